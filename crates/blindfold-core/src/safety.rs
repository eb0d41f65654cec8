//! Safety limits as decorators: each wraps any cell and implements the same traits, so the
//! controller cannot tell it is guarded and no cell has to re-implement a limit (openrr's
//! `JointPositionLimiter` pattern).
//!
//! - [`ForceLimit`]: a hard force limit that protects the sensor and the parts. A reading at or
//!   above the limit is an error and latches: every later motion is refused until the next trial.
//!   This is independent of, and normally set above, the controller's own F_limit error zone.
//!   A saturated or non-finite reading latches too: the load is then unknown and may well be
//!   above the limit, so it cannot be the reading that lets the next motion through.
//! - [`MotionLimit`]: bounds each commanded increment and the total displacement from the trial
//!   start (a workspace box around the approach pose).
//! - [`FaultLatch`]: after any fault or limit stop, refuses motion until re-armed.
//!
//! [`guard`] puts a cell inside all three with the [`SafetyLimits`] of the configuration; every
//! cell the command line opens is built that way.
//!
//! Both refuse with an error; neither clamps, because a silently clipped motion would make the
//! controller learn from a motion it did not make.

use crate::cell::{CellError, FaultKind, ForceSensor, GroundTruth, LinkStats, Robot, TrialSetup, Workcell};
use crate::motion::PoseIncrement;
use crate::sensor::SensorSpec;
use crate::wrench::Wrench;
use serde::{Deserialize, Serialize};

/// Hard force limit over any sensor (and pass-through robot): see the module docs.
#[derive(Debug)]
pub struct ForceLimit<C> {
    inner: C,
    limit_n: f64,
    /// Hard limits per component `[fx, fy, fz, mx, my, mz]` (N, N m), if set.
    component_limits: Option<[f64; 6]>,
    tripped: Option<Latch>,
}

