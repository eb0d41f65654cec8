//! From a wrench to the network's input pattern, and the force magnitude F of eq. (2).
//!
//! # Scaling (paper section 5.1, Fig. 7)
//! Each component is scaled linearly from its measuring range `[-R, +R]` to `[0, 1]`, so that
//! `0.5` is zero load, `[0, 0.5)` negative and `(0.5, 1]` positive: `p = 0.5 + c / (2 R)`. Forces
//! use the force range (±15 lbf in the paper), moments the torque range. The artmap library
//! complement-codes the pattern itself. A component beyond its range is an error
//! ([`PatternError::OutOfRange`]), never clipped: a clipped reading would teach the network a
//! force it did not see.
//!
//! # Moments about the tool centre point
//! The sensor reports moments about its own origin, about 0.1 m above the peg tip. Primitive
//! rotations turn about the tool centre point (the peg tip, `blindfold-core`), so we re-express
//! moments about the TCP, `M_tcp = M_sensor + (p_sensor - p_tcp) x F`, with the TCP
//! `tool_length_m` below the sensor (the tool transform every F/T sensor driver offers). Then a
//! moment is relieved by the rotation along it, as the sign convention of `ForceSensor` states,
//! and a lateral contact force does not masquerade as a moment through the gripper's lever arm
//! (about the sensor origin a 20 N push on the peg reads 2 N m, a third of the torque range, and a
//! rotation in the hole reads a moment of the *wrong* sign). `tool_length_m = 0` keeps the
//! sensor's own moments.
//!
//! # Weighting forces against moments in F (eq. 2)
//! Eq. (2) adds squared forces and squared moments, which have different units. We compute F on
//! the *range-normalised* components and express it in newtons by multiplying by the force range:
//! `F = R_f * sqrt(sum_i (c_i / R_i)^2)`. Equivalently, moments are converted to forces with the
//! characteristic length `L = R_m / R_f` (84.7 mm for the ±15 lbf / ±50 lbf in sensor). Why: this
//! is the F the network itself sees (distances between patterns are measured in the same scaled
//! space), it weighs each channel by how close it is to damaging the sensor, which is what the
//! F_limit of section 6.1 protects, and it does not depend on the sensor's (arbitrary) moment units.

use crate::config::SensorConfig;
use blindfold_core::Wrench;
use blindfold_core::wrench::COMPONENT_NAMES;

/// A scaled F/T pattern in `[0, 1]^6`, `[fx, fy, fz, mx, my, mz]`, 0.5 = zero load.
pub type Pattern = [f64; 6];

/// A reading that cannot be turned into a pattern.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PatternError {
    /// A component is outside the sensor's range (saturation): never clipped.
    #[error("{component} = {value} is outside the sensor range ±{range} (N or N m): saturated reading")]
    OutOfRange {
        /// Component name (`fx` ... `mz`).
        component: &'static str,
        /// The value, N or N m.
        value: f64,
        /// The range, N or N m.
        range: f64,
    },
    /// A component is NaN or infinite.
    #[error("{component} = {value} is not finite")]
    NonFinite {
        /// Component name.
        component: &'static str,
        /// The value.
        value: f64,
    },
}

/// Wrench scaling to patterns and the F of eq. (2) (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scaling {
    ranges: [f64; 6],
    tool_length_m: f64,
}

impl Scaling {
    /// Scaling for a sensor with the given (validated) ranges.
    pub fn new(sensor: &SensorConfig) -> Self {
        let (f, m) = (sensor.force_range_n(), sensor.torque_range_nm());
        Scaling { ranges: [f, f, f, m, m, m], tool_length_m: sensor.tool_length_m() }
    }

    /// The reading re-expressed about the tool centre point (see the module docs).
    pub fn at_tcp(&self, sensor_wrench: &Wrench) -> Wrench {
        if self.tool_length_m == 0.0 {
            *sensor_wrench
        } else {
            sensor_wrench.shifted([0.0; 3], [0.0, 0.0, -self.tool_length_m])
        }
    }

    /// The range of each component `[fx .. mz]`, N and N m.
    pub fn ranges(&self) -> [f64; 6] {
        self.ranges
    }

    /// The force range, N.
    pub fn force_range_n(&self) -> f64 {
        self.ranges[0]
    }

