//! `blindfold ekb` (under construction).

/// `blindfold ekb` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum EkbCommand {
    /// Placeholder until this subcommand is written.
    Todo,
}

/// Runs `blindfold ekb`.
pub fn run(_cmd: EkbCommand) -> anyhow::Result<()> {
    anyhow::bail!("`blindfold ekb` is not written yet")
}
