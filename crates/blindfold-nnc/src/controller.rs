//! The insertion loop (paper sections 5, 6.1): read, predict, move, settle, read, select, learn.
//!
//! [`Controller::insert`] is generic over `Robot + ForceSensor` only: it cannot reach the cell's
//! ground truth or the trial's offset. It returns an [`InsertionRun`]; the campaign harness adds
//! what only it knows (offset, ground truth) to make an
//! [`InsertionRecord`].
//!
//! # End condition (section 7)
//! "3/4 of the body of the peg inside the hole ... represented 50 motion steps in the -Z assembly
//! direction." We count the **net descent**: each Z- step counts +1 and each Z+ step -1, and the
//! insertion ends when the net count reaches `end_condition_z_steps`. A Z+ retreat undoes a Z-
//! step's depth, so counting only Z- steps would stop short of 3/4 inserted after retreats; the
//! paper's rows 15-16 (85 = 25 alignment + 60 Z-, of which 14-15 were Z+) show the same
//! bookkeeping: about 50 Z- net of the Z+ retreats. Lateral and angular motions do not change the
//! count. A step budget (`step_budget`, default 300 motions) ends a run that does not get there:
//! that is a failure.
//!
//! # Trace wrenches
//! The wrenches in the trace are the ones the controller used: tared if `sensor.tare` is on, and
//! with moments about the tool centre point ([`crate::pattern`]).
//!
//! # Error zone
//! A reading with `F >= F_limit` (before or after a motion) stops the insertion at once, learns
//! nothing, and reports [`Outcome::ErrorZone`]: the arm needs repositioning. A sensor that reports
//! saturation ([`CellError::Saturated`]) is in the error zone too (its true F is at least the
//! saturated component, and F_limit is at most the range). Any other cell error ends the run with
//! [`Outcome::CellFault`].

use crate::config::NncConfig;
use crate::knowledge::{Knowledge, KnowledgeError};
use crate::pattern::{PatternError, Scaling};
use crate::selection::{self, Verdict};
use blindfold_core::record::{InsertionRecord, Outcome, PatternRecord, Provenance, TraceStep, Zone};
use blindfold_core::{CellError, ForceSensor, Geometry, GroundTruth, PrimitiveMotion, Robot, Wrench};
use std::time::{Duration, Instant};

/// Errors that abort an insertion without a record (the cell's own errors end the run with an
/// [`Outcome`] instead).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ControllerError {
    /// The network failed (e.g. an untrained network).
    #[error(transparent)]
    Knowledge(#[from] KnowledgeError),
}

/// What the operator tells the controller about an insertion: labels for the record and the
/// provenance of learned patterns, and whether learning is on. Nothing about where the hole is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InsertionMeta {
    /// Insertion number in its campaign, 1-based.
    pub index: usize,
    /// The parts being assembled (recorded with learned patterns, as Table 1's geometry column).
    pub geometry: Geometry,
    /// On-line learning enabled.
    pub learning: bool,
}

/// The controller's account of one insertion.
#[derive(Debug, Clone, PartialEq)]
pub struct InsertionRun {
    /// What the operator said.
    pub meta: InsertionMeta,
    /// How it ended.
    pub outcome: Outcome,
    /// Patterns learned, in order.
    pub learned: Vec<PatternRecord>,
    /// Motions other than Z-.
    pub alignment_motions: usize,
    /// All motions.
    pub total_motions: usize,
    /// Controller time: scaling, predict, select, learn (no motion, no settling).
    pub processing_time: Duration,
    /// Largest F read, N-equivalent.
    pub peak_force_n: f64,
    /// Every step.
    pub trace: Vec<TraceStep>,
}

impl InsertionRun {
    /// Whether the end condition was reached.
    pub fn success(&self) -> bool {
        matches!(self.outcome, Outcome::Inserted)
    }

    /// The record, with what only the harness knows: the start offset and the ground truth.
    pub fn into_record(
        self,
        offset_mm: [f64; 2],
        offset_deg: f64,
        ground_truth: Option<GroundTruth>,
    ) -> InsertionRecord {
        let success = self.success();
        InsertionRecord {
            index: self.meta.index,
            geometry: self.meta.geometry,
            offset_mm,
            offset_deg,
            learning: self.meta.learning,
            new_patterns: self.learned.len(),
            learned_motions: self.learned.iter().map(|r| r.motion).collect(),
            alignment_motions: self.alignment_motions,
            total_motions: self.total_motions,
            processing_time_s: self.processing_time.as_secs_f64(),
            peak_force_n: self.peak_force_n,
            success,
            outcome: self.outcome,
            ground_truth,
            trace: self.trace,
        }
    }
}

