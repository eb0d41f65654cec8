//! The same controller over the network: Blindfold's NNC inserts a peg through the RSI and
//! Net F/T clients, against the emulators driving the simulator, all on 127.0.0.1, and the run
//! agrees with the in-process run of the same trial.
//!
//! Why the runs can agree exactly: with the PC's per-cycle limit at the controller's step size
//! every motion is one RSI cycle, so the simulator receives the same increments (to the wire's
//! 1e-4 mm resolution) in the same order; the sensor is noise-free (with noise, the emulated
//! Net F/T reads the simulator at 1 kHz and so draws its noise differently from a controller
//! reading once per step); and `read_wrench` counts only samples that reached the host after the
//! motion completed. A reply that misses its RSI cycle splits a motion; see the first test.
//! When a motion is split over cycles (the RSI default, 0.1 mm per cycle), the simulator
//! follows a different quasi-static path through stick and slip, so only the outcome is compared.

use blindfold_core::{Geometry, PrimitiveMotion, SplitCell, TrialSetup, Workcell};
use blindfold_emulate::{RobotEmulator, RobotEmulatorSettings, SensorEmulator, SensorEmulatorSettings};
use blindfold_netft::{CalibrationSource, NetFtSensor, NetFtSettings};
use blindfold_nnc::{Controller, InsertionMeta, InsertionRun, Knowledge, NncConfig, Pkb};
use blindfold_rsi::{RsiRobot, RsiSettings};
use blindfold_sim::{SensorConfig, SimCell, SimConfig};
use std::sync::{Arc, Mutex};
use std::time::Duration;

fn sim_config() -> SimConfig {
    SimConfig {
        sensor: SensorConfig { noise_std_n: 0.0, noise_std_nm: 0.0, ..Default::default() },
        ..Default::default()
    }
}

/// Table 1, insertion 1: circular peg, (-0.8, -0.4) mm.
fn setup() -> TrialSetup {
    TrialSetup { geometry: Geometry::Circular, dx_m: -0.8e-3, dy_m: -0.4e-3, drz_rad: 0.0, seed: 1 }
}

fn meta() -> InsertionMeta {
    InsertionMeta { index: 1, geometry: Geometry::Circular, learning: true, seed: 1 }
}

fn in_process() -> InsertionRun {
    let cfg = NncConfig::default();
    let mut knowledge = Knowledge::from_pkb(&Pkb::shipped().unwrap(), cfg.network()).unwrap();
    let mut sim = SimCell::new(sim_config()).unwrap();
    sim.begin_trial(&setup()).unwrap();
    Controller::new(cfg).insert(&mut sim, &mut knowledge, &meta()).unwrap()
}

/// Runs the controller through the network clients; returns the run and the emulators' reports.
fn over_loopback(
    pc_mm_per_cycle: f64,
    pc_deg_per_cycle: f64,
) -> (InsertionRun, blindfold_emulate::RobotEmulatorReport) {
    let sim_cfg = sim_config();
    let ranges = [sim_cfg.sensor.force_range_n, sim_cfg.sensor.torque_range_nm];
    let mut sim = SimCell::new(sim_cfg).unwrap();
    sim.begin_trial(&setup()).unwrap();
    let cell = Arc::new(Mutex::new(sim));

    let rsi = RsiSettings {
        listen: "127.0.0.1:0".parse().unwrap(),
        cycle: Duration::from_millis(2),
        max_mm_per_cycle: pc_mm_per_cycle,
        max_deg_per_cycle: pc_deg_per_cycle,
        watchdog: Duration::from_secs(1),
        move_timeout_margin: Duration::from_secs(5),
        ..RsiSettings::default()
    };
    let robot = RsiRobot::start(rsi.check().unwrap()).unwrap();
    let remu = RobotEmulator::start(
        RobotEmulatorSettings {
            cycle: Duration::from_millis(2),
            max_late: 100_000, // a loaded CI machine may be late; lateness is tested elsewhere
            ..RobotEmulatorSettings::new(robot.local_addr())
        },
        Arc::clone(&cell),
    )
    .unwrap();
    let semu = SensorEmulator::start(
        SensorEmulatorSettings {
            calib_listen: Some("127.0.0.1:0".parse().unwrap()),
            ..SensorEmulatorSettings::new("127.0.0.1:0".parse().unwrap())
        },
        Arc::clone(&cell),
    )
    .unwrap();
    let sensor = NetFtSensor::connect(NetFtSettings {
        calibration: CalibrationSource::Query(semu.calib_addr().unwrap()),
        range: Some([ranges[0], ranges[0], ranges[0], ranges[1], ranges[1], ranges[1]]),
        stale_after: Duration::from_millis(500),
        // One more than the default: this test compares exactly, on a shared, loaded machine.
        fresh_samples: 3,
        ..NetFtSettings::new(semu.rdt_addr())
    })
    .unwrap();
    let mut net = SplitCell { robot, sensor };
    let cfg = NncConfig::default();
    let mut knowledge = Knowledge::from_pkb(&Pkb::shipped().unwrap(), cfg.network()).unwrap();
    let run = Controller::new(cfg).insert(&mut net, &mut knowledge, &meta()).unwrap();
    drop(net);
    let report = remu.stop();
    semu.stop();
    (run, report)
}

