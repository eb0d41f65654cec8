//! Sequence tracking with wrap-around: loss, reordering and duplicates of `rdt_sequence`.
//!
//! Both counters are u32 and wrap. The distance from the last accepted number is taken as a signed
//! 32-bit difference (`new.wrapping_sub(last) as i32`), so `0xFFFF_FFFF -> 0` is one step forward
//! and anything up to 2^31 behind is "older". Older and duplicate records are dropped: the latest
//! sample never goes back in time.

/// What a new sequence number means relative to the last accepted one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The first number seen.
    First,
    /// Newer; `lost` numbers were skipped.
    Newer {
        /// How many numbers were skipped (0 when consecutive).
        lost: u32,
    },
    /// The same number again.
    Duplicate,
    /// Older than the last accepted (arrived out of order).
    Reordered,
}

/// Tracks one sequence counter.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SequenceTracker {
    last: Option<u32>,
}

impl SequenceTracker {
    /// Judges `seq` and, if newer, accepts it as the last.
    pub fn observe(&mut self, seq: u32) -> Verdict {
        let Some(last) = self.last else {
            self.last = Some(seq);
            return Verdict::First;
        };
        let d = seq.wrapping_sub(last) as i32;
        match d {
            0 => Verdict::Duplicate,
            d if d < 0 => Verdict::Reordered,
            d => {
                self.last = Some(seq);
                Verdict::Newer { lost: d as u32 - 1 }
            }
        }
    }

    /// The last accepted number.
    pub fn last(&self) -> Option<u32> {
        self.last
    }

    /// Forgets the history (after a restart of the stream).
    pub fn reset(&mut self) {
        self.last = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps_around_forward() {
        let mut t = SequenceTracker::default();
        assert_eq!(t.observe(u32::MAX - 1), Verdict::First);
        assert_eq!(t.observe(u32::MAX), Verdict::Newer { lost: 0 });
        assert_eq!(t.observe(0), Verdict::Newer { lost: 0 });
        assert_eq!(t.observe(3), Verdict::Newer { lost: 2 });
    }

    #[test]
    fn reordering_across_the_wrap_is_detected() {
        let mut t = SequenceTracker::default();
        t.observe(1);
        assert_eq!(t.observe(u32::MAX), Verdict::Reordered);
        assert_eq!(t.observe(1), Verdict::Duplicate);
        assert_eq!(t.last(), Some(1));
    }
}
