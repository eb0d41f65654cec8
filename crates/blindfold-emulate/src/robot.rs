//! A KUKA-like RSI controller: clocks a datagram every cycle to the PC, waits for the reply
//! within the cycle, applies the correction to the cell's robot, counts late replies and stops
//! like RSI does (too many late replies, a correction beyond the limits, or a fault).

use blindfold_core::{PoseIncrement, Workcell};
use blindfold_rsi::rotation::rotation_vector_from_abc;
use blindfold_rsi::{Cartesian, LatencyHistogram, RobotFrame, RobotFrameWriter, SensorReply};
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Shortest socket read timeout used while waiting for a reply. A reply that arrives wakes the
/// wait at once, whatever the timeout; only a *missing* reply is noticed this late at worst.
/// (Sub-millisecond read timeouts are unreliable: some kernels round them to their tick, some
/// sandboxes treat them as "no timeout". Polling instead costs CPU the PC's streamer needs.)
const MIN_WAIT: Duration = Duration::from_millis(1);

/// Most cycles whose round trips `record_round_trips` keeps (preallocated: 160 MB, 11 hours of
/// 4 ms cycles). More would be a failed allocation, not an error.
pub const MAX_RECORDED_ROUND_TRIPS: u64 = 10_000_000;

/// Settings of the robot emulator.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotEmulatorSettings {
    /// Where the PC listens (the `IP_NUMBER`/`PORT` of a real RSI configuration).
    pub target: SocketAddr,
    /// The emulator's own address.
    pub bind: SocketAddr,
    /// The SENTYPE the PC must answer with.
    pub sentype: String,
    /// The cycle: 4 ms like IPO_FAST.
    pub cycle: Duration,
    /// Late replies after which the robot stops (RSI's default: 100).
    pub max_late: u64,
    /// Largest accepted correction per cycle, mm (the RSI object's limits); beyond it the robot
    /// stops.
    pub max_mm_per_cycle: f64,
    /// Largest accepted correction per cycle, degrees.
    pub max_deg_per_cycle: f64,
    /// Stop after this many cycles.
    pub cycles: Option<u64>,
    /// Stop after this long.
    pub duration: Option<Duration>,
    /// The pose reported in `RIst` at the start, mm and degrees.
    pub start_pose: Cartesian,
    /// Keep every round-trip time (for the latency benchmark; preallocated for `cycles`).
    pub record_round_trips: bool,
    /// Count missing replies before the PC has answered once. A real robot does (the PC must be
    /// listening before the robot program starts RSI); `false` lets the emulator be started first.
    pub count_late_before_first_reply: bool,
    /// In a cycle whose reply is late, reuse the last correction received (the protocol notes'
    /// reading of RSI, and why the PC must send zeros when idle); `false` holds still.
    pub repeat_last_on_late: bool,
    /// Fault injection for tests: treat the reply of every n-th cycle as late (as if it had
    /// missed its deadline), whatever the PC did.
    pub late_every: Option<u64>,
}

impl RobotEmulatorSettings {
    /// Defaults that stream to `target`.
    pub fn new(target: SocketAddr) -> Self {
        RobotEmulatorSettings {
            target,
            bind: SocketAddr::from(([127, 0, 0, 1], 0)),
            sentype: "ImFree".into(),
            cycle: Duration::from_millis(4),
            max_late: 100,
            max_mm_per_cycle: 1.0,
            max_deg_per_cycle: 1.0,
            cycles: None,
            duration: None,
            start_pose: Cartesian { x_mm: 500.0, y_mm: 0.0, z_mm: 300.0, a_deg: 0.0, b_deg: 0.0, c_deg: 180.0 },
            record_round_trips: false,
            count_late_before_first_reply: true,
            repeat_last_on_late: true,
            late_every: None,
        }
    }
}

/// Why the robot emulator stopped.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum StopReason {
    /// Still running.
    Running,
    /// The configured number of cycles was reached.
    CyclesDone,
    /// The configured duration elapsed.
    DurationElapsed,
    /// Stopped by its owner.
    Requested,
    /// Too many late replies.
    TooManyLate {
        /// Late replies counted.
        late: u64,
    },
    /// A correction beyond the limits.
    CorrectionLimit {
        /// The component (`X` ... `C`).
        component: &'static str,
        /// Its value, mm or degrees.
        value: f64,
        /// The limit.
        limit: f64,
    },
    /// The cell refused the motion.
    CellFault(String),
    /// A socket error.
    Socket(String),
}

