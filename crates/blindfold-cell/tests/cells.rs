//! Every cell inside the decorators: the simulator, and the hardware cell over loopback against
//! the emulators (the emulated robot drives the simulator; the emulated Net F/T reads it).

use blindfold_cell::{NetworkCell, OpenError, guard_network, open_sim};
use blindfold_core::safety::SafetyLimits;
use blindfold_core::{
    CellError, FaultKind, ForceSensor, Geometry, PoseIncrement, PrimitiveMotion, Robot, SensorSpec, StepSizes,
    TrialSetup, Workcell,
};
use blindfold_emulate::{Injection, RobotEmulator, RobotEmulatorSettings, SensorEmulator, SensorEmulatorSettings};
use blindfold_netft::{CalibrationSource, NetFtSensor, NetFtSettings};
use blindfold_rsi::{RsiRobot, RsiSettings};
use blindfold_sim::{SensorConfig, SimCell, SimConfig};
use std::sync::{Arc, Mutex};
use std::time::Duration;

fn setup(dx_mm: f64) -> TrialSetup {
    TrialSetup::from_mm_deg(Geometry::Circular, [dx_mm, 0.0], 0.0, 1)
}

fn steps() -> StepSizes {
    StepSizes::new(0.5e-3, 0.5f64.to_radians()).unwrap()
}

fn limits() -> SafetyLimits {
    SafetyLimits::defaults_for(&SensorSpec::PAPER)
}

/// Pushes Z- until the cell refuses; returns the error and the number of motions made.
fn push_down<C: Robot + ForceSensor>(cell: &mut C) -> (CellError, usize) {
    let down = PrimitiveMotion::ZMinus.increment(&steps());
    for n in 0..200 {
        if let Err(e) = cell.move_relative(&down) {
            return (e, n);
        }
        if let Err(e) = cell.read_wrench() {
            return (e, n + 1);
        }
    }
    panic!("200 motions down onto the block and nothing stopped");
}

#[test]
fn a_simulator_with_another_sensor_is_refused_naming_both_ranges() {
    let sim = SimConfig { sensor: SensorConfig { force_range_n: 100.0, ..Default::default() }, ..Default::default() };
    let e = open_sim(sim, &SensorSpec::PAPER, &limits()).unwrap_err();
    assert!(matches!(e, OpenError::Sensor(_)), "{e}");
    let msg = e.to_string();
    assert!(msg.contains("66.72") && msg.contains("100"), "{msg}");
}

#[test]
fn the_simulator_pushed_onto_the_block_stops_at_the_hard_limit_and_the_next_trial_rearms_it() {
    let mut cell = open_sim(SimConfig::default(), &SensorSpec::PAPER, &limits()).unwrap();
    // 5 mm beside the hole: the peg lands on the top face.
    cell.begin_trial(&setup(5.0)).unwrap();
    let (e, n) = push_down(&mut cell);
    // The hard limit (0.95 of the range) or saturation, whichever the step reached first.
    assert!(matches!(e.kind(), FaultKind::ForceLimit | FaultKind::SensorSaturated), "{e} after {n} motions");
    let refused = cell.move_relative(&PrimitiveMotion::ZPlus.increment(&steps())).unwrap_err();
    assert!(matches!(refused, CellError::Halted { .. }), "{refused}");
    cell.begin_trial(&setup(0.0)).unwrap();
    cell.move_relative(&PrimitiveMotion::ZMinus.increment(&steps())).unwrap();
}

#[test]
fn the_simulator_refuses_a_motion_out_of_the_workspace_box() {
    let mut cell = open_sim(SimConfig::default(), &SensorSpec::PAPER, &limits()).unwrap();
    cell.begin_trial(&setup(0.0)).unwrap();
    let up = PoseIncrement::from_components([0.0, 0.0, 1e-3, 0.0, 0.0, 0.0]);
    let e = (0..100).find_map(|_| cell.move_relative(&up).err()).expect("the box ends within 100 mm");
    assert!(matches!(e, CellError::WorkspaceLimitExceeded { axis: "z", .. }), "{e}");
}

