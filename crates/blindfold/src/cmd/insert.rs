//! `blindfold insert`: one insertion, with the knowledge from an EKB file or the PKB.

use super::cell::{CellArgs, open_cell};
use super::pkb::{load_config, load_pkb};
use anyhow::Context as _;
use blindfold_core::record::InsertionRecord;
use blindfold_core::{Geometry, TrialSetup};
use blindfold_nnc::{Controller, Ekb, InsertionMeta, Knowledge};
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// On or off.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum OnOff {
    /// Enabled.
    On,
    /// Disabled.
    Off,
}

/// Arguments of `blindfold insert`.
#[derive(Debug, clap::Args)]
pub struct InsertArgs {
    /// Peg/hole cross-section: circular, square, radiused-square.
    #[arg(long, default_value = "circular")]
    pub geometry: Geometry,
    /// Start offset of the hole from where the robot believes it is: dx,dy,drz in mm, mm, degrees
    /// (e.g. `--offset -2.5,-2.5,0`).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_offset, default_value = "0,0,0")]
    pub offset: [f64; 3],
    /// On-line learning.
    #[arg(long, value_enum, default_value_t = OnOff::On)]
    pub learning: OnOff,
    /// EKB file: loaded when it exists (else the PKB), saved after the insertion.
    #[arg(long, value_name = "FILE")]
    pub ekb: Option<PathBuf>,
    /// PKB file; the embedded default when absent.
    #[arg(long, value_name = "FILE")]
    pub pkb: Option<PathBuf>,
    /// Write the per-step trace as CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub trace: Option<PathBuf>,
    /// Write the insertion record as JSON.
    #[arg(long, value_name = "FILE.json")]
    pub json: Option<PathBuf>,
    /// Controller configuration (TOML).
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Seed of the trial (sensor noise).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Leave every clock reading out of the records (processing times 0, no step times, no start
    /// time), so that two runs with the same arguments write identical files.
    #[arg(long)]
    pub deterministic: bool,
    /// The cell.
    #[command(flatten)]
    pub cell: CellArgs,
}

fn parse_offset(s: &str) -> Result<[f64; 3], String> {
    let v: Vec<f64> =
        s.split(',').map(|x| x.trim().parse::<f64>().map_err(|e| format!("`{x}`: {e}"))).collect::<Result<_, _>>()?;
    match v.as_slice() {
        [dx, dy, drz] if v.iter().all(|x| x.is_finite()) => Ok([*dx, *dy, *drz]),
        [_, _, _] => Err("offsets must be finite".into()),
        _ => Err(format!("expected DX,DY,DRZ (mm, mm, degrees), got {} values", v.len())),
    }
}

/// Runs `blindfold insert`.
pub fn run(args: InsertArgs) -> anyhow::Result<()> {
    let cfg = load_config(args.config.as_deref())?;
    let pkb = load_pkb(args.pkb.as_deref(), &cfg)?;
    let (mut knowledge, completed) = match args.ekb.as_deref().map(|p| Ekb::load_for(p, &cfg)).transpose()?.flatten() {
        Some(ekb) => (ekb.knowledge, ekb.insertions_completed),
        None => (Knowledge::from_pkb(&pkb, cfg.network())?, 0),
    };
    for path in [&args.ekb, &args.trace, &args.json].into_iter().flatten() {
        super::check_writable(path)?;
    }
    let mut cell = open_cell(&args.cell, &cfg)?;
    let [dx, dy, drz] = args.offset;
    let setup = TrialSetup::from_mm_deg(args.geometry, [dx, dy], drz, args.seed);
    cell.begin_trial(&setup).context("setting up the trial")?;
    let meta = InsertionMeta {
        index: completed + 1,
        geometry: args.geometry,
        learning: args.learning == OnOff::On,
        seed: args.seed,
    };
    let info = super::run_info(&cfg, &args.cell, args.pkb.as_deref(), args.deterministic)?;
    let link_before = cell.link_stats();
    let run = Controller::new(cfg).insert(&mut cell, &mut knowledge, &meta)?;
    let mut record = run.into_record([dx, dy], drz, cell.ground_truth());
    record.link = cell.link_stats().map(|after| after.since(&link_before.unwrap_or_default()));
    if let Some(l) = &record.link {
        eprintln!(
            "robot link: {} cycles, {} missed (replies after the robot's deadline), {} late replies, {} corrections resent",
            l.cycles, l.missed_cycles, l.late_replies, l.resent_corrections
        );
    }
    record.run = Some(info.clone());
    if args.deterministic {
        record.strip_timings();
    }
    if let Some(path) = &args.ekb {
        Ekb::new(completed + 1, knowledge, &cfg).with_run(Some(info)).save(path)?;
    }
    if let Some(path) = &args.trace {
        write_trace_csv(&record, path)?;
    }
    if let Some(path) = &args.json {
        super::write_atomic(path, (serde_json::to_string_pretty(&record)? + "\n").as_bytes())?;
    }
    let printed = print_summary(&record);
    if args.ekb.is_none() && record.new_patterns > 0 {
        eprintln!(
            "note: the {} pattern-motion pair(s) learned were discarded; give --ekb FILE to keep them for the next \
             insertion",
            record.new_patterns
        );
    }
    // A failed insertion is the exit status even when stdout was closed early.
    if !record.success {
        anyhow::bail!("the insertion did not succeed: {}", record.outcome);
    }
    Ok(printed?)
}

fn print_summary(r: &InsertionRecord) -> std::io::Result<()> {
    let learned: Vec<&str> = r.learned_motions.iter().map(|m| m.name()).collect();
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "insertion {} ({}, offset {:.2}, {:.2} mm, {} deg, learning {})",
        r.index,
        r.geometry,
        r.offset_mm[0],
        r.offset_mm[1],
        r.offset_deg,
        if r.learning { "on" } else { "off" }
    )?;
    writeln!(out, "  outcome            {}", r.outcome)?;
    writeln!(out, "  new patterns       {} {}", r.new_patterns, learned.join(", "))?;
    writeln!(out, "  alignment motions  {}", r.alignment_motions)?;
    writeln!(out, "  total motions      {}", r.total_motions)?;
    writeln!(out, "  processing time    {:.3} ms (controller only)", r.processing_time_s * 1e3)?;
    writeln!(out, "  peak F             {:.2} N", r.peak_force_n)?;
    if let Some(gt) = &r.ground_truth {
        writeln!(out, "  ground truth       depth {:.2} mm, {}", gt.depth_m * 1e3, gt.state)?;
    }
    Ok(())
}

