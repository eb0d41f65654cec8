//! Cell construction shared by `blindfold insert` and `blindfold campaign`.
//!
//! Every command that drives a cell takes [`CellArgs`] and calls [`open_cell`], so a new backend
//! (the hardware cells) is added here once and every command gets it.

use anyhow::Context as _;
use blindfold_core::Workcell;
use std::path::PathBuf;

/// Which cell to drive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CellKind {
    /// The embedded quasi-static simulator (`blindfold-sim`).
    Sim,
}

/// Options that choose and configure the cell.
#[derive(Debug, Clone, clap::Args)]
pub struct CellArgs {
    /// The cell to drive.
    #[arg(long = "cell", value_enum, default_value_t = CellKind::Sim)]
    pub cell: CellKind,
    /// Simulator configuration (TOML); the simulator's defaults when absent.
    #[arg(long = "sim-config", value_name = "FILE.toml")]
    pub sim_config: Option<PathBuf>,
}

/// Opens the cell `args` describe.
#[allow(dead_code)] // Used by `insert` and `campaign`, being written now.
pub fn open_cell(args: &CellArgs) -> anyhow::Result<Box<dyn Workcell + Send>> {
    match args.cell {
        CellKind::Sim => {
            if let Some(path) = &args.sim_config {
                let _text = std::fs::read_to_string(path)
                    .with_context(|| format!("reading the simulator configuration {}", path.display()))?;
            }
            anyhow::bail!("the simulator cell is not available yet (blindfold-sim is being written)")
        }
    }
}
