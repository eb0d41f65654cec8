//! What a run leaves behind: per-step traces, per-insertion records and whole campaigns. The
//! controller writes these, the reports read them; the JSON keys are part of the user interface.

use crate::cell::{CellError, FaultKind, GroundTruth, LinkStats};
use crate::geometry::Geometry;
use crate::motion::PrimitiveMotion;
use crate::wrench::Wrench;
use serde::{Deserialize, Serialize};

/// Schema version of [`CampaignRecord`] files.
pub const CAMPAIGN_SCHEMA_VERSION: u32 = 1;

/// The zone of the pattern-motion selection module (paper section 6.1, Fig. 8) a step fell in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Zone {
    /// F_after < 0.1 F_before and the motion is not along Z nor in free space: learned.
    Learning,
    /// Between the learning threshold and F_limit: recall only.
    Recall,
    /// F >= F_limit: stop for error recovery, learn nothing.
    Error,
}

/// One control step of an insertion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TraceStep {
    /// Step number, 0-based.
    pub step: usize,
    /// Wrench read before the motion (N, N m).
    pub wrench_before: Wrench,
    /// F of eq. (2) before the motion (the controller's weighting, see `blindfold-nnc`).
    pub force_before: f64,
    /// The motion commanded, `None` when the step stopped before moving (error zone).
    pub motion: Option<PrimitiveMotion>,
    /// Wrench read after the motion, if it moved.
    pub wrench_after: Option<Wrench>,
    /// F of eq. (2) after the motion.
    pub force_after: Option<f64>,
    /// Zone this step fell in.
    pub zone: Zone,
    /// Whether the (pattern before, motion) pair was trained into the EKB.
    pub learned: bool,
    /// ARTa category that made the prediction.
    pub category: Option<usize>,
    /// Controller time spent on this step (predict, select, learn), s.
    pub processing_time_s: f64,
    /// Fraction of the primitive step the motion was made at (1 = the full 0.5 mm / 0.5°).
    #[serde(default = "one")]
    pub step_fraction: f64,
    /// Rank of the motion in the network's ranking (0 = its first choice; higher = explored).
    #[serde(default)]
    pub rank: usize,
    /// A lift of the loop's recovery (limit cycle or error zone), not a policy decision.
    #[serde(default)]
    pub recovery: bool,
    /// The pose the controller had commanded at the end of this step (after its motion), relative
    /// to the approach pose where the insertion began: the sum of every increment sent, in mm and
    /// degrees. It is the robot's own account, not a measurement (absent in records written
    /// before it was recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub commanded: Option<CommandedPose>,
    /// When the step ended (its reading after the motion), seconds since the insertion began:
    /// settling and motion time included. Absent with `--deterministic`, where no clock may
    /// reach the record.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_s: Option<f64>,
}

/// A commanded pose relative to the insertion's start, in the units people read: mm and degrees
/// (the increments inside are m and rad; this is the record's edge).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct CommandedPose {
    /// Translation `[x, y, z]`, mm (z up: an insertion goes to negative z).
    pub position_mm: [f64; 3],
    /// Small rotation vector `[rx, ry, rz]` about the peg tip, degrees.
    pub rotation_deg: [f64; 3],
}

impl CommandedPose {
    /// From the summed increments `[x, y, z, rx, ry, rz]` in m and rad.
    pub fn from_si(c: &[f64; 6]) -> Self {
        CommandedPose {
            position_mm: [c[0] * 1e3, c[1] * 1e3, c[2] * 1e3],
            rotation_deg: [c[3].to_degrees(), c[4].to_degrees(), c[5].to_degrees()],
        }
    }
}

/// How a record was made, so that a result can be traced back and run again: the program and its
/// version, the command line, and every parameter of the controller and of the cell.
///
/// The configurations are kept as JSON values: the controller's is the configuration file's own
/// keys with every default filled in (so it can be written back to TOML and passed to
/// `--config`), the cell's names its kind and holds its settings (the simulator's whole
/// configuration, or the hardware addresses and limits). This crate does not know those types;
/// the crates that own them fill these in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    /// The program (`blindfold`).
    pub tool: String,
    /// Its version (the crate version it was built from).
    pub tool_version: String,
    /// The command line, program name first (empty when run from code).
    pub command_line: Vec<String>,
    /// Wall-clock start, seconds since the Unix epoch (absent with `--deterministic`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub started_unix_s: Option<f64>,
    /// Whether timings were left out (`--deterministic`): two such runs are byte-identical.
    #[serde(default)]
    pub deterministic: bool,
    /// The PKB the knowledge started from: a file name or `<embedded data/pkb.json>`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pkb: Option<String>,
    /// The controller configuration, every key (see the type docs).
    pub controller: serde_json::Value,
    /// The cell and its configuration (see the type docs).
    pub cell: serde_json::Value,
}

fn one() -> f64 {
    1.0
}

