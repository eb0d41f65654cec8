//! The paper's Table 1 (Lopez-Juarez & Howarth, section 7), as data: the protocol a campaign
//! replays and the numbers our results are printed beside.

use crate::geometry::Geometry;
use serde::{Deserialize, Serialize};

/// Which knowledge an insertion starts from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum KnowledgeStart {
    /// Reset to the primitive knowledge base.
    Pkb,
    /// Continue with the knowledge the previous insertion left (the EKB).
    Continue,
}

/// One row of Table 1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PaperInsertion {
    /// Insertion number, 1-based as in the paper.
    pub index: usize,
    /// Peg/hole cross-section.
    pub geometry: Geometry,
    /// Start offset (dx mm, dy mm).
    pub offset_mm: [f64; 2],
    /// Start orientation offset dRz, degrees.
    pub offset_deg: f64,
    /// Whether on-line learning was enabled.
    pub learning: bool,
    /// Knowledge the insertion starts from (our reading of the paper, see [`TABLE1`]).
    pub start: KnowledgeStart,
    /// New patterns learned.
    pub new_patterns: usize,
    /// Alignment motions (motions other than Z-).
    pub alignment_motions: usize,
    /// Total motions.
    pub total_motions: usize,
    /// Processing time, s (controller only, 100 MHz Pentium).
    pub processing_time_s: f64,
    /// The paper's comments column.
    pub comments: &'static str,
}

// One positional row per Table 1 line keeps the table below readable as the paper prints it.
#[allow(clippy::too_many_arguments)]
const fn row(
    index: usize,
    geometry: Geometry,
    offset_mm: [f64; 2],
    learning: bool,
    start: KnowledgeStart,
    new_patterns: usize,
    alignment_motions: usize,
    total_motions: usize,
    processing_time_s: f64,
    comments: &'static str,
) -> PaperInsertion {
    PaperInsertion {
        index,
        geometry,
        offset_mm,
        offset_deg: 0.0,
        learning,
        start,
        new_patterns,
        alignment_motions,
        total_motions,
        processing_time_s,
        comments,
    }
}

use Geometry::{Circular as C, RadiusedSquare as RS, Square as S};
use KnowledgeStart::{Continue as K, Pkb as P};

/// Table 1 of the paper, insertions 1-22.
///
/// Our reading of where the knowledge was reset to the PKB (the paper does not tabulate it):
/// - 1: the first insertion starts from the PKB (section 5.1).
/// - 2-14: each continues with the EKB left by the previous one (section 7: "after nine
///   insertions the NNC had learnt 12 additional patterns").
/// - 15-16: the expertise test "using the PKB and the incremental learning capability inhibited"
///   (section 7.1); with learning off the knowledge cannot change, so 16 also runs on the PKB.
/// - 17 and 20: "during square and radiused-square peg insertions the offsets were given as
///   indicated using the same PKB": each new geometry starts from the PKB, then continues.
pub const TABLE1: [PaperInsertion; 22] = [
    row(1, C, [-0.8, -0.4], true, P, 3, 8, 58, 5.17, "X+, X-, Y-"),
    row(2, C, [-0.8, -0.4], true, K, 2, 8, 58, 5.23, "X+, Y-"),
    row(3, C, [-0.8, -0.4], true, K, 0, 4, 54, 4.70, ""),
    row(4, C, [-0.8, -0.4], true, K, 1, 4, 54, 5.00, "X+"),
    row(5, C, [-0.8, -0.4], true, K, 1, 6, 56, 4.94, "X+"),
    row(6, C, [-0.8, -0.4], true, K, 2, 6, 56, 5.18, "X+, Y-"),
    row(7, C, [-0.8, -0.4], true, K, 1, 6, 58, 4.93, "X+"),
    row(8, C, [-0.8, -0.4], true, K, 1, 6, 56, 5.09, "X+"),
    row(9, C, [-0.8, -0.4], true, K, 1, 6, 56, 4.84, "X+"),
    row(10, C, [-2.5, -2.5], true, K, 1, 14, 64, 5.47, "Y+ (Incl. Rx-)"),
    row(11, C, [-2.5, -2.5], true, K, 0, 13, 63, 5.44, ""),
    row(12, C, [-2.5, -2.5], true, K, 0, 16, 66, 5.60, ""),
    row(13, C, [-2.5, -2.5], true, K, 0, 14, 64, 5.42, ""),
    row(14, C, [-2.5, -2.5], true, K, 0, 13, 63, 5.49, ""),
    row(15, C, [-2.5, -2.5], false, P, 0, 25, 85, 7.35, "Z+(14) Ry-(3)"),
    row(16, C, [-2.5, -2.5], false, P, 0, 24, 84, 7.27, "Z+(15) Ry-(3)"),
    row(17, S, [-2.5, -2.5], true, P, 1, 39, 89, 7.76, "X+"),
    row(18, S, [-2.5, -2.5], true, K, 12, 41, 91, 8.17, "Y+, Y-, X+, X-"),
    row(19, S, [-2.5, -2.5], true, K, 6, 15, 65, 5.66, "X+, Y+, Y-"),
    row(20, RS, [2.44, 0.19], true, P, 3, 14, 64, 5.56, "X-, Y-"),
    row(21, RS, [2.44, 0.19], true, K, 5, 17, 67, 5.95, "X-, Y-, X+"),
    row(22, RS, [-1.56, 2.38], true, K, 2, 22, 72, 6.17, "Y+"),
];

/// Motion steps in -Z that end an insertion: "3/4 of the body of the peg inside the hole ...
/// represented 50 motion steps in the -Z assembly direction" (section 7).
pub const END_CONDITION_Z_STEPS: usize = 50;

/// The paper's Fuzzy ARTMAP vigilances (section 7): base ARTa vigilance.
pub const RHO_A_BAR: f64 = 0.2;
/// Map-field vigilance.
pub const RHO_MAP: f64 = 0.7;
/// ARTb vigilance.
pub const RHO_B: f64 = 0.9;
/// The learning criterion of eq. (1): learn when F_after < LEARNING_RATIO * F_before.
pub const LEARNING_RATIO: f64 = 0.1;
/// Sensor range used for scaling to [0, 1]: ±15 lbf (section 5.1), in newtons.
pub const SENSOR_RANGE_N: f64 = crate::sensor::SensorSpec::PAPER.force_range_n;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_consistent() {
        for (i, r) in TABLE1.iter().enumerate() {
            assert_eq!(r.index, i + 1);
            // Every insertion ends with the 50 Z- steps, so total = alignment + 50, except as
            // printed in the paper: row 7 (6 + 50 != 58) and rows 15-16, whose Z+ retreats had to
            // be made good by extra Z- steps (25 + 60 = 85, 24 + 60 = 84).
            if ![7, 15, 16].contains(&r.index) {
                assert_eq!(r.total_motions, r.alignment_motions + END_CONDITION_Z_STEPS, "row {}", r.index);
            }
        }
        assert_eq!(TABLE1.iter().filter(|r| !r.learning).count(), 2);
    }
}
