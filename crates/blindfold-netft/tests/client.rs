//! The client against a scripted sensor on 127.0.0.1: calibration over TCP, conversion to SI,
//! sequence gaps, reordering and wrap-around, malformed datagrams, status faults, a stale sensor
//! and a dropout.

use blindfold_core::{CellError, ForceSensor};
use blindfold_netft::frame::{CALIB_REQUEST_LEN, decode_calib_request};
use blindfold_netft::{
    Calibration, CalibrationSource, Command, NetFtError, NetFtSensor, NetFtSettings, Record, Request,
};
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpListener, UdpSocket};
use std::time::Duration;

/// A scripted sensor: waits for the start request, then sends `datagrams` with `gap` between them.
fn scripted_sensor(datagrams: Vec<Vec<u8>>, gap: Duration) -> (SocketAddr, std::thread::JoinHandle<Vec<Request>>) {
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let addr = sock.local_addr().unwrap();
    let h = std::thread::spawn(move || {
        sock.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        let mut buf = [0u8; 64];
        let mut seen = Vec::new();
        let (n, client) = sock.recv_from(&mut buf).unwrap();
        seen.push(Request::decode(&buf[..n]).unwrap());
        for d in datagrams {
            sock.send_to(&d, client).unwrap();
            std::thread::sleep(gap);
        }
        // Collect whatever else the client sends (bias, stop) for a short while.
        sock.set_read_timeout(Some(Duration::from_millis(300))).unwrap();
        while let Ok((n, _)) = sock.recv_from(&mut buf) {
            seen.push(Request::decode(&buf[..n]).unwrap());
        }
        seen
    });
    (addr, h)
}

fn rec(rdt: u32, ft: u32, fz_counts: i32) -> Vec<u8> {
    Record { rdt_sequence: rdt, ft_sequence: ft, status: 0, counts: [0, 0, fz_counts, 0, 0, 0] }.encode().to_vec()
}

fn settings(sensor: SocketAddr) -> NetFtSettings {
    NetFtSettings {
        calibration: CalibrationSource::Fixed(Calibration::SI_DEFAULT),
        stale_after: Duration::from_millis(200),
        fresh_samples: 0,
        ..NetFtSettings::new(sensor)
    }
}

#[test]
fn queries_calibration_over_tcp_and_converts_to_si() {
    let tcp = TcpListener::bind("127.0.0.1:0").unwrap();
    let calib_addr = tcp.local_addr().unwrap();
    let calib = std::thread::spawn(move || {
        let (mut s, _) = tcp.accept().unwrap();
        let mut req = [0u8; CALIB_REQUEST_LEN];
        s.read_exact(&mut req).unwrap();
        decode_calib_request(&req).unwrap();
        // lbf and lbf in, 1000 counts per unit.
        s.write_all(&Calibration::new(1, 1, 1000, 1000).unwrap().to_reply().encode()).unwrap();
    });
    let (addr, sensor) = scripted_sensor((0..20).map(|k| rec(k, k, 2000)).collect(), Duration::from_millis(2));
    let s = NetFtSettings { calibration: CalibrationSource::Query(calib_addr), ..settings(addr) };
    let mut ft = NetFtSensor::connect(s).unwrap();
    calib.join().unwrap();
    let w = ft.read_wrench().unwrap();
    assert!((w.fz_n - 2.0 * 4.448_221_615_260_5).abs() < 1e-9, "{w:?}");
    drop(ft);
    let seen = sensor.join().unwrap();
    assert_eq!(seen.first().unwrap().command, Command::StartRealtime);
    assert_eq!(seen.last().unwrap().command, Command::Stop, "drop stops the stream");
}

