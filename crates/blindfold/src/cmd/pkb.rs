//! `blindfold pkb`: teach the primitive knowledge base (paper section 5.1, Fig. 6) and show it
//! (Fig. 7). Also the configuration and PKB loading every controller command shares.

use super::cell::{CellArgs, open_cell};
use anyhow::Context as _;
use blindfold_nnc::{NncConfig, Pkb, teach_pkb};
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// `blindfold pkb` subcommands.
#[derive(Debug, clap::Subcommand)]
#[allow(clippy::large_enum_variant)] // Parsed once per process; boxing buys nothing.
pub enum PkbCommand {
    /// Teach the 12-pattern PKB on a cell by pressing the peg against the parts (section 5.1).
    /// `blindfold pkb teach -o data/pkb.json` regenerates the default PKB shipped with the source.
    #[command(after_help = "Examples:\n  \
        blindfold pkb teach -o pkb.json                          # teach on the simulator\n  \
        blindfold pkb teach --single-component -o pkb-fig6.json  # the idealised PKB of Figs. 6-7")]
    Teach(TeachArgs),
    /// Print a PKB (default: the embedded one) like the paper's Fig. 7.
    #[command(after_help = "Example:\n  blindfold pkb show pkb.json")]
    Show {
        /// PKB file; the embedded default when absent.
        file: Option<PathBuf>,
    },
}

/// Arguments of `blindfold pkb teach`.
#[derive(Debug, clap::Args)]
pub struct TeachArgs {
    /// Where to write the PKB. Required: there is no default, so a teach never overwrites the
    /// shipped data/pkb.json unless asked to (`-o data/pkb.json`).
    #[arg(long, short, value_name = "FILE.json")]
    pub output: PathBuf,
    /// Controller configuration (TOML); the defaults when absent.
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Seed of the teaching trials (sensor noise).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Write the idealised single-component PKB of Figs. 6-7 (each pattern one component at the
    /// teaching target, as against a rigid flat object) instead of teaching on the cell.
    #[arg(long)]
    pub single_component: bool,
    /// The cell.
    #[command(flatten)]
    pub cell: CellArgs,
}

/// Loads the controller configuration, or the defaults.
pub fn load_config(path: Option<&Path>) -> anyhow::Result<NncConfig> {
    match path {
        None => Ok(NncConfig::default()),
        Some(p) => Ok(NncConfig::from_file(p)?),
    }
}

/// Loads a PKB file, or the embedded default, and checks it was scaled like `cfg` says.
pub fn load_pkb(path: Option<&Path>, cfg: &NncConfig) -> anyhow::Result<Pkb> {
    let (pkb, origin) = match path {
        None => (Pkb::shipped()?, "<embedded data/pkb.json>".to_string()),
        Some(p) => (Pkb::from_file(p)?, p.display().to_string()),
    };
    pkb.check_scaling(cfg.sensor(), &origin)?;
    Ok(pkb)
}

/// Runs `blindfold pkb`.
pub fn run(cmd: PkbCommand) -> anyhow::Result<()> {
    match cmd {
        PkbCommand::Teach(args) => {
            let cfg = load_config(args.config.as_deref())?;
            if let Some(dir) = args.output.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
            }
            super::check_writable(&args.output)?;
            if args.single_component {
                let pkb = blindfold_nnc::teach::single_component_pkb(&cfg);
                super::write_atomic(&args.output, pkb.to_json().as_bytes())?;
                print_pkb(&pkb)?;
                println!("wrote {}", args.output.display());
                return Ok(());
            }
            let mut cell = open_cell(&args.cell, &cfg)?;
            let source = format!("{:?} cell", args.cell.cell).to_lowercase();
            let source = match &args.cell.sim_config {
                Some(p) => format!("{source} ({})", p.display()),
                None => format!("{source} (default configuration)"),
            };
            let pkb = teach_pkb(&mut cell, &cfg, args.seed, &source).context("teaching the PKB")?;
            super::write_atomic(&args.output, pkb.to_json().as_bytes())?;
            print_pkb(&pkb)?;
            println!("wrote {}", args.output.display());
            Ok(())
        }
        PkbCommand::Show { file } => {
            let pkb = match &file {
                None => Pkb::shipped()?,
                Some(p) => Pkb::from_file(p)?,
            };
            print_pkb(&pkb)?;
            Ok(())
        }
    }
}

fn print_pkb(pkb: &Pkb) -> std::io::Result<()> {
    let mut out = std::io::stdout().lock();
    writeln!(out, "PKB ({}): pattern - 0.5 per component (0.5 = no load; ±0.5 = the sensor range)", pkb.source)?;
    writeln!(out, "{:>5}  {:>7} {:>7} {:>7} {:>7} {:>7} {:>7}  taught by", "PM", "fx", "fy", "fz", "mx", "my", "mz")?;
    for e in &pkb.entries {
        let p: Vec<String> = e.pattern.iter().map(|v| format!("{:+7.3}", v - 0.5)).collect();
        writeln!(out, "{:>5}  {}  {}", e.motion.name(), p.join(" "), e.taught_by)?;
    }
    Ok(())
}
