//! The insertion loop's bookkeeping with scripted cells: the tare it subtracts, the force it
//! estimates from a saturated component, the settle delay it waits, the processing time it
//! charges when a motion or a reading fails, and the one error step it records.

use blindfold_core::doubles::{RecordingRobot, ScriptedSensor};
use blindfold_core::record::{Outcome, Zone};
use blindfold_core::{CellError, FaultKind, ForceSensor, Geometry, PoseIncrement, Robot, SplitCell, Wrench};
use blindfold_nnc::config::RawConfig;
use blindfold_nnc::{Controller, InsertionMeta, NncConfig};
use std::time::{Duration, Instant};

mod common;
use common::{edited, pkb_knowledge};

/// Learning off: these tests are about the loop's bookkeeping, not about what is learned.
fn meta() -> InsertionMeta {
    InsertionMeta { learning: false, ..common::meta() }
}

/// The paper's controller with `edit` made to its file form.
fn paper_with(edit: impl FnOnce(&mut RawConfig)) -> NncConfig {
    edited(NncConfig::paper(), edit)
}

/// A sensor whose `n`-th reading (0-based) is `f(n)`.
struct FnSensor<F: FnMut(usize) -> Result<Wrench, CellError>> {
    f: F,
    n: usize,
}

impl<F: FnMut(usize) -> Result<Wrench, CellError>> ForceSensor for FnSensor<F> {
    fn read_wrench(&mut self) -> Result<Wrench, CellError> {
        let r = (self.f)(self.n);
        self.n += 1;
        r
    }
}

/// A robot that fails every motion (a drive disabled under the controller).
struct BrokenRobot;

impl Robot for BrokenRobot {
    fn move_relative(&mut self, _: &PoseIncrement) -> Result<(), CellError> {
        Err(CellError::RobotFault("drive disabled".into()))
    }
}

#[test]
fn the_controller_keeps_the_configuration_it_was_given() {
    let cfg = paper_with(|r| r.insertion.step_budget = Some(170));
    assert_ne!(cfg, NncConfig::default());
    assert_eq!(Controller::new(cfg).config(), &cfg);
}

#[test]
fn the_tare_is_subtracted_from_every_reading() {
    let cfg = paper_with(|r| {
        r.sensor.tare = Some(true);
        (r.insertion.step_budget, r.insertion.end_condition_z_steps) = (Some(3), Some(3));
    });
    assert!(cfg.sensor().tare());
    let offset = Wrench::new([1.5, -2.0, 3.0], [0.05, -0.02, 0.01]);
    let load = Wrench::new([0.0, 0.0, 4.0], [0.0; 3]);
    // The tare reading, then the same offset with a contact load on it.
    let sensor = ScriptedSensor::new(vec![offset, offset, offset + load]);
    let mut cell = SplitCell { robot: RecordingRobot::default(), sensor };
    let c = Controller::new(cfg);
    let run = c.insert(&mut cell, &mut pkb_knowledge(&cfg), &meta()).unwrap();
    let first = &run.trace[0];
    // Zero load before the first motion, the load alone after it (the tool length shifts moments
    // only, and there are no forces in x and y here).
    assert_eq!(first.wrench_before, Wrench::ZERO);
    let after = first.wrench_after.unwrap();
    assert!((after.fz_n - 4.0).abs() < 1e-12 && after.fx_n == 0.0 && after.fy_n == 0.0, "{after:?}");
    assert!((first.force_after.unwrap() - c.scaling().force(&after)).abs() < 1e-12);
}

#[test]
fn a_saturated_reading_is_charged_the_force_it_shows_at_least() {
    let cfg = NncConfig::paper();
    let c = Controller::new(cfg);
    let r_f = c.scaling().force_range_n();
    // A sensor with a 100 N range in fz reading 80 N: the load is at least 80 / 100 of the range R_f.
    let sensor = FnSensor {
        f: |n| {
            if n == 0 {
                Ok(Wrench::ZERO)
            } else {
                Err(CellError::Saturated { component: "fz", value: -80.0, range: 100.0 })
            }
        },
        n: 0,
    };
    let mut cell = SplitCell { robot: RecordingRobot::default(), sensor };
    let run = c.insert(&mut cell, &mut pkb_knowledge(&cfg), &meta()).unwrap();
    let want = 0.8 * r_f;
    assert!(
        matches!(run.outcome, Outcome::ErrorZone { force, .. } if (force - want).abs() < 1e-12),
        "{:?}",
        run.outcome
    );
    assert_eq!(run.trace.last().unwrap().force_after, Some(run.peak_force_n));
    assert!((run.peak_force_n - want).abs() < 1e-12);
}

