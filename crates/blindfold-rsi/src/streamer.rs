//! The slave: a thread that answers every robot cycle, independent of the controller.
//!
//! This is the paper's slave computer (section 2): the robot's streaming mode demands an answer
//! every cycle, so a dedicated thread keeps the loop alive while the host (the controller) thinks.
//! The host posts one motion at a time and waits. The streamer tracks a *target* (the sum of every
//! motion requested) and its account of what the robot executed; each cycle it sends the first
//! per-cycle part of the [`Plan`] for the difference, and reports completion on the first robot
//! datagram after the difference reached zero (the robot has executed the last part by then) and,
//! with `late_reply_repeats_last`, after the robot has received a zero correction on time: until
//! then a late reply would make it repeat the last part after the motion was reported done.
//! With nothing to do it sends an explicit zero correction, never a repeat of the last one.
//!
//! Late replies: a reply that misses its cycle is not executed; the robot instead reuses the last
//! correction it received (that is why idle cycles must send zeros) and its `Delay` count rises
//! by the next datagram. The streamer sees the rise, corrects its account (the part it sent was
//! not executed, the previous one was executed again, if `late_reply_repeats_last`) and the
//! target tracking makes good the difference in the following cycles, idle or not.
//!
//! The per-cycle path (receive, parse, pick the correction, format, send, record) takes the shared
//! lock twice, briefly, and never allocates.

use crate::config::RsiConfig;
use crate::connection::{Received, RsiConnection};
use crate::plan::{Plan, limits_units, units_to_cartesian};
use crate::stats::RsiStats;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// Why the streamer stopped serving motions. Latched: once set, every motion request fails.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Fault {
    /// No valid robot datagram for this long.
    RobotSilent {
        /// Silence, ms.
        silent_ms: u64,
    },
    /// A motion timed out on the controller's side.
    MoveTimedOut,
    /// A socket error ended the streamer.
    Socket(String),
    /// The streamer was shut down.
    Shutdown,
}

/// A motion being streamed.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Active {
    pub id: u64,
    /// Cycles the motion was planned for (for reporting).
    #[allow(dead_code)] // kept for debugging output (`{:?}`)
    pub cycles: u32,
    /// Cycles sent so far.
    pub sent: u32,
}

/// State shared by the streamer thread and the controller's handle.
#[derive(Debug)]
pub(crate) struct State {
    pub active: Option<Active>,
    pub done_id: u64,
    pub fault: Option<Fault>,
    pub connected: bool,
    pub stop: bool,
    pub stats: RsiStats,
    /// Where the robot should be, relative to where streaming started, wire units: every
    /// motion requested adds its total.
    pub target: [i64; 6],
    /// Where the robot is by our account: every correction it executed (a reply it received, or
    /// a repetition of the last one when a reply was late), wire units.
    pub accumulated: [i64; 6],
    /// The last frame from the robot.
    pub last_frame: Option<crate::frame::RobotFrame>,
}

#[derive(Debug)]
pub(crate) struct Shared {
    pub state: Mutex<State>,
    pub cv: Condvar,
}

impl Shared {
    pub fn new() -> Self {
        Shared {
            state: Mutex::new(State {
                active: None,
                done_id: 0,
                fault: None,
                connected: false,
                stop: false,
                stats: RsiStats::default(),
                target: [0; 6],
                accumulated: [0; 6],
                last_frame: None,
            }),
            cv: Condvar::new(),
        }
    }

