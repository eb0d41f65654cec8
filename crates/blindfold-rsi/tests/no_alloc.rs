//! Guards the house rule "no allocation in the per-cycle path": a counting global allocator
//! watches the process while the streamer answers a robot and executes motions. It runs without
//! the libtest harness (`harness = false`), so no test-runner thread allocates in the window.

use blindfold_core::{PoseIncrement, Robot};
use blindfold_rsi::{Cartesian, ReplyWriter, RobotFrame, RobotFrameWriter, RsiRobot, RsiSettings, SensorReply};
use std::alloc::{GlobalAlloc, Layout, System};
use std::net::UdpSocket;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

struct Counting;
static ALLOCS: AtomicU64 = AtomicU64::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn main() {
    per_cycle_path_does_not_allocate();
    println!("no_alloc: ok");
}

fn per_cycle_path_does_not_allocate() {
    // Frame layer alone.
    let frame = b"<Rob TYPE=\"KUKA\"><RIst X=\"1\" Y=\"2\" Z=\"3\" A=\"4\" B=\"5\" C=\"6\"/><Delay D=\"0\"/><IPOC>5</IPOC></Rob>";
    let mut w = ReplyWriter::new();
    let before = ALLOCS.load(Ordering::SeqCst);
    for _ in 0..1000 {
        let f = RobotFrame::parse(frame).unwrap();
        let r = w.write("ImFree", &Cartesian { x_mm: 0.1, ..Cartesian::ZERO }, f.ipoc).unwrap();
        assert_eq!(SensorReply::parse(r, "ImFree").unwrap().ipoc, 5);
    }
    assert_eq!(ALLOCS.load(Ordering::SeqCst) - before, 0, "frame layer allocated");

    // The streamer thread answering a robot, and the controller's motions.
    let s = RsiSettings {
        listen: "127.0.0.1:0".parse().unwrap(),
        cycle: Duration::from_millis(2),
        watchdog: Duration::from_millis(500),
        move_timeout_margin: Duration::from_secs(5),
        ..RsiSettings::default()
    };
    let mut robot = RsiRobot::start(s.check().unwrap()).unwrap();
    let target = robot.local_addr();
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    sock.set_read_timeout(Some(Duration::from_millis(20))).unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let stop2 = Arc::clone(&stop);
    let fake = std::thread::spawn(move || {
        let mut w = RobotFrameWriter::new();
        let mut buf = [0u8; 1024];
        let mut k = 0u64;
        while !stop2.load(Ordering::Relaxed) && k < 20_000 {
            let f = RobotFrame { ipoc: k, delay: Some(0), ..RobotFrame::default() };
            let _ = sock.send_to(w.write(&f).unwrap(), target);
            let _ = sock.recv_from(&mut buf);
            std::thread::sleep(Duration::from_micros(500));
            k += 1;
        }
    });
    robot.wait_connected(Duration::from_secs(5)).unwrap();
    // Warm up: the first motion may touch lazily initialised state (thread parking).
    robot.move_relative(&PoseIncrement { dx_m: 1e-4, ..PoseIncrement::ZERO }).unwrap();
    std::thread::sleep(Duration::from_millis(20));
    let c0 = robot.stats().cycles;
    let before = ALLOCS.load(Ordering::SeqCst);
    for _ in 0..5 {
        robot.move_relative(&PoseIncrement { dz_m: -0.25e-3, ..PoseIncrement::ZERO }).unwrap();
    }
    std::thread::sleep(Duration::from_millis(50));
    let allocated = ALLOCS.load(Ordering::SeqCst) - before;
    let cycles = robot.stats().cycles - c0;
    stop.store(true, Ordering::Relaxed);
    fake.join().unwrap();
    assert!(cycles > 10, "only {cycles} cycles");
    assert_eq!(allocated, 0, "{allocated} allocations over {cycles} cycles");
}
