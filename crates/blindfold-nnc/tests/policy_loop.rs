//! The insertion loop and the default (exploring) policy with scripted sensors: limit cycles,
//! recovery, revisits, refined steps, and what is offered for learning.

use blindfold_core::doubles::{RecordingRobot, ScriptedSensor};
use blindfold_core::record::{Outcome, Zone};
use blindfold_core::{PrimitiveMotion, SplitCell, Wrench};
use blindfold_nnc::policy::{Action, ExploringNnc, Observation, Policy, StepContext, Transition};
use blindfold_nnc::{Controller, InsertionMeta, NncConfig, Pkb, Scaling};

mod common;
use common::{meta, pkb_knowledge};

/// The sensor reading that the shipped PKB's pattern for `m` was scaled from.
fn pkb_wrench(cfg: &NncConfig, m: PrimitiveMotion) -> Wrench {
    let pkb = Pkb::shipped().unwrap();
    let e = pkb.entries.iter().find(|e| e.motion == m).unwrap();
    Scaling::new(cfg.sensor()).sensor_wrench(&e.pattern)
}

fn obs(cfg: &NncConfig, m: PrimitiveMotion) -> Observation {
    let s = Scaling::new(cfg.sensor());
    let w = s.at_tcp(&pkb_wrench(cfg, m));
    Observation { wrench: w, force_n: s.force(&w), pattern: s.pattern(&w).unwrap() }
}

/// A sensor that alternates the X+ and X- PKB readings: the paper's NNC answers X+, X-, X+, ...
fn alternating(cfg: &NncConfig, n: usize) -> ScriptedSensor {
    let (a, b) = (pkb_wrench(cfg, PrimitiveMotion::XPlus), pkb_wrench(cfg, PrimitiveMotion::XMinus));
    ScriptedSensor::new((0..n).map(|i| if i % 2 == 0 { a } else { b }).collect())
}

#[test]
fn the_paper_profile_runs_a_two_cycle_to_the_step_budget() {
    let cfg = NncConfig::paper();
    let mut kb = pkb_knowledge(&cfg);
    let mut cell = SplitCell { robot: RecordingRobot::default(), sensor: alternating(&cfg, 1000) };
    let run = Controller::new(cfg).insert(&mut cell, &mut kb, &InsertionMeta { learning: false, ..meta() }).unwrap();
    assert_eq!(run.outcome, Outcome::StepBudgetExhausted { budget: 300 });
    assert_eq!(run.total_motions, 300);
}

#[test]
fn a_detected_limit_cycle_ends_early_with_its_own_outcome() {
    let text = "[policy]\nkind = \"paper\"\n[insertion]\nlimit_cycle_visits = 3\nrecovery_attempts = 0\n";
    let cfg = NncConfig::from_toml_str(text).unwrap();
    let mut kb = pkb_knowledge(&cfg);
    let mut cell = SplitCell { robot: RecordingRobot::default(), sensor: alternating(&cfg, 1000) };
    let run = Controller::new(cfg).insert(&mut cell, &mut kb, &InsertionMeta { learning: false, ..meta() }).unwrap();
    assert_eq!(run.outcome, Outcome::LimitCycle { visits: 3, recoveries: 0 });
    // Start pose, X+, back (2nd visit), X+, back (3rd visit): four motions.
    assert_eq!(run.total_motions, 4);
}

#[test]
fn a_limit_cycle_is_lifted_out_of_before_giving_up() {
    let text = "[policy]\nkind = \"paper\"\n[insertion]\nlimit_cycle_visits = 3\nrecovery_attempts = 2\nrecovery_lift_steps = 4\n";
    let cfg = NncConfig::from_toml_str(text).unwrap();
    let mut kb = pkb_knowledge(&cfg);
    let mut cell = SplitCell { robot: RecordingRobot::default(), sensor: alternating(&cfg, 1000) };
    let run = Controller::new(cfg).insert(&mut cell, &mut kb, &InsertionMeta { learning: false, ..meta() }).unwrap();
    assert!(matches!(run.outcome, Outcome::LimitCycle { recoveries: 2, .. }), "{:?}", run.outcome);
    let lifts: Vec<_> = run.trace.iter().filter(|s| s.recovery).collect();
    assert_eq!(lifts.len(), 8, "two lifts of four Z+ steps");
    assert!(lifts.iter().all(|s| s.motion == Some(PrimitiveMotion::ZPlus) && !s.learned));
}

