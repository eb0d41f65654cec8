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
//! # Free increments (the spiral-search baseline)
//! A policy may command a free Cartesian increment instead of a primitive
//! ([`crate::policy::Action::free`], used by [`crate::spiral`]). It is booked like a primitive so
//! that every policy is counted by the same rules: one increment is **one motion** (one robot
//! command and one reading, as one primitive), counted as an alignment motion unless the primitive
//! it is booked as is Z-; the net descent is the commanded depth in whole linear steps,
//! `floor(-z / linear_step)`, which for primitive Z steps is exactly the count above. The
//! [`InsertionRun::path_length_m`] sums the commanded translations of every motion, primitive or
//! free, so path length compares like for like too. A search policy that covers its whole
//! search area without finding the hole says so ([`PolicyError::SearchExhausted`]) and the run
//! ends with [`Outcome::SearchExhausted`].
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
use crate::policy::{self, Observation, Policy, PolicyError, StepContext, Transition};
use crate::selection;
use blindfold_core::record::{CellFault, CommandedPose, InsertionRecord, Outcome, PatternRecord, TraceStep, Zone};
use blindfold_core::{
    CellError, FaultKind, ForceSensor, Geometry, GroundTruth, PoseIncrement, PrimitiveMotion, Robot, Wrench,
};
use std::collections::HashMap;
use std::time::{Duration, Instant};

