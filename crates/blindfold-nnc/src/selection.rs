//! The pattern-motion selection module (paper section 6.1, Fig. 8).
//!
//! It is a separate, pure function of the forces before and after a motion and of the motion, so
//! that the network never decides what it learns (the "switch SW" of Fig. 5 is outside the
//! network) and so that every rule of section 6.1 is unit-tested without a cell:
//!
//! - **error zone**: `F >= F_limit` on any reading: stop at once, alert, learn nothing (the arm
//!   needs repositioning; "learning a higher force would probably damage the sensor");
//! - **learning zone**: `F_after < 0.1 F_before` (eq. 1) *and* the motion is not along the
//!   insertion axis (Z+ or Z-, "redundant ... likely to corrupt the PKB") *and* the arm was not in
//!   free space before the motion (`F_before` below the free-space threshold: "F_after and F_before
//!   will be very similar and again learning another pattern in the Z- direction will be
//!   redundant");
//! - **recall zone**: everything else: the prediction is used, nothing is learned.

use crate::config::SelectionConfig;
use blindfold_core::PrimitiveMotion;
use blindfold_core::record::Zone;

/// Why a step was or was not learned (finer than [`Zone`], for traces and tests).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Learn the (pattern before, motion) pair.
    Learn,
    /// F_after >= F_limit.
    ErrorZone,
    /// The motion was along Z: never learned.
    InsertionAxis,
    /// F_before was below the free-space threshold: never learned.
    FreeSpace,
    /// Eq. (1) not met: recall only.
    NotReducedEnough,
    /// Eq. (1) met but learning is disabled for this insertion.
    LearningOff,
    /// Eq. (1) met, but the policy learns only corrections and the motion was the network's
    /// first choice (configuration `policy.learn = "corrections"`).
    NotACorrection,
}

impl Verdict {
    /// The zone of Fig. 8 this verdict belongs to. With learning off a step that met eq. (1) is
    /// recall: nothing is learned.
    pub fn zone(self) -> Zone {
        match self {
            Verdict::Learn => Zone::Learning,
            Verdict::ErrorZone => Zone::Error,
            _ => Zone::Recall,
        }
    }
}

/// Whether F is in the error zone.
pub fn is_error(cfg: &SelectionConfig, force: f64) -> bool {
    force >= cfg.force_limit_n
}

/// Classifies one step (see the module docs).
pub fn classify(
    cfg: &SelectionConfig,
    force_before: f64,
    force_after: f64,
    motion: PrimitiveMotion,
    learning: bool,
) -> Verdict {
    if is_error(cfg, force_after) || is_error(cfg, force_before) {
        Verdict::ErrorZone
    } else if motion.is_insertion_axis() {
        Verdict::InsertionAxis
    } else if force_before < cfg.free_space_threshold_n {
        Verdict::FreeSpace
    } else if force_after >= cfg.learning_ratio * force_before {
        Verdict::NotReducedEnough
    } else if !learning {
        Verdict::LearningOff
    } else {
        Verdict::Learn
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::NncConfig;
    use PrimitiveMotion::*;

    fn cfg() -> SelectionConfig {
        *NncConfig::default().selection()
    }

    #[test]
    fn learns_a_large_reduction_of_a_contact_force() {
        assert_eq!(classify(&cfg(), 20.0, 1.0, XPlus, true), Verdict::Learn);
        assert_eq!(classify(&cfg(), 20.0, 1.0, RyMinus, true).zone(), Zone::Learning);
    }

    #[test]
    fn never_learns_along_z() {
        for m in [ZPlus, ZMinus] {
            assert_eq!(classify(&cfg(), 20.0, 0.0, m, true), Verdict::InsertionAxis);
        }
    }

    #[test]
    fn never_learns_in_free_space() {
        let c = cfg();
        let before = c.free_space_threshold_n * 0.99;
        assert_eq!(classify(&c, before, 0.0, XPlus, true), Verdict::FreeSpace);
    }

    #[test]
    fn reduction_of_exactly_the_ratio_is_recall() {
        assert_eq!(classify(&cfg(), 20.0, 2.0, XPlus, true), Verdict::NotReducedEnough);
        assert_eq!(classify(&cfg(), 20.0, 2.0, XPlus, true).zone(), Zone::Recall);
    }

    #[test]
    fn force_limit_is_the_error_zone() {
        let c = cfg();
        assert_eq!(classify(&c, 20.0, c.force_limit_n, XPlus, true), Verdict::ErrorZone);
        assert_eq!(classify(&c, c.force_limit_n, 0.0, XPlus, true).zone(), Zone::Error);
    }

    #[test]
    fn learning_off_learns_nothing() {
        assert_eq!(classify(&cfg(), 20.0, 1.0, XPlus, false), Verdict::LearningOff);
        assert_eq!(Verdict::LearningOff.zone(), Zone::Recall);
    }
}