/// Why a [`ForceLimit`] latched; replayed as the error of every refused motion.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Latch {
    /// The force magnitude reached the limit, N.
    Force(f64),
    /// A component reached its own limit.
    Component { component: &'static str, value: f64, limit: f64, magnitude_n: f64 },
    /// The sensor saturated: the true load is unknown.
    Saturated { component: &'static str, value: f64, range: f64 },
    /// The sensor reported, or returned, a non-finite component.
    Invalid { component: &'static str, value: f64 },
}

impl Latch {
    fn error(self, limit_n: f64) -> CellError {
        match self {
            Latch::Force(magnitude_n) => CellError::ForceLimitExceeded { magnitude_n, limit_n },
            Latch::Component { component, value, limit, .. } => {
                CellError::ComponentLimitExceeded { component, value, limit }
            }
            Latch::Saturated { component, value, range } => CellError::Saturated { component, value, range },
            Latch::Invalid { component, value } => CellError::InvalidReading { component, value },
        }
    }
}

impl<C> ForceLimit<C> {
    /// Wraps `inner` with a limit on the force magnitude |(fx, fy, fz)| in newtons.
    ///
    /// # Errors
    /// [`CellError::InvalidMotion`] is not used here; a non-positive or non-finite limit is
    /// rejected with [`CellError::Unsupported`].
    pub fn new(inner: C, limit_n: f64) -> Result<Self, CellError> {
        if !(limit_n.is_finite() && limit_n > 0.0) {
            return Err(CellError::Unsupported(format!("force limit must be finite and > 0 N, got {limit_n}")));
        }
        Ok(ForceLimit { inner, limit_n, component_limits: None, tripped: None })
    }

    /// Wraps `inner` with a hard limit on each component `[fx, fy, fz, mx, my, mz]` (N, N m) as
    /// well as on the force magnitude (`limit_n`): the limits a [`SafetyLimits`] gives.
    ///
    /// # Errors
    /// [`CellError::Unsupported`] for a limit that is not finite and > 0.
    pub fn per_component(inner: C, limit_n: f64, component_limits: [f64; 6]) -> Result<Self, CellError> {
        let mut s = Self::new(inner, limit_n)?;
        if let Some(v) = component_limits.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
            return Err(CellError::Unsupported(format!("component limits must be finite and > 0, got {v}")));
        }
        s.component_limits = Some(component_limits);
        Ok(s)
    }

    /// The limit, N.
    pub fn limit_n(&self) -> f64 {
        self.limit_n
    }

    /// The force magnitude that tripped the limit (N), if it is latched; `f64::INFINITY` when a
    /// saturated or non-finite reading latched it (the load is unknown).
    pub fn tripped(&self) -> Option<f64> {
        self.tripped.map(|l| match l {
            Latch::Force(magnitude_n) => magnitude_n,
            Latch::Component { magnitude_n, .. } => magnitude_n,
            Latch::Saturated { .. } | Latch::Invalid { .. } => f64::INFINITY,
        })
    }

    /// The wrapped cell.
    pub fn inner(&self) -> &C {
        &self.inner
    }

    /// The wrapped cell, mutably.
    pub fn inner_mut(&mut self) -> &mut C {
        &mut self.inner
    }

    /// Releases the latch within a trial (an operator has checked the cell); a new trial releases
    /// it too.
    pub fn reset(&mut self) {
        self.tripped = None;
    }

    /// Unwraps.
    pub fn into_inner(self) -> C {
        self.inner
    }

    fn check(&mut self, w: &Wrench) -> Result<(), CellError> {
        let magnitude_n = w.force_magnitude_n();
        if magnitude_n >= self.limit_n {
            return Err(self.latch(Latch::Force(magnitude_n)));
        }
        if let Some(limits) = self.component_limits {
            let c = w.components();
            if let Some(i) = (0..6).find(|&i| c[i].abs() >= limits[i]) {
                let component = crate::wrench::COMPONENT_NAMES[i];
                return Err(self.latch(Latch::Component { component, value: c[i], limit: limits[i], magnitude_n }));
            }
        }
        Ok(())
    }

    fn latch(&mut self, why: Latch) -> CellError {
        self.tripped = Some(why);
        why.error(self.limit_n)
    }
}

impl<C: ForceSensor> ForceSensor for ForceLimit<C> {
    fn read_wrench(&mut self) -> Result<Wrench, CellError> {
        let w = match self.inner.read_wrench() {
            Ok(w) => w,
            Err(CellError::Saturated { component, value, range }) => {
                return Err(self.latch(Latch::Saturated { component, value, range }));
            }
            Err(CellError::InvalidReading { component, value }) => {
                return Err(self.latch(Latch::Invalid { component, value }));
            }
            Err(e) => return Err(e),
        };
        // Not every sensor keeps the trait's promise; a NaN force would compare below any limit.
        if let Some((component, value)) = w.first_non_finite() {
            return Err(self.latch(Latch::Invalid { component, value }));
        }
        self.check(&w)?;
        Ok(w)
    }
}

impl<C: Robot> Robot for ForceLimit<C> {
    fn move_relative(&mut self, increment: &PoseIncrement) -> Result<(), CellError> {
        if let Some(why) = self.tripped {
            return Err(why.error(self.limit_n));
        }
        self.inner.move_relative(increment)
    }
}

impl<C: Workcell> Workcell for ForceLimit<C> {
    fn begin_trial(&mut self, setup: &TrialSetup) -> Result<(), CellError> {
        self.tripped = None;
        self.inner.begin_trial(setup)
    }
    fn ground_truth(&self) -> Option<GroundTruth> {
        self.inner.ground_truth()
    }
    fn link_stats(&self) -> Option<LinkStats> {
        self.inner.link_stats()
    }
}

/// Bounds on the motions a robot may be commanded (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MotionBounds {
    /// Largest translation of one increment, m.
    pub max_step_m: f64,
    /// Largest rotation of one increment, rad.
    pub max_step_rad: f64,
    /// Largest |displacement| from the trial start along each of x, y, z, m.
    pub max_travel_m: [f64; 3],
    /// Largest |rotation| from the trial start about each of x, y, z, rad.
    pub max_travel_rad: [f64; 3],
}

impl MotionBounds {
    fn validate(&self) -> Result<(), CellError> {
        let all = [self.max_step_m, self.max_step_rad].into_iter().chain(self.max_travel_m).chain(self.max_travel_rad);
        for v in all {
            if !(v.is_finite() && v > 0.0) {
                return Err(CellError::Unsupported(format!("motion bounds must be finite and > 0, got {v}")));
            }
        }
        Ok(())
    }
}

