//! The reply-latency benchmark: the robot emulator clocks the PC's streamer (a real
//! [`RsiRobot`] executing motions) over loopback, faster than the robot would, and both sides
//! measure. Run by `blindfold emulate --bench-latency`.

use crate::robot::{RobotEmulator, RobotEmulatorSettings, StopReason};
use blindfold_core::{CellError, ForceSensor, PoseIncrement, Robot, TrialSetup, Workcell, Wrench};
use blindfold_rsi::{RsiRobot, RsiSettings, RsiStats};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// A cell that accepts every motion and reads zero: isolates the protocol from the simulator.
#[derive(Debug, Default, Clone, Copy)]
pub struct NullCell {
    /// Motions received.
    pub moves: u64,
}

impl Robot for NullCell {
    fn move_relative(&mut self, _: &PoseIncrement) -> Result<(), CellError> {
        self.moves += 1;
        Ok(())
    }
}

impl ForceSensor for NullCell {
    fn read_wrench(&mut self) -> Result<Wrench, CellError> {
        Ok(Wrench::ZERO)
    }
}

impl Workcell for NullCell {
    fn begin_trial(&mut self, _: &TrialSetup) -> Result<(), CellError> {
        Ok(())
    }
}

/// Results of the benchmark.
#[derive(Debug, Clone)]
pub struct LatencyBenchReport {
    /// Cycles clocked.
    pub cycles: u64,
    /// The cycle, as configured.
    pub cycle: Duration,
    /// Replies that missed their cycle (the robot's late count).
    pub missed: u64,
    /// Cycles the emulator itself started more than a cycle late.
    pub overruns: u64,
    /// Why the emulator stopped.
    pub stop: StopReason,
    /// Round trip seen by the robot (send to reply), exact quantiles: p50, p99, max.
    pub round_trip: [Duration; 3],
    /// The PC's statistics (reply latency from receipt to send, histogram quantiles).
    pub pc: RsiStats,
    /// Motions the PC completed meanwhile.
    pub motions: u64,
}

fn quantile(sorted: &[Duration], q: f64) -> Duration {
    if sorted.is_empty() {
        return Duration::ZERO;
    }
    let i = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1;
    sorted[i]
}

/// Runs `cycles` cycles of `cycle` on 127.0.0.1 while a controller thread streams motions.
///
/// # Errors
/// Socket or configuration errors.
///
/// `hogs` threads spin on the CPU meanwhile (a loaded host: a build, another process), and the
/// streamer runs under SCHED_FIFO at `rt_priority` if given, so the two can be compared.
pub fn run_latency_bench(
    cycles: u64,
    cycle: Duration,
    max_late: u64,
    hogs: usize,
    rt_priority: Option<u8>,
) -> Result<LatencyBenchReport, Box<dyn std::error::Error + Send + Sync>> {
    let s = RsiSettings {
        listen: "127.0.0.1:0".parse()?,
        cycle,
        watchdog: (cycle * 50).max(Duration::from_millis(100)),
        move_timeout_margin: Duration::from_secs(2),
        rt_priority,
        ..RsiSettings::default()
    };
    let spin = Arc::new(AtomicBool::new(true));
    let hog_threads: Vec<_> = (0..hogs)
        .map(|_| {
            let spin = Arc::clone(&spin);
            std::thread::spawn(move || {
                let mut x = 0u64;
                while spin.load(Ordering::Relaxed) {
                    x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
                }
            })
        })
        .collect();
    let result = bench_under_load(s, cycles, cycle, max_late);
    spin.store(false, Ordering::Relaxed);
    for h in hog_threads {
        let _ = h.join();
    }
    result
}

fn bench_under_load(
    s: RsiSettings,
    cycles: u64,
    cycle: Duration,
    max_late: u64,
) -> Result<LatencyBenchReport, Box<dyn std::error::Error + Send + Sync>> {
    let robot = RsiRobot::start(s.check()?)?;
    let mut es = RobotEmulatorSettings::new(robot.local_addr());
    es.cycle = cycle;
    es.cycles = Some(cycles);
    es.max_late = max_late;
    es.record_round_trips = true;
    let cell = Arc::new(Mutex::new(NullCell::default()));
    let emu = RobotEmulator::start(es, Arc::clone(&cell))?;
    // The host: back-and-forth 0.25 mm motions (3 cycles each at 0.1 mm per cycle) until stopped.
    let done = Arc::new(AtomicBool::new(false));
    let d2 = Arc::clone(&done);
    let host = std::thread::spawn(move || {
        let mut robot = robot;
        let mut sign = 1.0;
        while !d2.load(Ordering::Relaxed) {
            if robot.move_relative(&PoseIncrement { dz_m: sign * 0.25e-3, ..PoseIncrement::ZERO }).is_err() {
                break;
            }
            sign = -sign;
        }
        robot
    });
    let report = emu.wait();
    done.store(true, Ordering::Relaxed);
    let robot = host.join().map_err(|_| "host thread panicked")?;
    let pc = robot.stats();
    let mut rt = report.round_trips.clone();
    rt.sort_unstable();
    Ok(LatencyBenchReport {
        cycles: report.cycles,
        cycle,
        missed: report.late,
        overruns: report.overruns,
        stop: report.stop,
        round_trip: [quantile(&rt, 0.5), quantile(&rt, 0.99), rt.last().copied().unwrap_or_default()],
        motions: pc.motions,
        pc,
    })
}
