//! Connection layer and typed commands: the RDT client and [`NetFtSensor`].
//!
//! A receiver thread reads every datagram as it arrives (so the kernel buffer never overflows and
//! a sequence gap always means the network lost something), judges each record's sequence
//! numbers, and publishes the newest valid sample. [`NetFtSensor::read_wrench`] waits for
//! samples that reached this host after the call (configurable), so a reading taken right after
//! a motion reflects the motion, not the pose before it.
//!
//! "After the call" is judged by the socket, not by when the receiver thread got round to a
//! datagram: a receiver that was descheduled finds several datagrams queued, and counting them
//! as they are picked up would let a sample taken before the motion pass as fresh. So after each
//! datagram the receiver asks the socket, without blocking, whether another is queued; when
//! none is, it records a *drain* (every datagram that had reached the host is processed). A read
//! counts only samples accepted after the first drain that follows its call. Faults latch: after a status fault, a stale
//! sensor or a dropout, every later reading fails, and the controller stops.

use crate::calibration::Calibration;
use crate::error::NetFtError;
use crate::frame::{
    CALIB_REPLY_LEN, CalibReply, Command, MAX_RECORDS_PER_DATAGRAM, RECORD_LEN, Request, encode_calib_request, records,
};
use crate::sequence::{SequenceTracker, Verdict};
use blindfold_core::{CellError, ForceSensor, Wrench};
use std::io::{Read, Write};
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr, TcpStream, UdpSocket};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The standard RDT port of a Net F/T.
pub const RDT_PORT: u16 = 49152;
/// The standard calibration (TCP) port of a Net F/T.
pub const CALIB_PORT: u16 = 49151;

/// Where the calibration comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CalibrationSource {
    /// READCALINFO over TCP at this address (port 49151 on a Net F/T).
    Query(SocketAddr),
    /// Given by configuration (e.g. read from the sensor's web page).
    Fixed(Calibration),
}

/// Streaming mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StreamMode {
    /// One record per datagram.
    Realtime,
    /// Several records per datagram (fewer packets at high rates).
    Buffered,
}

/// Settings of the Net F/T client.
#[derive(Debug, Clone, PartialEq)]
pub struct NetFtSettings {
    /// The sensor's RDT address (port 49152 on a Net F/T).
    pub sensor: SocketAddr,
    /// Local address to bind; `None` picks loopback for a loopback sensor and the unspecified
    /// address otherwise, port chosen by the OS.
    pub bind: Option<SocketAddr>,
    /// Calibration source.
    pub calibration: CalibrationSource,
    /// Streaming mode.
    pub mode: StreamMode,
    /// The sensor is stale (fault) when its ft_sequence has not advanced for this long, and has
    /// dropped out (timeout) when nothing arrived for this long.
    pub stale_after: Duration,
    /// Samples that must reach this host after a `read_wrench` call before it returns (0 = the
    /// latest sample as it is). The default 2 costs about two sample periods (2 ms at 1 kHz):
    /// the first may have been taken by the sensor before the call and still been on its way
    /// (sent, not yet received); the second was taken after it.
    pub fresh_samples: u32,
    /// Time allowed for the calibration query and for the first sample.
    pub start_timeout: Duration,
    /// Measuring range of each component `[fx, fy, fz, tx, ty, tz]` (N, N m), if known: a reading
    /// at or beyond it is reported as [`CellError::Saturated`], as the `ForceSensor` contract
    /// asks, rather than as a value. (An ATI Gamma US-15-50: 66.7 N and 5.65 N m.)
    pub range: Option<[f64; 6]>,
}

impl NetFtSettings {
    /// Defaults for a sensor at `sensor`, calibration queried from the same host on port 49151.
    pub fn new(sensor: SocketAddr) -> Self {
        NetFtSettings {
            sensor,
            bind: None,
            calibration: CalibrationSource::Query(SocketAddr::new(sensor.ip(), CALIB_PORT)),
            mode: StreamMode::Realtime,
            stale_after: Duration::from_millis(100),
            fresh_samples: 2,
            start_timeout: Duration::from_secs(2),
            range: None,
        }
    }

    fn check(&self) -> Result<(), NetFtError> {
        if self.stale_after.is_zero() {
            return Err(NetFtError::Config { name: "stale_after", reason: "must be > 0" });
        }
        if self.start_timeout.is_zero() {
            return Err(NetFtError::Config { name: "start_timeout", reason: "must be > 0" });
        }
        if self.range.is_some_and(|r| r.iter().any(|v| !(v.is_finite() && *v > 0.0))) {
            return Err(NetFtError::Config { name: "range", reason: "every component must be finite and > 0" });
        }
        if self.fresh_samples > 1000 {
            return Err(NetFtError::Config { name: "fresh_samples", reason: "must be <= 1000" });
        }
        // `Calibration`'s fields are public: a fixed one may have been built without
        // `Calibration::new`, and zero counts per unit would turn every reading into inf or NaN.
        if let CalibrationSource::Fixed(c) = self.calibration {
            Calibration::new(c.force_unit.code(), c.torque_unit.code(), c.counts_per_force, c.counts_per_torque)?;
        }
        Ok(())
    }
}

