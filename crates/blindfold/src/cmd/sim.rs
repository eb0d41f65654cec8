//! `blindfold sim` (under construction).

/// `blindfold sim` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum SimCommand {
    /// Placeholder until this subcommand is written.
    Todo,
}

/// Runs `blindfold sim`.
pub fn run(_cmd: SimCommand) -> anyhow::Result<()> {
    anyhow::bail!("`blindfold sim` is not written yet")
}
