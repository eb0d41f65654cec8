//! `blindfold sim`: look at the simulator's force field. Thin glue over `blindfold_sim`:
//! `probe` one pose, `sweep` a grid of lateral offsets to CSV, `bench` the simulator on the
//! motions of recorded campaigns.
//!
//! Poses are given the way robot people write them: millimetres and degrees, relative to the hole
//! centre on the top face (z up, so a tip 2 mm inside the hole has z = -2). Readings are noise-free
//! unless `--noise` is given; the sensor is tared in free space, as before a real insertion.

use anyhow::Context as _;
use blindfold_core::Geometry;
use blindfold_sim::{Pose, ProbeResult, SensorConfig, SimCell, SimConfig};
use std::io::Write as _;
use std::path::PathBuf;

/// `blindfold sim` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum SimCommand {
    /// Print the wrench and contact state with the peg tip commanded to one pose.
    #[command(after_help = "Example:\n  blindfold sim probe --geometry square --pose -1,0,-2,0,0,0")]
    Probe(ProbeArgs),
    /// Write a CSV of the wrench over a grid of lateral offsets at one depth.
    #[command(
        after_help = "Example:\n  blindfold sim sweep --depth-mm 3 --range-mm 2 --step-mm 0.25 --output sweep.csv"
    )]
    Sweep(SweepArgs),
    /// Time the simulator on recorded campaigns (Table 1 and a seeded random protocol, replayed
    /// motion by motion): motions per second on one core and the cost per contact state.
    #[command(after_help = "Example:\n  blindfold sim bench --passes 3 --only table1")]
    Bench(BenchArgs),
}

/// The recorded sets of `blindfold sim bench` (`blindfold_sim::replay`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ReplaySet {
    /// The first landing's controller (`replay::recorded`).
    FirstLanding,
    /// Today's default controller (`replay::recorded_default`).
    Default,
    /// Both.
    All,
}

/// Arguments of `blindfold sim bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Timed passes over the recorded set (after one warm-up pass); the medians are reported.
    #[arg(long, default_value_t = 5)]
    pub passes: usize,
    /// Which recorded campaigns: the first landing's controller (`first-landing`: the speed
    /// target's set, with its limit cycles and failures), today's default controller (`default`:
    /// what users run), or both.
    #[arg(long, value_enum, default_value_t = ReplaySet::FirstLanding)]
    pub set: ReplaySet,
    /// Replay only the sequences whose label starts with this (`table1`, `random9`, `table1-3`;
    /// `default-random9` in the default set).
    #[arg(long)]
    pub only: Option<String>,
    /// Also replay at these sampling densities relative to the default (e.g. `0.5,2,4`): the
    /// cost against the number of samples.
    #[arg(long, value_delimiter = ',')]
    pub density: Vec<f64>,
    /// Simulator configuration (TOML, `blindfold_sim::SimConfig`); the campaigns' defaults when
    /// absent.
    #[arg(long = "sim-config", value_name = "FILE.toml")]
    pub sim_config: Option<PathBuf>,
}

/// Arguments of `blindfold sim probe`.
#[derive(Debug, clap::Args)]
pub struct ProbeArgs {
    /// Peg/hole cross-section: circular, square, radiused-square.
    #[arg(long, default_value = "circular")]
    pub geometry: Geometry,
    /// Commanded pose of the peg tip relative to the hole centre on the top face:
    /// X,Y,Z,RX,RY,RZ in mm and degrees (rotation vector), e.g. `--pose -1,0,-2,0,0,0`.
    #[arg(long, allow_hyphen_values = true, value_parser = parse_pose)]
    pub pose: [f64; 6],
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Add the sensor's noise (default configuration; see `--seed`).
    #[arg(long)]
    pub noise: bool,
    /// Seed of the trial's random elements (sensor noise and bias, robot positioning errors).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Simulator configuration (TOML, `blindfold_sim::SimConfig`).
    #[arg(long = "sim-config", value_name = "FILE.toml")]
    pub sim_config: Option<PathBuf>,
}

