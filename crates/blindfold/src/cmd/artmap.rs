//! `blindfold artmap` (under construction).

/// `blindfold artmap` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum ArtmapCommand {
    /// Placeholder until this subcommand is written.
    Todo,
}

/// Runs `blindfold artmap`.
pub fn run(_cmd: ArtmapCommand) -> anyhow::Result<()> {
    anyhow::bail!("`blindfold artmap` is not written yet")
}
