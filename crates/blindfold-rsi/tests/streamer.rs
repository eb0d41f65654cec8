//! The streamer against a scripted robot on 127.0.0.1: zero corrections when idle, motions split
//! within the per-cycle limit, IPOC echo, foreign datagrams ignored, watchdog fault.

use blindfold_core::{CellError, PoseIncrement, Robot};
use blindfold_rsi::{Cartesian, Fault, RobotFrame, RobotFrameWriter, RsiRobot, RsiSettings, SensorReply};
use std::net::UdpSocket;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

/// A scripted robot: clocks `cycles` frames every `cycle`, records every reply.
struct FakeRobot {
    replies: Arc<Mutex<Vec<SensorReply>>>,
    stop: Arc<AtomicBool>,
    handle: Option<thread::JoinHandle<()>>,
}

impl FakeRobot {
    fn start(socket: UdpSocket, target: std::net::SocketAddr, cycles: u64, cycle: Duration) -> FakeRobot {
        let replies = Arc::new(Mutex::new(Vec::new()));
        let stop = Arc::new(AtomicBool::new(false));
        let (r, s) = (Arc::clone(&replies), Arc::clone(&stop));
        let handle = thread::spawn(move || {
            socket.set_read_timeout(Some(cycle)).unwrap();
            let mut w = RobotFrameWriter::new();
            let mut buf = [0u8; 2048];
            for k in 0..cycles {
                if s.load(Ordering::Relaxed) {
                    break;
                }
                let f = RobotFrame { ipoc: 1_000_000 + k * 4, delay: Some(0), ..RobotFrame::default() };
                socket.send_to(w.write(&f).unwrap(), target).unwrap();
                if let Ok((n, _)) = socket.recv_from(&mut buf) {
                    r.lock().unwrap().push(SensorReply::parse(&buf[..n], "ImFree").unwrap());
                }
                thread::sleep(cycle);
            }
            // On a loaded machine a reply can miss the one-cycle wait and is then read a cycle
            // later, so a backlog builds up; read what is still queued, or the last corrections
            // sent would be missing from `replies`.
            socket.set_read_timeout(Some(Duration::from_millis(200))).unwrap();
            while let Ok((n, _)) = socket.recv_from(&mut buf) {
                r.lock().unwrap().push(SensorReply::parse(&buf[..n], "ImFree").unwrap());
            }
        });
        FakeRobot { replies, stop, handle: Some(handle) }
    }

    fn stop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.handle.take() {
            h.join().unwrap();
        }
    }
}

fn settings() -> RsiSettings {
    RsiSettings {
        listen: "127.0.0.1:0".parse().unwrap(),
        cycle: Duration::from_millis(2),
        watchdog: Duration::from_millis(300),
        connect_timeout: Duration::from_secs(5),
        move_timeout_margin: Duration::from_secs(3),
        max_mm_per_cycle: 0.05,
        ..RsiSettings::default()
    }
}

#[test]
fn idle_cycles_send_zero_and_a_motion_is_split_within_the_limit() {
    let mut robot = RsiRobot::start(settings().check().unwrap()).unwrap();
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut fake = FakeRobot::start(sock, robot.local_addr(), 5000, Duration::from_millis(1));
    robot.wait_connected(Duration::from_secs(5)).unwrap();
    // 0.12 mm at 0.05 mm/cycle: three cycles of 0.04 mm.
    robot.move_relative(&PoseIncrement { dx_m: 0.12e-3, ..PoseIncrement::ZERO }).unwrap();
    robot.move_relative(&PoseIncrement { drz_rad: 0.05_f64.to_radians(), ..PoseIncrement::ZERO }).unwrap();
    thread::sleep(Duration::from_millis(20));
    fake.stop();
    let replies = fake.replies.lock().unwrap().clone();
    let moving: Vec<Cartesian> = replies.iter().map(|r| r.correction).filter(|c| !c.is_zero()).collect();
    assert_eq!(moving.len(), 4, "{moving:?}");
    for c in &moving[..3] {
        assert!((c.x_mm - 0.04).abs() < 1e-9, "{c:?}");
    }
    assert!((moving[3].a_deg - 0.05).abs() < 1e-9, "{:?}", moving[3]);
    let sum: f64 = moving.iter().map(|c| c.x_mm).sum();
    assert!((sum - 0.12).abs() < 1e-9);
    // IPOC of every reply is one the robot sent, in order.
    assert!(replies.windows(2).all(|w| w[1].ipoc > w[0].ipoc));
    assert!(replies.iter().all(|r| (r.ipoc - 1_000_000) % 4 == 0));
    // Idle before, between (completion cycle) and after: zero corrections, never a repeat.
    assert!(replies.len() > moving.len() + 3);
    let acc = robot.accumulated();
    assert!((acc.x_mm - 0.12).abs() < 1e-9 && (acc.a_deg - 0.05).abs() < 1e-9);
    let st = robot.stats();
    assert_eq!(st.motions, 2);
    assert_eq!(st.moving_cycles, 4);
    assert!(st.latency.count() > 0 && st.cycles >= replies.len() as u64);
}