/// Reads the calibration with READCALINFO over TCP.
///
/// # Errors
/// Socket errors, a malformed reply, or an invalid calibration.
pub fn query_calibration(addr: SocketAddr, timeout: Duration) -> Result<Calibration, NetFtError> {
    let mut s = TcpStream::connect_timeout(&addr, timeout)?;
    s.set_read_timeout(Some(timeout))?;
    s.set_write_timeout(Some(timeout))?;
    s.write_all(&encode_calib_request())?;
    let mut b = [0u8; CALIB_REPLY_LEN];
    s.read_exact(&mut b)?;
    Ok(Calibration::from_reply(&CalibReply::decode(&b)?)?)
}

/// One sample as received.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sample {
    /// The record.
    pub record: crate::frame::Record,
    /// When it was received.
    pub at: Instant,
}

/// Counters of the client.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct NetFtStats {
    /// Datagrams received.
    pub datagrams: u64,
    /// Records accepted (newer than every earlier one).
    pub records: u64,
    /// Datagrams rejected by the frame layer (wrong length).
    pub malformed: u64,
    /// Records lost (gaps in rdt_sequence).
    pub lost: u64,
    /// Records that arrived after a newer one (dropped).
    pub reordered: u64,
    /// Records seen twice (dropped).
    pub duplicates: u64,
    /// Records with a non-zero status word.
    pub status_faults: u64,
}

#[derive(Debug)]
struct State {
    latest: Option<Sample>,
    accepted: u64,
    /// Drains so far: times the receiver found the socket's queue empty (module docs).
    drains: u64,
    /// `accepted` at the latest drain.
    accepted_at_drain: u64,
    ft_advanced_at: Option<Instant>,
    fault: Option<NetFtError>,
    stats: NetFtStats,
    rdt: SequenceTracker,
    stop: bool,
}

#[derive(Debug)]
struct Shared {
    state: Mutex<State>,
    cv: Condvar,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }
}

fn ms(d: Duration) -> u64 {
    u64::try_from(d.as_millis()).unwrap_or(u64::MAX)
}

/// Copies a latched fault for reporting (the original stays latched).
fn replay(e: &NetFtError) -> NetFtError {
    match e {
        NetFtError::Status { status, rdt_sequence } => {
            NetFtError::Status { status: *status, rdt_sequence: *rdt_sequence }
        }
        NetFtError::Stale { ft_sequence, stale_ms } => {
            NetFtError::Stale { ft_sequence: *ft_sequence, stale_ms: *stale_ms }
        }
        NetFtError::NoData { waited_ms } => NetFtError::NoData { waited_ms: *waited_ms },
        NetFtError::Frame(f) => NetFtError::Frame(*f),
        NetFtError::Io(io) => NetFtError::Io(std::io::Error::new(io.kind(), io.to_string())),
        _ => NetFtError::Shutdown,
    }
}

/// An ATI Net F/T streaming over RDT, implementing core's [`ForceSensor`].
///
/// ```no_run
/// use blindfold_core::ForceSensor;
/// use blindfold_netft::{NetFtSensor, NetFtSettings};
/// # fn main() -> Result<(), Box<dyn std::error::Error>> {
/// let mut sensor = NetFtSensor::connect(NetFtSettings::new("192.168.1.1:49152".parse()?))?;
/// sensor.bias()?;
/// let w = sensor.read_wrench()?; // N and N m
/// # let _ = w; Ok(()) }
/// ```
#[derive(Debug)]
pub struct NetFtSensor {
    socket: UdpSocket,
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
    cal: Calibration,
    settings: NetFtSettings,
}

