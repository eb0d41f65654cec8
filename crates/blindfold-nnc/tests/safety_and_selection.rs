//! The controller with scripted sensors: the error zone, free space, the insertion axis and the
//! end condition, without a simulator.

use blindfold_core::doubles::{RecordingRobot, ScriptedSensor};
use blindfold_core::record::{Outcome, Zone};
use blindfold_core::{CellError, ForceSensor, Geometry, PrimitiveMotion, SplitCell, Wrench};
use blindfold_nnc::{Controller, InsertionMeta, Knowledge, NncConfig, Pkb};

mod common;
use common::{meta, pkb_knowledge};

fn setup() -> (Controller, Knowledge) {
    let cfg = NncConfig::paper();
    let kb = pkb_knowledge(&cfg);
    (Controller::new(cfg), kb)
}

#[test]
fn force_limit_at_the_first_reading_stops_before_any_motion_and_learns_nothing() {
    let (c, mut kb) = setup();
    let limit = c.config().selection().force_limit_n;
    let sensor = ScriptedSensor::new(vec![Wrench::new([0.0, 0.0, limit * 1.01], [0.0; 3])]);
    let mut cell = SplitCell { robot: RecordingRobot::default(), sensor };
    let run = c.insert(&mut cell, &mut kb, &meta()).unwrap();
    assert!(matches!(run.outcome, Outcome::ErrorZone { .. }), "{:?}", run.outcome);
    assert!(cell.robot.moves.is_empty(), "no motion in the error zone");
    assert!(run.learned.is_empty() && kb.learned().is_empty());
    assert_eq!(run.trace.len(), 1);
    assert_eq!(run.trace[0].zone, Zone::Error);
}

#[test]
fn force_limit_after_a_motion_stops_within_that_step_and_learns_nothing() {
    let (c, mut kb) = setup();
    let limit = c.config().selection().force_limit_n;
    // Free space, then a hard contact above F_limit after the first motion.
    let sensor = ScriptedSensor::new(vec![Wrench::ZERO, Wrench::new([limit, 0.0, 0.0], [0.0; 3])]);
    let mut cell = SplitCell { robot: RecordingRobot::default(), sensor };
    let run = c.insert(&mut cell, &mut kb, &meta()).unwrap();
    assert!(matches!(run.outcome, Outcome::ErrorZone { force, .. } if force >= limit), "{:?}", run.outcome);
    assert_eq!(cell.robot.moves.len(), 1, "stopped within one step");
    assert_eq!(run.trace.last().unwrap().zone, Zone::Error);
    assert!(kb.learned().is_empty());
}

/// A sensor that saturates after `ok` readings.
struct SaturatingSensor {
    ok: usize,
}

impl ForceSensor for SaturatingSensor {
    fn read_wrench(&mut self) -> Result<Wrench, CellError> {
        if self.ok == 0 {
            return Err(CellError::Saturated { component: "fz", value: 66.7, range: 66.7 });
        }
        self.ok -= 1;
        Ok(Wrench::ZERO)
    }
}

#[test]
fn saturation_is_the_error_zone_not_a_clipped_reading() {
    let (c, mut kb) = setup();
    let mut cell = SplitCell { robot: RecordingRobot::default(), sensor: SaturatingSensor { ok: 3 } };
    let run = c.insert(&mut cell, &mut kb, &meta()).unwrap();
    assert!(matches!(run.outcome, Outcome::ErrorZone { .. }), "{:?}", run.outcome);
    assert_eq!(cell.robot.moves.len(), 3);
    assert!(kb.learned().is_empty());
}

#[test]
fn a_reading_beyond_the_configured_range_is_the_error_zone() {
    let (c, mut kb) = setup();
    let r = c.scaling().ranges();
    let sensor = ScriptedSensor::new(vec![Wrench::ZERO, Wrench::new([0.0; 3], [0.0, 0.0, r[5] * 1.5])]);
    let mut cell = SplitCell { robot: RecordingRobot::default(), sensor };
    let run = c.insert(&mut cell, &mut kb, &meta()).unwrap();
    assert!(matches!(run.outcome, Outcome::ErrorZone { .. }), "{:?}", run.outcome);
    assert!(kb.learned().is_empty());
}

#[test]
fn free_space_all_the_way_is_fifty_z_minus_steps_and_nothing_learned() {
    let (c, mut kb) = setup();
    let mut cell = SplitCell { robot: RecordingRobot::default(), sensor: ScriptedSensor::new(vec![]) };
    let run = c.insert(&mut cell, &mut kb, &meta()).unwrap();
    assert!(run.success());
    assert_eq!(run.total_motions, 50);
    assert_eq!(run.alignment_motions, 0);
    assert!(run.trace.iter().all(|s| s.motion == Some(PrimitiveMotion::ZMinus) && !s.learned));
    assert!(kb.learned().is_empty());
}

#[test]
fn a_contact_relieved_by_a_lateral_motion_is_learned_with_provenance() {
    let (c, mut kb) = setup();
    // The shipped PKB's X+ pattern as a reading: the network predicts X+; the force then vanishes.
    let pkb = Pkb::shipped().unwrap();
    let x_plus = c.scaling().sensor_wrench(&pkb.entries[PrimitiveMotion::XPlus.index()].pattern);
    let sensor = ScriptedSensor::new(vec![x_plus, Wrench::ZERO]);
    let mut cell = SplitCell { robot: RecordingRobot::default(), sensor };
    let run = c.insert(&mut cell, &mut kb, &meta()).unwrap();
    assert!(run.success());
    assert_eq!(run.trace[0].motion, Some(PrimitiveMotion::XPlus));
    assert!(run.trace[0].learned && run.trace[0].zone == Zone::Learning);
    assert_eq!(run.learned.len(), 1);
    assert_eq!(kb.learned().len(), 1);
    match &kb.learned()[0].provenance {
        blindfold_core::record::Provenance::Learned { insertion, geometry, step } => {
            assert_eq!((*insertion, *geometry, *step), (1, Geometry::Circular, 0));
        }
        p => panic!("{p:?}"),
    }
}

