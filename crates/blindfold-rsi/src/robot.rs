//! [`RsiRobot`]: the controller's handle on the streamer, implementing core's [`Robot`].

use crate::config::RsiConfig;
use crate::connection::RsiConnection;
use crate::error::RsiError;
use crate::frame::{Cartesian, RobotFrame};
use crate::plan::{Plan, UNITS_PER, limits_units, to_units};
use crate::stats::RsiStats;
use crate::streamer::{self, Active, Fault, Shared};
use blindfold_core::{CellError, PoseIncrement, Robot};
use std::net::SocketAddr;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// A KUKA robot streamed over RSI. Starting it binds the socket and starts the streamer thread;
/// dropping it stops the thread (the robot then stops on its own: late replies or RSI_OFF).
///
/// ```no_run
/// use blindfold_core::{PoseIncrement, Robot};
/// use blindfold_rsi::{RsiRobot, RsiSettings};
/// # fn main() -> Result<(), Box<dyn std::error::Error>> {
/// let settings = RsiSettings {
///     listen: "192.168.1.100:49152".parse()?, // the PC's address in the RSI Ethernet config
///     robot_ip: "192.168.1.10".parse()?,      // the robot controller
///     ..RsiSettings::default()
/// };
/// let mut robot = RsiRobot::start(settings.check()?)?;
/// robot.move_relative(&PoseIncrement { dz_m: -1e-4, ..PoseIncrement::ZERO })?;
/// # Ok(()) }
/// ```
#[derive(Debug)]
pub struct RsiRobot {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
    local: SocketAddr,
    cfg: RsiConfig,
    limits: [i64; 6],
    next_id: u64,
}

impl RsiRobot {
    /// Binds the listening socket and starts the streamer thread.
    ///
    /// # Errors
    /// Socket errors.
    pub fn start(cfg: RsiConfig) -> Result<RsiRobot, RsiError> {
        let s = cfg.settings();
        let conn = RsiConnection::bind(s.listen, s.robot_ip, s.robot_port, streamer::tick(&cfg))?
            .with_clock(std::sync::Arc::clone(&cfg.clock));
        let local = conn.local_addr()?;
        let shared = Arc::new(Shared::new());
        let (sh, c) = (Arc::clone(&shared), cfg.clone());
        // The thread takes its real-time priority itself, and says whether it got it before it
        // serves a single cycle: a refused priority is an error of `start`, not a silent downgrade.
        let priority = s.rt_priority;
        let (ready, started) = std::sync::mpsc::sync_channel::<Result<(), String>>(1);
        let thread = std::thread::Builder::new().name("rsi-streamer".into()).spawn(move || {
            let got = priority.map_or(Ok(()), crate::realtime::make_current_thread_fifo);
            let refused = got.is_err();
            let _ = ready.send(got);
            if !refused {
                streamer::run(conn, c, sh);
            }
        })?;
        match started.recv() {
            Ok(Ok(())) => {}
            Ok(Err(why)) => {
                let _ = thread.join();
                return Err(RsiError::RealTime(why));
            }
            Err(_) => return Err(RsiError::RealTime("the streamer thread ended before it started".into())),
        }
        let limits = limits_units(s.max_mm_per_cycle, s.max_deg_per_cycle);
        Ok(RsiRobot { shared, thread: Some(thread), local, cfg, limits, next_id: 1 })
    }

    /// The address the streamer listens on (the robot's target).
    pub fn local_addr(&self) -> SocketAddr {
        self.local
    }

    /// A snapshot of the statistics.
    pub fn stats(&self) -> RsiStats {
        self.shared.lock().stats
    }

    /// The last frame the robot sent (actual pose etc.), if any.
    pub fn last_frame(&self) -> Option<RobotFrame> {
        self.shared.lock().last_frame
    }

    /// The correction accumulated since start (or since the last return to start), mm and degrees.
    pub fn accumulated(&self) -> Cartesian {
        crate::plan::units_to_cartesian(self.shared.lock().accumulated)
    }

    /// The latched fault, if the streamer has stopped serving motions.
    pub fn fault(&self) -> Option<Fault> {
        self.shared.lock().fault.clone()
    }

    /// Waits until the robot has sent its first datagram.
    ///
    /// # Errors
    /// [`RsiError::NotStreaming`] after `timeout`; the latched fault if any.
    pub fn wait_connected(&self, timeout: Duration) -> Result<(), RsiError> {
        let t0 = Instant::now();
        let mut st = self.shared.lock();
        loop {
            if let Some(f) = &st.fault {
                return Err(fault_error(f, &self.cfg));
            }
            if st.connected {
                return Ok(());
            }
            let left = timeout.saturating_sub(t0.elapsed());
            if left.is_zero() {
                return Err(RsiError::NotStreaming { waited_ms: ms(t0.elapsed()) });
            }
            st = self.shared.cv.wait_timeout(st, left).unwrap_or_else(|p| p.into_inner()).0;
        }
    }

