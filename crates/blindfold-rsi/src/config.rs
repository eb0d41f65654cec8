//! Settings of the RSI streamer: [`RsiSettings`] (plain, public fields, defaults for a KUKA with
//! IPO_FAST) validated by [`RsiSettings::check`] into [`RsiConfig`], the only type the streamer
//! accepts.

use crate::clock::{Clock, SystemClock};
use crate::error::ConfigError;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::sync::Arc;
use std::time::Duration;

/// Unvalidated RSI settings.
#[derive(Debug, Clone, PartialEq)]
pub struct RsiSettings {
    /// Address the PC listens on: the IP and port configured in the robot's RSI Ethernet
    /// configuration (`IP_NUMBER`, `PORT`).
    pub listen: SocketAddr,
    /// IP address of the robot controller; datagrams from any other address are counted and
    /// ignored.
    pub robot_ip: IpAddr,
    /// Source port of the robot, if fixed; `None` accepts any source port from `robot_ip`.
    pub robot_port: Option<u16>,
    /// `SENTYPE` of the RSI configuration, written as `<Sen Type="...">`.
    pub sentype: String,
    /// The robot's cycle (4 ms with IPO_FAST, 12 ms in IPO mode): replies slower than this are
    /// counted as late.
    pub cycle: Duration,
    /// Largest translation correction per cycle and axis, mm. It must be below the limits of the
    /// robot's RSI configuration, or the robot stops. 0.1 mm per 4 ms cycle is 25 mm/s.
    pub max_mm_per_cycle: f64,
    /// Largest rotation correction per cycle and angle, degrees.
    pub max_deg_per_cycle: f64,
    /// The robot is considered stopped when no valid datagram arrived for this long.
    pub watchdog: Duration,
    /// How long a motion request waits for the robot to start streaming.
    pub connect_timeout: Duration,
    /// Slack a motion gets beyond its planned duration before it times out.
    pub move_timeout_margin: Duration,
    /// What the robot does in a cycle whose reply was late: `true` (the protocol notes' reading
    /// of RSI) reuses the last correction it received, `false` holds still. The streamer accounts
    /// for it when the robot's `Delay` count rises.
    pub late_reply_repeats_last: bool,
    /// Real-time priority of the streamer thread: `Some(1..=99)` runs it under SCHED_FIFO at
    /// that priority (where the system allows it: CAP_SYS_NICE or an rtprio limit; refused with a
    /// message otherwise), so a loaded host does not make it miss the robot's cycles. `None`
    /// leaves it an ordinary thread.
    pub rt_priority: Option<u8>,
}

impl Default for RsiSettings {
    fn default() -> Self {
        RsiSettings {
            listen: SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), 0),
            robot_ip: IpAddr::V4(Ipv4Addr::LOCALHOST),
            robot_port: None,
            sentype: "ImFree".into(),
            cycle: Duration::from_millis(4),
            max_mm_per_cycle: 0.1,
            max_deg_per_cycle: 0.1,
            // 25 cycles of 4 ms: long enough to ride out a loaded PC, short against the robot's
            // own stop after 100 late replies.
            watchdog: Duration::from_millis(100),
            connect_timeout: Duration::from_secs(5),
            move_timeout_margin: Duration::from_millis(500),
            late_reply_repeats_last: true,
            rt_priority: None,
        }
    }
}

/// Largest accepted per-cycle limit (mm or degrees): far above any sane RSI limit, it bounds the
/// size of a reply.
pub const MAX_LIMIT_PER_CYCLE: f64 = 10.0;

/// Validated RSI settings, and the clock the streamer reads.
#[derive(Debug, Clone)]
pub struct RsiConfig {
    pub(crate) s: RsiSettings,
    pub(crate) clock: Arc<dyn Clock>,
}

impl PartialEq for RsiConfig {
    /// The settings; the clock is not a setting.
    fn eq(&self, other: &Self) -> bool {
        self.s == other.s
    }
}

