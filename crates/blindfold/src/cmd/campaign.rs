//! `blindfold campaign`: a protocol of insertions; by default the paper's Table 1 on the
//! simulator, printed beside the paper's numbers.

use super::cell::{CellArgs, open_cell};
use super::pkb::{load_config, load_pkb};
use blindfold_core::paper::TABLE1;
use blindfold_core::record::{CampaignRecord, InsertionRecord};
use blindfold_nnc::{CampaignOptions, Protocol, RandomSpec, run_campaign};
use std::io::Write as _;
use std::path::PathBuf;

/// Which protocol.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ProtocolKind {
    /// The paper's Table 1: 22 insertions, three geometries, PKB resets as core::paper::TABLE1.
    Table1,
    /// Seeded random geometries and offsets up to 2.5 mm, learning on, one knowledge base.
    Random,
}

/// Arguments of `blindfold campaign`.
#[derive(Debug, clap::Args)]
pub struct CampaignArgs {
    /// The protocol.
    #[arg(long, value_enum, default_value_t = ProtocolKind::Table1)]
    pub protocol: ProtocolKind,
    /// Number of insertions of the random protocol (22 when absent; Table 1 always has its 22).
    #[arg(long)]
    pub insertions: Option<usize>,
    /// Override the protocol's learning flags for every insertion (e.g. `--protocol random
    /// --learning off` runs the PKB alone on random offsets).
    #[arg(long, value_enum)]
    pub learning: Option<super::insert::OnOff>,
    /// Random protocol: offsets uniform in the disc of this radius, mm.
    #[arg(long, default_value_t = 2.5, value_name = "MM")]
    pub max_offset_mm: f64,
    /// Random protocol: orientation errors uniform in [-D, D] degrees (square and
    /// radiused-square pegs; a circular peg has none).
    #[arg(long, default_value_t = 0.0, value_name = "D")]
    pub max_rz_deg: f64,
    /// Seed of the run (trial noise; the random protocol's draws).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Persist the EKB here as the insertions finish (loaded at start when it exists).
    #[arg(long, value_name = "FILE")]
    pub ekb: Option<PathBuf>,
    /// PKB file; the embedded default when absent.
    #[arg(long, value_name = "FILE")]
    pub pkb: Option<PathBuf>,
    /// Controller configuration (TOML).
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Write the campaign record (JSON) as the insertions finish: after every one unless the saves would
    /// take more than a fifth of the time (a killed campaign keeps what it saved; `--resume` goes on).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Continue a killed campaign from its record (`--json`) and EKB (`--ekb`), with the same protocol
    /// arguments; it ends with the record and EKB an uninterrupted run writes (timings apart).
    #[arg(long, requires_all = ["json", "ekb"])]
    pub resume: bool,
    /// Render the report (figures and HTML) into this directory.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// Also print p50/p99 of one controller decision at 12, 1,000 and 100,000 categories.
    #[arg(long)]
    pub bench: bool,
    /// Leave every clock reading out of the record and the EKB (processing times 0, no step
    /// times, no start time), so that two runs with the same arguments write identical files.
    #[arg(long)]
    pub deterministic: bool,
    /// The cell.
    #[command(flatten)]
    pub cell: CellArgs,
}

/// Runs `blindfold campaign`.
pub fn run(args: CampaignArgs) -> anyhow::Result<()> {
    let cfg = load_config(args.config.as_deref())?;
    let pkb = load_pkb(args.pkb.as_deref(), &cfg)?;
    let mut protocol = match args.protocol {
        ProtocolKind::Table1 => {
            if args.insertions.is_some() {
                anyhow::bail!("--insertions applies to --protocol random; Table 1 has its own 22 insertions");
            }
            Protocol::table1()
        }
        ProtocolKind::Random => {
            if !(args.max_offset_mm.is_finite() && (0.0..=10.0).contains(&args.max_offset_mm)) {
                anyhow::bail!("--max-offset-mm {} must be in [0, 10] mm", args.max_offset_mm);
            }
            if !(args.max_rz_deg.is_finite() && (0.0..=10.0).contains(&args.max_rz_deg)) {
                anyhow::bail!("--max-rz-deg {} must be in [0, 10] degrees", args.max_rz_deg);
            }
            let spec = RandomSpec { max_offset_mm: args.max_offset_mm, max_rz_deg: args.max_rz_deg };
            Protocol::random_with(args.insertions.unwrap_or(22), args.seed, &spec)
        }
    };
    if args.protocol == ProtocolKind::Table1 && (args.max_offset_mm != 2.5 || args.max_rz_deg != 0.0) {
        anyhow::bail!("--max-offset-mm and --max-rz-deg apply to --protocol random");
    }
    if let Some(l) = args.learning {
        for p in &mut protocol.insertions {
            p.learning = l == super::insert::OnOff::On;
        }
    }
    for path in [&args.ekb, &args.json].into_iter().flatten() {
        super::check_writable(path)?;
    }
    let mut cell = open_cell(&args.cell, &cfg)?;
    let bar = indicatif::ProgressBar::new(protocol.insertions.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} insertions {msg}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_prefix(format!("campaign {}", protocol.name));
    let run = super::run_info(&cfg, &args.cell, args.pkb.as_deref(), args.deterministic)?;
    let options = CampaignOptions {
        seed: args.seed,
        ekb: args.ekb.clone(),
        run: Some(run),
        record: args.json.clone(),
        resume: args.resume,
    };
    let mut record = run_campaign(&mut cell, &cfg, &pkb, &protocol, &options, |r| {
        bar.set_message(format!("#{} {}", r.index, if r.success { "ok" } else { "FAILED" }));
        bar.inc(1);
    })?;
    bar.finish_and_clear();
    if args.deterministic {
        record.strip_timings();
    }
    // The files first: a reader that closes stdout early (`| head`) must not cost the record or the report.
    let mut wrote = Vec::new();
    if let Some(path) = &args.json {
        // Written by the campaign as the insertions finish; once more here for a campaign of no insertions.
        if record.insertions.is_empty() {
            blindfold_nnc::save_record(&record, path)?;
        }
        wrote.push(format!("wrote {}", path.display()));
    }
    if let Some(dir) = &args.report {
        let summary = blindfold_report::render_report(&record, dir)?;
        wrote.push(format!("report: {}", summary.index.display()));
    }
    let printed = (|| -> anyhow::Result<()> {
        print_table(&record, args.protocol == ProtocolKind::Table1)?;
        let mut out = std::io::stdout().lock();
        for line in wrote {
            writeln!(out, "{line}")?;
        }
        if args.bench {
            for (n, decisions) in [(12usize, 20_000usize), (1_000, 20_000), (100_000, 2_000)] {
                writeln!(
                    out,
                    "decision latency {}",
                    blindfold_nnc::bench::decision_latency_with(&cfg, n, decisions, args.seed)?
                )?;
            }
        }
        Ok(())
    })();
    // A failed insertion is the exit status even when stdout was closed early.
    if let Some(failures) = failure_summary(&record) {
        anyhow::bail!(failures);
    }
    printed
}

