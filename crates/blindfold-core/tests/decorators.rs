//! The safety decorators and the trait forwarding, from outside the crate: every method reaches
//! the cell below through `Box`, `&mut` and every decorator; every bound holds exactly at its
//! value and refuses just past it; a refused configuration is refused for the reason given.

use blindfold_core::safety::{FaultLatch, ForceLimit, Guarded, MotionBounds, MotionLimit, Rearm, SafetyLimits, guard};
use blindfold_core::{
    CellError, ContactState, FaultKind, ForceSensor, Geometry, GroundTruth, LinkStats, PoseIncrement, Robot,
    SensorSpec, TrialSetup, Workcell, Wrench,
};

/// A cell that records what reaches it and answers with what it was given.
#[derive(Debug, Default)]
struct Probe {
    moves: Vec<PoseIncrement>,
    trials: usize,
    reading: Wrench,
    fail_next_trial: bool,
}

const TRUTH: GroundTruth = GroundTruth { depth_m: 0.012, state: ContactState::OnePoint, peak_contact_force_n: 7.0 };
const LINK: LinkStats = LinkStats { cycles: 40, missed_cycles: 3, late_replies: 2, resent_corrections: 1 };

impl Robot for Probe {
    fn move_relative(&mut self, i: &PoseIncrement) -> Result<(), CellError> {
        self.moves.push(*i);
        Ok(())
    }
}

impl ForceSensor for Probe {
    fn read_wrench(&mut self) -> Result<Wrench, CellError> {
        Ok(self.reading)
    }
}

impl Workcell for Probe {
    fn begin_trial(&mut self, _: &TrialSetup) -> Result<(), CellError> {
        if std::mem::take(&mut self.fail_next_trial) {
            return Err(CellError::Unsupported("no such offset".into()));
        }
        self.trials += 1;
        Ok(())
    }
    fn ground_truth(&self) -> Option<GroundTruth> {
        Some(TRUTH)
    }
    fn link_stats(&self) -> Option<LinkStats> {
        Some(LINK)
    }
}

fn setup() -> TrialSetup {
    TrialSetup::from_mm_deg(Geometry::Square, [0.0, 0.0], 0.0, 3)
}

fn mm(x: f64, y: f64, z: f64) -> PoseIncrement {
    PoseIncrement::from_components([x * 1e-3, y * 1e-3, z * 1e-3, 0.0, 0.0, 0.0])
}

fn deg(x: f64, y: f64, z: f64) -> PoseIncrement {
    PoseIncrement::from_components([0.0, 0.0, 0.0, x.to_radians(), y.to_radians(), z.to_radians()])
}

/// Everything a controller or a campaign asks of a cell, asked of `cell`.
fn exercise(cell: &mut dyn Workcell) {
    cell.begin_trial(&setup()).unwrap();
    cell.move_relative(&mm(0.5, 0.0, 0.0)).unwrap();
    assert_eq!(cell.read_wrench().unwrap().fz_n, 4.0);
    assert_eq!(cell.ground_truth(), Some(TRUTH));
    assert_eq!(cell.link_stats(), Some(LINK));
}

fn probe() -> Probe {
    Probe { reading: Wrench::new([0.0, 0.0, 4.0], [0.0; 3]), ..Probe::default() }
}

#[test]
fn box_and_mut_ref_forward_every_method() {
    let mut boxed: Box<dyn Workcell> = Box::new(probe());
    exercise(&mut boxed);
    let mut inner = probe();
    {
        let mut by_ref: &mut Probe = &mut inner;
        exercise(&mut by_ref);
    }
    assert_eq!((inner.moves.len(), inner.trials), (1, 1));
}

#[test]
fn every_decorator_forwards_every_method() {
    let spec = SensorSpec::PAPER;
    let mut g: Guarded<Probe> = guard(probe(), &SafetyLimits::defaults_for(&spec), &spec, Rearm::Operator).unwrap();
    exercise(&mut g);
    let p = g.inner().inner().inner();
    assert_eq!((p.moves.len(), p.trials), (1, 1), "the trial and the motion reached the cell");
    // And each decorator on its own.
    let mut f = ForceLimit::new(probe(), 50.0).unwrap();
    exercise(&mut f);
    assert_eq!(f.limit_n(), 50.0);
    assert_eq!(f.inner().trials, 1);
    let bounds = SafetyLimits::defaults_for(&spec).motion;
    let mut m = MotionLimit::new(probe(), bounds).unwrap();
    exercise(&mut m);
    assert_eq!(m.inner().trials, 1);
    let mut l = FaultLatch::new(probe(), Rearm::EachTrial);
    exercise(&mut l);
    assert_eq!(l.inner().trials, 1);
}