/// Arguments of `blindfold sim sweep`.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// Peg/hole cross-section: circular, square, radiused-square.
    #[arg(long, default_value = "circular")]
    pub geometry: Geometry,
    /// Commanded depth of the tip below the top face, mm (e.g. 3 = 3 mm down, in the chamfer).
    #[arg(long = "depth-mm", allow_hyphen_values = true)]
    pub depth_mm: f64,
    /// Half width of the square grid of lateral offsets, mm.
    #[arg(long = "range-mm", default_value_t = 3.0)]
    pub range_mm: f64,
    /// Grid spacing, mm.
    #[arg(long = "step-mm", default_value_t = 0.5)]
    pub step_mm: f64,
    /// Orientation error about the peg axis, degrees.
    #[arg(long = "rz-deg", allow_hyphen_values = true, default_value_t = 0.0)]
    pub rz_deg: f64,
    /// Add the sensor's noise.
    #[arg(long)]
    pub noise: bool,
    /// Seed of the sweep: grid point k (in output order) is probed with seed SEED + k.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output CSV file; standard output when absent.
    #[arg(long, value_name = "FILE.csv")]
    pub output: Option<PathBuf>,
    /// Simulator configuration (TOML, `blindfold_sim::SimConfig`).
    #[arg(long = "sim-config", value_name = "FILE.toml")]
    pub sim_config: Option<PathBuf>,
}

fn parse_pose(s: &str) -> Result<[f64; 6], String> {
    let number = |x: &str| match x.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("`{x}` is not a finite number")),
        Err(e) => Err(format!("`{x}`: {e}")),
    };
    let v: Vec<f64> = s.split(',').map(number).collect::<Result<_, _>>()?;
    let n = v.len();
    v.try_into().map_err(|_| format!("expected 6 comma-separated numbers X,Y,Z,RX,RY,RZ (mm, degrees), got {n}"))
}

fn config(path: &Option<PathBuf>, noise: bool) -> anyhow::Result<SimConfig> {
    let mut config: SimConfig = match path {
        None => SimConfig::default(),
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("reading the simulator configuration {}", p.display()))?;
            toml::from_str(&text).with_context(|| format!("simulator configuration {}", p.display()))?
        }
    };
    if !noise {
        config.sensor = SensorConfig { noise_std_n: 0.0, noise_std_nm: 0.0, ..config.sensor };
    }
    Ok(config)
}

fn open(config: SimConfig, geometry: Geometry) -> anyhow::Result<SimCell> {
    use blindfold_core::{TrialSetup, Workcell as _};
    let mut cell = SimCell::new(config).context("starting the simulator")?;
    cell.begin_trial(&TrialSetup { geometry, dx_m: 0.0, dy_m: 0.0, drz_rad: 0.0, seed: 0 })?;
    Ok(cell)
}

/// Runs `blindfold sim`.
pub fn run(cmd: SimCommand) -> anyhow::Result<()> {
    match cmd {
        SimCommand::Probe(a) => probe(a),
        SimCommand::Sweep(a) => sweep(a),
        SimCommand::Bench(a) => bench(a),
    }
}