impl NetFtSensor {
    /// Reads the calibration, starts streaming and waits for the first sample.
    ///
    /// # Errors
    /// Settings, socket, calibration errors; [`NetFtError::NoData`] if nothing arrives within
    /// `start_timeout`.
    pub fn connect(settings: NetFtSettings) -> Result<NetFtSensor, NetFtError> {
        settings.check()?;
        let cal = match settings.calibration {
            CalibrationSource::Fixed(c) => c,
            CalibrationSource::Query(a) => query_calibration(a, settings.start_timeout)?,
        };
        let bind = settings.bind.unwrap_or_else(|| {
            let ip = match (settings.sensor.ip().is_loopback(), settings.sensor.ip()) {
                (true, ip) => ip,
                (false, IpAddr::V4(_)) => IpAddr::V4(Ipv4Addr::UNSPECIFIED),
                (false, IpAddr::V6(_)) => IpAddr::V6(Ipv6Addr::UNSPECIFIED),
            };
            SocketAddr::new(ip, 0)
        });
        let socket = UdpSocket::bind(bind)?;
        // connect(): the kernel then delivers only the sensor's datagrams to us.
        socket.connect(settings.sensor)?;
        let tick = (settings.stale_after / 4).clamp(Duration::from_millis(1), Duration::from_millis(20));
        socket.set_read_timeout(Some(tick))?;
        let shared = Arc::new(Shared {
            state: Mutex::new(State {
                latest: None,
                accepted: 0,
                drains: 0,
                accepted_at_drain: 0,
                ft_advanced_at: None,
                fault: None,
                stats: NetFtStats::default(),
                rdt: SequenceTracker::default(),
                stop: false,
            }),
            cv: Condvar::new(),
        });
        let rx = socket.try_clone()?;
        let sh = Arc::clone(&shared);
        let thread = std::thread::Builder::new().name("netft-rx".into()).spawn(move || receive(rx, sh))?;
        let s = NetFtSensor { socket, shared, thread: Some(thread), cal, settings };
        let command = match s.settings.mode {
            StreamMode::Realtime => Command::StartRealtime,
            StreamMode::Buffered => Command::StartBuffered,
        };
        s.send(command)?;
        drop(s.wait_samples(1, s.settings.start_timeout)?);
        Ok(s)
    }

    fn send(&self, command: Command) -> Result<(), NetFtError> {
        let bytes = Request { command, sample_count: 0 }.encode();
        // The receiver's handle shares this socket's flags and turns it non-blocking while it
        // drains, so a full send buffer can answer WouldBlock here: wait for room as a blocking
        // send would, within the stale time.
        let t0 = Instant::now();
        loop {
            match self.socket.send(&bytes) {
                Ok(_) => return Ok(()),
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock && t0.elapsed() < self.settings.stale_after => {
                    std::thread::sleep(Duration::from_micros(100));
                }
                Err(e) => return Err(e.into()),
            }
        }
    }

