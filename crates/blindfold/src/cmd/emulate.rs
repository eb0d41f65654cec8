//! `blindfold emulate`: the hardware emulators on loopback, driven by the simulator.
//!
//! A KUKA-like RSI controller clocks datagrams to the PC (`--rsi-target`) and moves the
//! simulator's peg by the corrections it receives; an ATI Net F/T serves the simulator's wrench
//! over RDT (`--netft-listen`) and its calibration over TCP (`--calib-listen`). The hole offset
//! is physical, as on a real cell: it is set here (`--offset`), not by the controller.
//! `--bench-latency` instead measures the streamer's reply latency against the robot emulator.
//!
//! Only loopback addresses are accepted: the emulators must never send traffic anywhere else.

use anyhow::{Context as _, bail};
use blindfold_core::{Geometry, TrialSetup, Workcell};
use blindfold_emulate::{RobotEmulator, RobotEmulatorSettings, SensorEmulator, SensorEmulatorSettings, StopReason};
use blindfold_netft::Calibration;
use std::net::SocketAddr;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Arguments of `blindfold emulate`.
#[derive(Debug, clap::Args)]
pub struct EmulateArgs {
    /// Peg/hole cross-section of the simulated part.
    #[arg(long, default_value = "circular")]
    pub geometry: Geometry,
    /// Physical start offset of the hole relative to the taught pose: DX,DY in mm and DRZ in
    /// degrees (e.g. `-0.8,-0.4,0`).
    #[arg(long, value_name = "DX,DY,DRZ", default_value = "0,0,0", allow_hyphen_values = true)]
    pub offset: String,
    /// Seed of the simulator's random elements.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Simulator configuration (TOML, `blindfold_sim::SimConfig`); the defaults when absent.
    #[arg(long, value_name = "FILE.toml")]
    pub sim_config: Option<std::path::PathBuf>,
    /// Where the PC's RSI streamer listens (the robot sends its datagrams there). `-` reads the
    /// address from the first line of standard input once the Net F/T emulator is listening, for
    /// a script that starts the PC on port 0 and passes on the port it reports.
    #[arg(long, value_name = "127.0.0.1:PORT|-", required_unless_present = "bench_latency")]
    pub rsi_target: Option<RsiTarget>,
    /// The robot emulator's own address.
    #[arg(long, value_name = "127.0.0.1:PORT", default_value = "127.0.0.1:0")]
    pub rsi_bind: SocketAddr,
    /// The Net F/T emulator's RDT address (UDP; 49152 on a real sensor).
    #[arg(long, value_name = "127.0.0.1:PORT", default_value = "127.0.0.1:49152")]
    pub netft_listen: SocketAddr,
    /// The calibration service's address (TCP; 49151 on a real sensor).
    #[arg(long, value_name = "127.0.0.1:PORT", default_value = "127.0.0.1:49151")]
    pub calib_listen: SocketAddr,
    /// The robot's cycle, ms (4 = IPO_FAST).
    #[arg(long, default_value_t = 4.0)]
    pub cycle_ms: f64,
    /// Late replies after which the robot stops.
    #[arg(long, default_value_t = 100)]
    pub max_late: u64,
    /// Count late replies from the first datagram, before the PC has ever answered (a real robot
    /// does; by default counting starts with the first reply so the emulator can start first).
    #[arg(long)]
    pub strict_start: bool,
    /// The robot's correction limit per cycle, mm; a larger correction stops it.
    #[arg(long, default_value_t = 1.0)]
    pub max_mm_per_cycle: f64,
    /// The robot's correction limit per cycle, degrees.
    #[arg(long, default_value_t = 1.0)]
    pub max_deg_per_cycle: f64,
    /// SENTYPE the PC must answer with.
    #[arg(long, default_value = "ImFree")]
    pub sentype: String,
    /// Stop after this many seconds (default: run until the robot stops or Ctrl-C).
    #[arg(long)]
    pub duration_s: Option<f64>,
    /// Stop after this many cycles (also the benchmark's length).
    #[arg(long)]
    pub cycles: Option<u64>,
    /// RDT output rate, Hz.
    #[arg(long, default_value_t = 1000.0)]
    pub netft_rate_hz: f64,
    /// Records per datagram in buffered mode.
    #[arg(long, default_value_t = 4)]
    pub records_per_datagram: usize,
    /// Calibration: force unit code (1 lbf, 2 N, 3 klbf, 4 kN, 5 kgf, 6 gf).
    #[arg(long, default_value_t = 2)]
    pub force_units: u8,
    /// Calibration: torque unit code (1 lbf in, 2 lbf ft, 3 N m, 4 N mm, 5 kgf cm, 6 kN m).
    #[arg(long, default_value_t = 3)]
    pub torque_units: u8,
    /// Calibration: counts per force unit.
    #[arg(long, default_value_t = 1_000_000)]
    pub counts_per_force: u32,
    /// Calibration: counts per torque unit.
    #[arg(long, default_value_t = 1_000_000)]
    pub counts_per_torque: u32,
    /// Measure the RSI reply latency instead (robot emulator against the PC streamer, no
    /// simulator); prints p50, p99, max and missed cycles. Use with `--cycles` and `--cycle-ms`.
    #[arg(long)]
    pub bench_latency: bool,
    /// With `--bench-latency`: this many threads spin on the CPU meanwhile (a loaded host).
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub hogs: usize,
    /// With `--bench-latency`: run the PC's streamer under SCHED_FIFO at this priority (1-99), to
    /// compare with an ordinary thread under the same load.
    #[arg(long, value_name = "N")]
    pub rt_priority: Option<u8>,
}