#[test]
fn a_saturated_tare_reading_is_charged_the_force_it_shows_at_least() {
    let cfg = paper_with(|r| r.sensor.tare = Some(true));
    let c = Controller::new(cfg);
    let r_f = c.scaling().force_range_n();
    let sensor = FnSensor { f: |_| Err(CellError::Saturated { component: "fx", value: 150.0, range: 120.0 }), n: 0 };
    let mut cell = SplitCell { robot: RecordingRobot::default(), sensor };
    let run = c.insert(&mut cell, &mut pkb_knowledge(&cfg), &meta()).unwrap();
    let want = 1.25 * r_f;
    assert!(
        matches!(run.outcome, Outcome::ErrorZone { force, .. } if (force - want).abs() < 1e-12),
        "{:?}",
        run.outcome
    );
    assert!(cell.robot.moves.is_empty());
    assert!((run.peak_force_n - want).abs() < 1e-12);
}

#[test]
fn an_error_zone_after_a_motion_is_recorded_once() {
    let cfg = NncConfig::paper();
    let c = Controller::new(cfg);
    let limit = cfg.selection().force_limit_n;
    let sensor = ScriptedSensor::new(vec![Wrench::ZERO, Wrench::new([0.0, 0.0, limit * 1.2], [0.0; 3])]);
    let mut cell = SplitCell { robot: RecordingRobot::default(), sensor };
    let run = c.insert(&mut cell, &mut pkb_knowledge(&cfg), &meta()).unwrap();
    assert!(matches!(run.outcome, Outcome::ErrorZone { .. }), "{:?}", run.outcome);
    let errors = run.trace.iter().filter(|s| s.zone == Zone::Error).count();
    assert_eq!((run.trace.len(), errors), (1, 1), "{:#?}", run.trace);
    assert!(run.trace[0].motion.is_some(), "the error step is the motion that led there");
}

#[test]
fn the_settle_delay_is_waited_after_every_motion() {
    let cfg = paper_with(|r| {
        r.motion.settle_delay_s = Some(0.03);
        (r.insertion.step_budget, r.insertion.end_condition_z_steps) = (Some(4), Some(4));
    });
    let c = Controller::new(cfg);
    let mut cell = SplitCell { robot: RecordingRobot::default(), sensor: ScriptedSensor::new(vec![Wrench::ZERO]) };
    let t0 = Instant::now();
    let run = c.insert(&mut cell, &mut pkb_knowledge(&cfg), &meta()).unwrap();
    let took = t0.elapsed();
    assert_eq!(run.total_motions, 4);
    // A sleep lasts at least what it was asked for: four motions, four delays.
    assert!(took >= Duration::from_millis(120), "{took:?}");
}

#[test]
fn a_failed_motion_ends_the_run_as_a_typed_cell_fault_with_the_decision_charged() {
    let cfg = NncConfig::paper();
    let c = Controller::new(cfg);
    let mut cell = SplitCell { robot: BrokenRobot, sensor: ScriptedSensor::new(vec![Wrench::ZERO]) };
    let run = c.insert(&mut cell, &mut pkb_knowledge(&cfg), &meta()).unwrap();
    match &run.outcome {
        Outcome::CellFault(f) => {
            assert_eq!(f.kind, FaultKind::RobotFault);
            assert!(f.message.starts_with("move ") && f.message.contains("drive disabled"), "{}", f.message);
        }
        o => panic!("{o:?}"),
    }
    assert_eq!((run.total_motions, run.trace.len()), (0, 0));
    // The decision was made before the motion failed: its time is the controller's.
    assert!(run.processing_time > Duration::ZERO);
}

#[test]
fn a_failed_reading_after_a_motion_ends_the_run_with_that_step_recorded() {
    let cfg = NncConfig::paper();
    let c = Controller::new(cfg);
    let sensor = FnSensor {
        f: |n| {
            if n == 0 {
                Ok(Wrench::ZERO)
            } else {
                Err(CellError::SensorStale { what: "no datagram".into(), stale_ms: 120 })
            }
        },
        n: 0,
    };
    let mut cell = SplitCell { robot: RecordingRobot::default(), sensor };
    let run = c.insert(&mut cell, &mut pkb_knowledge(&cfg), &meta()).unwrap();
    assert!(matches!(&run.outcome, Outcome::CellFault(f) if f.kind == FaultKind::SensorStale), "{:?}", run.outcome);
    assert_eq!((run.total_motions, run.trace.len(), cell.robot.moves.len()), (1, 1, 1));
    assert!(run.trace[0].wrench_after.is_none());
    assert!(run.processing_time > Duration::ZERO);
    assert!((run.trace[0].processing_time_s - run.processing_time.as_secs_f64()).abs() < 1e-12);
}

/// A cell that records the increments it is given on their way to `inner`.
struct Recording<C> {
    inner: C,
    moves: Vec<PoseIncrement>,
}

impl<C: Robot> Robot for Recording<C> {
    fn move_relative(&mut self, increment: &PoseIncrement) -> Result<(), CellError> {
        self.moves.push(*increment);
        self.inner.move_relative(increment)
    }
}