fn motions(run: &InsertionRun) -> Vec<PrimitiveMotion> {
    run.trace.iter().filter_map(|t| t.motion).collect()
}

/// The tests of this file run one at a time: each runs two emulators and two clients in real
/// time, and on a 2-core machine two of them at once make RSI replies miss their cycle.
static SERIAL: Mutex<()> = Mutex::new(());

/// The network run inserts; and when every motion was executed in one RSI cycle, as in the
/// in-process run, it makes the same motions and every reading equals the in-process one.
///
/// One cycle per motion is the premise of exact agreement: a reply that misses its cycle on a
/// loaded machine (the robot executes nothing, or the last correction again, and the streamer
/// re-sends the difference) splits a motion, and the simulator then follows another quasi-static
/// path through stick and slip, so the readings, and from them the decisions, may differ. The
/// readings themselves are always taken after the motion: the Net F/T client counts a sample
/// only once its socket has been drained after the call.
#[test]
fn insertion_over_loopback_succeeds_and_agrees_with_the_in_process_run() {
    let _serial = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
    let a = in_process();
    assert!(a.success(), "in-process run failed: {:?}", a.outcome);
    let (b, report) = over_loopback(0.5, 0.5);
    assert!(b.success(), "network run failed: {:?}", b.outcome);
    assert!(report.moving_cycles >= b.total_motions as u64);
    if report.moving_cycles != b.total_motions as u64 {
        eprintln!(
            "{} moving cycles for {} motions ({} late replies): a motion was split, runs not compared",
            report.moving_cycles, b.total_motions, report.late
        );
        return;
    }
    assert_eq!(motions(&a), motions(&b), "same motions in the same order");
    assert_eq!((a.alignment_motions, a.total_motions), (b.alignment_motions, b.total_motions));
    assert_eq!(a.learned.len(), b.learned.len());
    assert_eq!(a.trace.len(), b.trace.len());
    for (x, y) in a.trace.iter().zip(&b.trace) {
        let (wa, wb) = (x.wrench_before.components(), y.wrench_before.components());
        for i in 0..6 {
            // Counts carry 1e-6 N; the wire 1e-4 mm.
            assert!((wa[i] - wb[i]).abs() < 1e-3, "step {}: {wa:?} vs {wb:?}", x.step);
        }
    }
}

#[test]
fn insertion_with_motions_split_over_cycles_also_succeeds() {
    let _serial = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
    // RSI's usual 0.1 mm and 0.1 degree per cycle: each 0.5 mm step takes five cycles.
    let (b, report) = over_loopback(0.1, 0.1);
    assert!(b.success(), "network run failed: {:?}", b.outcome);
    assert!(report.moving_cycles >= 5 * b.total_motions as u64, "{} cycles", report.moving_cycles);
}