/// Per-step and workspace limits over any robot (see the module docs).
#[derive(Debug)]
pub struct MotionLimit<C> {
    inner: C,
    bounds: MotionBounds,
    travelled: [f64; 6],
}

impl<C> MotionLimit<C> {
    /// Wraps `inner`.
    pub fn new(inner: C, bounds: MotionBounds) -> Result<Self, CellError> {
        bounds.validate()?;
        Ok(MotionLimit { inner, bounds, travelled: [0.0; 6] })
    }

    /// Displacement from the trial start so far, `[x, y, z, rx, ry, rz]` (m, rad), summed
    /// component-wise (small-motion approximation).
    pub fn travelled(&self) -> [f64; 6] {
        self.travelled
    }

    /// The wrapped cell.
    pub fn inner(&self) -> &C {
        &self.inner
    }

    /// The wrapped cell, mutably.
    pub fn inner_mut(&mut self) -> &mut C {
        &mut self.inner
    }
}

const AXIS_NAMES: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

impl<C: Robot> Robot for MotionLimit<C> {
    fn move_relative(&mut self, increment: &PoseIncrement) -> Result<(), CellError> {
        if !increment.is_finite() {
            return Err(CellError::InvalidMotion { reason: format!("non-finite increment {increment:?}") });
        }
        let t = increment.translation_m();
        let r = increment.rotation_rad();
        let tn = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
        let rn = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
        if tn > self.bounds.max_step_m {
            return Err(CellError::InvalidMotion {
                reason: format!("translation {tn:.6} m exceeds the per-step limit {} m", self.bounds.max_step_m),
            });
        }
        if rn > self.bounds.max_step_rad {
            return Err(CellError::InvalidMotion {
                reason: format!("rotation {rn:.6} rad exceeds the per-step limit {} rad", self.bounds.max_step_rad),
            });
        }
        let c = increment.components();
        let limits = [
            self.bounds.max_travel_m[0],
            self.bounds.max_travel_m[1],
            self.bounds.max_travel_m[2],
            self.bounds.max_travel_rad[0],
            self.bounds.max_travel_rad[1],
            self.bounds.max_travel_rad[2],
        ];
        let next: [f64; 6] = std::array::from_fn(|i| self.travelled[i] + c[i]);
        for i in 0..6 {
            if next[i].abs() > limits[i] {
                return Err(CellError::WorkspaceLimitExceeded {
                    axis: AXIS_NAMES[i],
                    displacement: next[i],
                    limit: limits[i],
                });
            }
        }
        self.inner.move_relative(increment)?;
        self.travelled = next;
        Ok(())
    }
}

impl<C: ForceSensor> ForceSensor for MotionLimit<C> {
    fn read_wrench(&mut self) -> Result<Wrench, CellError> {
        self.inner.read_wrench()
    }
}

impl<C: Workcell> Workcell for MotionLimit<C> {
    fn begin_trial(&mut self, setup: &TrialSetup) -> Result<(), CellError> {
        self.inner.begin_trial(setup)?;
        self.travelled = [0.0; 6];
        Ok(())
    }
    fn ground_truth(&self) -> Option<GroundTruth> {
        self.inner.ground_truth()
    }
    fn link_stats(&self) -> Option<LinkStats> {
        self.inner.link_stats()
    }
}

/// When a [`FaultLatch`] may move again after it halted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Rearm {
    /// Only [`FaultLatch::rearm`] releases it: a person has looked at the cell. A real cell.
    Operator,
    /// The next trial releases it. Only for a cell whose `begin_trial` rebuilds the world (a
    /// simulator): nothing there can have been broken.
    EachTrial,
}

/// The outermost safety decorator: after any fault or limit stop of the cell below (a safety
/// limit, saturation, a stale sensor, a lost link, a protocol or I/O error) it refuses every
/// motion, and every new trial, until it is re-armed ([`Rearm`]). Readings still pass, so the
/// state can be inspected.
///
/// The decorators below it latch within a trial ([`ForceLimit`]); this latch is what keeps a real
/// arm from being driven into the next trial by a campaign that carries on after a stop.
#[derive(Debug)]
pub struct FaultLatch<C> {
    inner: C,
    rearm: Rearm,
    halted: Option<(FaultKind, String)>,
}