/// How an insertion ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "kind", content = "detail")]
#[non_exhaustive]
pub enum Outcome {
    /// The end condition (50 Z- steps) was reached.
    Inserted,
    /// F >= F_limit: the controller stopped and asks for the arm to be repositioned.
    ErrorZone {
        /// F when it stopped.
        force: f64,
        /// The limit.
        limit: f64,
    },
    /// The step budget ran out before the end condition.
    StepBudgetExhausted {
        /// The budget.
        budget: usize,
    },
    /// The cell reported an error (safety limit, saturation, stale sensor, link loss, ...): what
    /// kind, and its message.
    CellFault(CellFault),
    /// The arm kept coming back to the same commanded pose (a limit cycle such as X+/X- or
    /// Z+/Z-) and the recoveries allowed did not break it: stopped early rather than running out
    /// the step budget.
    LimitCycle {
        /// Visits of the pose that ended it.
        visits: usize,
        /// Recoveries tried before.
        recoveries: usize,
    },
    /// A search policy (the spiral-search baseline) covered its whole search area without
    /// finding the hole and gave up: a failure that ends early rather than running out the step
    /// budget, as an industrial search reports "hole not found" at the end of its pattern.
    SearchExhausted {
        /// The search radius covered, m.
        radius_m: f64,
    },
}

/// A cell failure as a record keeps it: its kind, for counting and reports, and the message.
///
/// Records written before failures were classified hold only the message; they read back with
/// the kind [`FaultKind::Unclassified`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "CellFaultForm")]
pub struct CellFault {
    /// What kind of failure.
    pub kind: FaultKind,
    /// What happened, in words (where: `move Z-: ...`, `tare: ...`).
    pub message: String,
}

impl CellFault {
    /// The fault `e` as it happened during `during` (`move Z-`, `tare`; empty for a reading).
    pub fn new(during: &str, e: &CellError) -> Self {
        let message = if during.is_empty() { e.to_string() } else { format!("{during}: {e}") };
        CellFault { kind: e.kind(), message }
    }
}

impl std::fmt::Display for CellFault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ({})", self.message, self.kind)
    }
}

/// The forms a record's cell fault takes: today's, or a bare message.
#[derive(Deserialize)]
#[serde(untagged)]
enum CellFaultForm {
    Typed { kind: FaultKind, message: String },
    Message(String),
}

impl From<CellFaultForm> for CellFault {
    fn from(f: CellFaultForm) -> Self {
        match f {
            CellFaultForm::Typed { kind, message } => CellFault { kind, message },
            CellFaultForm::Message(message) => CellFault { kind: FaultKind::Unclassified, message },
        }
    }
}

/// In words, for people: `step budget of 300 motions exhausted`, not the `Debug` form
/// `StepBudgetExhausted { budget: 300 }`. Forces are in the controller's units (N-equivalent, eq. 2).
impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Outcome::Inserted => f.write_str("inserted"),
            Outcome::ErrorZone { force, limit } => {
                write!(f, "stopped in the error zone (F = {force:.2} N >= limit {limit:.2} N)")
            }
            Outcome::StepBudgetExhausted { budget } => write!(f, "step budget of {budget} motions exhausted"),
            Outcome::CellFault(m) => write!(f, "cell fault: {m}"),
            Outcome::LimitCycle { visits, recoveries } => {
                write!(f, "stuck in a limit cycle (the same pose {visits} times, {recoveries} recoveries tried)")
            }
            Outcome::SearchExhausted { radius_m } => {
                write!(f, "hole not found within the search radius of {:.2} mm", radius_m * 1e3)
            }
        }
    }
}

/// One insertion of a campaign (a row of Table 1 plus its trace).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InsertionRecord {
    /// Insertion number, 1-based.
    pub index: usize,
    /// Peg/hole cross-section.
    pub geometry: Geometry,
    /// Start offset (dx, dy), mm.
    pub offset_mm: [f64; 2],
    /// Start orientation offset dRz, degrees.
    pub offset_deg: f64,
    /// On-line learning enabled.
    pub learning: bool,
    /// Number of patterns learned in this insertion.
    pub new_patterns: usize,
    /// The motions of the learned patterns, in order.
    pub learned_motions: Vec<PrimitiveMotion>,
    /// Motions other than Z-.
    pub alignment_motions: usize,
    /// All motions.
    pub total_motions: usize,
    /// Controller processing time (predict, select, learn; no settling, no motion), s.
    pub processing_time_s: f64,
    /// Largest F of eq. (2) the controller read, in the controller's units (N-equivalent).
    pub peak_force_n: f64,
    /// Whether the end condition was reached.
    pub success: bool,
    /// How it ended.
    pub outcome: Outcome,
    /// Ground truth from a simulator at the end of the insertion (absent on real cells).
    pub ground_truth: Option<GroundTruth>,
    /// How the real-time robot link kept the robot's cycle during this insertion (missed
    /// cycles, late replies); absent on a cell without one (the simulator).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link: Option<LinkStats>,
    /// Every control step.
    pub trace: Vec<TraceStep>,
    /// How the insertion was run: present on the record `blindfold insert --json` writes; inside
    /// a campaign the campaign's [`CampaignRecord::run`] says it once for all.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub run: Option<RunInfo>,
}