/// Where the robot emulator sends: an address given now, or one read from standard input later.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RsiTarget {
    /// This address.
    Addr(SocketAddr),
    /// The first line of standard input, read after the Net F/T emulator has started.
    Stdin,
}

impl std::str::FromStr for RsiTarget {
    type Err = std::net::AddrParseError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s == "-" { Ok(RsiTarget::Stdin) } else { s.parse().map(RsiTarget::Addr) }
    }
}

/// Reads the RSI target from the first line of standard input.
fn target_from_stdin() -> anyhow::Result<SocketAddr> {
    let mut line = String::new();
    let n = std::io::stdin().read_line(&mut line).context("--rsi-target -: reading standard input")?;
    if n == 0 {
        bail!("--rsi-target -: standard input closed before an address was given");
    }
    let line = line.trim();
    line.parse().with_context(|| format!("--rsi-target -: `{line}` on standard input is not an address HOST:PORT"))
}

fn parse_offset(s: &str) -> anyhow::Result<[f64; 3]> {
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("--offset `{s}`: expected DX,DY,DRZ numbers"))?;
    match v[..] {
        [dx, dy, drz] if v.iter().all(|x| x.is_finite()) => Ok([dx, dy, drz]),
        _ => bail!("--offset `{s}`: expected three finite numbers DX,DY,DRZ (mm, mm, degrees)"),
    }
}

fn loopback(name: &str, a: SocketAddr) -> anyhow::Result<SocketAddr> {
    if !a.ip().is_loopback() {
        bail!("{name} {a}: the emulators only use loopback addresses (127.0.0.1, ::1)");
    }
    Ok(a)
}

fn cycle(ms: f64) -> anyhow::Result<Duration> {
    if !(ms.is_finite() && (0.1..=1000.0).contains(&ms)) {
        bail!("--cycle-ms {ms}: must be between 0.1 and 1000");
    }
    Ok(Duration::from_secs_f64(ms / 1000.0))
}

/// `--duration-s`: `Duration::from_secs_f64` would panic on a negative, NaN or huge value.
fn duration(s: f64) -> anyhow::Result<Duration> {
    match Duration::try_from_secs_f64(s) {
        Ok(d) if !d.is_zero() => Ok(d),
        _ => bail!("--duration-s {s}: must be a finite number of seconds > 0"),
    }
}

