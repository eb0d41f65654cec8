//! The PC-side clients against the emulators on 127.0.0.1: motions reach the cell in SI, late
//! replies stop the robot, limits stop it, the sensor streams the cell's wrench, faults stop the
//! controller, and a sensor dropout ends in a safe stop with no motion after it.

use blindfold_core::{CellError, ForceSensor, PoseIncrement, Robot, SplitCell, TrialSetup, Workcell, Wrench};
use blindfold_emulate::{
    Injection, RobotEmulator, RobotEmulatorSettings, SensorEmulator, SensorEmulatorSettings, StopReason,
};
use blindfold_netft::{Calibration, CalibrationSource, NetFtSensor, NetFtSettings, StreamMode};
use blindfold_rsi::{Fault, RsiRobot, RsiSettings};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// A cell that records motions and reads a settable wrench.
#[derive(Debug, Default)]
struct Recording {
    moves: Vec<PoseIncrement>,
    wrench: Wrench,
}

impl Robot for Recording {
    fn move_relative(&mut self, i: &PoseIncrement) -> Result<(), CellError> {
        self.moves.push(*i);
        Ok(())
    }
}
impl ForceSensor for Recording {
    fn read_wrench(&mut self) -> Result<Wrench, CellError> {
        Ok(self.wrench)
    }
}
impl Workcell for Recording {
    fn begin_trial(&mut self, _: &TrialSetup) -> Result<(), CellError> {
        Ok(())
    }
}

fn rsi(cycle_ms: u64) -> RsiSettings {
    RsiSettings {
        listen: "127.0.0.1:0".parse().unwrap(),
        cycle: Duration::from_millis(cycle_ms),
        watchdog: Duration::from_millis(200),
        move_timeout_margin: Duration::from_secs(3),
        max_mm_per_cycle: 0.1,
        max_deg_per_cycle: 0.1,
        ..RsiSettings::default()
    }
}

fn emu(target: std::net::SocketAddr, cycle_ms: u64) -> RobotEmulatorSettings {
    RobotEmulatorSettings { cycle: Duration::from_millis(cycle_ms), ..RobotEmulatorSettings::new(target) }
}

fn sum(moves: &[PoseIncrement]) -> [f64; 6] {
    moves.iter().fold([0.0; 6], |a, m| {
        let c = m.components();
        std::array::from_fn(|i| a[i] + c[i])
    })
}

#[test]
fn motions_reach_the_cell_in_si_split_within_the_limit() {
    let cell = Arc::new(Mutex::new(Recording::default()));
    let mut robot = RsiRobot::start(rsi(2).check().unwrap()).unwrap();
    let e = RobotEmulator::start(emu(robot.local_addr(), 2), Arc::clone(&cell)).unwrap();
    let a = PoseIncrement { dx_m: -0.25e-3, ..PoseIncrement::ZERO };
    let b = PoseIncrement { drz_rad: -0.2_f64.to_radians(), ..PoseIncrement::ZERO };
    robot.move_relative(&a).unwrap();
    robot.move_relative(&b).unwrap();
    // Completion is reported only once the robot has applied the last part.
    let moves = cell.lock().unwrap().moves.clone();
    let s = sum(&moves);
    assert!((s[0] - a.dx_m).abs() < 1e-12 && (s[5] - b.drz_rad).abs() < 1e-12, "{s:?}");
    assert!(moves.iter().all(|m| m.dx_m.abs() <= 0.1e-3 + 1e-12));
    // In as many cycles as parts, unless a reply was late on this machine (then the robot
    // repeated a part and the streamer made it good: more cycles, the same sum).
    let on_time = robot.stats().robot_late == 0;
    if on_time {
        assert_eq!(moves.len(), 3 + 2, "{moves:?}");
    }
    let r = e.stop();
    if on_time {
        assert_eq!(r.moving_cycles, 5);
    }
    assert_eq!(r.stop, StopReason::Requested);
    assert!(r.cycles > 5);
}