/// Errors that abort an insertion without a record (the cell's own errors end the run with an
/// [`Outcome`] instead).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ControllerError {
    /// The network failed (e.g. an untrained network).
    #[error(transparent)]
    Knowledge(#[from] KnowledgeError),
    /// The policy failed.
    #[error(transparent)]
    Policy(#[from] PolicyError),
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
    /// Seed for anything random a policy does (the trial's seed in a campaign).
    pub seed: u64,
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
    /// Length of the commanded path: the sum of the translations of every motion, m.
    pub path_length_m: f64,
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
            link: None,
            trace: self.trace,
            run: None,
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
/// let meta = InsertionMeta { index: 1, geometry: Geometry::Circular, learning: true, seed: 1 };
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
    Ok(Observation),
    Saturated { force: f64 },
    Fault(CellFault),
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
                    Ok(pattern) => Read::Ok(Observation { wrench, force_n: force, pattern }),
                    Err(PatternError::OutOfRange { .. }) => Read::Saturated { force },
                    Err(e) => Read::Fault(CellFault { kind: FaultKind::InvalidReading, message: e.to_string() }),
                }
            }
            Err(CellError::Saturated { value, range, .. }) => {
                // The true load is at least the saturated component: F >= |value| / range * R_f.
                let force = value.abs() / range * self.scaling.force_range_n();
                Read::Saturated { force }
            }
            Err(e) => Read::Fault(CellFault::new("", &e)),
        }
    }

    /// Runs one insertion on `cell`, learning into `knowledge` when `meta.learning` is on, with
    /// the policy the configuration names (`policy.kind`, [`crate::policy::for_config`]).
    ///
    /// The cell is assumed to be at the approach pose, in free space. Cell errors end the run
    /// with an [`Outcome`] (the record is still returned); only a network failure is an `Err`.
    pub fn insert<C: Robot + ForceSensor>(
        &self,
        cell: &mut C,
        knowledge: &mut Knowledge,
        meta: &InsertionMeta,
    ) -> Result<InsertionRun, ControllerError> {
        let mut policy = policy::for_config(&self.cfg, knowledge);
        self.insert_with(cell, policy.as_mut(), meta)
    }

    /// The insertion loop with any [`Policy`]. One step, top to bottom (Fig. 8):
    /// read; error zone (stop, or lift and retry); limit cycle (lift and retry, or stop);
    /// decide; move; read; select and learn; record.
    pub fn insert_with<C: Robot + ForceSensor>(
        &self,
        cell: &mut C,
        policy: &mut dyn Policy,
        meta: &InsertionMeta,
    ) -> Result<InsertionRun, ControllerError> {
        let sel = *self.cfg.selection();
        let ins = *self.cfg.insertion();
        // The clock of the trace's step times (`TraceStep::time_s`).
        let started = Instant::now();
        let mut run = InsertionRun {
            meta: *meta,
            outcome: Outcome::StepBudgetExhausted { budget: ins.step_budget },
            learned: Vec::new(),
            alignment_motions: 0,
            total_motions: 0,
            path_length_m: 0.0,
            processing_time: Duration::ZERO,
            peak_force_n: 0.0,
            trace: Vec::new(),
        };
        policy.begin(meta);
        let bias = match self.tare(cell, &mut run) {
            Some(b) => b,
            None => return Ok(run),
        };
        let mut now = match self.read(cell, &bias) {
            Read::Ok(obs) => obs,
            Read::Saturated { force } => {
                run.peak_force_n = force;
                run.trace.push(error_step(0, Wrench::ZERO, force, &[0.0; 6], started));
                run.outcome = Outcome::ErrorZone { force, limit: sel.force_limit_n };
                return Ok(run);
            }
            Read::Fault(e) => {
                run.outcome = Outcome::CellFault(e);
                return Ok(run);
            }
        };
        run.peak_force_n = now.force_n;
        let mut ctx = StepContext { step: 0, commanded: [0.0; 6], net_descent: 0 };
        let mut visits: HashMap<[i64; 6], usize> = HashMap::new();
        let mut recoveries = 0;
        let target = ins.end_condition_z_steps as i64;
        loop {
            ctx.step = run.trace.len();
            if ctx.net_descent >= target {
                run.outcome = Outcome::Inserted;
                break;
            }
            if run.total_motions >= ins.step_budget {
                run.outcome = Outcome::StepBudgetExhausted { budget: ins.step_budget };
                break;
            }
            // The two stops a lift can recover from: the error zone and a limit cycle.
            let stop = if selection::is_error(&sel, now.force_n) {
                // A reading after a motion is already in the trace as that step's error zone.
                if run.trace.last().is_none_or(|s| s.zone != Zone::Error) {
                    run.trace.push(error_step(ctx.step, now.wrench, now.force_n, &ctx.commanded, started));
                }
                Some(Outcome::ErrorZone { force: now.force_n, limit: sel.force_limit_n })
            } else if ins.limit_cycle_visits > 0 {
                let v = visits.entry(pose_key(&ctx.commanded)).or_insert(0);
                *v += 1;
                (*v >= ins.limit_cycle_visits).then_some(Outcome::LimitCycle { visits: *v, recoveries })
            } else {
                None
            };
            if let Some(outcome) = stop {
                if recoveries < ins.recovery_attempts {
                    recoveries += 1;
                    match self.lift(cell, &bias, &mut run, &mut ctx, policy, started) {
                        Ok(obs) => {
                            now = obs;
                            visits.clear();
                            continue;
                        }
                        Err(outcome) => {
                            run.outcome = outcome;
                            break;
                        }
                    }
                }
                run.outcome = outcome;
                break;
            }

            let t0 = Instant::now();
            let action = match policy.decide(&now, &ctx) {
                Ok(action) => action,
                Err(PolicyError::SearchExhausted { radius_m }) => {
                    run.outcome = Outcome::SearchExhausted { radius_m };
                    break;
                }
                Err(e) => return Err(e.into()),
            };
            let mut elapsed = t0.elapsed();
            let motion = action.motion;
            let increment = action.increment(self.cfg.steps());
            if let Err(e) = cell.move_relative(&increment) {
                run.processing_time += elapsed;
                run.outcome = Outcome::CellFault(CellFault::new(&format!("move {motion}"), &e));
                break;
            }
            self.count_motion(&mut run, &mut ctx, motion, &increment, action.free.is_some());
            if !ins.settle_delay.is_zero() {
                std::thread::sleep(ins.settle_delay);
            }
            let mut trace_step = TraceStep {
                step: ctx.step,
                wrench_before: now.wrench,
                force_before: now.force_n,
                motion: Some(motion),
                wrench_after: None,
                force_after: None,
                zone: Zone::Recall,
                learned: false,
                category: action.category,
                processing_time_s: 0.0,
                step_fraction: action.step_fraction,
                rank: action.rank,
                recovery: false,
                commanded: Some(CommandedPose::from_si(&ctx.commanded)),
                time_s: None,
            };
            // The context the decision was made in (before this motion's increment).
            let decided_in = StepContext { commanded: sub(&ctx.commanded, &increment), ..ctx };
            match self.read(cell, &bias) {
                Read::Ok(after) => {
                    run.peak_force_n = run.peak_force_n.max(after.force_n);
                    let t1 = Instant::now();
                    let learned = policy.learn(&Transition {
                        before: &now,
                        action: &action,
                        after: &after,
                        context: &decided_in,
                    })?;
                    elapsed += t1.elapsed();
                    if let Some(pair) = learned.pair {
                        trace_step.learned = true;
                        run.learned.push(pair);
                    }
                    trace_step.zone = learned.verdict.zone();
                    trace_step.wrench_after = Some(after.wrench);
                    trace_step.force_after = Some(after.force_n);
                    trace_step.processing_time_s = elapsed.as_secs_f64();
                    trace_step.time_s = Some(started.elapsed().as_secs_f64());
                    run.processing_time += elapsed;
                    run.trace.push(trace_step);
                    now = after;
                    // An error-zone reading is handled at the top of the next step (stop, or
                    // lift and retry).
                }
                Read::Saturated { force: f_after } => {
                    run.peak_force_n = run.peak_force_n.max(f_after);
                    trace_step.zone = Zone::Error;
                    trace_step.force_after = Some(f_after);
                    trace_step.processing_time_s = elapsed.as_secs_f64();
                    trace_step.time_s = Some(started.elapsed().as_secs_f64());
                    run.processing_time += elapsed;
                    run.trace.push(trace_step);
                    run.outcome = Outcome::ErrorZone { force: f_after, limit: sel.force_limit_n };
                    break;
                }
                Read::Fault(e) => {
                    trace_step.processing_time_s = elapsed.as_secs_f64();
                    trace_step.time_s = Some(started.elapsed().as_secs_f64());
                    run.processing_time += elapsed;
                    run.trace.push(trace_step);
                    run.outcome = Outcome::CellFault(e);
                    break;
                }
            }
        }
        Ok(run)
    }

    /// The tare of `sensor.tare`: the bias to subtract, or `None` when the run already ended
    /// (a first reading in the error zone, a fault).
    fn tare<C: ForceSensor>(&self, cell: &mut C, run: &mut InsertionRun) -> Option<Wrench> {
        if !self.cfg.sensor().tare() {
            return Some(Wrench::ZERO);
        }
        let sel = self.cfg.selection();
        let raw = cell.read_wrench();
        // The reading the bias is taken from must be out of the error zone itself: taring away a
        // load at F_limit would let the controller push on with the sensor at its limit.
        let tare_force = match &raw {
            Ok(w) => Some(self.scaling.force(&self.scaling.at_tcp(w))),
            Err(CellError::Saturated { value, range, .. }) => Some(value.abs() / range * self.scaling.force_range_n()),
            Err(_) => None,
        };
        if let Some(force) = tare_force.filter(|&f| selection::is_error(sel, f)) {
            run.peak_force_n = force;
            run.trace.push(error_step(0, Wrench::ZERO, force, &[0.0; 6], Instant::now()));
            run.outcome = Outcome::ErrorZone { force, limit: sel.force_limit_n };
            return None;
        }
        match raw {
            Ok(w) => Some(w),
            Err(e) => {
                run.outcome = Outcome::CellFault(CellFault::new("tare", &e));
                None
            }
        }
    }

    fn count_motion(
        &self,
        run: &mut InsertionRun,
        ctx: &mut StepContext,
        motion: PrimitiveMotion,
        inc: &PoseIncrement,
        free: bool,
    ) {
        run.total_motions += 1;
        if motion.is_alignment() {
            run.alignment_motions += 1;
        }
        let [dx, dy, dz] = inc.translation_m();
        run.path_length_m += (dx * dx + dy * dy + dz * dz).sqrt();
        for (c, d) in ctx.commanded.iter_mut().zip(inc.components()) {
            *c += d;
        }
        match motion {
            // A free increment's depth is its commanded Z in whole linear steps (the 1e-9 absorbs
            // the rounding of a sum of increments; see the module docs).
            _ if free => {
                ctx.net_descent = (-ctx.commanded[2] / self.cfg.steps().linear_m() + 1e-9).floor() as i64;
            }
            PrimitiveMotion::ZMinus => ctx.net_descent += 1,
            PrimitiveMotion::ZPlus => ctx.net_descent -= 1,
            _ => {}
        }
    }

    /// Recovery: lift with Z+ primitive steps (`insertion.recovery_lift_steps`, fewer when the
    /// budget ends first), each recorded as a recovery step, then hand back the reading. The
    /// lift is the paper's "repositioning" done by the controller itself; a reading still in the
    /// error zone after the lift, a fault or the budget end the run.
    fn lift<C: Robot + ForceSensor>(
        &self,
        cell: &mut C,
        bias: &Wrench,
        run: &mut InsertionRun,
        ctx: &mut StepContext,
        policy: &mut dyn Policy,
        started: Instant,
    ) -> Result<Observation, Outcome> {
        let sel = self.cfg.selection();
        let ins = self.cfg.insertion();
        let inc = PrimitiveMotion::ZPlus.increment(self.cfg.steps());
        let mut last = None;
        for _ in 0..ins.recovery_lift_steps {
            if run.total_motions >= ins.step_budget {
                return Err(Outcome::StepBudgetExhausted { budget: ins.step_budget });
            }
            cell.move_relative(&inc).map_err(|e| Outcome::CellFault(CellFault::new("recovery lift", &e)))?;
            self.count_motion(run, ctx, PrimitiveMotion::ZPlus, &inc, false);
            let obs = match self.read(cell, bias) {
                Read::Ok(obs) => obs,
                Read::Saturated { force } => return Err(Outcome::ErrorZone { force, limit: sel.force_limit_n }),
                Read::Fault(e) => return Err(Outcome::CellFault(e)),
            };
            run.peak_force_n = run.peak_force_n.max(obs.force_n);
            run.trace.push(TraceStep {
                step: run.trace.len(),
                wrench_before: last.map_or(obs.wrench, |o: Observation| o.wrench),
                force_before: last.map_or(obs.force_n, |o: Observation| o.force_n),
                motion: Some(PrimitiveMotion::ZPlus),
                wrench_after: Some(obs.wrench),
                force_after: Some(obs.force_n),
                zone: Zone::Recall,
                learned: false,
                category: None,
                processing_time_s: 0.0,
                step_fraction: 1.0,
                rank: 0,
                recovery: true,
                commanded: Some(CommandedPose::from_si(&ctx.commanded)),
                time_s: Some(started.elapsed().as_secs_f64()),
            });
            last = Some(obs);
        }
        let obs = last.expect("recovery_lift_steps > 0");
        if selection::is_error(sel, obs.force_n) {
            return Err(Outcome::ErrorZone { force: obs.force_n, limit: sel.force_limit_n });
        }
        policy.recovered();
        Ok(obs)
    }
}

fn pose_key(p: &[f64; 6]) -> [i64; 6] {
    p.map(|v| (v * 1e6).round() as i64)
}

fn sub(p: &[f64; 6], inc: &PoseIncrement) -> [f64; 6] {
    let c = inc.components();
    std::array::from_fn(|i| p[i] - c[i])
}

fn error_step(step: usize, wrench: Wrench, force: f64, commanded: &[f64; 6], started: Instant) -> TraceStep {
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
        step_fraction: 1.0,
        rank: 0,
        recovery: false,
        commanded: Some(CommandedPose::from_si(commanded)),
        time_s: Some(started.elapsed().as_secs_f64()),
    }
}