impl<C> FaultLatch<C> {
    /// Wraps `inner`.
    pub fn new(inner: C, rearm: Rearm) -> Self {
        FaultLatch { inner, rearm, halted: None }
    }

    /// What halted the cell, if it is halted: the kind and the message of the error.
    pub fn halted(&self) -> Option<(FaultKind, &str)> {
        self.halted.as_ref().map(|(k, m)| (*k, m.as_str()))
    }

    /// Releases the latch (an operator has checked the cell).
    pub fn rearm(&mut self) {
        self.halted = None;
    }

    /// The wrapped cell.
    pub fn inner(&self) -> &C {
        &self.inner
    }

    /// The wrapped cell, mutably.
    pub fn inner_mut(&mut self) -> &mut C {
        &mut self.inner
    }

    fn refuse(&self) -> Result<(), CellError> {
        match &self.halted {
            Some((kind, cause)) => Err(CellError::Halted { kind: *kind, cause: cause.clone() }),
            None => Ok(()),
        }
    }

    fn observe<T>(&mut self, r: Result<T, CellError>) -> Result<T, CellError> {
        if let Err(e) = &r {
            // A setup the cell cannot realise is a refusal, not a fault of the cell.
            if !matches!(e, CellError::Unsupported(_)) && self.halted.is_none() {
                self.halted = Some((e.kind(), e.to_string()));
            }
        }
        r
    }
}

impl<C: Robot> Robot for FaultLatch<C> {
    fn move_relative(&mut self, increment: &PoseIncrement) -> Result<(), CellError> {
        self.refuse()?;
        let r = self.inner.move_relative(increment);
        self.observe(r)
    }
}

impl<C: ForceSensor> ForceSensor for FaultLatch<C> {
    fn read_wrench(&mut self) -> Result<Wrench, CellError> {
        let r = self.inner.read_wrench();
        self.observe(r)
    }
}

impl<C: Workcell> Workcell for FaultLatch<C> {
    fn begin_trial(&mut self, setup: &TrialSetup) -> Result<(), CellError> {
        if self.rearm == Rearm::EachTrial {
            self.halted = None;
        }
        self.refuse()?;
        let r = self.inner.begin_trial(setup);
        self.observe(r)
    }
    fn ground_truth(&self) -> Option<GroundTruth> {
        self.inner.ground_truth()
    }
    fn link_stats(&self) -> Option<LinkStats> {
        self.inner.link_stats()
    }
}

/// The hard limits every cell is opened with (the `[safety]` section of the controller
/// configuration; SI here, millimetres and degrees in the file): independent of, and above, the
/// controller's own error zone (F_limit of eq. 2), and below the sensor's saturation, so the
/// sensor and the parts are protected even when the controller is wrong.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SafetyLimits {
    /// Hard limit on the force magnitude |(fx, fy, fz)|, N.
    pub max_force_n: f64,
    /// Hard limit on each force component, N.
    pub max_force_component_n: f64,
    /// Hard limit on each moment component, N m.
    pub max_moment_component_nm: f64,
    /// The workspace box and the largest increment.
    pub motion: MotionBounds,
}

impl SafetyLimits {
    /// The defaults for `sensor`: every component limit at 0.95 of its range (the controller's
    /// error zone is at 0.8 of eq. 2's F), the magnitude at the force range; a box of ±10 mm
    /// laterally and ±60 mm along z around the approach pose (the paper's offsets reach 2.5 mm;
    /// an insertion descends 25 mm, lifts add at most a few mm) and ±15 degrees; increments of at
    /// most 1 mm and 1 degree (the primitive motions are 0.5 mm and 0.5 degrees).
    pub fn defaults_for(sensor: &SensorSpec) -> Self {
        SafetyLimits {
            max_force_n: sensor.force_range_n,
            max_force_component_n: 0.95 * sensor.force_range_n,
            max_moment_component_nm: 0.95 * sensor.torque_range_nm,
            motion: MotionBounds {
                max_step_m: 1e-3,
                max_step_rad: 1f64.to_radians(),
                max_travel_m: [10e-3, 10e-3, 60e-3],
                max_travel_rad: [15f64.to_radians(); 3],
            },
        }
    }