/// Runs `blindfold emulate`.
pub fn run(args: EmulateArgs) -> anyhow::Result<()> {
    if args.bench_latency {
        return bench(&args);
    }
    let target = args.rsi_target.context("--rsi-target is required")?;
    if let RsiTarget::Addr(a) = target {
        loopback("--rsi-target", a)?;
    }
    let rsi_bind = loopback("--rsi-bind", args.rsi_bind)?;
    let netft_listen = loopback("--netft-listen", args.netft_listen)?;
    let calib_listen = loopback("--calib-listen", args.calib_listen)?;
    let [dx, dy, drz] = parse_offset(&args.offset)?;
    let cycle = cycle(args.cycle_ms)?;
    let duration = args.duration_s.map(duration).transpose()?;
    let calibration =
        Calibration::new(args.force_units, args.torque_units, args.counts_per_force, args.counts_per_torque)?;

    let sim_config: blindfold_sim::SimConfig = match &args.sim_config {
        None => blindfold_sim::SimConfig::default(),
        Some(path) => {
            let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
            toml::from_str(&text).with_context(|| format!("simulator configuration {}", path.display()))?
        }
    };
    let mut sim = blindfold_sim::SimCell::new(sim_config)?;
    let setup = TrialSetup::from_mm_deg(args.geometry, [dx, dy], drz, args.seed);
    sim.begin_trial(&setup).context("setting up the simulated part")?;
    let cell = Arc::new(Mutex::new(sim));

    let sensor = SensorEmulator::start(
        SensorEmulatorSettings {
            calib_listen: Some(calib_listen),
            calibration,
            rate_hz: args.netft_rate_hz,
            records_per_datagram: args.records_per_datagram,
            ..SensorEmulatorSettings::new(netft_listen)
        },
        Arc::clone(&cell),
    )
    .context("starting the Net F/T emulator")?;
    // One line a script can wait for: the sensor answers from here on (its ports, when 0 was asked).
    eprintln!(
        "Net F/T emulator listening: RDT {}, calibration {}",
        sensor.rdt_addr(),
        sensor.calib_addr().map_or_else(|| "-".into(), |a| a.to_string())
    );
    let target = match target {
        RsiTarget::Addr(a) => a,
        RsiTarget::Stdin => loopback("--rsi-target", target_from_stdin()?)?,
    };
    let robot = RobotEmulator::start(
        RobotEmulatorSettings {
            bind: rsi_bind,
            sentype: args.sentype.clone(),
            cycle,
            max_late: args.max_late,
            max_mm_per_cycle: args.max_mm_per_cycle,
            max_deg_per_cycle: args.max_deg_per_cycle,
            cycles: args.cycles,
            duration,
            count_late_before_first_reply: args.strict_start,
            ..RobotEmulatorSettings::new(target)
        },
        Arc::clone(&cell),
    )
    .context("starting the RSI robot emulator")?;
    eprintln!(
        "emulating {} (offset {dx} mm, {dy} mm, {drz} deg, seed {}): RSI robot {} -> {target}",
        args.geometry,
        args.seed,
        robot.local_addr(),
    );
    let t0 = Instant::now();
    while !robot.is_finished() {
        std::thread::sleep(Duration::from_millis(20));
    }
    let r = robot.wait();
    let s = sensor.stop();
    let gt = cell.lock().map_err(|_| anyhow::anyhow!("cell lock poisoned"))?.ground_truth();
    eprintln!(
        "robot stopped after {:.1} s: {}; {} cycles, {} late, {} stale, {} moving; round trip p50 {:?} p99 {:?} max {:?}",
        t0.elapsed().as_secs_f64(),
        r.stop,
        r.cycles,
        r.late,
        r.stale_replies,
        r.moving_cycles,
        r.round_trip.quantile(0.5),
        r.round_trip.quantile(0.99),
        r.round_trip.max(),
    );
    eprintln!(
        "Net F/T: {} records in {} datagrams, {} biases, {} calibration queries",
        s.records, s.datagrams, s.biases, s.calib_queries
    );
    if let Some(g) = gt {
        eprintln!(
            "peg: depth {:.2} mm, {}, peak contact force {:.1} N",
            g.depth_m * 1e3,
            g.state,
            g.peak_contact_force_n
        );
    }
    match r.stop {
        StopReason::CyclesDone | StopReason::DurationElapsed | StopReason::Requested => Ok(()),
        // The PC going away is the normal end of a session: the robot stops on late replies.
        StopReason::TooManyLate { .. } => Ok(()),
        other => bail!("the robot stopped: {other}"),
    }
}

fn bench(args: &EmulateArgs) -> anyhow::Result<()> {
    let cycles = args.cycles.unwrap_or(15_000);
    let c = cycle(args.cycle_ms)?;
    eprintln!("clocking {cycles} RSI cycles of {:?} over 127.0.0.1 ...", c);
    if args.hogs > 0 || args.rt_priority.is_some() {
        eprintln!(
            "with {} CPU-hog thread(s); streamer {}",
            args.hogs,
            args.rt_priority.map_or("an ordinary thread".to_string(), |p| format!("under SCHED_FIFO priority {p}"))
        );
    }
    let r =
        blindfold_emulate::bench::run_latency_bench(cycles, c, args.max_late.max(cycles), args.hogs, args.rt_priority)
            .map_err(|e| anyhow::anyhow!("{e}"))?;
    let us = |d: Duration| d.as_secs_f64() * 1e6;
    println!("cycles            {}", r.cycles);
    println!("cycle             {:.3} ms", c.as_secs_f64() * 1e3);
    println!("missed cycles     {} (replies not back within their cycle)", r.missed);
    println!("emulator overruns {} (the robot emulator itself more than a cycle behind)", r.overruns);
    println!("PC late replies   {} (streamer took longer than the cycle: descheduled)", r.pc.own_late);
    println!(
        "PC reply latency  p50 {:.0} us, p99 {:.0} us (5 us histogram buckets), max {:.0} us, mean {:.1} us",
        us(r.pc.latency.quantile(0.5)),
        us(r.pc.latency.quantile(0.99)),
        us(r.pc.latency.max()),
        us(r.pc.latency.mean())
    );
    println!(
        "round trip        p50 {:.0} us, p99 {:.0} us, max {:.0} us (robot's view: send to reply)",
        us(r.round_trip[0]),
        us(r.round_trip[1]),
        us(r.round_trip[2])
    );
    println!("motions streamed  {} ({} moving cycles)", r.motions, r.pc.moving_cycles);
    println!("stop              {}", r.stop);
    Ok(())
}