    /// Streams one motion in wire units and waits for its completion.
    fn execute(&mut self, total: [i64; 6]) -> Result<(), RsiError> {
        self.wait_connected(self.cfg.settings().connect_timeout)?;
        let plan = Plan::new(total, self.limits);
        if plan.is_zero() {
            return Ok(());
        }
        let s = self.cfg.settings();
        // Planned duration twice over (the robot may be slowed by a loaded PC), plus the margin.
        let timeout = s.cycle * plan.cycles.saturating_add(2).saturating_mul(2) + s.move_timeout_margin;
        let id = self.next_id;
        self.next_id += 1;
        let t0 = Instant::now();
        let mut st = self.shared.lock();
        if let Some(f) = &st.fault {
            return Err(fault_error(f, &self.cfg));
        }
        for (t, d) in st.target.iter_mut().zip(total) {
            *t += d;
        }
        st.active = Some(Active { id, cycles: plan.cycles, sent: 0 });
        loop {
            if st.done_id == id {
                return Ok(());
            }
            if let Some(f) = &st.fault {
                return Err(fault_error(f, &self.cfg));
            }
            let left = timeout.saturating_sub(t0.elapsed());
            if left.is_zero() {
                let sent = st.active.take().map_or(0, |a| a.sent);
                // Stop where the robot is: nothing more is streamed.
                st.target = st.accumulated;
                st.fault = Some(Fault::MoveTimedOut);
                return Err(RsiError::MoveTimeout {
                    waited_ms: ms(t0.elapsed()),
                    cycles_sent: sent,
                    cycles: plan.cycles,
                });
            }
            st = self.shared.cv.wait_timeout(st, left).unwrap_or_else(|p| p.into_inner()).0;
        }
    }

    /// Streams one increment (m, rad) and waits until the robot has executed it.
    ///
    /// # Errors
    /// See [`RsiError`]; a latched fault fails every later motion.
    pub fn move_increment(&mut self, inc: &PoseIncrement) -> Result<(), RsiError> {
        let total = to_units(inc)?;
        self.execute(total)
    }

    /// Streams the robot back to where streaming started, undoing every correction executed
    /// (exactly, in wire units). When the tool is below its start height it first retracts along z, so a
    /// peg in the hole comes straight out before moving sideways; otherwise the lateral and
    /// rotational part goes first and z last.
    ///
    /// # Errors
    /// As [`RsiRobot::move_increment`].
    pub fn return_to_start(&mut self) -> Result<(), RsiError> {
        let acc = self.shared.lock().target;
        let back = acc.map(|v| -v);
        let z_only = [0, 0, back[2], 0, 0, 0];
        let rest = [back[0], back[1], 0, back[3], back[4], back[5]];
        if acc[2] < 0 {
            self.execute(z_only)?;
            self.execute(rest)
        } else {
            self.execute(rest)?;
            self.execute(z_only)
        }
    }

    /// Stops the streamer thread and waits for it. Idempotent; also done on drop.
    pub fn shutdown(&mut self) {
        self.shared.lock().stop = true;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }

    /// The per-cycle translation limit, mm (as configured).
    pub fn max_mm_per_cycle(&self) -> f64 {
        self.limits[0] as f64 / UNITS_PER
    }
}

fn ms(d: Duration) -> u64 {
    u64::try_from(d.as_millis()).unwrap_or(u64::MAX)
}

fn fault_error(f: &Fault, cfg: &RsiConfig) -> RsiError {
    match f {
        Fault::RobotSilent { silent_ms } => {
            RsiError::RobotSilent { silent_ms: *silent_ms, watchdog_ms: ms(cfg.settings().watchdog) }
        }
        Fault::MoveTimedOut => RsiError::Halted("an earlier motion timed out".into()),
        Fault::Socket(e) => RsiError::Halted(format!("socket error: {e}")),
        Fault::Shutdown => RsiError::Halted("shut down".into()),
    }
}

impl Drop for RsiRobot {
    fn drop(&mut self) {
        self.shutdown();
    }
}

impl Robot for RsiRobot {
    fn move_relative(&mut self, increment: &PoseIncrement) -> Result<(), CellError> {
        self.move_increment(increment).map_err(CellError::from)
    }
}