/// Result of one controller decision ([`Controller::decide`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    /// The motion to make.
    pub motion: PrimitiveMotion,
    /// The ARTa category that predicted it.
    pub category: usize,
}

/// The neural network controller.
///
/// ```
/// use blindfold_core::doubles::{RecordingRobot, ScriptedSensor};
/// use blindfold_core::{Geometry, SplitCell};
/// use blindfold_nnc::{Controller, InsertionMeta, Knowledge, NncConfig, Pkb};
///
/// let config = NncConfig::default();
/// let mut knowledge = Knowledge::from_pkb(&Pkb::shipped()?, config.network())?;
/// // A cell that never touches anything: the PKB says Z- in free space, 50 times.
/// let mut cell = SplitCell { robot: RecordingRobot::default(), sensor: ScriptedSensor::new(vec![]) };
/// let meta = InsertionMeta { index: 1, geometry: Geometry::Circular, learning: true };
/// let run = Controller::new(config).insert(&mut cell, &mut knowledge, &meta)?;
/// assert!(run.success());
/// assert_eq!(run.total_motions, 50);
/// assert!(run.learned.is_empty(), "nothing is learned in free space");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct Controller {
    cfg: NncConfig,
    scaling: Scaling,
}

enum Read {
    Ok { wrench: Wrench, force: f64, pattern: [f64; 6] },
    Saturated { force: f64 },
    Fault(String),
}

impl Controller {
    /// A controller with a validated configuration.
    pub fn new(cfg: NncConfig) -> Self {
        Controller { scaling: Scaling::new(cfg.sensor()), cfg }
    }

    /// The configuration.
    pub fn config(&self) -> &NncConfig {
        &self.cfg
    }

    /// The scaling.
    pub fn scaling(&self) -> &Scaling {
        &self.scaling
    }

    /// One decision: predict the motion for a pattern (the hot path the benches time).
    pub fn decide(&self, knowledge: &Knowledge, pattern: &[f64; 6]) -> Result<Decision, KnowledgeError> {
        let r = knowledge.predict(pattern)?;
        Ok(Decision { motion: r.motion, category: r.category })
    }

    fn read<S: ForceSensor>(&self, sensor: &mut S, bias: &Wrench) -> Read {
        match sensor.read_wrench() {
            Ok(raw) => {
                let wrench = self.scaling.at_tcp(&(raw - *bias));
                let force = self.scaling.force(&wrench);
                match self.scaling.pattern(&wrench) {
                    Ok(pattern) => Read::Ok { wrench, force, pattern },
                    Err(PatternError::OutOfRange { .. }) => Read::Saturated { force },
                    Err(e) => Read::Fault(e.to_string()),
                }
            }
            Err(CellError::Saturated { value, range, .. }) => {
                // The true load is at least the saturated component: F >= |value| / range * R_f.
                let force = value.abs() / range * self.scaling.force_range_n();
                Read::Saturated { force }
            }
            Err(e) => Read::Fault(e.to_string()),
        }
    }

