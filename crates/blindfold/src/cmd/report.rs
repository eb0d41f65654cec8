//! `blindfold report` (under construction).

/// Arguments of `blindfold report`.
#[derive(Debug, clap::Args)]
pub struct ReportArgs {}

/// Runs `blindfold report`.
pub fn run(_args: ReportArgs) -> anyhow::Result<()> {
    anyhow::bail!("`blindfold report` is not written yet")
}