#[test]
fn late_replies_are_made_good_so_the_cell_moves_exactly_as_commanded() {
    for repeat in [true, false] {
        let cell = Arc::new(Mutex::new(Recording::default()));
        let s = RsiSettings { late_reply_repeats_last: repeat, ..rsi(2) };
        let mut robot = RsiRobot::start(s.check().unwrap()).unwrap();
        let es = RobotEmulatorSettings {
            late_every: Some(3),
            repeat_last_on_late: repeat,
            max_late: 10_000,
            ..emu(robot.local_addr(), 2)
        };
        let e = RobotEmulator::start(es, Arc::clone(&cell)).unwrap();
        let moves = [
            PoseIncrement { dx_m: 0.5e-3, ..PoseIncrement::ZERO },
            PoseIncrement { dy_m: -0.35e-3, dz_m: -0.5e-3, ..PoseIncrement::ZERO },
            PoseIncrement { drz_rad: 0.5_f64.to_radians(), ..PoseIncrement::ZERO },
        ];
        for m in &moves {
            robot.move_relative(m).unwrap();
        }
        let want = sum(&moves);
        let got = sum(&cell.lock().unwrap().moves);
        for i in 0..6 {
            assert!((got[i] - want[i]).abs() < 1e-9, "repeat={repeat}: {got:?} vs {want:?}");
        }
        // Idle for a while: late zero replies must not make it drift.
        std::thread::sleep(Duration::from_millis(60));
        let idle = sum(&cell.lock().unwrap().moves);
        for i in 0..6 {
            assert!((idle[i] - want[i]).abs() < 1e-9, "repeat={repeat}: drifted to {idle:?}");
        }
        let st = robot.stats();
        assert!(st.robot_late > 0 && st.motions == 3, "{st:?}");
        if !repeat {
            assert!(st.resent_corrections > 0, "a held cycle must be made good: {st:?}");
        }
        e.stop();
    }
}

#[test]
fn a_pc_that_stops_answering_makes_the_robot_stop_after_max_late() {
    let cell = Arc::new(Mutex::new(Recording::default()));
    let mut robot = RsiRobot::start(rsi(2).check().unwrap()).unwrap();
    let e = RobotEmulator::start(RobotEmulatorSettings { max_late: 10, ..emu(robot.local_addr(), 2) }, cell).unwrap();
    robot.wait_connected(Duration::from_secs(5)).unwrap();
    robot.shutdown();
    let t0 = Instant::now();
    while !e.is_finished() {
        assert!(t0.elapsed() < Duration::from_secs(10), "robot emulator did not stop");
        std::thread::sleep(Duration::from_millis(5));
    }
    let r = e.wait();
    assert_eq!(r.stop, StopReason::TooManyLate { late: 10 });
}

#[test]
fn the_robots_delay_count_reaches_the_pc() {
    let cell = Arc::new(Mutex::new(Recording::default()));
    let robot = RsiRobot::start(rsi(2).check().unwrap()).unwrap();
    // The PC is reachable only after a while: the first cycles are late.
    let target = robot.local_addr();
    drop(robot);
    let e = RobotEmulator::start(RobotEmulatorSettings { max_late: 1000, ..emu(target, 2) }, cell).unwrap();
    std::thread::sleep(Duration::from_millis(30));
    let late_before = e.report().late;
    assert!(late_before > 0);
    let robot = RsiRobot::start(RsiSettings { listen: target, ..rsi(2) }.check().unwrap()).unwrap();
    robot.wait_connected(Duration::from_secs(5)).unwrap();
    std::thread::sleep(Duration::from_millis(20));
    assert!(robot.stats().robot_late >= late_before, "{:?}", robot.stats());
    e.stop();
}

#[test]
fn a_correction_beyond_the_robots_limits_stops_it_and_then_the_controller() {
    let cell = Arc::new(Mutex::new(Recording::default()));
    let mut robot = RsiRobot::start(rsi(2).check().unwrap()).unwrap();
    // The robot accepts only 0.05 mm per cycle; the PC is configured for 0.1.
    let e = RobotEmulator::start(
        RobotEmulatorSettings { max_mm_per_cycle: 0.05, ..emu(robot.local_addr(), 2) },
        Arc::clone(&cell),
    )
    .unwrap();
    let err = robot.move_relative(&PoseIncrement { dz_m: -0.1e-3, ..PoseIncrement::ZERO }).unwrap_err();
    assert!(matches!(err, CellError::RobotLinkLost { .. }), "{err}");
    assert!(matches!(robot.fault(), Some(Fault::RobotSilent { .. })));
    let r = e.wait();
    assert!(matches!(r.stop, StopReason::CorrectionLimit { component: "Z", .. }), "{:?}", r.stop);
    assert!(cell.lock().unwrap().moves.is_empty(), "the offending correction was not applied");
}

fn netft(addr: std::net::SocketAddr) -> NetFtSettings {
    NetFtSettings {
        calibration: CalibrationSource::Fixed(Calibration::SI_DEFAULT),
        stale_after: Duration::from_millis(150),
        ..NetFtSettings::new(addr)
    }
}