    /// Waits until `n` samples that reached this host after the call have been accepted: those
    /// accepted after the first drain that follows the call (module docs).
    fn wait_samples(&self, n: u64, timeout: Duration) -> Result<MutexGuard<'_, State>, NetFtError> {
        let t0 = Instant::now();
        let mut st = self.shared.lock();
        let drains_at_call = st.drains;
        let mut target = None;
        loop {
            if let Some(f) = &st.fault {
                return Err(replay(f));
            }
            // A drain recorded after this call saw the socket empty after the call: every
            // datagram counted up to it reached the host before then, or at the latest then.
            if target.is_none() && st.drains > drains_at_call {
                target = Some(st.accepted_at_drain + n);
            }
            if target.is_some_and(|t| st.accepted >= t) {
                return Ok(st);
            }
            let left = timeout.saturating_sub(t0.elapsed());
            if left.is_zero() {
                let e = NetFtError::NoData { waited_ms: ms(t0.elapsed()) };
                st.fault = Some(replay(&e));
                return Err(e);
            }
            st = self.shared.cv.wait_timeout(st, left).unwrap_or_else(|p| p.into_inner()).0;
        }
    }

    /// The calibration in use.
    pub fn calibration(&self) -> Calibration {
        self.cal
    }

    /// A snapshot of the counters.
    pub fn stats(&self) -> NetFtStats {
        self.shared.lock().stats
    }

    /// The newest accepted sample, if any.
    pub fn latest(&self) -> Option<Sample> {
        self.shared.lock().latest
    }

    /// Sets the sensor's software bias to the current load and waits until biased samples arrive.
    ///
    /// # Errors
    /// Socket errors, or the latched fault.
    pub fn bias(&mut self) -> Result<(), NetFtError> {
        self.send(Command::SetBias)?;
        // Samples already in flight were taken before the bias: skip one more than usual.
        let n = u64::from(self.settings.fresh_samples) + 1;
        self.wait_samples(n, self.settings.stale_after).map(drop)
    }

    /// Reads the newest valid sample (N, N m), after waiting for `fresh_samples` new ones.
    ///
    /// # Errors
    /// [`NetFtError::NoData`] (dropout), [`NetFtError::Stale`], [`NetFtError::Status`]; all latch.
    pub fn read(&mut self) -> Result<Wrench, NetFtError> {
        let st = self.wait_samples(u64::from(self.settings.fresh_samples), self.settings.stale_after)?;
        let mut st = st;
        let Some(sample) = st.latest else {
            return Err(NetFtError::NoData { waited_ms: 0 });
        };
        if let Some(t) = st.ft_advanced_at {
            let still = t.elapsed();
            if still >= self.settings.stale_after {
                let e = NetFtError::Stale { ft_sequence: sample.record.ft_sequence, stale_ms: ms(still) };
                st.fault = Some(replay(&e));
                return Err(e);
            }
        }
        Ok(self.cal.to_wrench(&sample.record.counts))
    }

    /// The latched fault, if any (as a copy).
    pub fn fault(&self) -> Option<NetFtError> {
        self.shared.lock().fault.as_ref().map(replay)
    }

    /// Stops streaming and the receiver thread. Idempotent; also done on drop.
    pub fn shutdown(&mut self) {
        let _ = self.send(Command::Stop);
        self.shared.lock().stop = true;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for NetFtSensor {
    fn drop(&mut self) {
        self.shutdown();
    }
}

impl ForceSensor for NetFtSensor {
    fn read_wrench(&mut self) -> Result<Wrench, CellError> {
        let w = self.read()?;
        match self.settings.range {
            Some(range) => blindfold_core::sensor::check_ranges(&w, &range)?,
            None => {
                if let Some((component, value)) = w.first_non_finite() {
                    return Err(CellError::InvalidReading { component, value });
                }
            }
        }
        Ok(w)
    }
}

/// The receiver loop: no allocation per datagram.
///
/// It alternates two modes on the socket. Blocking (with the read timeout) while it waits for a
/// datagram; then non-blocking, under the state lock, to take whatever else is queued, until
/// the socket reports nothing queued: a drain, recorded in the same lock hold, so no reader can
/// start between the empty queue and its record (module docs).
fn receive(socket: UdpSocket, shared: Arc<Shared>) {
    // One record more than the limit, so an oversized datagram is seen as such.
    let mut buf = [0u8; RECORD_LEN * (MAX_RECORDS_PER_DATAGRAM + 1)];
    let fail = |e: std::io::Error| {
        let mut st = shared.lock();
        st.fault.get_or_insert(NetFtError::Io(e));
        shared.cv.notify_all();
    };
    loop {
        if shared.lock().stop {
            return;
        }
        // Blocking: wait for the next datagram.
        let n = match socket.recv(&mut buf) {
            Ok(n) => n,
            // Nothing for a whole tick: the queue is empty, which is a drain too.
            Err(e) if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) => {
                let mut st = shared.lock();
                drained(&mut st);
                drop(st);
                shared.cv.notify_all();
                continue;
            }
            // ICMP port unreachable from a sensor that is not there yet: keep listening.
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => {
                std::thread::sleep(Duration::from_millis(5));
                continue;
            }
            Err(e) => return fail(e),
        };
        let mut st = shared.lock();
        datagram(&mut st, &buf[..n]);
        // Non-blocking: take the rest of the queue, then record the drain.
        if let Err(e) = socket.set_nonblocking(true) {
            drop(st);
            return fail(e);
        }
        loop {
            match socket.recv(&mut buf) {
                Ok(n) => datagram(&mut st, &buf[..n]),
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                    drained(&mut st);
                    break;
                }
                Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => break,
                Err(e) => {
                    drop(st);
                    return fail(e);
                }
            }
        }
        drop(st);
        shared.cv.notify_all();
        if let Err(e) = socket.set_nonblocking(false) {
            return fail(e);
        }
    }
}

fn drained(st: &mut State) {
    st.drains += 1;
    st.accepted_at_drain = st.accepted;
}

fn datagram(st: &mut State, bytes: &[u8]) {
    let at = Instant::now();
    st.stats.datagrams += 1;
    match records(bytes) {
        Err(_) => st.stats.malformed += 1,
        Ok(recs) => {
            for record in recs {
                accept(st, record, at);
            }
        }
    }
}

fn accept(st: &mut State, record: crate::frame::Record, at: Instant) {
    match st.rdt.observe(record.rdt_sequence) {
        Verdict::Duplicate => {
            st.stats.duplicates += 1;
            return;
        }
        Verdict::Reordered => {
            st.stats.reordered += 1;
            return;
        }
        Verdict::Newer { lost } => st.stats.lost += u64::from(lost),
        Verdict::First => {}
    }
    if record.status != 0 {
        st.stats.status_faults += 1;
        st.fault.get_or_insert(NetFtError::Status { status: record.status, rdt_sequence: record.rdt_sequence });
    }
    let advanced = match st.latest {
        None => true,
        Some(prev) => (record.ft_sequence.wrapping_sub(prev.record.ft_sequence) as i32) > 0,
    };
    if advanced || st.ft_advanced_at.is_none() {
        st.ft_advanced_at = Some(at);
    }
    st.latest = Some(Sample { record, at });
    st.accepted += 1;
    st.stats.records += 1;
}