/// The hardware cell against the emulators; the emulators are returned to keep them running.
fn network_cell() -> (blindfold_core::safety::Guarded<NetworkCell>, RobotEmulator, SensorEmulator) {
    let sim = SimConfig {
        sensor: SensorConfig { noise_std_n: 0.0, noise_std_nm: 0.0, ..Default::default() },
        ..Default::default()
    };
    let mut sim = SimCell::new(sim).unwrap();
    sim.begin_trial(&setup(5.0)).unwrap();
    let world = Arc::new(Mutex::new(sim));
    let rsi = RsiSettings {
        listen: "127.0.0.1:0".parse().unwrap(),
        cycle: Duration::from_millis(2),
        max_mm_per_cycle: 0.5,
        max_deg_per_cycle: 0.5,
        watchdog: Duration::from_secs(1),
        move_timeout_margin: Duration::from_secs(5),
        ..RsiSettings::default()
    };
    let robot = RsiRobot::start(rsi.check().unwrap()).unwrap();
    let remu = RobotEmulator::start(
        RobotEmulatorSettings {
            cycle: Duration::from_millis(2),
            max_late: 100_000,
            ..RobotEmulatorSettings::new(robot.local_addr())
        },
        Arc::clone(&world),
    )
    .unwrap();
    let semu = SensorEmulator::start(
        SensorEmulatorSettings {
            calib_listen: Some("127.0.0.1:0".parse().unwrap()),
            ..SensorEmulatorSettings::new("127.0.0.1:0".parse().unwrap())
        },
        world,
    )
    .unwrap();
    let sensor = NetFtSensor::connect(NetFtSettings {
        calibration: CalibrationSource::Query(semu.calib_addr().unwrap()),
        range: Some(SensorSpec::PAPER.ranges()),
        stale_after: Duration::from_millis(200),
        ..NetFtSettings::new(semu.rdt_addr())
    })
    .unwrap();
    robot.wait_connected(Duration::from_secs(5)).unwrap();
    let cell = guard_network(NetworkCell { robot, sensor }, &SensorSpec::PAPER, &limits()).unwrap();
    (cell, remu, semu)
}

#[test]
fn the_hardware_cell_stops_at_the_hard_limit_and_stays_halted_until_rearmed() {
    let (mut cell, remu, _semu) = network_cell();
    let (e, n) = push_down(&mut cell);
    assert!(matches!(e.kind(), FaultKind::ForceLimit | FaultKind::SensorSaturated), "{e} after {n} motions");
    let executed = remu.report().moving_cycles;
    // Halted: neither a motion nor a new trial reaches the robot.
    let refused = cell.move_relative(&PrimitiveMotion::ZPlus.increment(&steps())).unwrap_err();
    assert!(matches!(refused, CellError::Halted { kind: FaultKind::ForceLimit | FaultKind::SensorSaturated, .. }));
    assert!(matches!(cell.begin_trial(&setup(0.0)), Err(CellError::Halted { .. })));
    assert_eq!(remu.report().moving_cycles, executed, "no cycle moved the robot after the stop");
    // Every motion took one RSI cycle (0.5 mm per cycle): the stop came within one cycle of the
    // reading that tripped it.
    assert!(executed <= n as u64 + 1, "{executed} moving cycles for {n} motions");
    cell.rearm_all();
    cell.move_relative(&PrimitiveMotion::ZPlus.increment(&steps())).unwrap();
}

#[test]
fn a_frozen_net_ft_stream_stops_the_cell_as_sensor_stale() {
    let (mut cell, _remu, semu) = network_cell();
    cell.read_wrench().unwrap();
    semu.inject(Injection::FreezeFtSequence);
    let e = (0..50)
        .find_map(|_| {
            std::thread::sleep(Duration::from_millis(20));
            cell.read_wrench().err()
        })
        .expect("a frozen ft_sequence is noticed within a second");
    assert_eq!(e.kind(), FaultKind::SensorStale, "{e}");
    assert!(e.to_string().contains("stale"), "{e}");
    let refused = cell.move_relative(&PrimitiveMotion::ZPlus.increment(&steps())).unwrap_err();
    assert!(matches!(refused, CellError::Halted { kind: FaultKind::SensorStale, .. }), "{refused}");
}
