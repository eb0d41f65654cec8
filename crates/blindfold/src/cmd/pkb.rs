//! `blindfold pkb` (under construction).

/// `blindfold pkb` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum PkbCommand {
    /// Placeholder until this subcommand is written.
    Todo,
}

/// Runs `blindfold pkb`.
pub fn run(_cmd: PkbCommand) -> anyhow::Result<()> {
    anyhow::bail!("`blindfold pkb` is not written yet")
}
