//! `blindfold insert` (under construction).

/// Arguments of `blindfold insert`.
#[derive(Debug, clap::Args)]
pub struct InsertArgs {}

/// Runs `blindfold insert`.
pub fn run(_args: InsertArgs) -> anyhow::Result<()> {
    anyhow::bail!("`blindfold insert` is not written yet")
}