fn bench(a: BenchArgs) -> anyhow::Result<()> {
    use blindfold_sim::replay;
    // The campaigns ran with the sensor's noise: keep it (it costs a few draws per read).
    let base = config(&a.sim_config, true)?;
    let set = match a.set {
        ReplaySet::FirstLanding => replay::recorded(),
        ReplaySet::Default => replay::recorded_default(),
        ReplaySet::All => replay::recorded().into_iter().chain(replay::recorded_default()).collect(),
    };
    let sequences: Vec<_> =
        set.into_iter().filter(|s| a.only.as_deref().is_none_or(|p| s.label.starts_with(p))).collect();
    anyhow::ensure!(!sequences.is_empty(), "no recorded sequence is labelled {:?}", a.only.unwrap_or_default());
    let r = replay::bench(&base, &sequences, a.passes)?;
    println!(
        "replay of {} insertions, {} motions, {} passes (medians; one core)",
        sequences.len(),
        r.motions,
        r.passes
    );
    println!(
        "  {:.0} motions/s ({:.0} with trial set-ups); per motion p50 {:.1} us, p90 {:.1} us, p99 {:.1} us",
        r.motions_per_s, r.motions_per_s_with_setup, r.p50_us, r.p90_us, r.p99_us
    );
    println!("  {:<10} {:>8} {:>10} {:>10} {:>7}", "state", "motions", "p50 us", "p90 us", "time");
    for s in &r.per_state {
        let name = serde_json::to_value(s.state)?.as_str().unwrap_or("?").to_string();
        println!("  {name:<10} {:>8} {:>10.1} {:>10.1} {:>6.1}%", s.motions, s.p50_us, s.p90_us, 100.0 * s.share);
    }
    let failed: Vec<_> = r.per_insertion.iter().filter(|i| i.outcome != "inserted").collect();
    if !failed.is_empty() {
        let worst = failed.iter().map(|i| i.p50_ms).fold(0.0, f64::max);
        let names: Vec<String> = failed.iter().map(|i| format!("{} {:.1} ms", i.label, i.p50_ms)).collect();
        println!(
            "  failed insertions ({} motions each at most): worst {worst:.1} ms [{}]",
            failed.iter().map(|i| i.motions).max().unwrap_or(0),
            names.join(", ")
        );
    }
    let st = &r.solver;
    println!(
        "  solver per pass: {} sub-steps, {:.1} Newton iterations each, {:.1} contact evaluations per motion, {} halved, {} by the friction-cap fixed point, {} accepted unconverged (worst residual {:.2} N)",
        st.substeps,
        st.iterations as f64 / st.substeps.max(1) as f64,
        st.evaluations as f64 / r.motions.max(1) as f64,
        st.bisections,
        st.fixed_point,
        st.unconverged,
        st.worst_residual_n
    );
    for factor in a.density {
        anyhow::ensure!(factor.is_finite() && factor > 0.0, "--density {factor}: must be > 0");
        let config = SimConfig { sampling: base.sampling.scaled(factor), ..base.clone() };
        let peg = blindfold_sim::peg::Peg::new(Geometry::Circular, &config.parts, &config.sampling);
        let samples = peg.points.len() + config.sampling.edge_points;
        let r = replay::bench(&config, &sequences, a.passes)?;
        println!(
            "  density x{factor}: {samples} samples (circular peg), {:.0} motions/s, per motion p50 {:.1} us, {:.1} contact evaluations per motion, {} halved, {} unconverged",
            r.motions_per_s,
            r.p50_us,
            r.solver.evaluations as f64 / r.motions.max(1) as f64,
            r.solver.bisections,
            r.solver.unconverged
        );
    }
    Ok(())
}

fn probe(a: ProbeArgs) -> anyhow::Result<()> {
    let mut cell = open(config(&a.sim_config, a.noise)?, a.geometry)?;
    let p = a.pose;
    let pose = Pose {
        x_m: p[0] * 1e-3,
        y_m: p[1] * 1e-3,
        z_m: p[2] * 1e-3,
        rx_rad: p[3].to_radians(),
        ry_rad: p[4].to_radians(),
        rz_rad: p[5].to_radians(),
    };
    let r: ProbeResult = cell.probe_seeded(&pose, a.seed)?;
    if a.json {
        println!("{}", probe_json(&r));
    } else {
        let w = r.wrench;
        println!("state     {}", serde_json::to_value(r.state)?.as_str().unwrap_or("?"));
        println!("depth     {:.4} mm", r.depth_m * 1e3);
        println!("force     fx {:9.4}  fy {:9.4}  fz {:9.4}  N", w.fx_n, w.fy_n, w.fz_n);
        println!("moment    mx {:9.5}  my {:9.5}  mz {:9.5}  N m (about the sensor origin)", w.mx_nm, w.my_nm, w.mz_nm);
        if let Some(c) = r.saturated {
            println!("warning   {c} is beyond the sensor's range: a real sensor would report saturation");
        }
    }
    Ok(())
}

/// The `--json` output of `probe`: the wrench (N, N m), the state, the depth in mm and the
/// saturated component (`null` when none), so a script sees the saturation the text warns about.
fn probe_json(r: &ProbeResult) -> serde_json::Value {
    serde_json::json!({
        "wrench": r.wrench,
        "state": r.state,
        "depth_mm": r.depth_m * 1e3,
        "saturated": r.saturated,
    })
}