    /// The limits per component `[fx, fy, fz, mx, my, mz]` (N, N m).
    pub fn component_limits(&self) -> [f64; 6] {
        let (f, m) = (self.max_force_component_n, self.max_moment_component_nm);
        [f, f, f, m, m, m]
    }

    /// Checks the limits and that each lies below the sensor's range: a limit at or above the
    /// range could never trip before the sensor saturates.
    ///
    /// # Errors
    /// [`CellError::Unsupported`] naming the limit and the range.
    pub fn validate(&self, sensor: &SensorSpec) -> Result<(), CellError> {
        self.motion.validate()?;
        let checks = [
            ("max_force_component_n", self.max_force_component_n, sensor.force_range_n),
            ("max_moment_component_nm", self.max_moment_component_nm, sensor.torque_range_nm),
        ];
        for (name, v, range) in checks {
            if !(v.is_finite() && v > 0.0 && v < range) {
                return Err(CellError::Unsupported(format!(
                    "safety {name} = {v} must be > 0 and below the sensor's range {range}"
                )));
            }
        }
        if !(self.max_force_n.is_finite() && self.max_force_n > 0.0) {
            return Err(CellError::Unsupported(format!("safety max_force_n = {} must be > 0", self.max_force_n)));
        }
        Ok(())
    }
}

/// A cell inside every safety decorator, outermost first: the fault latch, the hard force limits,
/// the workspace box and increment limit.
pub type Guarded<C> = FaultLatch<ForceLimit<MotionLimit<C>>>;

impl<C> Guarded<C> {
    /// Re-arms every latch of the stack: the fault latch and the force limit's (an operator has
    /// checked the cell). [`FaultLatch::rearm`] alone would leave a tripped force limit refusing.
    pub fn rearm_all(&mut self) {
        self.rearm();
        self.inner_mut().reset();
    }
}