/// In words, for the end-of-session message (`too many late replies (100)`, not
/// `TooManyLate { late: 100 }`).
impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StopReason::Running => f.write_str("still running"),
            StopReason::CyclesDone => f.write_str("the requested number of cycles is done"),
            StopReason::DurationElapsed => f.write_str("the requested duration elapsed"),
            StopReason::Requested => f.write_str("stopped on request"),
            StopReason::TooManyLate { late } => write!(f, "too many late replies ({late})"),
            StopReason::CorrectionLimit { component, value, limit } => {
                write!(f, "correction {component} = {value} beyond the limit {limit} per cycle (mm or degrees)")
            }
            StopReason::CellFault(m) => write!(f, "cell fault: {m}"),
            StopReason::Socket(m) => write!(f, "socket error: {m}"),
        }
    }
}

/// What the robot emulator observed.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotEmulatorReport {
    /// Cycles clocked (datagrams sent).
    pub cycles: u64,
    /// Replies missing at the end of their cycle.
    pub late: u64,
    /// Replies that arrived after their cycle (wrong IPOC), ignored.
    pub stale_replies: u64,
    /// Replies that failed to parse or had the wrong SENTYPE, ignored.
    pub bad_replies: u64,
    /// Cycles with a non-zero correction applied.
    pub moving_cycles: u64,
    /// Cycles the emulator itself started late by more than one cycle (a loaded machine).
    pub overruns: u64,
    /// Round-trip time from sending a datagram to receiving its reply.
    pub round_trip: LatencyHistogram,
    /// Every round trip, in order, when `record_round_trips` was set.
    pub round_trips: Vec<Duration>,
    /// Sum of the applied corrections, mm and degrees.
    pub applied: Cartesian,
    /// Why it stopped.
    pub stop: StopReason,
}

/// A running robot emulator.
#[derive(Debug)]
pub struct RobotEmulator {
    stop: Arc<AtomicBool>,
    report: Arc<Mutex<RobotEmulatorReport>>,
    handle: Option<JoinHandle<()>>,
    local: SocketAddr,
}

fn si_increment(c: &Cartesian) -> PoseIncrement {
    let [rx, ry, rz] = rotation_vector_from_abc([c.a_deg, c.b_deg, c.c_deg]);
    PoseIncrement {
        dx_m: c.x_mm * 1e-3,
        dy_m: c.y_mm * 1e-3,
        dz_m: c.z_mm * 1e-3,
        drx_rad: rx,
        dry_rad: ry,
        drz_rad: rz,
    }
}