impl InsertionRecord {
    /// Leaves every clock reading out (processing times become 0, step times absent, no start
    /// time): what `--deterministic` writes, so that two runs of the same seed are byte-identical.
    pub fn strip_timings(&mut self) {
        self.processing_time_s = 0.0;
        for s in &mut self.trace {
            s.processing_time_s = 0.0;
            s.time_s = None;
        }
        if let Some(run) = &mut self.run {
            run.strip_timings();
        }
    }
}

impl RunInfo {
    /// Leaves the start time out and marks the record deterministic.
    pub fn strip_timings(&mut self) {
        self.started_unix_s = None;
        self.deterministic = true;
    }
}

/// Where a pattern in a knowledge base came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "source")]
pub enum Provenance {
    /// Taught when the PKB was formed (section 5.1).
    Pkb,
    /// Learned on-line.
    Learned {
        /// Insertion number in its campaign (1-based).
        insertion: usize,
        /// Geometry of that insertion.
        geometry: Geometry,
        /// Step within the insertion.
        step: usize,
    },
}

/// One pattern-motion pair of a knowledge base.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PatternRecord {
    /// The scaled F/T pattern in [0, 1]^6 (0.5 = zero), `[fx, fy, fz, mx, my, mz]`.
    pub pattern: [f64; 6],
    /// The motion it maps to.
    pub motion: PrimitiveMotion,
    /// Fraction of the primitive step the motion was made at when it earned the pair (1 for the
    /// PKB and the paper's NNC; a refined step of the default controller is smaller).
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub step_fraction: f64,
    /// The controller's net descent (Z- steps minus Z+ steps) when the pair was earned: where in
    /// the insertion it was learned, from the robot's own commands (absent for the PKB).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth_steps: Option<i64>,
    /// Where it came from.
    pub provenance: Provenance,
}

fn is_one(v: &f64) -> bool {
    *v == 1.0
}

/// A campaign: what `blindfold campaign --json` writes and `blindfold report` reads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CampaignRecord {
    /// [`CAMPAIGN_SCHEMA_VERSION`].
    pub schema_version: u32,
    /// Name of the protocol run (`table1`, ...).
    pub protocol: String,
    /// Seed of the run.
    pub seed: u64,
    /// The PKB every reset went back to.
    pub pkb: Vec<PatternRecord>,
    /// All patterns learned during the campaign, with provenance.
    pub learned: Vec<PatternRecord>,
    /// The insertions, in order.
    pub insertions: Vec<InsertionRecord>,
    /// How the campaign was run: tool, command line, controller and cell configuration (absent in
    /// records written before it was recorded, and when a library caller gives none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub run: Option<RunInfo>,
    /// `insertions_completed` of the EKB file the campaign started from (0 for a new file); absent for a
    /// campaign without an EKB file. With it, a record saved along the way tells `campaign --resume`
    /// which state of the EKB file it belongs with.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ekb_insertions_at_start: Option<usize>,
}

impl CampaignRecord {
    /// [`InsertionRecord::strip_timings`] for every insertion, and the start time left out.
    pub fn strip_timings(&mut self) {
        for r in &mut self.insertions {
            r.strip_timings();
        }
        if let Some(run) = &mut self.run {
            run.strip_timings();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outcomes_display_in_words_not_debug_form() {
        let cases = [
            (Outcome::Inserted, "inserted"),
            (
                Outcome::ErrorZone { force: 12.345, limit: 10.0 },
                "stopped in the error zone (F = 12.35 N >= limit 10.00 N)",
            ),
            (Outcome::StepBudgetExhausted { budget: 300 }, "step budget of 300 motions exhausted"),
            (
                Outcome::CellFault(CellFault { kind: FaultKind::SensorStale, message: "no sample".into() }),
                "cell fault: no sample (sensor stale)",
            ),
            (
                Outcome::LimitCycle { visits: 4, recoveries: 2 },
                "stuck in a limit cycle (the same pose 4 times, 2 recoveries tried)",
            ),
            (Outcome::SearchExhausted { radius_m: 0.005 }, "hole not found within the search radius of 5.00 mm"),
        ];
        for (o, want) in cases {
            assert_eq!(o.to_string(), want);
            assert!(!o.to_string().contains('{'), "{o}");
        }
    }

    #[test]
    fn a_cell_fault_keeps_its_kind_and_reads_old_records() {
        let e = CellError::RobotLinkLost { silent_ms: 120, watchdog_ms: 100 };
        let o = Outcome::CellFault(CellFault::new("move Z-", &e));
        let json = serde_json::to_string(&o).unwrap();
        assert!(json.contains("\"robot-link-lost\""), "{json}");
        assert_eq!(serde_json::from_str::<Outcome>(&json).unwrap(), o);
        // A record of an earlier version: the message only.
        let old: Outcome = serde_json::from_str(r#"{"kind":"cell-fault","detail":"sensor saturated"}"#).unwrap();
        let Outcome::CellFault(f) = old else { panic!("{old:?}") };
        assert_eq!((f.kind, f.message.as_str()), (FaultKind::Unclassified, "sensor saturated"));
    }
}