/// Wraps `cell` in every safety decorator with `limits` (validated against `sensor`).
///
/// # Errors
/// [`CellError::Unsupported`] for invalid limits.
pub fn guard<C>(cell: C, limits: &SafetyLimits, sensor: &SensorSpec, rearm: Rearm) -> Result<Guarded<C>, CellError> {
    limits.validate(sensor)?;
    let moved = MotionLimit::new(cell, limits.motion)?;
    let forced = ForceLimit::per_component(moved, limits.max_force_n, limits.component_limits())?;
    Ok(FaultLatch::new(forced, rearm))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cell::SplitCell;
    use crate::doubles::{RecordingRobot, ScriptedSensor};
    use std::collections::VecDeque;

    fn bounds() -> MotionBounds {
        MotionBounds { max_step_m: 1e-3, max_step_rad: 0.02, max_travel_m: [2e-3; 3], max_travel_rad: [0.05; 3] }
    }

    #[test]
    fn force_limit_trips_and_latches() {
        let sensor = ScriptedSensor::new(vec![
            Wrench::new([0.0, 0.0, -5.0], [0.0; 3]),
            Wrench::new([0.0, 0.0, -50.0], [0.0; 3]),
        ]);
        let mut cell = ForceLimit::new(SplitCell { robot: RecordingRobot::default(), sensor }, 40.0).unwrap();
        assert!(cell.read_wrench().is_ok());
        assert!(cell.move_relative(&PoseIncrement::ZERO).is_ok());
        let e = cell.read_wrench().unwrap_err();
        assert!(matches!(e, CellError::ForceLimitExceeded { magnitude_n, .. } if magnitude_n == 50.0));
        assert!(cell.move_relative(&PoseIncrement::ZERO).is_err(), "a tripped limit refuses motion");
        assert_eq!(cell.inner().robot.moves.len(), 1);
    }

    /// A sensor that returns what it is given, errors included, without validating anything.
    struct RawSensor(VecDeque<Result<Wrench, CellError>>);

    impl ForceSensor for RawSensor {
        fn read_wrench(&mut self) -> Result<Wrench, CellError> {
            self.0.pop_front().unwrap_or(Ok(Wrench::ZERO))
        }
    }

    fn guarded(readings: Vec<Result<Wrench, CellError>>) -> ForceLimit<SplitCell<RecordingRobot, RawSensor>> {
        let cell = SplitCell { robot: RecordingRobot::default(), sensor: RawSensor(readings.into()) };
        ForceLimit::new(cell, 40.0).unwrap()
    }

    #[test]
    fn force_limit_latches_on_a_saturated_reading() {
        // Used to pass the error through without latching, so the next motion went ahead with the load unknown.
        let saturated = CellError::Saturated { component: "fz", value: -66.7, range: 66.7 };
        let mut cell = guarded(vec![Err(saturated)]);
        assert!(matches!(cell.read_wrench(), Err(CellError::Saturated { component: "fz", .. })));
        let e = cell.move_relative(&PoseIncrement::ZERO).unwrap_err();
        assert!(matches!(e, CellError::Saturated { component: "fz", .. }), "{e}");
        assert_eq!(cell.tripped(), Some(f64::INFINITY));
        assert!(cell.inner().robot.moves.is_empty(), "no motion after saturation");
    }

    #[test]
    fn force_limit_latches_on_a_non_finite_reading_even_from_a_sensor_that_returns_it() {
        // |F| = NaN compared below every limit: a NaN force went straight through the hard limit.
        let nan = Wrench::new([f64::NAN, 0.0, 0.0], [0.0; 3]);
        let mut cell = guarded(vec![Ok(nan)]);
        assert!(matches!(cell.read_wrench(), Err(CellError::InvalidReading { component: "fx", .. })));
        assert!(matches!(cell.move_relative(&PoseIncrement::ZERO), Err(CellError::InvalidReading { .. })));
        let mut cell = guarded(vec![Err(CellError::InvalidReading { component: "my", value: f64::INFINITY })]);
        assert!(cell.read_wrench().is_err());
        assert!(cell.move_relative(&PoseIncrement::ZERO).is_err());
        assert!(cell.inner().robot.moves.is_empty());
    }

    #[test]
    fn force_limit_passes_other_errors_through_without_latching() {
        let mut cell = guarded(vec![Err(CellError::SensorFault("cable".into()))]);
        assert!(matches!(cell.read_wrench(), Err(CellError::SensorFault(_))));
        assert!(cell.move_relative(&PoseIncrement::ZERO).is_ok());
        assert_eq!(cell.tripped(), None);
    }

    #[test]
    fn force_limit_rejects_bad_limit() {
        assert!(ForceLimit::new(RecordingRobot::default(), f64::NAN).is_err());
        assert!(ForceLimit::new(RecordingRobot::default(), 0.0).is_err());
    }

    #[test]
    fn motion_limit_refuses_large_step_and_leaving_workspace() {
        let mut r = MotionLimit::new(RecordingRobot::default(), bounds()).unwrap();
        let step = PoseIncrement { dx_m: 0.9e-3, ..PoseIncrement::ZERO };
        assert!(r.move_relative(&step).is_ok());
        assert!(r.move_relative(&step).is_ok());
        let e = r.move_relative(&step).unwrap_err();
        assert!(matches!(e, CellError::WorkspaceLimitExceeded { axis: "x", .. }), "{e}");
        let big = PoseIncrement { dy_m: 2e-3, ..PoseIncrement::ZERO };
        assert!(matches!(r.move_relative(&big), Err(CellError::InvalidMotion { .. })));
        let nan = PoseIncrement { drz_rad: f64::NAN, ..PoseIncrement::ZERO };
        assert!(matches!(r.move_relative(&nan), Err(CellError::InvalidMotion { .. })));
        assert_eq!(r.inner().moves.len(), 2, "refused motions never reach the robot");
    }

    #[test]
    fn motion_limit_rejects_bad_bounds() {
        let mut b = bounds();
        b.max_travel_rad[2] = -1.0;
        assert!(MotionLimit::new(RecordingRobot::default(), b).is_err());
    }

    fn setup() -> TrialSetup {
        TrialSetup { geometry: crate::Geometry::Circular, dx_m: 0.0, dy_m: 0.0, drz_rad: 0.0, seed: 1 }
    }

    /// A cell that is its own trial host: a scripted sensor and a recording robot.
    #[derive(Debug)]
    struct Cell(SplitCell<RecordingRobot, ScriptedSensor>);
    impl Robot for Cell {
        fn move_relative(&mut self, i: &PoseIncrement) -> Result<(), CellError> {
            self.0.move_relative(i)
        }
    }
    impl ForceSensor for Cell {
        fn read_wrench(&mut self) -> Result<Wrench, CellError> {
            self.0.read_wrench()
        }
    }
    impl Workcell for Cell {
        fn begin_trial(&mut self, _: &TrialSetup) -> Result<(), CellError> {
            Ok(())
        }
    }

    fn guarded_cell(readings: Vec<Wrench>, rearm: Rearm) -> Guarded<Cell> {
        let cell = Cell(SplitCell { robot: RecordingRobot::default(), sensor: ScriptedSensor::new(readings) });
        let spec = SensorSpec::PAPER;
        guard(cell, &SafetyLimits::defaults_for(&spec), &spec, rearm).unwrap()
    }

    #[test]
    fn a_component_limit_below_saturation_stops_and_the_latch_holds_until_rearmed() {
        let spec = SensorSpec::PAPER;
        let limit = SafetyLimits::defaults_for(&spec).max_moment_component_nm;
        let calm = Wrench::new([0.0, 0.0, 5.0], [0.0; 3]);
        // A moment above the hard limit, below the range: only the component limit sees it.
        let twisted = Wrench::new([0.0, 0.0, 5.0], [0.0, 0.0, -(limit + spec.torque_range_nm) / 2.0]);
        let mut cell = guarded_cell(vec![calm, twisted, calm], Rearm::Operator);
        let step = PoseIncrement::from_components([0.5e-3, 0.0, 0.0, 0.0, 0.0, 0.0]);
        cell.read_wrench().unwrap();
        cell.move_relative(&step).unwrap();
        let e = cell.read_wrench().unwrap_err();
        assert!(matches!(e, CellError::ComponentLimitExceeded { component: "mz", .. }), "{e}");
        assert_eq!(e.kind(), FaultKind::ForceLimit);
        let refused = cell.move_relative(&step).unwrap_err();
        assert!(matches!(refused, CellError::Halted { kind: FaultKind::ForceLimit, .. }), "{refused}");
        // A new trial does not release a real cell's latch; the operator does.
        assert!(matches!(cell.begin_trial(&setup()), Err(CellError::Halted { .. })));
        assert_eq!(cell.halted().map(|(k, _)| k), Some(FaultKind::ForceLimit));
        cell.rearm_all();
        cell.begin_trial(&setup()).unwrap();
        cell.move_relative(&step).unwrap();
        assert_eq!(cell.inner().inner().inner().0.robot.moves.len(), 2);
    }

    #[test]
    fn a_simulated_cell_is_rearmed_by_the_next_trial() {
        let calm = Wrench::new([0.0, 0.0, 5.0], [0.0; 3]);
        let mut cell = guarded_cell(vec![calm], Rearm::EachTrial);
        // Beyond the workspace box in one go is refused by the increment limit first...
        let far = PoseIncrement::from_components([20e-3, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(cell.move_relative(&far).unwrap_err().kind(), FaultKind::MotionLimit);
        assert!(cell.halted().is_some());
        cell.begin_trial(&setup()).unwrap();
        // ...and walking out of it step by step by the box.
        let step = PoseIncrement::from_components([0.0, 0.8e-3, 0.0, 0.0, 0.0, 0.0]);
        for _ in 0..12 {
            cell.move_relative(&step).unwrap();
        }
        let e = cell.move_relative(&step).unwrap_err();
        assert!(matches!(e, CellError::WorkspaceLimitExceeded { axis: "y", .. }), "{e}");
        assert_eq!(cell.halted().map(|(k, _)| k), Some(FaultKind::WorkspaceLimit));
    }

    #[test]
    fn limits_at_or_above_the_sensor_range_are_refused() {
        let spec = SensorSpec::PAPER;
        let mut l = SafetyLimits::defaults_for(&spec);
        assert!(l.validate(&spec).is_ok());
        l.max_force_component_n = spec.force_range_n;
        let e = l.validate(&spec).unwrap_err().to_string();
        assert!(e.contains("max_force_component_n") && e.contains("66.72"), "{e}");
    }
}