#[test]
fn learning_off_never_learns() {
    let (c, mut kb) = setup();
    let pkb = Pkb::shipped().unwrap();
    let x_plus = c.scaling().sensor_wrench(&pkb.entries[PrimitiveMotion::XPlus.index()].pattern);
    let sensor = ScriptedSensor::new(vec![x_plus, Wrench::ZERO]);
    let mut cell = SplitCell { robot: RecordingRobot::default(), sensor };
    let m = InsertionMeta { learning: false, ..meta() };
    let run = c.insert(&mut cell, &mut kb, &m).unwrap();
    assert!(run.success());
    assert!(run.learned.is_empty() && kb.learned().is_empty());
}

#[test]
fn a_z_plus_retreat_that_relieves_the_contact_is_not_learned_and_counts_back() {
    let (c, mut kb) = setup();
    let pkb = Pkb::shipped().unwrap();
    let z_plus = c.scaling().sensor_wrench(&pkb.entries[PrimitiveMotion::ZPlus.index()].pattern);
    let sensor = ScriptedSensor::new(vec![z_plus, Wrench::ZERO]);
    let mut cell = SplitCell { robot: RecordingRobot::default(), sensor };
    let run = c.insert(&mut cell, &mut kb, &meta()).unwrap();
    assert_eq!(run.trace[0].motion, Some(PrimitiveMotion::ZPlus));
    assert!(!run.trace[0].learned);
    assert!(kb.learned().is_empty());
    // Net descent: the Z+ step is made good by one more Z- step.
    assert!(run.success());
    assert_eq!(run.total_motions, 52);
    assert_eq!(run.alignment_motions, 1);
}

#[test]
fn the_step_budget_ends_a_run_that_never_gets_there_as_a_failure() {
    let (c, mut kb) = setup();
    let pkb = Pkb::shipped().unwrap();
    let x_plus = c.scaling().sensor_wrench(&pkb.entries[PrimitiveMotion::XPlus.index()].pattern);
    // The contact never goes away.
    let sensor = ScriptedSensor::new(vec![x_plus]);
    let mut cell = SplitCell { robot: RecordingRobot::default(), sensor };
    let run = c.insert(&mut cell, &mut kb, &meta()).unwrap();
    assert!(!run.success());
    assert!(matches!(run.outcome, Outcome::StepBudgetExhausted { budget: 300 }));
    assert_eq!(run.total_motions, 300);
}

/// A cell for teaching: every trial starts fine, the sensor plays a script.
struct TeachCell(SplitCell<RecordingRobot, ScriptedSensor>);

impl blindfold_core::Robot for TeachCell {
    fn move_relative(&mut self, inc: &blindfold_core::PoseIncrement) -> Result<(), CellError> {
        self.0.move_relative(inc)
    }
}

impl ForceSensor for TeachCell {
    fn read_wrench(&mut self) -> Result<Wrench, CellError> {
        self.0.read_wrench()
    }
}

impl blindfold_core::Workcell for TeachCell {
    fn begin_trial(&mut self, _: &blindfold_core::TrialSetup) -> Result<(), CellError> {
        Ok(())
    }
}

#[test]
fn teaching_never_keeps_a_reading_in_the_error_zone_even_at_the_target() {
    let cfg = NncConfig::paper();
    let scaling = blindfold_nnc::Scaling::new(cfg.sensor());
    let depth = cfg.teach().insert_depth_steps;
    // X+ is taught first: descend into the hole in free space, then push X-. The first push
    // reading has fx at 0.3 of the range (the target is far lower) but my at 0.9 of its range:
    // F = 0.95 R_f, above F_limit = 0.8 R_f.
    let mut script = vec![Wrench::ZERO; depth];
    script.push(scaling.sensor_wrench(&[0.65, 0.5, 0.5, 0.5, 0.95, 0.5]));
    let mut cell = TeachCell(SplitCell { robot: RecordingRobot::default(), sensor: ScriptedSensor::new(script) });
    let e = blindfold_nnc::teach_pkb(&mut cell, &cfg, 1, "scripted").unwrap_err();
    assert!(matches!(e, blindfold_nnc::TeachError::ForceLimit { motion: PrimitiveMotion::XPlus, .. }), "{e}");
    assert_eq!(cell.0.robot.moves.len(), depth + 1, "stopped at the first push in the error zone");
}

#[test]
fn with_tare_on_a_first_reading_in_the_error_zone_is_not_tared_away() {
    let cfg = NncConfig::from_toml_str("[sensor]\ntare = true\n").unwrap();
    let limit = cfg.selection().force_limit_n;
    let mut kb = pkb_knowledge(&cfg);
    // The load never changes: tared, every later reading would look like free space.
    let w = Wrench::new([0.0, 0.0, limit * 1.05], [0.0; 3]);
    let mut cell = SplitCell { robot: RecordingRobot::default(), sensor: ScriptedSensor::new(vec![w]) };
    let run = Controller::new(cfg).insert(&mut cell, &mut kb, &meta()).unwrap();
    assert!(matches!(run.outcome, Outcome::ErrorZone { force, .. } if force >= limit), "{:?}", run.outcome);
    assert!(cell.robot.moves.is_empty(), "no motion in the error zone");
    assert!(kb.learned().is_empty());
}