#[test]
fn sensor_streams_the_cells_wrench_with_queried_calibration_in_buffered_mode_across_the_wrap() {
    let w = Wrench::new([1.25, -3.5, 12.0], [0.02, -0.01, 0.003]);
    let cell = Arc::new(Mutex::new(Recording { wrench: w, ..Recording::default() }));
    let cal = Calibration::new(1, 1, 1_000_000, 1_000_000).unwrap(); // lbf, lbf in
    let s = SensorEmulatorSettings {
        calib_listen: Some("127.0.0.1:0".parse().unwrap()),
        calibration: cal,
        first_rdt_sequence: u32::MAX - 50,
        records_per_datagram: 5,
        ..SensorEmulatorSettings::new("127.0.0.1:0".parse().unwrap())
    };
    let emu = SensorEmulator::start(s, Arc::clone(&cell)).unwrap();
    let settings = NetFtSettings {
        calibration: CalibrationSource::Query(emu.calib_addr().unwrap()),
        mode: StreamMode::Buffered,
        ..netft(emu.rdt_addr())
    };
    let mut ft = NetFtSensor::connect(settings).unwrap();
    assert_eq!(ft.calibration(), cal);
    let r = ft.read_wrench().unwrap();
    for (a, b) in r.components().iter().zip(w.components()) {
        assert!((a - b).abs() < 1e-5, "{r:?} vs {w:?}");
    }
    let t0 = Instant::now();
    while ft.stats().records < 120 {
        assert!(t0.elapsed() < Duration::from_secs(5));
        std::thread::sleep(Duration::from_millis(5));
    }
    let st = ft.stats();
    assert_eq!((st.lost, st.reordered, st.malformed), (0, 0, 0), "{st:?}");
    assert!(st.datagrams * 5 >= st.records, "buffered: several records per datagram");
    assert!(ft.latest().unwrap().record.rdt_sequence < 1000, "wrapped around");
    // Bias: the reading becomes ~zero.
    ft.bias().unwrap();
    let b = ft.read_wrench().unwrap();
    assert!(b.force_magnitude_n() < 1e-5, "{b:?}");
    drop(ft);
    let es = emu.stop();
    assert_eq!((es.calib_queries, es.biases), (1, 1));
}

#[test]
fn injected_status_fault_and_frozen_sensor_stop_the_controller() {
    let cell = Arc::new(Mutex::new(Recording::default()));
    let emu =
        SensorEmulator::start(SensorEmulatorSettings::new("127.0.0.1:0".parse().unwrap()), Arc::clone(&cell)).unwrap();
    let mut ft = NetFtSensor::connect(netft(emu.rdt_addr())).unwrap();
    assert!(ft.read_wrench().is_ok());
    emu.inject(Injection::Status(0x0000_0100));
    let t0 = Instant::now();
    let e = loop {
        match ft.read_wrench() {
            Ok(_) => assert!(t0.elapsed() < Duration::from_secs(5)),
            Err(e) => break e,
        }
    };
    assert!(matches!(e, CellError::SensorFault(_)), "{e}");

    let mut ft2 = {
        emu.inject(Injection::None);
        drop(ft);
        // fresh_samples 0: a descheduled emulator cannot turn the stale fault into a dropout.
        NetFtSensor::connect(NetFtSettings { fresh_samples: 0, ..netft(emu.rdt_addr()) }).unwrap()
    };
    emu.inject(Injection::FreezeFtSequence);
    std::thread::sleep(Duration::from_millis(250));
    let e = ft2.read_wrench().unwrap_err();
    assert!(matches!(e, CellError::SensorStale { .. }), "{e}");
}

/// A minimal force-guided loop, generic over the traits like the real controller: step down
/// until the sensor reads a contact, at most `steps` steps.
fn descend<C: Robot + ForceSensor>(cell: &mut C, steps: usize) -> Result<usize, CellError> {
    for k in 0..steps {
        let w = cell.read_wrench()?;
        if w.fz_n > 5.0 {
            return Ok(k);
        }
        cell.move_relative(&PoseIncrement { dz_m: -0.1e-3, ..PoseIncrement::ZERO })?;
    }
    Ok(steps)
}