    /// Scales a wrench into a pattern.
    ///
    /// # Errors
    /// [`PatternError`] for a non-finite component or one outside its range.
    pub fn pattern(&self, w: &Wrench) -> Result<Pattern, PatternError> {
        let c = w.components();
        let mut p = [0.0; 6];
        for i in 0..6 {
            let (value, range, component) = (c[i], self.ranges[i], COMPONENT_NAMES[i]);
            if !value.is_finite() {
                return Err(PatternError::NonFinite { component, value });
            }
            if value.abs() > range {
                return Err(PatternError::OutOfRange { component, value, range });
            }
            p[i] = 0.5 + value / (2.0 * range);
        }
        Ok(p)
    }

    /// The wrench (about the TCP) a pattern stands for: the inverse of [`Scaling::pattern`].
    pub fn wrench(&self, p: &Pattern) -> Wrench {
        Wrench::from_components(std::array::from_fn(|i| (p[i] - 0.5) * 2.0 * self.ranges[i]))
    }

    /// What the sensor reads (moments about its origin) when the controller sees pattern `p`:
    /// the inverse of [`Scaling::at_tcp`] then [`Scaling::pattern`]. For test doubles.
    pub fn sensor_wrench(&self, p: &Pattern) -> Wrench {
        let tcp = self.wrench(p);
        if self.tool_length_m == 0.0 { tcp } else { tcp.shifted([0.0, 0.0, -self.tool_length_m], [0.0; 3]) }
    }

    /// F of eq. (2) in newton-equivalents: `R_f * sqrt(sum (c_i / R_i)^2)` (see the module docs).
    /// Defined for any finite wrench, also beyond the range.
    pub fn force(&self, w: &Wrench) -> f64 {
        blindfold_core::SensorSpec { force_range_n: self.ranges[0], torque_range_nm: self.ranges[3] }.force_eq2(w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::NncConfig;

    fn scaling() -> Scaling {
        Scaling::new(NncConfig::default().sensor())
    }

    #[test]
    fn zero_load_is_one_half_and_range_maps_to_the_unit_interval() {
        let s = scaling();
        assert_eq!(s.pattern(&Wrench::ZERO).unwrap(), [0.5; 6]);
        let r = s.ranges();
        let p = s.pattern(&Wrench::from_components([r[0], -r[1], 0.0, r[3], 0.0, -r[5]])).unwrap();
        assert_eq!(p, [1.0, 0.0, 0.5, 1.0, 0.5, 0.0]);
    }

    #[test]
    fn positive_components_map_to_the_upper_half() {
        let s = scaling();
        let p = s.pattern(&Wrench::new([1.0, -1.0, 0.0], [0.1, -0.1, 0.0])).unwrap();
        assert!(p[0] > 0.5 && p[1] < 0.5 && p[3] > 0.5 && p[4] < 0.5);
    }

    #[test]
    fn out_of_range_is_an_error_not_clipped() {
        let s = scaling();
        let w = Wrench::new([0.0, 0.0, s.force_range_n() * 1.01], [0.0; 3]);
        assert!(matches!(s.pattern(&w), Err(PatternError::OutOfRange { component: "fz", .. })));
        let w = Wrench::new([0.0; 3], [0.0, f64::NAN, 0.0]);
        assert!(matches!(s.pattern(&w), Err(PatternError::NonFinite { component: "my", .. })));
    }

    #[test]
    fn force_weighs_moments_by_the_range_ratio() {
        let s = scaling();
        let r = s.ranges();
        assert!((s.force(&Wrench::new([3.0, 4.0, 0.0], [0.0; 3])) - 5.0).abs() < 1e-12);
        // A full-range moment counts as a full-range force.
        let m = s.force(&Wrench::new([0.0; 3], [0.0, 0.0, r[5]]));
        assert!((m - r[0]).abs() < 1e-9, "{m}");
    }

    #[test]
    fn a_push_at_the_tip_has_no_moment_about_the_tcp() {
        let s = scaling();
        // 10 N along +x applied at the tip, 0.1 m below the sensor: about the sensor origin
        // M = r x F = (0, 0, -0.1) x (10, 0, 0) = (0, -1, 0).
        let at_sensor = Wrench::new([10.0, 0.0, 0.0], [0.0, -1.0, 0.0]);
        let tcp = s.at_tcp(&at_sensor);
        assert!(tcp.my_nm.abs() < 1e-12 && tcp.fx_n == 10.0, "{tcp:?}");
    }

    #[test]
    fn pattern_round_trips_to_the_wrench() {
        let s = scaling();
        let w = Wrench::new([1.0, -2.0, 3.0], [0.1, -0.2, 0.3]);
        let back = s.wrench(&s.pattern(&w).unwrap());
        for (a, b) in back.components().iter().zip(w.components()) {
            assert!((a - b).abs() < 1e-12);
        }
    }
}