#[test]
fn the_error_zone_is_lifted_out_of_when_recovery_is_on() {
    let cfg = NncConfig::default();
    assert!(cfg.insertion().recovery_attempts > 0);
    let limit = cfg.selection().force_limit_n;
    // Free space, a hard contact after the first motion, then free space again once lifted.
    let sensor = ScriptedSensor::new(vec![Wrench::ZERO, Wrench::new([0.0, 0.0, limit * 1.1], [0.0; 3]), Wrench::ZERO]);
    let mut kb = pkb_knowledge(&cfg);
    let mut cell = SplitCell { robot: RecordingRobot::default(), sensor };
    let run = Controller::new(cfg).insert(&mut cell, &mut kb, &meta()).unwrap();
    assert_eq!(run.outcome, Outcome::Inserted);
    assert!(run.trace.iter().any(|s| s.zone == Zone::Error), "the error-zone reading is recorded");
    let lifts = run.trace.iter().filter(|s| s.recovery).count();
    assert_eq!(lifts, cfg.insertion().recovery_lift_steps);
    assert!(run.learned.is_empty(), "nothing learned from the error zone or a lift");
}

#[test]
fn the_exploring_policy_never_commands_a_revisit_while_another_motion_is_left() {
    let cfg = NncConfig::default();
    let mut kb = pkb_knowledge(&cfg);
    let mut p = ExploringNnc::new(cfg, &mut kb);
    p.begin(&meta());
    // Pressing onto a face after one Z- step: the network's first choice, Z+, would go back to
    // the start pose, which is visited.
    let pressing = obs(&cfg, PrimitiveMotion::ZPlus);
    let after_z_minus = StepContext { step: 1, commanded: [0.0, 0.0, -0.5e-3, 0.0, 0.0, 0.0], net_descent: 1 };
    let a = p.decide(&pressing, &after_z_minus).unwrap();
    assert_ne!(a.motion, PrimitiveMotion::ZPlus);
    assert!(a.rank > 0, "an explored (next-ranked) motion");
    // From a pose not visited the first choice stands.
    let fresh = StepContext { step: 1, commanded: [1e-3, 0.0, -0.5e-3, 0.0, 0.0, 0.0], net_descent: 1 };
    assert_eq!(p.decide(&pressing, &fresh).unwrap().motion, PrimitiveMotion::ZPlus);
}

#[test]
fn a_reversal_is_made_at_half_the_step_down_to_the_smallest() {
    // The PKB's X+ and X- readings were taught against the bore's wall: mostly lateral, so the
    // default slides along them (Z-); bisection is what this test is about.
    let cfg = NncConfig::from_toml_str("[policy]\nslide_axial_ratio = 0\n").unwrap();
    let sensor = alternating(&cfg, 1000);
    let mut kb = pkb_knowledge(&cfg);
    let mut cell = SplitCell { robot: RecordingRobot::default(), sensor };
    let run = Controller::new(cfg).insert(&mut cell, &mut kb, &InsertionMeta { learning: false, ..meta() }).unwrap();
    let fractions: Vec<f64> = run.trace.iter().take(4).map(|s| s.step_fraction).collect();
    assert_eq!(fractions, [1.0, 0.5, 0.25, 0.125]);
    let x: f64 = cell.robot.moves.iter().take(4).map(|m| m.components()[0]).sum();
    assert!((x - (0.5 - 0.25 + 0.125 - 0.0625) * 1e-3).abs() < 1e-12, "bisection: {x}");
    // At the smallest step the next reversal (X+ by 0.0625 mm) would return to 0.375 mm, a pose
    // already visited: the next-ranked motion is taken instead.
    assert_ne!(run.trace[4].motion, Some(PrimitiveMotion::XPlus));
    assert!(run.trace[4].rank > 0);
}

#[test]
fn the_paper_policy_makes_every_step_at_full_size_and_rank_zero() {
    let cfg = NncConfig::paper();
    let mut kb = pkb_knowledge(&cfg);
    let mut cell = SplitCell { robot: RecordingRobot::default(), sensor: alternating(&cfg, 40) };
    let run = Controller::new(cfg).insert(&mut cell, &mut kb, &meta()).unwrap();
    assert!(run.trace.iter().all(|s| s.step_fraction == 1.0 && s.rank == 0 && !s.recovery));
}