/// `None` when every insertion succeeded; else which ones failed and how, in words.
fn failure_summary(record: &CampaignRecord) -> Option<String> {
    let failed: Vec<String> =
        record.insertions.iter().filter(|r| !r.success).map(|r| format!("#{}: {}", r.index, r.outcome)).collect();
    (!failed.is_empty()).then(|| {
        format!("{} of {} insertions did not succeed ({})", failed.len(), record.insertions.len(), failed.join("; "))
    })
}

fn motions(r: &InsertionRecord) -> String {
    r.learned_motions.iter().map(|m| m.name()).collect::<Vec<_>>().join(", ")
}

/// One line per insertion (a random campaign may have thousands): written with `writeln!` so a closed pipe ends the
/// command quietly instead of panicking.
fn print_table(record: &CampaignRecord, with_paper: bool) -> std::io::Result<()> {
    let mut out = std::io::stdout().lock();
    let paper = |i: usize| if with_paper { TABLE1.get(i) } else { None };
    if with_paper {
        writeln!(
            out,
            "Campaign `{}` (seed {}): ours | paper (Lopez-Juarez & Howarth, Table 1). Time: ours = controller only, \
             ms;",
            record.protocol, record.seed
        )?;
        writeln!(out, "paper = s on a 100 MHz Pentium. Alignment = motions other than Z-.")?;
    } else {
        // The paper has no numbers for this protocol: no paper columns are named.
        writeln!(
            out,
            "Campaign `{}` (seed {}). Time: controller only, ms. Alignment = motions other than Z-.",
            record.protocol, record.seed
        )?;
    }
    let (time, comments) = if with_paper { ("time ms|s", "paper comments") } else { ("time ms", "") };
    writeln!(
        out,
        "{:>3} {:<15} {:<20} {:<5} {:>9} {:>9} {:>9} {:>13} {:<4} {:<22} {comments}",
        "#", "geometry", "offset (mm,mm,deg)", "learn", "new", "align", "total", time, "ok", "learned (ours)",
    )?;
    for (i, r) in record.insertions.iter().enumerate() {
        let p = paper(i);
        let pair = |ours: usize, theirs: Option<usize>| match theirs {
            Some(t) => format!("{ours:>3} | {t:<3}"),
            None => format!("{ours:>3}"),
        };
        let time = match p {
            Some(p) => format!("{:>6.3} | {:<4.2}", r.processing_time_s * 1e3, p.processing_time_s),
            None => format!("{:>6.3}", r.processing_time_s * 1e3),
        };
        writeln!(
            out,
            "{:>3} {:<15} {:<20} {:<5} {:>9} {:>9} {:>9} {:>13} {:<4} {:<22} {}",
            r.index,
            r.geometry.name(),
            format!("({:.2}, {:.2}, {:.1})", r.offset_mm[0], r.offset_mm[1], r.offset_deg),
            if r.learning { "ON" } else { "OFF" },
            pair(r.new_patterns, p.map(|p| p.new_patterns)),
            pair(r.alignment_motions, p.map(|p| p.alignment_motions)),
            pair(r.total_motions, p.map(|p| p.total_motions)),
            time,
            if r.success { "yes" } else { "NO" },
            motions(r),
            p.map(|p| p.comments).unwrap_or(""),
        )?;
    }
    let total_time: f64 = record.insertions.iter().map(|r| r.processing_time_s).sum();
    let ok = record.insertions.iter().filter(|r| r.success).count();
    writeln!(
        out,
        "{ok}/{} inserted; {} patterns learned; controller time {:.2} ms in total",
        record.insertions.len(),
        record.learned.len(),
        total_time * 1e3
    )?;
    Ok(())
}
