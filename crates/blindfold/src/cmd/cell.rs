//! Cell construction shared by `blindfold insert` and `blindfold campaign`.
//!
//! Every command that drives a cell takes [`CellArgs`] and calls [`open_cell`], so a new backend
//! (the hardware cells) is added here once and every command gets it.

use anyhow::Context as _;
use blindfold_core::Workcell;
use blindfold_sim::{SimCell, SimConfig};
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
    /// Simulator configuration (TOML, `blindfold_sim::SimConfig`); the simulator's defaults when
    /// absent.
    #[arg(long = "sim-config", value_name = "FILE.toml")]
    pub sim_config: Option<PathBuf>,
}

/// Reads the simulator configuration `args` names, or the defaults.
pub fn sim_config(args: &CellArgs) -> anyhow::Result<SimConfig> {
    match &args.sim_config {
        None => Ok(SimConfig::default()),
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading the simulator configuration {}", path.display()))?;
            toml::from_str(&text).with_context(|| format!("simulator configuration {}", path.display()))
        }
    }
}

/// Opens the cell `args` describe.
pub fn open_cell(args: &CellArgs) -> anyhow::Result<Box<dyn Workcell + Send>> {
    match args.cell {
        CellKind::Sim => {
            let config = sim_config(args)?;
            let cell = SimCell::new(config).context("starting the simulator")?;
            Ok(Box::new(cell))
        }
    }
}