#[test]
fn sensor_dropout_ends_in_a_safe_stop_with_no_motion_after_it() {
    let cell = Arc::new(Mutex::new(Recording::default()));
    let robot = RsiRobot::start(rsi(2).check().unwrap()).unwrap();
    let remu = RobotEmulator::start(emu(robot.local_addr(), 2), Arc::clone(&cell)).unwrap();
    let semu =
        SensorEmulator::start(SensorEmulatorSettings::new("127.0.0.1:0".parse().unwrap()), Arc::clone(&cell)).unwrap();
    let sensor = NetFtSensor::connect(netft(semu.rdt_addr())).unwrap();
    let mut c = SplitCell { robot, sensor };
    assert_eq!(descend(&mut c, 5).unwrap(), 5);
    // Five 0.1 mm steps down, in five cycles unless a reply was late on this machine (a
    // repeated part made good: more cycles, the same sum).
    let moves = cell.lock().unwrap().moves.clone();
    assert!((sum(&moves)[2] + 0.5e-3).abs() < 1e-12, "{moves:?}");
    if c.robot.stats().robot_late == 0 {
        assert_eq!(moves.len(), 5);
    }
    semu.inject(Injection::Dropout);
    let err = descend(&mut c, 1000).unwrap_err();
    assert!(matches!(err, CellError::SensorStale { .. }), "{err}");
    let moved_at_error = cell.lock().unwrap().moves.len();
    // The sensor fault is latched: a retry fails at once, before any motion.
    semu.inject(Injection::None);
    assert!(descend(&mut c, 1000).is_err());
    std::thread::sleep(Duration::from_millis(50));
    assert_eq!(cell.lock().unwrap().moves.len(), moved_at_error, "no motion after the dropout");
    // The robot kept being fed zero corrections all along: it is still streaming, not faulted.
    assert!(c.robot.fault().is_none());
    remu.stop();
}

#[test]
fn sensor_emulator_refuses_records_per_datagram_it_cannot_send_instead_of_clamping() {
    let cell = Arc::new(Mutex::new(Recording::default()));
    for n in [0, blindfold_netft::frame::MAX_RECORDS_PER_DATAGRAM + 1] {
        let s = SensorEmulatorSettings {
            records_per_datagram: n,
            ..SensorEmulatorSettings::new("127.0.0.1:0".parse().unwrap())
        };
        let Err(e) = SensorEmulator::start(s, Arc::clone(&cell)) else { panic!("accepted {n} records per datagram") };
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput, "{n}: {e}");
    }
}

#[test]
fn robot_emulator_refuses_a_nan_or_zero_limit_a_zero_cycle_and_too_many_recorded_cycles() {
    let cell = Arc::new(Mutex::new(Recording::default()));
    let target = "127.0.0.1:9".parse().unwrap();
    let bad = [
        RobotEmulatorSettings { max_mm_per_cycle: f64::NAN, ..RobotEmulatorSettings::new(target) },
        RobotEmulatorSettings { max_deg_per_cycle: 0.0, ..RobotEmulatorSettings::new(target) },
        RobotEmulatorSettings { cycle: Duration::ZERO, ..RobotEmulatorSettings::new(target) },
        // Preallocating u64::MAX round trips used to panic (capacity overflow) or abort.
        RobotEmulatorSettings {
            record_round_trips: true,
            cycles: Some(u64::MAX),
            ..RobotEmulatorSettings::new(target)
        },
    ];
    for s in bad {
        let e = RobotEmulator::start(s.clone(), Arc::clone(&cell)).err().unwrap_or_else(|| panic!("accepted {s:?}"));
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput, "{e}");
    }
}

/// Regression (own notes): the emulator library accepted any address; only the command line checked. Now both
/// emulators refuse a non-loopback address themselves, before binding or sending anything.
#[test]
fn the_emulators_refuse_addresses_that_are_not_loopback() {
    let cell = Arc::new(Mutex::new(Recording::default()));
    let far: std::net::SocketAddr = "192.0.2.10:49152".parse().unwrap(); // TEST-NET-1: never a real host
    let any: std::net::SocketAddr = "0.0.0.0:0".parse().unwrap();
    let e = RobotEmulator::start(RobotEmulatorSettings::new(far), Arc::clone(&cell)).err().unwrap();
    assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput);
    assert!(e.to_string().contains("not a loopback address"), "{e}");
    let bind_any = RobotEmulatorSettings { bind: any, ..RobotEmulatorSettings::new("127.0.0.1:9".parse().unwrap()) };
    assert!(RobotEmulator::start(bind_any, Arc::clone(&cell)).is_err());
    assert!(SensorEmulator::start(SensorEmulatorSettings::new(any), Arc::clone(&cell)).is_err());
    let calib_far = SensorEmulatorSettings {
        calib_listen: Some(far),
        ..SensorEmulatorSettings::new("127.0.0.1:0".parse().unwrap())
    };
    assert!(SensorEmulator::start(calib_far, cell).is_err());
    assert!(blindfold_emulate::check_loopback("x", "[::1]:1".parse().unwrap()).is_ok());
}