#[test]
fn link_counters_since_an_earlier_snapshot() {
    let earlier = LinkStats { cycles: 10, missed_cycles: 1, late_replies: 0, resent_corrections: 1 };
    assert_eq!(
        LINK.since(&earlier),
        LinkStats { cycles: 30, missed_cycles: 2, late_replies: 2, resent_corrections: 0 }
    );
    // A counter that went backwards (a reconnected link) reads as nothing, not as a wrap-around.
    assert_eq!(earlier.since(&LINK), LinkStats::default());
}

#[test]
fn per_component_limits_must_be_positive_and_finite() {
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let mut limits = [10.0; 6];
        limits[4] = bad;
        assert!(ForceLimit::per_component(probe(), 50.0, limits).is_err(), "{bad}");
    }
    assert!(ForceLimit::per_component(probe(), 50.0, [10.0; 6]).is_ok());
    assert!(ForceLimit::new(probe(), 0.0).is_err());
}

#[test]
fn a_tripped_force_limit_is_released_by_reset_and_by_a_new_trial() {
    let mut f = ForceLimit::per_component(probe(), 50.0, [10.0, 10.0, 3.0, 1.0, 1.0, 1.0]).unwrap();
    // fz = 4 N reaches the 3 N component limit.
    let e = f.read_wrench().unwrap_err();
    assert!(
        matches!(e, CellError::ComponentLimitExceeded { component: "fz", value, limit } if value == 4.0 && limit == 3.0)
    );
    assert_eq!(f.tripped(), Some(4.0));
    assert!(f.move_relative(&mm(0.5, 0.0, 0.0)).is_err());
    f.reset();
    assert_eq!(f.tripped(), None);
    f.move_relative(&mm(0.5, 0.0, 0.0)).unwrap();
    let _ = f.read_wrench();
    f.begin_trial(&setup()).unwrap();
    assert_eq!(f.tripped(), None);
    assert_eq!(f.inner().trials, 1);
}

fn bounds() -> MotionBounds {
    MotionBounds {
        max_step_m: 1e-3,
        max_step_rad: 1f64.to_radians(),
        max_travel_m: [2e-3, 3e-3, 4e-3],
        max_travel_rad: [2f64.to_radians(), 3f64.to_radians(), 4f64.to_radians()],
    }
}

#[test]
fn the_step_limit_is_on_the_length_of_the_increment_exactly() {
    let mut m = MotionLimit::new(probe(), bounds()).unwrap();
    // Each component below 1 mm, the length above: refused.
    assert!(matches!(m.move_relative(&mm(0.6, 0.6, 0.6)), Err(CellError::InvalidMotion { .. })));
    assert!(matches!(m.move_relative(&mm(0.0, 0.6, 0.9)), Err(CellError::InvalidMotion { .. })));
    assert!(matches!(m.move_relative(&mm(0.9, 0.0, 0.6)), Err(CellError::InvalidMotion { .. })));
    assert!(matches!(m.move_relative(&deg(0.6, 0.6, 0.6)), Err(CellError::InvalidMotion { .. })));
    assert!(matches!(m.move_relative(&deg(0.0, 0.6, 0.9)), Err(CellError::InvalidMotion { .. })));
    assert!(matches!(m.move_relative(&deg(0.9, 0.0, 0.6)), Err(CellError::InvalidMotion { .. })));
    // A 3-4-5 step of exactly the limit passes.
    m.move_relative(&mm(0.0, 0.6, -0.8)).unwrap();
    m.move_relative(&mm(0.6, 0.0, -0.8)).unwrap();
    m.move_relative(&deg(0.6, -0.8, 0.0)).unwrap();
    assert!(m.inner().moves.len() == 3);
    let t = m.travelled();
    let want = [0.6e-3, 0.6e-3, -1.6e-3, 0.6f64.to_radians(), -0.8f64.to_radians(), 0.0];
    for i in 0..6 {
        assert!((t[i] - want[i]).abs() < 1e-15, "{t:?}");
    }
}

