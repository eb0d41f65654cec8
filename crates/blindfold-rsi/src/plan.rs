//! Typed commands: a [`PoseIncrement`] (m, rad) becomes a [`Plan`] of per-cycle corrections in wire
//! units, within the per-cycle limits.
//!
//! Plans are kept in integer wire units (1e-4 mm, 1e-4 degree, the resolution written on the wire,
//! see [`crate::frame::DECIMALS`]). A motion of total `T` units over `N` cycles sends
//! `floor((k+1) T / N) - floor(k T / N)` in cycle `k`: every cycle is within the limit, the parts sum
//! to `T` exactly, and the path is a straight line in (x, y, z, A, B, C). The accumulated correction
//! is therefore known exactly and can be undone exactly.

use crate::error::RsiError;
use crate::frame::Cartesian;
use crate::rotation::abc_from_rotation_vector;
use blindfold_core::PoseIncrement;

/// Wire units per mm or degree.
pub const UNITS_PER: f64 = 1e4;

/// Largest motion one plan may carry, mm or degrees: bounds the plan's arithmetic and catches
/// unit mistakes (a metre passed as millimetres).
pub const MAX_MOTION: f64 = 1000.0;

/// A motion in wire units, split over cycles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Plan {
    /// Total correction, wire units, `[x, y, z, a, b, c]`.
    pub total: [i64; 6],
    /// Cycles it is spread over (>= 1).
    pub cycles: u32,
}

/// The per-cycle limits in wire units `[mm, mm, mm, deg, deg, deg]`.
pub(crate) fn limits_units(max_mm: f64, max_deg: f64) -> [i64; 6] {
    let mm = (max_mm * UNITS_PER + 1e-6).floor() as i64;
    let deg = (max_deg * UNITS_PER + 1e-6).floor() as i64;
    [mm, mm, mm, deg, deg, deg]
}

/// Converts an increment (m, rad) into wire units: translation m -> mm; rotation vector -> A, B, C
/// (see [`crate::rotation`]).
///
/// # Errors
/// [`RsiError::InvalidMotion`] if not finite or larger than [`MAX_MOTION`].
pub fn to_units(inc: &PoseIncrement) -> Result<[i64; 6], RsiError> {
    if !inc.is_finite() {
        return Err(RsiError::InvalidMotion("increment is not finite"));
    }
    let [a, b, c] = abc_from_rotation_vector(inc.rotation_rad());
    let v = [inc.dx_m * 1e3, inc.dy_m * 1e3, inc.dz_m * 1e3, a, b, c];
    if v.iter().any(|x| x.abs() > MAX_MOTION) {
        return Err(RsiError::InvalidMotion("increment larger than 1000 mm or 1000 degrees"));
    }
    Ok(v.map(|x| (x * UNITS_PER).round() as i64))
}

impl Plan {
    /// Plans `total` so that no cycle exceeds `limits` (wire units per cycle, each >= 1).
    pub fn new(total: [i64; 6], limits: [i64; 6]) -> Plan {
        let cycles = (0..6).map(|i| total[i].unsigned_abs().div_ceil(limits[i].max(1) as u64)).max().unwrap_or(0);
        Plan { total, cycles: u32::try_from(cycles.max(1)).unwrap_or(u32::MAX) }
    }

    /// Whether it moves at all.
    pub fn is_zero(&self) -> bool {
        self.total == [0; 6]
    }

    /// The correction of cycle `k` (0-based, `k < cycles`), wire units.
    pub fn step(&self, k: u32) -> [i64; 6] {
        let n = i128::from(self.cycles);
        let k = i128::from(k);
        std::array::from_fn(|i| {
            let t = i128::from(self.total[i]);
            ((k + 1) * t).div_euclid(n) as i64 - (k * t).div_euclid(n) as i64
        })
    }
}

/// Wire units to a [`Cartesian`] in mm and degrees.
pub fn units_to_cartesian(u: [i64; 6]) -> Cartesian {
    Cartesian::from_array(u.map(|x| x as f64 / UNITS_PER))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_sum_to_total_and_respect_limits() {
        let limits = [1000, 1000, 1000, 500, 500, 500];
        let total = [2345, -999, 0, 7, -1501, 0];
        let p = Plan::new(total, limits);
        assert_eq!(p.cycles, 4);
        let mut sum = [0i64; 6];
        for k in 0..p.cycles {
            let s = p.step(k);
            for i in 0..6 {
                assert!(s[i].abs() <= limits[i], "{s:?}");
                sum[i] += s[i];
            }
        }
        assert_eq!(sum, total);
    }

    #[test]
    fn small_motion_is_one_cycle_and_zero_is_zero() {
        let p = Plan::new([10, 0, 0, 0, 0, 0], [1000; 6]);
        assert_eq!((p.cycles, p.step(0)), (1, [10, 0, 0, 0, 0, 0]));
        assert!(Plan::new([0; 6], [1000; 6]).is_zero());
    }

    #[test]
    fn converts_si_to_wire_units() {
        let inc = PoseIncrement { dx_m: 1e-4, dz_m: -2.5e-4, drz_rad: 0.01_f64.to_radians(), ..PoseIncrement::ZERO };
        assert_eq!(to_units(&inc).unwrap(), [1000, 0, -2500, 100, 0, 0]);
        assert!(to_units(&PoseIncrement { dx_m: f64::NAN, ..PoseIncrement::ZERO }).is_err());
        assert!(to_units(&PoseIncrement { dy_m: 2.0, ..PoseIncrement::ZERO }).is_err());
    }
}
