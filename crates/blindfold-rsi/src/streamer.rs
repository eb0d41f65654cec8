//! The slave: a thread that answers every robot cycle, independent of the controller.
//!
//! This is the paper's slave computer (section 2): the robot's streaming mode demands an answer
//! every cycle, so a dedicated thread keeps the loop alive while the host (the controller) thinks.
//! The host posts one [`Plan`] at a time and waits; the streamer sends its per-cycle parts, then
//! reports completion on the next robot datagram (the robot has executed the last part by then).
//! With nothing to do it sends an explicit zero correction, never a repeat of the last one.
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
    pub plan: Plan,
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
    /// Sum of every correction sent since start (or since the last reset), wire units.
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
                    let silent = t.elapsed();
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
            let mut step = [0i64; 6];
            let mut completed = false;
            if let Some(a) = st.active.as_mut() {
                if a.sent < a.plan.cycles {
                    step = a.plan.step(a.sent);
                    a.sent += 1;
                } else {
                    // The previous datagram carried the last part; this one shows the robot is
                    // still with us after executing it.
                    completed = true;
                }
            }
            if completed {
                let id = st.active.take().map_or(0, |a| a.id);
                st.done_id = id;
                st.stats.motions += 1;
                shared.cv.notify_all();
            } else if !was_connected {
                shared.cv.notify_all();
            }
            if step != [0; 6] {
                st.stats.moving_cycles += 1;
                for (acc, d) in st.accumulated.iter_mut().zip(step) {
                    *acc += d;
                }
            }
            units_to_cartesian(step)
        };
        let sent = conn.reply(from, &s.sentype, &korr, frame.ipoc);
        let latency = t0.elapsed();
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
    shared.cv.notify_all();
}