/// A policy that owns its knowledge ([`blindfold_nnc::policy::owned_for_config`]) runs the loop as
/// the borrowing one [`Controller::insert`] makes, insertion after insertion, and hands the
/// knowledge back for inspection.
#[test]
fn an_owned_policy_runs_as_the_borrowing_one() {
    fn assert_send_sync<T: Send + Sync + ?Sized>(_: &T) {}
    for cfg in [NncConfig::default(), NncConfig::paper()] {
        let kb = pkb_knowledge(&cfg);
        let mut borrowed = kb.clone();
        let mut owned = blindfold_nnc::policy::owned_for_config(&cfg, kb);
        assert_send_sync(&owned);
        let controller = Controller::new(cfg);
        for index in 1..=2 {
            let m = InsertionMeta { index, ..meta() };
            let mut a = SplitCell { robot: RecordingRobot::default(), sensor: alternating(&cfg, 1000) };
            let mut b = SplitCell { robot: RecordingRobot::default(), sensor: alternating(&cfg, 1000) };
            let run_a = controller.insert(&mut a, &mut borrowed, &m).unwrap();
            let run_b = controller.insert_with(&mut b, owned.as_mut(), &m).unwrap();
            let motions = |r: &blindfold_nnc::InsertionRun| {
                r.trace.iter().map(|s| (s.motion, s.step_fraction, s.learned)).collect::<Vec<_>>()
            };
            assert_eq!(motions(&run_a), motions(&run_b));
            assert_eq!(run_a.outcome, run_b.outcome);
        }
        let k = owned.knowledge().expect("both policies hold knowledge");
        assert_eq!(k.categories(), borrowed.categories());
        assert_eq!(k.learned().len(), borrowed.learned().len());
    }
}

/// A sensor that alternates the Rz+ and Rz- PKB readings.
fn alternating_rz(cfg: &NncConfig, n: usize) -> ScriptedSensor {
    let (a, b) = (pkb_wrench(cfg, PrimitiveMotion::RzPlus), pkb_wrench(cfg, PrimitiveMotion::RzMinus));
    ScriptedSensor::new((0..n).map(|i| if i % 2 == 0 { a } else { b }).collect())
}

#[test]
fn rotations_are_refined_only_when_angular_refinement_is_on() {
    let run_with = |toml: &str| {
        let cfg = NncConfig::from_toml_str(toml).unwrap();
        let mut kb = pkb_knowledge(&cfg);
        let mut cell = SplitCell { robot: RecordingRobot::default(), sensor: alternating_rz(&cfg, 1000) };
        Controller::new(cfg).insert(&mut cell, &mut kb, &InsertionMeta { learning: false, ..meta() }).unwrap()
    };
    // On: the reversal Rz+ -> Rz- is made at half the step.
    let on = run_with("[policy]\nrefine_angular = true\n");
    assert_eq!(on.trace[0].motion, Some(PrimitiveMotion::RzPlus));
    assert_eq!((on.trace[1].motion, on.trace[1].step_fraction), (Some(PrimitiveMotion::RzMinus), 0.5));
    // Off (the default): every rotation is a whole primitive step.
    let off = run_with("");
    assert_eq!(off.trace[0].motion, Some(PrimitiveMotion::RzPlus));
    let rotations: Vec<f64> =
        off.trace.iter().filter(|s| s.motion.is_some_and(|m| !m.axis().is_linear())).map(|s| s.step_fraction).collect();
    assert!(rotations.len() > 1 && rotations.iter().all(|&f| f == 1.0), "{rotations:?}");
}

/// An observation of `w` (at the TCP) as the loop makes it.
fn observed(cfg: &NncConfig, w: Wrench) -> Observation {
    let s = Scaling::new(cfg.sensor());
    Observation { wrench: w, force_n: s.force(&w), pattern: s.pattern(&w).unwrap() }
}

#[test]
fn a_contact_whose_load_is_mostly_lateral_is_slid_along_not_answered() {
    // fz against the lateral load tells the contact normal's slope: about the friction
    // coefficient against a vertical wall, about 1 on the 45-degree chamfer.
    let wall = Wrench { fx_n: 6.0, fy_n: -2.0, fz_n: 1.5, ..Wrench::ZERO };
    let chamfer = Wrench { fx_n: 6.0, fy_n: -2.0, fz_n: 6.5, ..Wrench::ZERO };
    let faint = Wrench { fx_n: 1.0, fy_n: 0.0, fz_n: 0.1, ..Wrench::ZERO };
    let ctx = StepContext { step: 20, commanded: [0.0, 0.0, -8e-3, 0.0, 0.0, 0.0], net_descent: 16 };
    let cfg = NncConfig::default();
    let mut kb = pkb_knowledge(&cfg);
    let mut p = ExploringNnc::new(cfg, &mut kb);
    p.begin(&meta());
    let a = p.decide(&observed(&cfg, wall), &ctx).unwrap();
    assert_eq!((a.motion, a.category, a.step_fraction), (PrimitiveMotion::ZMinus, None, 1.0), "{a:?}");
    let a = p.decide(&observed(&cfg, chamfer), &ctx).unwrap();
    assert!(a.category.is_some(), "the network answers a chamfer contact: {a:?}");
    let free = observed(&cfg, faint);
    assert!(free.force_n < cfg.selection().free_space_threshold_n);
    assert!(p.decide(&free, &ctx).unwrap().category.is_some(), "free space is the network's to answer");
    // Off: the network answers the wall too (with its lateral motion).
    let off = NncConfig::from_toml_str("[policy]\nslide_axial_ratio = 0\n").unwrap();
    let mut kb = pkb_knowledge(&off);
    let mut p = ExploringNnc::new(off, &mut kb);
    p.begin(&meta());
    let a = p.decide(&observed(&off, wall), &ctx).unwrap();
    assert!(a.category.is_some() && a.motion != PrimitiveMotion::ZMinus, "{a:?}");
}