#[test]
fn return_to_start_undoes_the_accumulated_correction_z_first_when_below() {
    let mut robot = RsiRobot::start(settings().check().unwrap()).unwrap();
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut fake = FakeRobot::start(sock, robot.local_addr(), 5000, Duration::from_millis(1));
    robot.move_relative(&PoseIncrement { dx_m: 0.03e-3, dz_m: -0.1e-3, ..PoseIncrement::ZERO }).unwrap();
    robot.return_to_start().unwrap();
    assert_eq!(robot.accumulated(), Cartesian::ZERO);
    fake.stop();
    let moving: Vec<Cartesian> =
        fake.replies.lock().unwrap().iter().map(|r| r.correction).filter(|c| !c.is_zero()).collect();
    // The way back: z up first (two cycles of 0.05 mm), then x.
    let back = &moving[moving.len() - 3..];
    assert!(back[0].z_mm > 0.0 && back[0].x_mm == 0.0 && back[1].z_mm > 0.0, "{back:?}");
    assert!(back[2].x_mm < 0.0 && back[2].z_mm == 0.0, "{back:?}");
}

#[test]
fn foreign_datagrams_are_counted_and_never_obeyed() {
    // Only 127.0.0.2 is "the robot"; our 127.0.0.1 sender is foreign.
    let s = RsiSettings { robot_ip: "127.0.0.2".parse().unwrap(), ..settings() };
    let robot = RsiRobot::start(s.check().unwrap()).unwrap();
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    sock.set_read_timeout(Some(Duration::from_millis(50))).unwrap();
    let mut w = RobotFrameWriter::new();
    for k in 0..5 {
        sock.send_to(w.write(&RobotFrame { ipoc: k, ..RobotFrame::default() }).unwrap(), robot.local_addr()).unwrap();
    }
    let mut buf = [0u8; 512];
    assert!(sock.recv_from(&mut buf).is_err(), "a foreign sender got an answer");
    let t0 = Instant::now();
    while robot.stats().foreign_datagrams < 5 && t0.elapsed() < Duration::from_secs(5) {
        thread::sleep(Duration::from_millis(5));
    }
    assert_eq!(robot.stats().foreign_datagrams, 5);
    assert_eq!(robot.stats().cycles, 0);
}

#[test]
fn malformed_datagrams_from_the_robot_are_counted_and_ignored() {
    let robot = RsiRobot::start(settings().check().unwrap()).unwrap();
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    sock.set_read_timeout(Some(Duration::from_millis(50))).unwrap();
    for d in [&b"<Rob><IPOC>1</IPOC>"[..], b"garbage", b"", &[b'x'; 5000]] {
        sock.send_to(d, robot.local_addr()).unwrap();
    }
    let mut buf = [0u8; 512];
    assert!(sock.recv_from(&mut buf).is_err());
    let t0 = Instant::now();
    while robot.stats().malformed_datagrams < 4 && t0.elapsed() < Duration::from_secs(5) {
        thread::sleep(Duration::from_millis(5));
    }
    assert_eq!(robot.stats().malformed_datagrams, 4);
}

#[test]
fn a_silent_robot_trips_the_watchdog_and_halts_the_controller() {
    let mut robot = RsiRobot::start(settings().check().unwrap()).unwrap();
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    // The robot streams 20 cycles, then stops (as a real KUKA does after a fault).
    let mut fake = FakeRobot::start(sock, robot.local_addr(), 20, Duration::from_millis(1));
    robot.wait_connected(Duration::from_secs(5)).unwrap();
    fake.stop();
    // A long motion that cannot finish: 10 mm at 0.05 mm per cycle.
    let e = robot.move_relative(&PoseIncrement { dz_m: -10e-3, ..PoseIncrement::ZERO }).unwrap_err();
    assert!(matches!(e, CellError::RobotLinkLost { .. } | CellError::RobotFault(_)), "{e}");
    assert_eq!(e.kind(), blindfold_core::FaultKind::RobotLinkLost, "{e}");
    assert!(matches!(robot.fault(), Some(Fault::RobotSilent { .. })));
    // Latched: no motion is accepted afterwards.
    assert!(robot.move_relative(&PoseIncrement { dz_m: 1e-5, ..PoseIncrement::ZERO }).is_err());
}

#[test]
fn no_robot_at_all_times_out_the_motion() {
    let s = RsiSettings { connect_timeout: Duration::from_millis(100), ..settings() };
    let mut robot = RsiRobot::start(s.check().unwrap()).unwrap();
    let e = robot.move_relative(&PoseIncrement { dz_m: -1e-4, ..PoseIncrement::ZERO }).unwrap_err();
    assert!(matches!(e, CellError::Timeout { .. }), "{e}");
}

#[test]
fn non_finite_motion_is_refused_before_streaming() {
    let mut robot = RsiRobot::start(settings().check().unwrap()).unwrap();
    let e = robot.move_relative(&PoseIncrement { dy_m: f64::INFINITY, ..PoseIncrement::ZERO }).unwrap_err();
    assert!(matches!(e, CellError::InvalidMotion { .. }), "{e}");
}