/// Writes one CSV row per step.
pub fn write_trace_csv(r: &InsertionRecord, path: &Path) -> anyhow::Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "step",
        "motion",
        "zone",
        "learned",
        "category",
        "force_before_n",
        "force_after_n",
        "fx_n",
        "fy_n",
        "fz_n",
        "mx_nm",
        "my_nm",
        "mz_nm",
        "fx_after_n",
        "fy_after_n",
        "fz_after_n",
        "mx_after_nm",
        "my_after_nm",
        "mz_after_nm",
        "processing_time_us",
        "x_mm",
        "y_mm",
        "z_mm",
        "rx_deg",
        "ry_deg",
        "rz_deg",
        "time_s",
    ])?;
    for s in &r.trace {
        let mut row = vec![
            s.step.to_string(),
            s.motion.map(|m| m.name().to_string()).unwrap_or_default(),
            format!("{:?}", s.zone).to_lowercase(),
            s.learned.to_string(),
            s.category.map(|c| c.to_string()).unwrap_or_default(),
            format!("{:.6}", s.force_before),
            s.force_after.map(|f| format!("{f:.6}")).unwrap_or_default(),
        ];
        row.extend(s.wrench_before.components().iter().map(|v| format!("{v:.6}")));
        match &s.wrench_after {
            Some(w) => row.extend(w.components().iter().map(|v| format!("{v:.6}"))),
            None => row.extend(std::iter::repeat_n(String::new(), 6)),
        }
        row.push(format!("{:.3}", s.processing_time_s * 1e6));
        // The pose commanded at the end of the step, mm and degrees from the start pose.
        match &s.commanded {
            Some(c) => row.extend(c.position_mm.iter().chain(&c.rotation_deg).map(|v| format!("{v:.6}"))),
            None => row.extend(std::iter::repeat_n(String::new(), 6)),
        }
        row.push(s.time_s.map(|t| format!("{t:.6}")).unwrap_or_default());
        w.write_record(&row)?;
    }
    let bytes = w.into_inner().map_err(|e| anyhow::anyhow!("formatting the trace CSV: {e}"))?;
    super::write_atomic(path, &bytes)
}
