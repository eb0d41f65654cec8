//! The wrist F/T sensor's specification, defined once: its measuring ranges, the saturation
//! check, the scalar force of the paper's eq. (2) and the unit conversions. The controller (pattern
//! scaling, eq. 2), the simulator (its sensor model), the Net F/T client (its saturation check) and
//! the report all take it from here, and a configuration whose parts name different ranges is
//! refused at start ([`SensorSpec::agree`]).

use crate::cell::CellError;
use crate::wrench::{COMPONENT_NAMES, Wrench};
use serde::{Deserialize, Serialize};

/// One pound-force, N (exact by definition).
pub const LBF_N: f64 = 4.448_221_615_260_5;
/// One inch, m (exact by definition).
pub const INCH_M: f64 = 0.0254;
/// One pound-force inch, N m.
pub const LBF_IN_NM: f64 = LBF_N * INCH_M;

/// Measuring ranges of a six-axis F/T sensor: each force component within ±`force_range_n`, each
/// moment within ±`torque_range_nm`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorSpec {
    /// Range of each force component, ±N.
    pub force_range_n: f64,
    /// Range of each moment component, ±N m.
    pub torque_range_nm: f64,
}

/// Two parts of a configuration name different sensors.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the sensor ranges disagree: {a} says {a_value} and {b} says {b_value}; give both the sensor's range")]
pub struct SensorMismatch {
    /// Where the first value comes from (e.g. `controller [sensor] force_range_n`).
    pub a: String,
    /// Its value.
    pub a_value: f64,
    /// Where the second comes from.
    pub b: String,
    /// Its value.
    pub b_value: f64,
}

impl SensorSpec {
    /// The paper's sensor (section 5.1): ±15 lbf, with the ±50 lbf in torque range of its class
    /// (ATI Gamma US-15-50).
    pub const PAPER: SensorSpec = SensorSpec { force_range_n: 15.0 * LBF_N, torque_range_nm: 50.0 * LBF_IN_NM };

    /// A spec with both ranges finite and > 0.
    ///
    /// # Errors
    /// [`CellError::Unsupported`] naming the bad range.
    pub fn new(force_range_n: f64, torque_range_nm: f64) -> Result<Self, CellError> {
        for (name, v) in [("force_range_n", force_range_n), ("torque_range_nm", torque_range_nm)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(CellError::Unsupported(format!("sensor {name} must be finite and > 0, got {v}")));
            }
        }
        Ok(SensorSpec { force_range_n, torque_range_nm })
    }

    /// The range of each component `[fx, fy, fz, mx, my, mz]` (N, N m).
    pub fn ranges(&self) -> [f64; 6] {
        let (f, t) = (self.force_range_n, self.torque_range_nm);
        [f, f, f, t, t, t]
    }

    /// The reading as a sensor may report it: an error for a non-finite component, and for a
    /// component at or beyond its range (the true value is unknown there; never a clipped value).
    ///
    /// # Errors
    /// [`CellError::InvalidReading`], [`CellError::Saturated`] with the value a saturated sensor
    /// reports: its range, with the reading's sign.
    pub fn check(&self, w: &Wrench) -> Result<(), CellError> {
        check_ranges(w, &self.ranges())
    }

    /// The scalar force of eq. (2), N-equivalent: F = R_f sqrt(sum (c_i / R_i)^2), each component
    /// weighed by its own range, so a moment counts as the force that would load the sensor as
    /// much (moments enter at the characteristic length R_m / R_f).
    pub fn force_eq2(&self, w: &Wrench) -> f64 {
        let (c, r) = (w.components(), self.ranges());
        let s: f64 = (0..6).map(|i| (c[i] / r[i]).powi(2)).sum();
        self.force_range_n * s.sqrt()
    }

    /// Checks that two parts of a configuration describe the same sensor, within 1e-9 relative.
    ///
    /// # Errors
    /// [`SensorMismatch`] naming both sources and values of the first range that differs.
    pub fn agree(a_name: &str, a: &SensorSpec, b_name: &str, b: &SensorSpec) -> Result<(), SensorMismatch> {
        let same = |x: f64, y: f64| (x - y).abs() <= 1e-9 * x.abs().max(y.abs());
        let pairs = [
            ("force_range_n", a.force_range_n, b.force_range_n),
            ("torque_range_nm", a.torque_range_nm, b.torque_range_nm),
        ];
        for (key, x, y) in pairs {
            if !same(x, y) {
                return Err(SensorMismatch {
                    a: format!("{a_name} {key}"),
                    a_value: x,
                    b: format!("{b_name} {key}"),
                    b_value: y,
                });
            }
        }
        Ok(())
    }
}

