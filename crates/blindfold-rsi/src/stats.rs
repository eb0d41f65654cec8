//! Cycle statistics: counters and a fixed-bucket latency histogram (no allocation, `Copy`).

use std::time::Duration;

/// Width of the fine histogram buckets, microseconds.
const FINE_US: u64 = 5;
/// Number of fine buckets (covering 0 to 1 ms).
const FINE: usize = 200;
/// Width of the coarse buckets, microseconds.
const COARSE_US: u64 = 100;
/// Number of coarse buckets (covering 1 ms to 20 ms).
const COARSE: usize = 190;
/// Total buckets, the last one being "20 ms or more".
const BUCKETS: usize = FINE + COARSE + 1;

/// Histogram of reply latencies: 5 us buckets up to 1 ms, 100 us buckets up to 20 ms, then one
/// overflow bucket. The maximum is kept exactly.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LatencyHistogram {
    counts: [u64; BUCKETS],
    total: u64,
    max_ns: u64,
    sum_ns: u128,
}

impl Default for LatencyHistogram {
    fn default() -> Self {
        LatencyHistogram { counts: [0; BUCKETS], total: 0, max_ns: 0, sum_ns: 0 }
    }
}

impl LatencyHistogram {
    fn bucket(us: u64) -> usize {
        if us < FINE as u64 * FINE_US {
            (us / FINE_US) as usize
        } else {
            let c = ((us - FINE as u64 * FINE_US) / COARSE_US) as usize;
            (FINE + c).min(BUCKETS - 1)
        }
    }

    fn upper_bound_us(bucket: usize) -> u64 {
        if bucket < FINE {
            (bucket as u64 + 1) * FINE_US
        } else {
            FINE as u64 * FINE_US + (bucket - FINE + 1) as u64 * COARSE_US
        }
    }

    /// Records one latency.
    pub fn record(&mut self, d: Duration) {
        let ns = u64::try_from(d.as_nanos()).unwrap_or(u64::MAX);
        self.counts[Self::bucket(ns / 1000)] += 1;
        self.total += 1;
        self.max_ns = self.max_ns.max(ns);
        self.sum_ns += u128::from(ns);
    }

    /// Number of samples.
    pub fn count(&self) -> u64 {
        self.total
    }

    /// The largest latency recorded.
    pub fn max(&self) -> Duration {
        Duration::from_nanos(self.max_ns)
    }

    /// The mean latency (zero when empty).
    pub fn mean(&self) -> Duration {
        if self.total == 0 {
            return Duration::ZERO;
        }
        Duration::from_nanos(u64::try_from(self.sum_ns / u128::from(self.total)).unwrap_or(u64::MAX))
    }

    /// The `q`-quantile (0..=1), as the upper bound of its bucket (so never an underestimate, at
    /// most one bucket width high), capped at the exact maximum.
    pub fn quantile(&self, q: f64) -> Duration {
        if self.total == 0 {
            return Duration::ZERO;
        }
        let rank = ((q.clamp(0.0, 1.0) * self.total as f64).ceil() as u64).max(1);
        let mut seen = 0;
        for (i, &c) in self.counts.iter().enumerate() {
            seen += c;
            if seen >= rank && i < BUCKETS - 1 {
                return Duration::from_micros(Self::upper_bound_us(i)).min(self.max());
            }
        }
        self.max()
    }
}

/// Counters of the streaming connection. A snapshot is `Copy`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RsiStats {
    /// Robot datagrams answered.
    pub cycles: u64,
    /// Datagrams from other addresses, ignored.
    pub foreign_datagrams: u64,
    /// Datagrams from the robot that failed the frame check or parse, ignored.
    pub malformed_datagrams: u64,
    /// The robot's own count of late replies (`Delay D` of the last frame).
    pub robot_late: u64,
    /// Replies whose measured latency (receive to send) exceeded the configured cycle.
    pub own_late: u64,
    /// Cycles in which a non-zero correction was sent.
    pub moving_cycles: u64,
    /// Motions completed.
    pub motions: u64,
    /// Late replies after which the robot executed something other than what the reply carried
    /// (its `Delay` count rose): the streamer corrected its account and made good the difference.
    pub resent_corrections: u64,
    /// Reply latency (from the datagram's receipt to the reply's send).
    pub latency: LatencyHistogram,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_are_bucket_upper_bounds_capped_at_max() {
        let mut h = LatencyHistogram::default();
        for us in [12, 13, 14, 40, 3000] {
            h.record(Duration::from_micros(us));
        }
        assert_eq!(h.count(), 5);
        assert_eq!(h.quantile(0.5), Duration::from_micros(15));
        assert_eq!(h.quantile(0.8), Duration::from_micros(45));
        assert_eq!(h.quantile(1.0), Duration::from_micros(3000));
        assert_eq!(h.max(), Duration::from_micros(3000));
        h.record(Duration::from_secs(1));
        assert_eq!(h.quantile(1.0), Duration::from_secs(1));
    }

    #[test]
    fn empty_histogram_is_zero() {
        let h = LatencyHistogram::default();
        assert_eq!(h.quantile(0.99), Duration::ZERO);
        assert_eq!(h.mean(), Duration::ZERO);
    }
}
