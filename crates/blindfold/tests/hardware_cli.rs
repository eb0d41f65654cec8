//! The user's path, end to end on 127.0.0.1: `blindfold emulate` in one process (the KUKA and the
//! Net F/T, driven by the simulator), `blindfold insert --cell rsi` in another (the unchanged
//! controller over the network), exactly as the README tells a user to try it.

use std::net::{TcpListener, UdpSocket};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn free_udp_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

fn free_tcp_port() -> u16 {
    TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// Waits for `child` at most `limit`, killing it after that; returns its success.
fn wait(child: &mut Child, limit: Duration) -> bool {
    let t0 = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status.success();
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("process did not finish within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn emulate_and_insert_over_rsi_and_netft() {
    let bin = env!("CARGO_BIN_EXE_blindfold");
    let (rsi, rdt, calib) = (free_udp_port(), free_udp_port(), free_tcp_port());
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("insert.json");
    let mut emulator = Command::new(bin)
        .args(["emulate", "--geometry", "circular", "--offset", "-0.8,-0.4,0", "--seed", "1"])
        .args(["--rsi-target", &format!("127.0.0.1:{rsi}")])
        .args(["--netft-listen", &format!("127.0.0.1:{rdt}")])
        .args(["--calib-listen", &format!("127.0.0.1:{calib}")])
        .args(["--cycle-ms", "2", "--duration-s", "120"])
        .stdin(Stdio::null())
        .spawn()
        .unwrap();
    // Start the PC once the emulated sensor answers (the simulator takes a moment to set up).
    let t0 = Instant::now();
    while std::net::TcpStream::connect(("127.0.0.1", calib)).is_err() {
        assert!(t0.elapsed() < Duration::from_secs(30), "the emulator's calibration service never came up");
        std::thread::sleep(Duration::from_millis(50));
    }
    let mut insert = Command::new(bin)
        .args(["insert", "--geometry", "circular", "--cell", "rsi"])
        .args(["--robot-listen", &format!("127.0.0.1:{rsi}")])
        .args(["--netft", &format!("127.0.0.1:{rdt}")])
        .args(["--netft-calib", &format!("127.0.0.1:{calib}")])
        .args(["--rsi-cycle-ms", "2", "--rsi-max-mm-per-cycle", "0.5", "--rsi-max-deg-per-cycle", "0.5"])
        .args(["--rsi-watchdog-ms", "1000", "--netft-stale-ms", "500"])
        .arg("--json")
        .arg(&json)
        .stdin(Stdio::null())
        .spawn()
        .unwrap();
    let inserted = wait(&mut insert, Duration::from_secs(90));
    // With the PC gone, the robot counts late replies and stops after 100: the emulator exits.
    let emulator_ok = wait(&mut emulator, Duration::from_secs(30));
    assert!(inserted, "blindfold insert --cell rsi failed");
    assert!(emulator_ok, "blindfold emulate failed");
    let record: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(record["success"], serde_json::Value::Bool(true), "{record}");
    assert!(record["ground_truth"].is_null(), "a real cell knows no ground truth");
    // The link's counters are in the record: every motion took at least one robot cycle.
    let cycles = record["link"]["cycles"].as_u64().unwrap_or_else(|| panic!("no link counters: {record}"));
    assert!(cycles >= record["total_motions"].as_u64().unwrap(), "{record}");
    assert!(record["link"]["missed_cycles"].is_u64(), "{record}");
}

#[test]
fn emulate_refuses_non_loopback_addresses() {
    let out = Command::new(env!("CARGO_BIN_EXE_blindfold"))
        .args(["emulate", "--rsi-target", "192.0.2.1:49152", "--duration-s", "1"])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("loopback"), "{}", String::from_utf8_lossy(&out.stderr));
}

/// Runs `blindfold ARGS` and checks it failed with a clean error naming `flag` (exit code 1), not
/// a panic (exit code 101).
fn refused(args: &[&str], flag: &str) {
    let out = Command::new(env!("CARGO_BIN_EXE_blindfold")).args(args).stdin(Stdio::null()).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
    assert!(stderr.contains(flag) && !stderr.contains("panicked"), "{args:?}: {stderr}");
}

#[test]
fn absurd_durations_on_the_command_line_are_errors_not_panics() {
    let quiet = ["--netft-listen", "127.0.0.1:0", "--calib-listen", "127.0.0.1:0"];
    for d in ["nan", "1e30", "0"] {
        let mut a = vec!["emulate", "--rsi-target", "127.0.0.1:9", "--duration-s", d];
        a.extend(quiet);
        refused(&a, "--duration-s");
    }
    let cell = ["insert", "--cell", "rsi", "--robot-listen", "127.0.0.1:0", "--netft", "127.0.0.1:9"];
    for (flag, v) in
        [("--rsi-cycle-ms", "1e30"), ("--rsi-connect-timeout-s", "1e30"), ("--rsi-connect-timeout-s", "nan")]
    {
        let mut a = cell.to_vec();
        a.extend([flag, v]);
        refused(&a, flag);
    }
}