/// [`SensorSpec::check`] with a range per component `[fx, fy, fz, mx, my, mz]` (N, N m), for a
/// sensor whose components differ (a Net F/T can be calibrated so).
///
/// # Errors
/// As [`SensorSpec::check`].
pub fn check_ranges(w: &Wrench, ranges: &[f64; 6]) -> Result<(), CellError> {
    if let Some((component, value)) = w.first_non_finite() {
        return Err(CellError::InvalidReading { component, value });
    }
    let c = w.components();
    match (0..6).find(|&i| c[i].abs() >= ranges[i]) {
        Some(i) => Err(CellError::Saturated {
            component: COMPONENT_NAMES[i],
            value: ranges[i].copysign(c[i]),
            range: ranges[i],
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_sensor_is_15_lbf_and_50_lbf_in() {
        assert!((SensorSpec::PAPER.force_range_n - 66.723_324_228_907_5).abs() < 1e-12);
        assert!((SensorSpec::PAPER.torque_range_nm - 5.649_241_451_380_834).abs() < 1e-12);
    }

    #[test]
    fn saturation_and_non_finite_readings_are_errors_not_values() {
        let s = SensorSpec::new(10.0, 1.0).unwrap();
        assert!(s.check(&Wrench::new([9.99, -9.99, 0.0], [0.99, 0.0, 0.0])).is_ok());
        let e = s.check(&Wrench::new([0.0, -12.0, 0.0], [0.0; 3])).unwrap_err();
        assert!(matches!(e, CellError::Saturated { component: "fy", value, range } if value == -10.0 && range == 10.0));
        let e = s.check(&Wrench::new([0.0; 3], [0.0, 0.0, f64::NAN])).unwrap_err();
        assert!(matches!(e, CellError::InvalidReading { component: "mz", .. }));
        assert!(SensorSpec::new(0.0, 1.0).is_err());
        assert!(SensorSpec::new(1.0, f64::INFINITY).is_err());
    }

    #[test]
    fn eq2_weighs_moments_by_the_range_ratio() {
        let s = SensorSpec::new(10.0, 1.0).unwrap();
        // 0.5 N m is half the moment range: as much as 5 N of force.
        assert!((s.force_eq2(&Wrench::new([0.0; 3], [0.5, 0.0, 0.0])) - 5.0).abs() < 1e-12);
        assert!((s.force_eq2(&Wrench::new([3.0, 4.0, 0.0], [0.0; 3])) - 5.0).abs() < 1e-12);
    }

    #[test]
    fn a_mismatch_names_both_sources_and_values() {
        let a = SensorSpec::PAPER;
        let b = SensorSpec { force_range_n: 100.0, ..a };
        let e = SensorSpec::agree("controller [sensor]", &a, "simulator [sensor]", &b).unwrap_err().to_string();
        assert!(e.contains("controller [sensor] force_range_n") && e.contains("66.72"), "{e}");
        assert!(e.contains("simulator [sensor] force_range_n") && e.contains("100"), "{e}");
        assert!(SensorSpec::agree("a", &a, "b", &a).is_ok());
    }
}