impl RsiConfig {
    /// The settings it was built from.
    pub fn settings(&self) -> &RsiSettings {
        &self.s
    }

    /// The same settings with another clock for the streamer and its connection (the watchdog,
    /// receive times, reply latencies): a [`crate::clock::ManualClock`] in tests.
    pub fn with_clock(mut self, clock: Arc<dyn Clock>) -> Self {
        self.clock = clock;
        self
    }
}

impl RsiSettings {
    /// Validates the settings.
    ///
    /// # Errors
    /// [`ConfigError`] naming the first rejected setting.
    pub fn check(self) -> Result<RsiConfig, ConfigError> {
        let st = &self.sentype;
        if st.is_empty() || st.len() > 32 || !st.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_') {
            return Err(ConfigError::SenType(st.clone()));
        }
        for (name, value) in
            [("max_mm_per_cycle", self.max_mm_per_cycle), ("max_deg_per_cycle", self.max_deg_per_cycle)]
        {
            // At least one wire unit (1e-4) per cycle, or nothing could ever move.
            if !((1e-4..=MAX_LIMIT_PER_CYCLE).contains(&value)) {
                return Err(ConfigError::Limit { name, value, max: MAX_LIMIT_PER_CYCLE });
            }
        }
        let ms = |d: Duration| d.as_millis();
        if self.cycle.is_zero() || self.cycle > Duration::from_secs(1) {
            return Err(ConfigError::Duration {
                name: "cycle",
                value_ms: ms(self.cycle),
                reason: "must be in (0, 1000]",
            });
        }
        if self.watchdog < self.cycle * 2 {
            return Err(ConfigError::Duration {
                name: "watchdog",
                value_ms: ms(self.watchdog),
                reason: "must be at least two cycles",
            });
        }
        if self.connect_timeout.is_zero() {
            return Err(ConfigError::Duration { name: "connect_timeout", value_ms: 0, reason: "must be > 0" });
        }
        if let Some(p) = self.rt_priority
            && !(1..=99).contains(&p)
        {
            return Err(ConfigError::Priority(p));
        }
        Ok(RsiConfig { s: self, clock: Arc::new(SystemClock) })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        assert!(RsiSettings::default().check().is_ok());
    }

    #[test]
    fn rejects_sentype_with_quote() {
        let s = RsiSettings { sentype: "Im\"Free".into(), ..Default::default() };
        assert!(matches!(s.check(), Err(ConfigError::SenType(_))));
    }

    #[test]
    fn rejects_empty_sentype() {
        let s = RsiSettings { sentype: String::new(), ..Default::default() };
        assert!(matches!(s.check(), Err(ConfigError::SenType(_))));
    }

    #[test]
    fn rejects_nan_limit() {
        let s = RsiSettings { max_mm_per_cycle: f64::NAN, ..Default::default() };
        assert!(matches!(s.check(), Err(ConfigError::Limit { name: "max_mm_per_cycle", .. })));
    }

    #[test]
    fn rejects_huge_angle_limit() {
        let s = RsiSettings { max_deg_per_cycle: 45.0, ..Default::default() };
        assert!(matches!(s.check(), Err(ConfigError::Limit { name: "max_deg_per_cycle", .. })));
    }

    #[test]
    fn rejects_zero_cycle() {
        let s = RsiSettings { cycle: Duration::ZERO, ..Default::default() };
        assert!(matches!(s.check(), Err(ConfigError::Duration { name: "cycle", .. })));
    }

    #[test]
    fn rejects_watchdog_shorter_than_two_cycles() {
        let s = RsiSettings { watchdog: Duration::from_millis(5), ..Default::default() };
        assert!(matches!(s.check(), Err(ConfigError::Duration { name: "watchdog", .. })));
    }

    #[test]
    fn rejects_zero_connect_timeout() {
        let s = RsiSettings { connect_timeout: Duration::ZERO, ..Default::default() };
        assert!(matches!(s.check(), Err(ConfigError::Duration { name: "connect_timeout", .. })));
    }
}
