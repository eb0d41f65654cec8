//! `blindfold ekb`: inspect an enhanced knowledge base file.

use blindfold_core::PrimitiveMotion;
use blindfold_core::record::Provenance;
use blindfold_nnc::Ekb;
use std::io::Write as _;
use std::path::PathBuf;

/// `blindfold ekb` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum EkbCommand {
    /// List the knowledge: counts per motion and every pattern with its provenance.
    #[command(after_help = "Example:\n  blindfold campaign --ekb ekb.json && blindfold ekb show ekb.json | less")]
    Show {
        /// The EKB file.
        file: PathBuf,
    },
}

/// Runs `blindfold ekb`.
pub fn run(cmd: EkbCommand) -> anyhow::Result<()> {
    match cmd {
        EkbCommand::Show { file } => {
            let ekb = Ekb::load(&file)?;
            let k = &ekb.knowledge;
            // One pattern a line, hundreds of lines after a long campaign: written to a locked stdout with `writeln!`,
            // so a closed pipe (`| head`) is an error `main` ends quietly on, not a panic.
            let mut out = std::io::stdout().lock();
            writeln!(
                out,
                "{}: {} insertions, {} PKB patterns + {} learned, {} ARTa categories",
                file.display(),
                ekb.insertions_completed,
                k.pkb().len(),
                k.learned().len(),
                k.categories()
            )?;
            writeln!(out, "\n{:>5} {:>4} {:>8}", "PM", "PKB", "learned")?;
            for m in PrimitiveMotion::ALL {
                let pkb = k.pkb().iter().filter(|r| r.motion == m).count();
                let learned = k.learned().iter().filter(|r| r.motion == m).count();
                writeln!(out, "{:>5} {:>4} {:>8}", m.name(), pkb, learned)?;
            }
            writeln!(
                out,
                "\n{:>4} {:>5}  {:>6} {:>6} {:>6} {:>6} {:>6} {:>6}  provenance",
                "#", "PM", "fx", "fy", "fz", "mx", "my", "mz"
            )?;
            for (i, r) in k.pkb().iter().chain(k.learned()).enumerate() {
                let p: Vec<String> = r.pattern.iter().map(|v| format!("{:+6.3}", v - 0.5)).collect();
                let prov = match &r.provenance {
                    Provenance::Pkb => "PKB".to_string(),
                    Provenance::Learned { insertion, geometry, step } => {
                        format!("learned in insertion {insertion} ({geometry}), step {step}")
                    }
                };
                writeln!(out, "{:>4} {:>5}  {}  {}", i + 1, r.motion.name(), p.join(" "), prov)?;
            }
            Ok(())
        }
    }
}