#[test]
fn the_workspace_box_holds_at_its_bound_and_refuses_past_it() {
    let mut m = MotionLimit::new(probe(), bounds()).unwrap();
    // x: two 1 mm steps reach the 2 mm bound exactly; the next one is refused without moving.
    m.move_relative(&mm(1.0, 0.0, 0.0)).unwrap();
    m.move_relative(&mm(1.0, 0.0, 0.0)).unwrap();
    let e = m.move_relative(&mm(0.5, 0.0, 0.0)).unwrap_err();
    assert!(matches!(e, CellError::WorkspaceLimitExceeded { axis: "x", .. }), "{e}");
    // Back inside it moves again; the other way the bound is the same.
    m.move_relative(&mm(-1.0, 0.0, 0.0)).unwrap();
    assert_eq!(m.inner().moves.len(), 3);
    let mut m = MotionLimit::new(probe(), bounds()).unwrap();
    for _ in 0..4 {
        m.move_relative(&deg(0.0, 0.0, -1.0)).unwrap();
    }
    let e = m.move_relative(&deg(0.0, 0.0, -0.5)).unwrap_err();
    assert!(matches!(e, CellError::WorkspaceLimitExceeded { axis: "rz", .. }), "{e}");
    // A new trial starts the box again at the new approach pose.
    m.begin_trial(&setup()).unwrap();
    assert_eq!(m.travelled(), [0.0; 6]);
    m.move_relative(&deg(0.0, 0.0, -1.0)).unwrap();
}

#[test]
fn motion_bounds_must_be_positive() {
    let mut b = bounds();
    b.max_travel_m[1] = 0.0;
    assert!(MotionLimit::new(probe(), b).is_err());
    let mut b = bounds();
    b.max_step_rad = -1.0;
    assert!(MotionLimit::new(probe(), b).is_err());
}

#[test]
fn the_latch_keeps_the_first_cause_and_ignores_a_refused_setup() {
    let mut l = FaultLatch::new(probe(), Rearm::Operator);
    // A setup the cell cannot realise is a refusal, not a fault: nothing latches.
    l.inner_mut().fail_next_trial = true;
    assert!(matches!(l.begin_trial(&setup()), Err(CellError::Unsupported(_))));
    assert!(l.halted().is_none());
    l.move_relative(&mm(0.5, 0.0, 0.0)).unwrap();
    // Under a force limit, a reading over it halts; the cause stays the first one.
    let mut l = FaultLatch::new(ForceLimit::new(probe(), 3.0).unwrap(), Rearm::Operator);
    assert!(l.read_wrench().is_err());
    let _ = l.move_relative(&mm(0.5, 0.0, 0.0));
    let (kind, cause) = l.halted().unwrap();
    assert_eq!(kind, FaultKind::ForceLimit);
    assert!(cause.contains("force limit"), "{cause}");
}

#[test]
fn default_limits_sit_at_0_95_of_the_range_and_validate_their_magnitude() {
    let spec = SensorSpec::new(20.0, 2.0).unwrap();
    let l = SafetyLimits::defaults_for(&spec);
    assert_eq!((l.max_force_component_n, l.max_moment_component_nm, l.max_force_n), (19.0, 1.9, 20.0));
    assert_eq!(l.component_limits(), [19.0, 19.0, 19.0, 1.9, 1.9, 1.9]);
    for bad in [0.0, -3.0, f64::NAN] {
        let mut m = l;
        m.max_force_n = bad;
        assert!(m.validate(&spec).is_err(), "max_force_n {bad}");
        let mut m = l;
        m.max_force_component_n = bad;
        assert!(m.validate(&spec).is_err(), "component {bad}");
        let mut m = l;
        m.max_moment_component_nm = bad;
        assert!(m.validate(&spec).is_err(), "moment {bad}");
    }
    let mut m = l;
    m.max_moment_component_nm = 2.0;
    assert!(m.validate(&spec).is_err(), "at the range");
}

#[test]
fn sensors_agree_only_to_rounding() {
    let a = SensorSpec::PAPER;
    let near = SensorSpec { force_range_n: a.force_range_n * (1.0 + 1e-12), ..a };
    let off = SensorSpec { torque_range_nm: a.torque_range_nm * (1.0 + 1e-6), ..a };
    assert!(SensorSpec::agree("a", &a, "b", &near).is_ok());
    let e = SensorSpec::agree("a", &a, "b", &off).unwrap_err();
    assert!(e.b.ends_with("torque_range_nm"), "{e}");
}
