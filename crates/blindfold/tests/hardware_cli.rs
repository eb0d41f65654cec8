//! The user's path, end to end on 127.0.0.1: `blindfold emulate` in one process (the KUKA and the
//! Net F/T, driven by the simulator), `blindfold insert --cell rsi` in another (the unchanged
//! controller over the network), exactly as the README tells a user to try it.

use std::io::{BufRead, BufReader, Write};
use std::net::SocketAddr;
use std::process::{Child, ChildStderr, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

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

/// Forwards a child's stderr lines to a channel (and to this test's stderr), so the child never
/// blocks on a full pipe and the test can wait for a line it announces.
fn lines(stderr: ChildStderr, who: &'static str) -> mpsc::Receiver<String> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            eprintln!("[{who}] {line}");
            let _ = tx.send(line);
        }
    });
    rx
}

/// Waits up to `limit` for a line starting with `prefix`; returns the rest of it.
fn announced(rx: &mpsc::Receiver<String>, prefix: &str, limit: Duration) -> String {
    let t0 = Instant::now();
    loop {
        let left = limit.checked_sub(t0.elapsed()).unwrap_or_else(|| panic!("no `{prefix}` line within {limit:?}"));
        match rx.recv_timeout(left) {
            Ok(line) => {
                if let Some(rest) = line.strip_prefix(prefix) {
                    return rest.trim().to_string();
                }
            }
            Err(e) => panic!("no `{prefix}` line within {limit:?}: {e}"),
        }
    }
}

#[test]
fn emulate_and_insert_over_rsi_and_netft() {
    let bin = env!("CARGO_BIN_EXE_blindfold");
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("insert.json");
    // Every port is bound by the process that uses it (port 0) and reported on its stderr: the
    // emulator's sensor ports first, then the PC's streamer port, handed to the emulator's robot.
    let mut emulator = Command::new(bin)
        .args(["emulate", "--geometry", "circular", "--offset", "-0.8,-0.4,0", "--seed", "1"])
        .args(["--rsi-target", "-", "--netft-listen", "127.0.0.1:0", "--calib-listen", "127.0.0.1:0"])
        .args(["--cycle-ms", "2", "--duration-s", "120"])
        .stdin(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let emulator_log = lines(emulator.stderr.take().unwrap(), "emulate");
    let sensor = announced(&emulator_log, "Net F/T emulator listening:", Duration::from_secs(30));
    let (rdt, calib) = sensor
        .strip_prefix("RDT ")
        .and_then(|s| s.split_once(", calibration "))
        .unwrap_or_else(|| panic!("unexpected announcement `{sensor}`"));
    let (rdt, calib): (SocketAddr, SocketAddr) = (rdt.parse().unwrap(), calib.parse().unwrap());
    let mut insert = Command::new(bin)
        .args(["insert", "--geometry", "circular", "--cell", "rsi", "--robot-listen", "127.0.0.1:0"])
        .args(["--netft", &rdt.to_string(), "--netft-calib", &calib.to_string()])
        .args(["--rsi-cycle-ms", "2", "--rsi-max-mm-per-cycle", "0.5", "--rsi-max-deg-per-cycle", "0.5"])
        .args(["--rsi-watchdog-ms", "1000", "--netft-stale-ms", "500"])
        .arg("--json")
        .arg(&json)
        .stdin(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let insert_log = lines(insert.stderr.take().unwrap(), "insert");
    let streamer: SocketAddr =
        announced(&insert_log, "RSI streamer listening on", Duration::from_secs(30)).parse().unwrap();
    assert_ne!(streamer.port(), 0, "the streamer reports the port it was given");
    let mut to_robot = emulator.stdin.take().unwrap();
    writeln!(to_robot, "{streamer}").unwrap();
    drop(to_robot);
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
fn emulate_reads_a_malformed_or_missing_target_from_stdin_as_an_error() {
    for input in ["not an address\n", ""] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_blindfold"))
            .args(["emulate", "--rsi-target", "-", "--netft-listen", "127.0.0.1:0", "--calib-listen", "127.0.0.1:0"])
            .args(["--duration-s", "5"])
            .stdin(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        child.stdin.take().unwrap().write_all(input.as_bytes()).unwrap();
        let out = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{input:?}: {stderr}");
        assert!(stderr.contains("--rsi-target -") && !stderr.contains("panicked"), "{input:?}: {stderr}");
    }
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
