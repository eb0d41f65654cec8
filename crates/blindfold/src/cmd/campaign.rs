//! `blindfold campaign` (under construction).

/// Arguments of `blindfold campaign`.
#[derive(Debug, clap::Args)]
pub struct CampaignArgs {}

/// Runs `blindfold campaign`.
pub fn run(_args: CampaignArgs) -> anyhow::Result<()> {
    anyhow::bail!("`blindfold campaign` is not written yet")
}