#[test]
fn a_real_time_priority_is_taken_or_refused_with_what_to_change() {
    for p in [0u8, 100] {
        let s = RsiSettings { rt_priority: Some(p), ..settings() };
        assert!(matches!(s.check(), Err(blindfold_rsi::ConfigError::Priority(q)) if q == p));
    }
    let s = RsiSettings { rt_priority: Some(10), ..settings() };
    match RsiRobot::start(s.check().unwrap()) {
        // Allowed here: the streamer serves as usual.
        Ok(mut robot) => {
            let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
            let mut fake = FakeRobot::start(sock, robot.local_addr(), 1000, Duration::from_millis(1));
            robot.wait_connected(Duration::from_secs(5)).unwrap();
            robot.move_relative(&PoseIncrement { dz_m: -0.1e-3, ..PoseIncrement::ZERO }).unwrap();
            fake.stop();
        }
        // Not allowed: an error of start that says what to change, not a silent downgrade.
        Err(e) => {
            let msg = e.to_string();
            assert!(matches!(e, blindfold_rsi::RsiError::RealTime(_)) && msg.contains("CAP_SYS_NICE"), "{msg}");
        }
    }
}

/// The watchdog reads the streamer's clock, not the wall: on a clock that stands still a silent
/// robot never trips it, however long the test waits in real time; moved past the watchdog time,
/// the next check trips it. No race with a loaded machine's scheduling either way.
#[test]
fn the_watchdog_trips_on_its_clock_not_on_the_wall() {
    let clock = Arc::new(blindfold_rsi::clock::ManualClock::new());
    let s = RsiSettings { watchdog: Duration::from_millis(40), ..settings() };
    let cfg = s.check().unwrap().with_clock(Arc::clone(&clock) as Arc<dyn blindfold_rsi::clock::Clock>);
    let robot = RsiRobot::start(cfg).unwrap();
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut fake = FakeRobot::start(sock, robot.local_addr(), 10, Duration::from_millis(1));
    robot.wait_connected(Duration::from_secs(5)).unwrap();
    fake.stop();
    // Ten watchdog times of real silence: the clock has not moved, so the robot is not silent.
    thread::sleep(Duration::from_millis(400));
    assert!(robot.fault().is_none(), "{:?}", robot.fault());
    clock.advance(Duration::from_millis(41));
    let t0 = Instant::now();
    while robot.fault().is_none() {
        assert!(t0.elapsed() < Duration::from_secs(5), "the watchdog never tripped after the clock moved");
        thread::sleep(Duration::from_millis(2));
    }
    assert!(matches!(robot.fault(), Some(Fault::RobotSilent { silent_ms }) if (41..1000).contains(&silent_ms)));
}

/// A lockstep robot that repeats the last correction it received when a reply is late, and
/// declares late the first zero reply after a motion's last part: the cycle where a repeat moves
/// the robot after the motion. Each cycle it waits for the reply (so the machine's load cannot
/// make others late), executes it (or the repeat) and counts the late one in the next frame's
/// `Delay`.
#[test]
fn a_motion_is_done_only_once_the_robot_holds_a_zero_so_a_late_reply_cannot_move_it_after() {
    let mut robot = RsiRobot::start(settings().check().unwrap()).unwrap();
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    sock.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
    let target = robot.local_addr();
    let executed = Arc::new(Mutex::new(0.0_f64));
    let stop = Arc::new(AtomicBool::new(false));
    let (e, s) = (Arc::clone(&executed), Arc::clone(&stop));
    let fake = thread::spawn(move || {
        let (mut w, mut buf) = (RobotFrameWriter::new(), [0u8; 2048]);
        let (mut delay, mut last_received, mut moved, mut declared) = (0u64, 0.0_f64, false, false);
        for k in 0..5000u64 {
            if s.load(Ordering::Relaxed) {
                break;
            }
            let f = RobotFrame { ipoc: 1_000_000 + k * 4, delay: Some(delay), ..RobotFrame::default() };
            sock.send_to(w.write(&f).unwrap(), target).unwrap();
            let Ok((n, _)) = sock.recv_from(&mut buf) else { break };
            let x = SensorReply::parse(&buf[..n], "ImFree").unwrap().correction.x_mm;
            moved |= x != 0.0;
            if moved && x == 0.0 && !declared {
                declared = true;
                delay += 1;
                *e.lock().unwrap() += last_received;
            } else {
                last_received = x;
                *e.lock().unwrap() += x;
            }
            thread::sleep(Duration::from_millis(1));
        }
    });
    robot.wait_connected(Duration::from_secs(5)).unwrap();
    robot.move_relative(&PoseIncrement { dx_m: 0.12e-3, ..PoseIncrement::ZERO }).unwrap();
    let at_done = *executed.lock().unwrap();
    stop.store(true, Ordering::Relaxed);
    fake.join().unwrap();
    assert!((at_done - 0.12).abs() < 1e-9, "the robot had executed {at_done} mm when the motion was reported done");
    let st = robot.stats();
    assert_eq!((st.robot_late, st.resent_corrections, st.motions), (1, 1, 1), "{st:?}");
    assert!((*executed.lock().unwrap() - 0.12).abs() < 1e-9, "and nothing after");
}
