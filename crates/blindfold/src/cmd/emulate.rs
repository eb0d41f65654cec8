//! `blindfold emulate` (under construction).

/// Arguments of `blindfold emulate`.
#[derive(Debug, clap::Args)]
pub struct EmulateArgs {}

/// Runs `blindfold emulate`.
pub fn run(_args: EmulateArgs) -> anyhow::Result<()> {
    anyhow::bail!("`blindfold emulate` is not written yet")
}
