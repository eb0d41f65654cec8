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
//!
//! Both refuse with an error; neither clamps, because a silently clipped motion would make the
//! controller learn from a motion it did not make.

use crate::cell::{CellError, ForceSensor, GroundTruth, Robot, TrialSetup, Workcell};
use crate::motion::PoseIncrement;
use crate::wrench::Wrench;

/// Hard force limit over any sensor (and pass-through robot): see the module docs.
#[derive(Debug)]
pub struct ForceLimit<C> {
    inner: C,
    limit_n: f64,
    tripped: Option<Latch>,
}

/// Why a [`ForceLimit`] latched; replayed as the error of every refused motion.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Latch {
    /// The force magnitude reached the limit, N.
    Force(f64),
    /// The sensor saturated: the true load is unknown.
    Saturated { component: &'static str, value: f64, range: f64 },
    /// The sensor reported, or returned, a non-finite component.
    Invalid { component: &'static str, value: f64 },
}

impl Latch {
    fn error(self, limit_n: f64) -> CellError {
        match self {
            Latch::Force(magnitude_n) => CellError::ForceLimitExceeded { magnitude_n, limit_n },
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
        Ok(ForceLimit { inner, limit_n, tripped: None })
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

    /// Unwraps.
    pub fn into_inner(self) -> C {
        self.inner
    }

    fn check(&mut self, w: &Wrench) -> Result<(), CellError> {
        let magnitude_n = w.force_magnitude_n();
        if magnitude_n >= self.limit_n {
            return Err(self.latch(Latch::Force(magnitude_n)));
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
}

/// Bounds on the motions a robot may be commanded (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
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
        let mut cell = guarded(vec![Err(CellError::Fault("cable".into()))]);
        assert!(matches!(cell.read_wrench(), Err(CellError::Fault(_))));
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
}