    /// Runs one insertion on `cell`, learning into `knowledge` when `meta.learning` is on.
    ///
    /// The cell is assumed to be at the approach pose, in free space. Cell errors end the run
    /// with an [`Outcome`] (the record is still returned); only a network failure is an `Err`.
    pub fn insert<C: Robot + ForceSensor>(
        &self,
        cell: &mut C,
        knowledge: &mut Knowledge,
        meta: &InsertionMeta,
    ) -> Result<InsertionRun, ControllerError> {
        let sel = *self.cfg.selection();
        let ins = *self.cfg.insertion();
        let mut run = InsertionRun {
            meta: *meta,
            outcome: Outcome::StepBudgetExhausted { budget: ins.step_budget },
            learned: Vec::new(),
            alignment_motions: 0,
            total_motions: 0,
            processing_time: Duration::ZERO,
            peak_force_n: 0.0,
            trace: Vec::new(),
        };
        let mut bias = Wrench::ZERO;
        if self.cfg.sensor().tare() {
            let raw = cell.read_wrench();
            // The reading the bias is taken from must be out of the error zone itself: taring
            // away a load at F_limit would let the controller push on with the sensor at its limit.
            let tare_force = match &raw {
                Ok(w) => Some(self.scaling.force(&self.scaling.at_tcp(w))),
                Err(CellError::Saturated { value, range, .. }) => {
                    Some(value.abs() / range * self.scaling.force_range_n())
                }
                Err(_) => None,
            };
            if let Some(force) = tare_force.filter(|&f| selection::is_error(&sel, f)) {
                run.peak_force_n = force;
                run.trace.push(error_step(0, Wrench::ZERO, force));
                run.outcome = Outcome::ErrorZone { force, limit: sel.force_limit_n };
                return Ok(run);
            }
            match raw {
                Ok(w) => bias = w,
                Err(e) => {
                    run.outcome = Outcome::CellFault(format!("tare: {e}"));
                    return Ok(run);
                }
            }
        }
        let (mut wrench, mut force, mut pattern) = match self.read(cell, &bias) {
            Read::Ok { wrench, force, pattern } => (wrench, force, pattern),
            Read::Saturated { force, .. } => {
                run.peak_force_n = force;
                run.trace.push(error_step(0, Wrench::ZERO, force));
                run.outcome = Outcome::ErrorZone { force, limit: sel.force_limit_n };
                return Ok(run);
            }
            Read::Fault(e) => {
                run.outcome = Outcome::CellFault(e);
                return Ok(run);
            }
        };
        run.peak_force_n = force;
        let mut net_descent: i64 = 0;
        let target = ins.end_condition_z_steps as i64;
        loop {
            let step = run.trace.len();
            if net_descent >= target {
                run.outcome = Outcome::Inserted;
                break;
            }
            if run.total_motions >= ins.step_budget {
                run.outcome = Outcome::StepBudgetExhausted { budget: ins.step_budget };
                break;
            }
            if selection::is_error(&sel, force) {
                run.trace.push(error_step(step, wrench, force));
                run.outcome = Outcome::ErrorZone { force, limit: sel.force_limit_n };
                break;
            }
            let t0 = Instant::now();
            let decision = self.decide(knowledge, &pattern)?;
            let mut elapsed = t0.elapsed();
            let motion = decision.motion;

            if let Err(e) = cell.move_relative(&motion.increment(self.cfg.steps())) {
                run.processing_time += elapsed;
                run.outcome = Outcome::CellFault(format!("move {motion}: {e}"));
                break;
            }
            run.total_motions += 1;
            if motion.is_alignment() {
                run.alignment_motions += 1;
            }
            match motion {
                PrimitiveMotion::ZMinus => net_descent += 1,
                PrimitiveMotion::ZPlus => net_descent -= 1,
                _ => {}
            }
            if !ins.settle_delay.is_zero() {
                std::thread::sleep(ins.settle_delay);
            }
            let mut trace_step = TraceStep {
                step,
                wrench_before: wrench,
                force_before: force,
                motion: Some(motion),
                wrench_after: None,
                force_after: None,
                zone: Zone::Recall,
                learned: false,
                category: Some(decision.category),
                processing_time_s: 0.0,
            };
            match self.read(cell, &bias) {
                Read::Ok { wrench: w_after, force: f_after, pattern: p_after } => {
                    run.peak_force_n = run.peak_force_n.max(f_after);
                    let t1 = Instant::now();
                    let verdict = selection::classify(&sel, force, f_after, motion, meta.learning);
                    if verdict == Verdict::Learn {
                        let provenance = Provenance::Learned { insertion: meta.index, geometry: meta.geometry, step };
                        let trained = knowledge.learn(pattern, motion, provenance.clone())?;
                        if trained.category.is_some() {
                            trace_step.learned = true;
                            run.learned.push(PatternRecord { pattern, motion, provenance });
                        }
                    }
                    elapsed += t1.elapsed();
                    trace_step.zone = verdict.zone();
                    trace_step.wrench_after = Some(w_after);
                    trace_step.force_after = Some(f_after);
                    trace_step.processing_time_s = elapsed.as_secs_f64();
                    run.processing_time += elapsed;
                    run.trace.push(trace_step);
                    if verdict == Verdict::ErrorZone {
                        run.outcome = Outcome::ErrorZone { force: f_after, limit: sel.force_limit_n };
                        break;
                    }
                    (wrench, force, pattern) = (w_after, f_after, p_after);
                }
                Read::Saturated { force: f_after } => {
                    run.peak_force_n = run.peak_force_n.max(f_after);
                    trace_step.zone = Zone::Error;
                    trace_step.force_after = Some(f_after);
                    trace_step.processing_time_s = elapsed.as_secs_f64();
                    run.processing_time += elapsed;
                    run.trace.push(trace_step);
                    run.outcome = Outcome::ErrorZone { force: f_after, limit: sel.force_limit_n };
                    break;
                }
                Read::Fault(e) => {
                    trace_step.processing_time_s = elapsed.as_secs_f64();
                    run.processing_time += elapsed;
                    run.trace.push(trace_step);
                    run.outcome = Outcome::CellFault(e);
                    break;
                }
            }
        }
        Ok(run)
    }
}

fn error_step(step: usize, wrench: Wrench, force: f64) -> TraceStep {
    TraceStep {
        step,
        wrench_before: wrench,
        force_before: force,
        motion: None,
        wrench_after: None,
        force_after: None,
        zone: Zone::Error,
        learned: false,
        category: None,
        processing_time_s: 0.0,
    }
}