#[test]
fn the_slide_ratio_is_validated() {
    for bad in ["-0.1", "1.0", "nan", "inf"] {
        let text = format!("[policy]\nslide_axial_ratio = {bad}\n");
        let err = NncConfig::from_toml_str(&text).unwrap_err().to_string();
        assert!(err.contains("slide_axial_ratio"), "{bad}: {err}");
    }
    assert_eq!(NncConfig::default().policy().slide_axial_ratio, 0.5);
    assert_eq!(NncConfig::paper().policy().slide_axial_ratio, 0.0);
}

#[test]
fn a_mostly_axial_contact_with_a_twist_is_turned_with_the_moment() {
    use PrimitiveMotion as M;
    // A turned square peg on the chamfer: large fz, small lateral load, a moment about the axis.
    let on_rim = |mz_nm: f64| Wrench { fx_n: 1.2, fy_n: 0.7, fz_n: 24.0, mz_nm, ..Wrench::ZERO };
    let ctx = StepContext { step: 12, commanded: [0.5e-3, 0.5e-3, -5.5e-3, 0.0, 0.0, 0.0], net_descent: 11 };
    let cfg = NncConfig::default();
    let decide = |cfg: &NncConfig, w: Wrench, visited: &[(M, f64)]| {
        let mut kb = pkb_knowledge(cfg);
        let mut p = ExploringNnc::new(*cfg, &mut kb);
        p.begin(&meta());
        // Mark the poses `visited` leads to from `ctx` as visited (the policy's own bookkeeping).
        for &(m, f) in visited {
            let action = Action { motion: m, step_fraction: f, category: None, rank: 0, refined: false, free: None };
            let o = observed(cfg, Wrench::ZERO);
            p.learn(&Transition { before: &o, action: &action, after: &o, context: &ctx }).unwrap();
        }
        p.decide(&observed(cfg, w), &ctx).unwrap()
    };
    for (mz, turn) in [(0.12, M::RzPlus), (-0.12, M::RzMinus), (0.05, M::RzPlus), (-0.05, M::RzMinus)] {
        let a = decide(&cfg, on_rim(mz), &[]);
        assert_eq!((a.motion, a.category, a.rank, a.step_fraction), (turn, None, 0, 1.0), "mz {mz}: {a:?}");
    }
    // Below the threshold, or switched off: the network answers (with its own motion).
    let off = NncConfig::from_toml_str("[policy]\ntwist_moment_nm = 0\n").unwrap();
    for (cfg, w) in [(&cfg, on_rim(0.04)), (&off, on_rim(0.12))] {
        let a = decide(cfg, w, &[]);
        assert!(a.category.is_some(), "{a:?}");
    }
    // A lateral load larger than the axial one is a push to answer, not a peg standing on the rim.
    let pushed = Wrench { fx_n: 8.0, fy_n: 0.0, fz_n: 6.0, mz_nm: 0.12, ..Wrench::ZERO };
    assert!(decide(&cfg, pushed, &[]).category.is_some());
    // In free space nothing is felt.
    let graze = Wrench { fz_n: 1.0, mz_nm: 0.12, ..Wrench::ZERO };
    assert!(observed(&cfg, graze).force_n < cfg.selection().free_space_threshold_n);
    assert!(decide(&cfg, graze, &[]).category.is_some());
    // A turn back to a pose already visited is left to the network.
    let a = decide(&cfg, on_rim(0.12), &[(M::RzPlus, 1.0)]);
    assert!(a.category.is_some(), "{a:?}");
}

#[test]
fn the_twist_threshold_is_validated() {
    for bad in ["-0.01", "nan", "inf"] {
        let text = format!("[policy]\ntwist_moment_nm = {bad}\n");
        let err = NncConfig::from_toml_str(&text).unwrap_err().to_string();
        assert!(err.contains("twist_moment_nm"), "{bad}: {err}");
    }
    assert_eq!(NncConfig::default().policy().twist_moment_nm, 0.05);
    assert_eq!(NncConfig::paper().policy().twist_moment_nm, 0.0);
}