impl RobotEmulator {
    /// Starts clocking datagrams to `settings.target`, moving `cell`.
    ///
    /// # Errors
    /// Socket errors; `InvalidInput` for an address that is not loopback, a zero cycle, a correction limit that is not finite
    /// and > 0 (a NaN limit would never stop the robot), or more than
    /// [`MAX_RECORDED_ROUND_TRIPS`] cycles to record.
    pub fn start<W: Workcell + Send + 'static>(
        settings: RobotEmulatorSettings,
        cell: Arc<Mutex<W>>,
    ) -> std::io::Result<RobotEmulator> {
        let invalid = |m: &str| std::io::Error::new(std::io::ErrorKind::InvalidInput, m.to_string());
        crate::check_loopback("the RSI target", settings.target)?;
        crate::check_loopback("the robot emulator's bind address", settings.bind)?;
        if settings.cycle.is_zero() {
            return Err(invalid("cycle must be > 0"));
        }
        for (name, v) in
            [("max_mm_per_cycle", settings.max_mm_per_cycle), ("max_deg_per_cycle", settings.max_deg_per_cycle)]
        {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(&format!("{name} = {v}: must be finite and > 0")));
            }
        }
        let socket = UdpSocket::bind(settings.bind)?;
        let local = socket.local_addr()?;
        let stop = Arc::new(AtomicBool::new(false));
        let cap = match (settings.record_round_trips, settings.cycles) {
            (false, _) | (true, None) => 0,
            (true, Some(n)) if n <= MAX_RECORDED_ROUND_TRIPS => usize::try_from(n).unwrap_or(0),
            (true, Some(n)) => {
                return Err(invalid(&format!(
                    "{n} cycles: at most {MAX_RECORDED_ROUND_TRIPS} round trips can be recorded"
                )));
            }
        };
        let report = Arc::new(Mutex::new(RobotEmulatorReport {
            cycles: 0,
            late: 0,
            stale_replies: 0,
            bad_replies: 0,
            moving_cycles: 0,
            overruns: 0,
            round_trip: LatencyHistogram::default(),
            round_trips: Vec::with_capacity(cap),
            applied: Cartesian::ZERO,
            stop: StopReason::Running,
        }));
        let (st, rp) = (Arc::clone(&stop), Arc::clone(&report));
        let handle = std::thread::Builder::new()
            .name("emu-robot".into())
            .spawn(move || clock(socket, settings, cell, st, rp))?;
        Ok(RobotEmulator { stop, report, handle: Some(handle), local })
    }

    /// The emulator's own address (the source of its datagrams).
    pub fn local_addr(&self) -> SocketAddr {
        self.local
    }

    /// A snapshot of the report so far.
    pub fn report(&self) -> RobotEmulatorReport {
        self.report.lock().unwrap_or_else(|p| p.into_inner()).clone()
    }

    /// Whether it has stopped by itself.
    pub fn is_finished(&self) -> bool {
        self.handle.as_ref().is_none_or(|h| h.is_finished())
    }

    /// Waits until it stops by itself, then returns the report.
    pub fn wait(mut self) -> RobotEmulatorReport {
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
        self.report()
    }

    /// Stops it and returns the report.
    pub fn stop(self) -> RobotEmulatorReport {
        self.stop.store(true, Ordering::Relaxed);
        self.wait()
    }
}