    pub fn lock(&self) -> MutexGuard<'_, State> {
        // A panic while holding the lock cannot leave the plain-data state inconsistent.
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// Socket read timeout: the resolution of the watchdog and of the stop flag.
pub(crate) fn tick(cfg: &RsiConfig) -> Duration {
    (cfg.s.watchdog / 4).clamp(Duration::from_millis(1), Duration::from_millis(20))
}

/// The streamer loop. Returns when stopped or faulted; the fault is in the shared state.
pub(crate) fn run(mut conn: RsiConnection, cfg: RsiConfig, shared: Arc<Shared>) {
    let s = &cfg.s;
    let limits = limits_units(s.max_mm_per_cycle, s.max_deg_per_cycle);
    debug_assert!(Plan::new([0; 6], limits).is_zero());
    let mut last_valid: Option<Instant> = None;
    // The last correction sent, the last one the robot is known to have received (wire units),
    // and the robot's late count in the last datagram.
    let mut last_step = [0i64; 6];
    let mut robot_last = [0i64; 6];
    let mut last_delay: Option<u64> = None;
    let fault = loop {
        if shared.lock().stop {
            break Fault::Shutdown;
        }
        let rx = match conn.recv() {
            Ok(r) => r,
            Err(e) => break Fault::Socket(e.to_string()),
        };
        let (frame, from, t0) = match rx {
            Received::Frame(f, from, t0) => (f, from, t0),
            other => {
                let mut st = shared.lock();
                match other {
                    Received::Foreign(_) => st.stats.foreign_datagrams += 1,
                    Received::Malformed(_) => st.stats.malformed_datagrams += 1,
                    _ => {}
                }
                drop(st);
                if let Some(t) = last_valid {
                    let silent = cfg.clock.now().saturating_duration_since(t);
                    if silent >= s.watchdog {
                        let silent_ms = u64::try_from(silent.as_millis()).unwrap_or(u64::MAX);
                        break Fault::RobotSilent { silent_ms };
                    }
                }
                continue;
            }
        };
        last_valid = Some(t0);
        // Pick this cycle's correction.
        let korr = {
            let mut st = shared.lock();
            let was_connected = std::mem::replace(&mut st.connected, true);
            st.last_frame = Some(frame);
            if let Some(d) = frame.delay {
                st.stats.robot_late = d;
            }
            let lost = matches!((last_delay, frame.delay), (Some(before), Some(now)) if now > before);
            last_delay = frame.delay;
            if lost {
                // Our last reply was late: the robot executed `robot_last` (again) instead.
                let executed = if s.late_reply_repeats_last { robot_last } else { [0; 6] };
                if executed != last_step {
                    for i in 0..6 {
                        st.accumulated[i] += executed[i] - last_step[i];
                    }
                    st.stats.resent_corrections += 1;
                }
            } else {
                robot_last = last_step;
            }
            let remaining: [i64; 6] = std::array::from_fn(|i| st.target[i] - st.accumulated[i]);
            let step = if remaining == [0; 6] { [0; 6] } else { Plan::new(remaining, limits).step(0) };
            // A robot that repeats the last correction it received when a reply is late would
            // repeat the motion's last part if this cycle's zero reply came late: the motion is
            // done only once the robot has received a zero (its next datagram without a new
            // delay says so), so nothing moves after completion is reported.
            let settled = !s.late_reply_repeats_last || robot_last == [0; 6];
            if step != [0; 6] {
                if let Some(a) = st.active.as_mut() {
                    a.sent += 1;
                }
            } else if let Some(a) = st.active.take_if(|_| settled) {
                // The difference is zero as of this datagram and the robot holds a zero
                // correction: it executed the last part and will not repeat it.
                st.done_id = a.id;
                st.stats.motions += 1;
                shared.cv.notify_all();
            }
            if !was_connected {
                shared.cv.notify_all();
            }
            last_step = step;
            if step != [0; 6] {
                st.stats.moving_cycles += 1;
                for (acc, d) in st.accumulated.iter_mut().zip(step) {
                    *acc += d;
                }
            }
            units_to_cartesian(step)
        };
        let sent = conn.reply(from, &s.sentype, &korr, frame.ipoc);
        let latency = cfg.clock.now().saturating_duration_since(t0);
        let mut st = shared.lock();
        if let Err(e) = sent {
            drop(st);
            break Fault::Socket(e.to_string());
        }
        st.stats.cycles += 1;
        st.stats.latency.record(latency);
        if latency > s.cycle {
            st.stats.own_late += 1;
        }
    };
    let mut st = shared.lock();
    if st.fault.is_none() {
        st.fault = Some(fault);
    }
    st.active = None;
    st.target = st.accumulated;
    shared.cv.notify_all();
}