#[test]
fn gaps_reordering_duplicates_and_wrap_around_are_counted_and_latest_never_goes_back() {
    let seq = [u32::MAX - 2, u32::MAX - 1, u32::MAX, 0, 3, 1, 3, 4];
    let d: Vec<Vec<u8>> = seq.iter().map(|&s| rec(s, s, s.wrapping_add(3) as i32)).collect();
    let (addr, sensor) = scripted_sensor(d, Duration::from_millis(3));
    let ft = NetFtSensor::connect(settings(addr)).unwrap();
    wait_for(|| ft.stats().datagrams == 8);
    let st = ft.stats();
    assert_eq!((st.records, st.lost, st.reordered, st.duplicates), (6, 2, 1, 1), "{st:?}");
    assert_eq!(ft.latest().unwrap().record.rdt_sequence, 4);
    // The stream ended after the script, so a read may already be stale: check the newest sample
    // itself (a conditional check on the read passed whatever it held).
    let w = ft.calibration().to_wrench(&ft.latest().unwrap().record.counts);
    assert!((w.fz_n - 7e-6).abs() < 1e-12, "{w:?}");
    drop(ft);
    sensor.join().unwrap();
}

fn wait_for(mut cond: impl FnMut() -> bool) {
    let t0 = std::time::Instant::now();
    while !cond() {
        assert!(t0.elapsed() < Duration::from_secs(5), "condition not reached");
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[test]
fn malformed_datagrams_are_counted_and_rejected() {
    let mut d = vec![rec(0, 0, 1)];
    d.push(vec![0u8; 35]);
    d.push(vec![0u8; 37]);
    d.push(vec![0u8; 36 * 41]);
    d.push(rec(1, 1, 2));
    let (addr, sensor) = scripted_sensor(d, Duration::from_millis(3));
    let ft = NetFtSensor::connect(settings(addr)).unwrap();
    wait_for(|| ft.stats().datagrams == 5);
    let st = ft.stats();
    assert_eq!((st.malformed, st.records), (3, 2), "{st:?}");
    assert!(ft.fault().is_none(), "malformed datagrams are dropped, not fatal");
    drop(ft);
    sensor.join().unwrap();
}

#[test]
fn status_fault_stops_the_controller_and_latches() {
    let mut d: Vec<Vec<u8>> = (0..5).map(|k| rec(k, k, 0)).collect();
    let mut bad = Record { rdt_sequence: 5, ft_sequence: 5, status: 0x8000_0001, counts: [0; 6] };
    d.push(bad.encode().to_vec());
    bad.status = 0;
    for k in 6..40 {
        bad.rdt_sequence = k;
        bad.ft_sequence = k;
        d.push(bad.encode().to_vec());
    }
    let (addr, sensor) = scripted_sensor(d, Duration::from_millis(2));
    let mut ft = NetFtSensor::connect(settings(addr)).unwrap();
    wait_for(|| ft.stats().status_faults == 1);
    let e = ft.read_wrench().unwrap_err();
    assert!(matches!(e, CellError::SensorFault(ref m) if m.contains("0x80000001")), "{e}");
    std::thread::sleep(Duration::from_millis(20));
    assert!(ft.read_wrench().is_err(), "the fault latches although healthy records follow");
    drop(ft);
    sensor.join().unwrap();
}

#[test]
fn frozen_ft_sequence_is_a_stale_sensor_fault() {
    // rdt_sequence advances (the box is alive) but ft_sequence is stuck (the sensor is not).
    let d: Vec<Vec<u8>> = (0..150).map(|k| rec(k, 7, 0)).collect();
    let (addr, sensor) = scripted_sensor(d, Duration::from_millis(2));
    // fresh_samples 0: the read does not wait for a new record, so a sender thread descheduled
    // on a loaded machine cannot turn the stale fault into a dropout (NoData) instead.
    let s = NetFtSettings { stale_after: Duration::from_millis(60), fresh_samples: 0, ..settings(addr) };
    let mut ft = NetFtSensor::connect(s).unwrap();
    std::thread::sleep(Duration::from_millis(100));
    let e = ft.read_wrench().unwrap_err();
    assert!(matches!(e, CellError::SensorStale { ref what, .. } if what.contains("ft_sequence")), "{e}");
    drop(ft);
    sensor.join().unwrap();
}

#[test]
fn dropout_times_out_and_latches() {
    let d: Vec<Vec<u8>> = (0..5).map(|k| rec(k, k, 0)).collect();
    let (addr, sensor) = scripted_sensor(d, Duration::from_millis(1));
    let s = NetFtSettings { stale_after: Duration::from_millis(80), fresh_samples: 1, ..settings(addr) };
    let mut ft = NetFtSensor::connect(s).unwrap();
    wait_for(|| ft.stats().records == 5);
    let e = ft.read_wrench().unwrap_err();
    assert!(matches!(e, CellError::SensorStale { .. }), "{e}");
    assert!(matches!(ft.fault(), Some(NetFtError::NoData { .. })));
    drop(ft);
    sensor.join().unwrap();
}

#[test]
fn no_sensor_at_all_fails_to_connect() {
    // A bound socket that never answers.
    let silent = UdpSocket::bind("127.0.0.1:0").unwrap();
    let s = NetFtSettings { start_timeout: Duration::from_millis(100), ..settings(silent.local_addr().unwrap()) };
    assert!(matches!(NetFtSensor::connect(s), Err(NetFtError::NoData { .. })));
}

#[test]
fn bias_sends_the_bias_command_and_waits_for_new_samples() {
    let d: Vec<Vec<u8>> = (0..100).map(|k| rec(k, k, 0)).collect();
    let (addr, sensor) = scripted_sensor(d, Duration::from_millis(2));
    let mut ft = NetFtSensor::connect(NetFtSettings { fresh_samples: 1, ..settings(addr) }).unwrap();
    let before = ft.stats().records;
    ft.bias().unwrap();
    assert!(ft.stats().records >= before + 2);
    drop(ft);
    let seen = sensor.join().unwrap();
    assert!(seen.iter().any(|r| r.command == Command::SetBias), "{seen:?}");
}

#[test]
fn rejects_zero_stale_time() {
    let s = NetFtSettings { stale_after: Duration::ZERO, ..settings("127.0.0.1:9".parse().unwrap()) };
    assert!(matches!(NetFtSensor::connect(s), Err(NetFtError::Config { name: "stale_after", .. })));
}

#[test]
fn a_reading_at_the_range_is_saturated_not_a_value() {
    // 70 N on fz with a 66.7 N range.
    let d: Vec<Vec<u8>> = (0..100).map(|k| rec(k, k, 70_000_000)).collect();
    let (addr, sensor) = scripted_sensor(d, Duration::from_millis(2));
    let s = NetFtSettings { range: Some([66.7, 66.7, 66.7, 5.65, 5.65, 5.65]), ..settings(addr) };
    let mut ft = NetFtSensor::connect(s).unwrap();
    let e = ft.read_wrench().unwrap_err();
    assert!(matches!(e, CellError::Saturated { component: "fz", range, .. } if range == 66.7), "{e}");
    drop(ft);
    sensor.join().unwrap();
}

#[test]
fn rejects_non_positive_range() {
    let s = NetFtSettings { range: Some([1.0, 1.0, 0.0, 1.0, 1.0, 1.0]), ..settings("127.0.0.1:9".parse().unwrap()) };
    assert!(matches!(NetFtSensor::connect(s), Err(NetFtError::Config { name: "range", .. })));
}

#[test]
fn rejects_a_fixed_calibration_with_zero_counts() {
    let cal = Calibration { counts_per_torque: 0, ..Calibration::SI_DEFAULT };
    let s = NetFtSettings {
        calibration: CalibrationSource::Fixed(cal),
        start_timeout: Duration::from_millis(50),
        ..settings("127.0.0.1:9".parse().unwrap())
    };
    assert!(matches!(NetFtSensor::connect(s), Err(NetFtError::Calibration(_))));
}