impl<C: ForceSensor> ForceSensor for Recording<C> {
    fn read_wrench(&mut self) -> Result<Wrench, CellError> {
        self.inner.read_wrench()
    }
}

#[test]
fn the_path_length_is_the_sum_of_the_commanded_translations() {
    use blindfold_core::{TrialSetup, Workcell};
    let cfg = NncConfig::default();
    let mut sim = blindfold_sim::SimCell::new(blindfold_sim::SimConfig::default()).unwrap();
    sim.begin_trial(&TrialSetup::from_mm_deg(Geometry::Square, [-2.5, -2.5], 0.0, 1)).unwrap();
    let mut cell = Recording { inner: sim, moves: Vec::new() };
    let run = Controller::new(cfg).insert(&mut cell, &mut pkb_knowledge(&cfg), &meta()).unwrap();
    let moved = |axis: usize| cell.moves.iter().any(|m| m.translation_m()[axis] != 0.0);
    assert!(moved(0) && moved(1) && moved(2), "the run moved along every axis");
    let want: f64 = cell.moves.iter().map(|m| m.translation_m().iter().map(|d| d * d).sum::<f64>().sqrt()).sum();
    assert_eq!(run.total_motions, cell.moves.len());
    assert!((run.path_length_m - want).abs() < 1e-12, "{} vs {want}", run.path_length_m);
}

/// A policy that plays a fixed list of actions (then repeats the last), learning nothing.
struct Scripted {
    actions: Vec<blindfold_nnc::policy::Action>,
    at: usize,
}

impl blindfold_nnc::policy::Policy for Scripted {
    fn name(&self) -> &'static str {
        "scripted"
    }
    fn begin(&mut self, _: &InsertionMeta) {
        self.at = 0;
    }
    fn decide(
        &mut self,
        _: &blindfold_nnc::policy::Observation,
        _: &blindfold_nnc::policy::StepContext,
    ) -> Result<blindfold_nnc::policy::Action, blindfold_nnc::policy::PolicyError> {
        let a = self.actions[self.at.min(self.actions.len() - 1)];
        self.at += 1;
        Ok(a)
    }
    fn learn(
        &mut self,
        _: &blindfold_nnc::policy::Transition<'_>,
    ) -> Result<blindfold_nnc::policy::Learned, blindfold_nnc::policy::PolicyError> {
        Ok(blindfold_nnc::policy::Learned { verdict: blindfold_nnc::selection::Verdict::LearningOff, pair: None })
    }
}

fn action(
    motion: blindfold_core::PrimitiveMotion,
    step_fraction: f64,
    free: Option<PoseIncrement>,
) -> blindfold_nnc::policy::Action {
    blindfold_nnc::policy::Action { motion, step_fraction, category: None, rank: 0, refined: false, free }
}

/// Runs `policy` on a free-space cell with an end condition of `target` net Z- steps.
fn run_scripted(policy: &mut Scripted, target: usize) -> blindfold_nnc::InsertionRun {
    let cfg = paper_with(|r| (r.insertion.step_budget, r.insertion.end_condition_z_steps) = (Some(100), Some(target)));
    let mut cell = SplitCell { robot: RecordingRobot::default(), sensor: ScriptedSensor::new(vec![Wrench::ZERO]) };
    Controller::new(cfg).insert_with(&mut cell, policy, &meta()).unwrap()
}

#[test]
fn a_primitive_z_step_counts_one_step_of_descent_whatever_its_fraction() {
    use blindfold_core::PrimitiveMotion::ZMinus;
    // Half steps of Z-: each is one step of the end condition, as the paper counts primitives.
    let run = run_scripted(&mut Scripted { actions: vec![action(ZMinus, 0.5, None)], at: 0 }, 4);
    assert_eq!((run.outcome.clone(), run.total_motions), (Outcome::Inserted, 4));
}

#[test]
fn a_free_increment_descends_by_its_commanded_z_in_whole_steps() {
    use blindfold_core::PrimitiveMotion::ZMinus;
    let steps = NncConfig::paper().steps().linear_m();
    // Twelfths of a step straight down: 24 make two steps, though their sum is a hair short of it in
    // floating point; the loop's rounding allowance counts it whole.
    let twelfth = PoseIncrement::from_components([0.0, 0.0, -steps / 12.0, 0.0, 0.0, 0.0]);
    let sum = (0..24).fold(0.0, |z, _| z - steps / 12.0);
    assert!(-sum / steps < 2.0, "the case the allowance is for");
    let run = run_scripted(&mut Scripted { actions: vec![action(ZMinus, 1.0, Some(twelfth))], at: 0 }, 2);
    assert_eq!((run.outcome.clone(), run.total_motions), (Outcome::Inserted, 24));
}