impl Drop for RobotEmulator {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

fn limit_violation(c: &Cartesian, mm: f64, deg: f64) -> Option<StopReason> {
    const NAMES: [&str; 6] = ["X", "Y", "Z", "A", "B", "C"];
    let v = c.to_array();
    (0..6).find_map(|i| {
        let limit = if i < 3 { mm } else { deg };
        // A hair of tolerance for the 4-decimal formatting.
        (v[i].abs() > limit + 1e-9).then_some(StopReason::CorrectionLimit { component: NAMES[i], value: v[i], limit })
    })
}

fn clock<W: Workcell + Send>(
    socket: UdpSocket,
    s: RobotEmulatorSettings,
    cell: Arc<Mutex<W>>,
    stop: Arc<AtomicBool>,
    report: Arc<Mutex<RobotEmulatorReport>>,
) {
    let mut writer = RobotFrameWriter::new();
    let mut buf = [0u8; 2048];
    let t_start = Instant::now();
    let mut next = t_start;
    let mut pose = s.start_pose;
    // KUKA's IPOC is a millisecond timestamp; any increasing number will do.
    let mut ipoc: u64 = 1_000_000;
    let step_ms = u64::try_from(s.cycle.as_millis()).unwrap_or(1).max(1);
    let mut late = 0u64;
    let mut answered = false;
    let mut last_received = Cartesian::ZERO;
    let mut k: u64 = 0;
    let reason = 'run: loop {
        if stop.load(Ordering::Relaxed) {
            break StopReason::Requested;
        }
        let cycles_done = report.lock().map(|r| r.cycles).unwrap_or(0);
        if s.cycles.is_some_and(|n| cycles_done >= n) {
            break StopReason::CyclesDone;
        }
        if s.duration.is_some_and(|d| t_start.elapsed() >= d) {
            break StopReason::DurationElapsed;
        }
        let now = Instant::now();
        if next > now {
            std::thread::sleep(next - now);
        } else if now - next > s.cycle {
            // We fell more than a cycle behind (a loaded machine): resynchronise, count it.
            if let Ok(mut r) = report.lock() {
                r.overruns += 1;
            }
            next = now;
        }
        ipoc += step_ms;
        let frame =
            RobotFrame { ipoc, actual: Some(pose), setpoint: Some(pose), delay: Some(late), ..RobotFrame::default() };
        let bytes = match writer.write(&frame) {
            Ok(b) => b,
            Err(e) => break StopReason::Socket(e.to_string()),
        };
        let t_send = Instant::now();
        // The reply is due within one cycle of the datagram. Measured from the actual send, so
        // the emulator's own scheduling delays (a loaded machine) are not charged to the PC.
        let deadline = t_send + s.cycle;
        if let Err(e) = socket.send_to(bytes, s.target) {
            // The PC not listening yet (ICMP unreachable) is a missing reply, not the end.
            if e.kind() != std::io::ErrorKind::ConnectionRefused {
                break StopReason::Socket(e.to_string());
            }
        }
        let mut reply = None;
        let (mut stale, mut bad) = (0u64, 0u64);
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break;
            }
            if socket.set_read_timeout(Some(left.max(MIN_WAIT))).is_err() {
                break;
            }
            match socket.recv_from(&mut buf) {
                // Past the deadline it is late, even if it is this cycle's reply.
                Ok(_) if Instant::now() > deadline => {
                    stale += 1;
                    break;
                }
                Ok((n, from)) if from == s.target => match SensorReply::parse(&buf[..n], &s.sentype) {
                    Ok(r) if r.ipoc == ipoc => {
                        reply = Some((r, t_send.elapsed()));
                        break;
                    }
                    Ok(_) => stale += 1,
                    Err(_) => bad += 1,
                },
                Ok(_) => bad += 1,
                Err(e) if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) => break,
                // An ICMP "port unreachable" from the PC not listening (yet): as good as no reply.
                Err(_) => std::thread::sleep(left.min(MIN_WAIT)),
            }
        }
        k += 1;
        if s.late_every.is_some_and(|n| n > 0 && k.is_multiple_of(n)) && reply.is_some() {
            reply = None;
            stale += 1;
        }
        let mut applied = None;
        let correction = match reply {
            None => {
                if answered || s.count_late_before_first_reply {
                    late += 1;
                }
                if s.repeat_last_on_late { last_received } else { Cartesian::ZERO }
            }
            Some((r, _)) => {
                answered = true;
                if let Some(v) = limit_violation(&r.correction, s.max_mm_per_cycle, s.max_deg_per_cycle) {
                    record(&report, reply, stale, bad, None, late);
                    break 'run v;
                }
                last_received = r.correction;
                r.correction
            }
        };
        if !correction.is_zero() {
            let inc = si_increment(&correction);
            let moved = cell.lock().unwrap_or_else(|p| p.into_inner()).move_relative(&inc);
            if let Err(e) = moved {
                record(&report, reply, stale, bad, None, late);
                break 'run StopReason::CellFault(e.to_string());
            }
            let (p, c) = (pose.to_array(), correction.to_array());
            pose = Cartesian::from_array(std::array::from_fn(|i| p[i] + c[i]));
            applied = Some(correction);
        }
        record(&report, reply, stale, bad, applied, late);
        if late >= s.max_late {
            break StopReason::TooManyLate { late };
        }
        next += s.cycle;
    };
    if let Ok(mut r) = report.lock() {
        r.late = late;
        r.stop = reason;
    }
}

fn record(
    report: &Mutex<RobotEmulatorReport>,
    reply: Option<(SensorReply, Duration)>,
    stale: u64,
    bad: u64,
    applied: Option<Cartesian>,
    late: u64,
) {
    let Ok(mut r) = report.lock() else { return };
    r.cycles += 1;
    r.late = late;
    r.stale_replies += stale;
    r.bad_replies += bad;
    if let Some((_, rtt)) = reply {
        r.round_trip.record(rtt);
        if r.round_trips.len() < r.round_trips.capacity() {
            r.round_trips.push(rtt);
        }
    }
    if let Some(c) = applied {
        r.moving_cycles += 1;
        let (a, c) = (r.applied.to_array(), c.to_array());
        r.applied = Cartesian::from_array(std::array::from_fn(|i| a[i] + c[i]));
    }
}

#[cfg(test)]
mod stop_reason_tests {
    use super::StopReason;

    #[test]
    fn stop_reasons_display_in_words_not_debug_form() {
        assert_eq!(StopReason::TooManyLate { late: 100 }.to_string(), "too many late replies (100)");
        assert_eq!(StopReason::CyclesDone.to_string(), "the requested number of cycles is done");
        let limit = StopReason::CorrectionLimit { component: "X", value: 1.5, limit: 1.0 };
        assert_eq!(limit.to_string(), "correction X = 1.5 beyond the limit 1 per cycle (mm or degrees)");
    }
}