fn sweep(a: SweepArgs) -> anyhow::Result<()> {
    // Before minutes of probing, not after: the grid is only written once it is complete.
    if let Some(path) = &a.output {
        let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
        anyhow::ensure!(dir.is_dir(), "cannot write {}: directory {} does not exist", path.display(), dir.display());
    }
    let mut cell = open(config(&a.sim_config, a.noise)?, a.geometry)?;
    let points = cell.sweep(a.depth_mm * 1e-3, a.range_mm * 1e-3, a.step_mm * 1e-3, a.rz_deg.to_radians(), a.seed)?;
    let csv = sweep_csv(&points)?;
    match &a.output {
        // Atomically: a failed or interrupted run never leaves half a grid at `path`.
        Some(path) => {
            super::write_atomic(path, &csv)?;
            eprintln!("wrote {} grid points to {}", points.len(), path.display());
        }
        None => std::io::stdout().lock().write_all(&csv).context("writing the sweep to stdout")?,
    }
    let _ = std::io::stderr().flush();
    Ok(())
}

/// The sweep as CSV: offsets and depth in mm, forces in N, moments in N m.
fn sweep_csv(points: &[blindfold_sim::SweepPoint]) -> anyhow::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "x_mm",
        "y_mm",
        "fx_n",
        "fy_n",
        "fz_n",
        "mx_nm",
        "my_nm",
        "mz_nm",
        "state",
        "depth_mm",
        "saturated",
    ])?;
    for p in points {
        let r = &p.probe;
        let c = r.wrench.components();
        let state = serde_json::to_value(r.state)?.as_str().unwrap_or("?").to_string();
        let mut row: Vec<String> = vec![format!("{:.4}", p.x_m * 1e3), format!("{:.4}", p.y_m * 1e3)];
        row.extend(c.iter().map(|v| format!("{v:.6}")));
        row.push(state);
        row.push(format!("{:.4}", r.depth_m * 1e3));
        row.push(r.saturated.unwrap_or("").to_string());
        w.write_record(&row)?;
    }
    w.into_inner().map_err(|e| anyhow::anyhow!("formatting the sweep CSV: {}", e.error()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Debug, Parser)]
    struct Cli {
        #[command(subcommand)]
        cmd: SimCommand,
    }

    #[test]
    fn pose_takes_negative_numbers_in_mm_and_degrees() {
        let cli =
            Cli::try_parse_from(["blindfold", "probe", "--geometry", "square", "--pose", "-1,0,-2.5,0,0,-3"]).unwrap();
        match cli.cmd {
            SimCommand::Probe(a) => {
                assert_eq!(a.pose, [-1.0, 0.0, -2.5, 0.0, 0.0, -3.0]);
                assert_eq!(a.geometry, Geometry::Square);
                assert!(!a.json && !a.noise);
            }
            other => panic!("{other:?}"),
        }
    }

    /// `blindfold bench ARGS...` parsed.
    fn bench_args(args: &[&str]) -> BenchArgs {
        match Cli::try_parse_from(["blindfold", "bench"].iter().chain(args)).unwrap().cmd {
            SimCommand::Bench(a) => a,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn bench_takes_a_label_prefix_and_a_density_list() {
        let a = bench_args(&["--only", "table1-3", "--density", "0.5,2", "--passes", "1"]);
        assert_eq!((a.only.as_deref(), a.density.as_slice(), a.passes), (Some("table1-3"), &[0.5, 2.0][..], 1));
        assert_eq!(a.set, ReplaySet::FirstLanding);
        bench(a).unwrap();
    }

    #[test]
    fn bench_replays_the_default_controllers_set_too() {
        let a = bench_args(&["--set", "default", "--only", "default-rz9-3", "--passes", "1"]);
        assert_eq!(a.set, ReplaySet::Default);
        bench(a).unwrap();
        let first = BenchArgs {
            passes: 1,
            set: ReplaySet::FirstLanding,
            only: Some("default-".into()),
            density: vec![],
            sim_config: None,
        };
        assert!(
            bench(first).unwrap_err().to_string().contains("no recorded sequence"),
            "not in the first landing's set"
        );
    }

    #[test]
    fn bench_of_an_unknown_label_or_a_bad_density_is_an_error() {
        let args = |only: &str, density: Vec<f64>| BenchArgs {
            passes: 1,
            set: ReplaySet::FirstLanding,
            only: Some(only.into()),
            density,
            sim_config: None,
        };
        assert!(bench(args("no-such-label", vec![])).unwrap_err().to_string().contains("no recorded sequence"));
        assert!(bench(args("table1-3", vec![0.0])).unwrap_err().to_string().contains("must be > 0"));
    }

    #[test]
    fn pose_needs_six_numbers() {
        assert!(parse_pose("1,2,3").is_err());
        assert!(parse_pose("1,2,3,4,5").unwrap_err().contains("got 5"));
        assert!(parse_pose("1,2,3,4,5,6,7").unwrap_err().contains("got 7"));
        assert!(parse_pose("1,2,3,4,5,x").is_err());
        assert_eq!(parse_pose(" 1, 2,3,4,5,6 ").unwrap(), [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    }

    #[test]
    fn pose_rejects_nan_and_infinity_at_the_cli() {
        // Rejected here, in the user's mm and degrees, not later as an SI `Pose` debug dump.
        for bad in ["nan,0,0,0,0,0", "0,0,inf,0,0,0", "0,0,0,0,0,-infinity"] {
            let err = parse_pose(bad).unwrap_err();
            assert!(err.contains("not a finite number"), "{bad}: {err}");
        }
    }

    #[test]
    fn sweep_to_an_unwritable_path_fails_and_leaves_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("no-such-dir").join("grid.csv");
        let args = |output| SweepArgs {
            geometry: Geometry::Circular,
            depth_mm: 2.0,
            range_mm: 0.0,
            step_mm: 1.0,
            rz_deg: 0.0,
            noise: false,
            seed: 0,
            output: Some(output),
            sim_config: None,
        };
        let err = format!("{:#}", sweep(args(missing.clone())).unwrap_err());
        assert!(err.contains("no-such-dir") && err.contains("does not exist"), "checked before the sweep: {err}");
        // A rejected run keeps an existing file whole; a good one replaces it, leaving no temporary file.
        let existing = dir.path().join("grid.csv");
        std::fs::write(&existing, "old\n").unwrap();
        let mut bad = args(existing.clone());
        bad.step_mm = 0.0;
        assert!(sweep(bad).is_err());
        assert_eq!(std::fs::read_to_string(&existing).unwrap(), "old\n");
        sweep(args(existing.clone())).unwrap();
        let text = std::fs::read_to_string(&existing).unwrap();
        assert!(text.starts_with("x_mm,y_mm,fx_n"), "{text}");
        assert_eq!(text.lines().count(), 2, "{text}");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "no temporary file left");
    }

    #[test]
    fn sweep_arguments_parse() {
        let cli = Cli::try_parse_from(["blindfold", "sweep", "--depth-mm", "3", "--range-mm", "1", "--step-mm", "0.5"])
            .unwrap();
        assert!(matches!(cli.cmd, SimCommand::Sweep(SweepArgs { depth_mm: 3.0, .. })));
    }

    #[test]
    fn probe_json_is_one_object_with_the_agreed_keys() {
        let mut cell = open(config(&None, false).unwrap(), Geometry::Circular).unwrap();
        let r = cell.probe(&Pose { x_m: -1e-3, z_m: -3.5e-3, ..Pose::default() }).unwrap();
        // The function `probe --json` prints, not a copy of it.
        let v = probe_json(&r);
        let top: Vec<&String> = v.as_object().unwrap().keys().collect();
        assert_eq!(top, ["depth_mm", "saturated", "state", "wrench"]);
        assert!(v["saturated"].is_null(), "{v}");
        let keys: Vec<&String> = v["wrench"].as_object().unwrap().keys().collect();
        assert_eq!(keys, ["fx", "fy", "fz", "mx", "my", "mz"]);
        assert_eq!(v["state"], "chamfer");
        assert!(v["wrench"]["fz"].as_f64().unwrap() > 0.0, "pressed onto the chamfer: {v}");
        assert!(v["wrench"]["fx"].as_f64().unwrap() > 0.0, "pushed back towards the axis: {v}");
    }
}
