//! The six-axis wrench a wrist force/torque sensor reports.

use serde::{Deserialize, Serialize};

/// A force/torque reading: force in newtons and moment in newton metres, axes parallel to the world
/// frame, moment about the sensor origin.
///
/// Serialised with the short keys `fx fy fz mx my mz` that robot people use; the units are always
/// N and N m.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Wrench {
    /// Force along x, N.
    #[serde(rename = "fx")]
    pub fx_n: f64,
    /// Force along y, N.
    #[serde(rename = "fy")]
    pub fy_n: f64,
    /// Force along z, N.
    #[serde(rename = "fz")]
    pub fz_n: f64,
    /// Moment about x, N m.
    #[serde(rename = "mx")]
    pub mx_nm: f64,
    /// Moment about y, N m.
    #[serde(rename = "my")]
    pub my_nm: f64,
    /// Moment about z, N m.
    #[serde(rename = "mz")]
    pub mz_nm: f64,
}

/// Names of the six components, in [`Wrench::components`] order.
pub const COMPONENT_NAMES: [&str; 6] = ["fx", "fy", "fz", "mx", "my", "mz"];

impl Wrench {
    /// The zero wrench.
    pub const ZERO: Wrench = Wrench { fx_n: 0.0, fy_n: 0.0, fz_n: 0.0, mx_nm: 0.0, my_nm: 0.0, mz_nm: 0.0 };

    /// Builds a wrench from a force (N) and a moment (N m).
    pub fn new(force_n: [f64; 3], moment_nm: [f64; 3]) -> Self {
        Wrench {
            fx_n: force_n[0],
            fy_n: force_n[1],
            fz_n: force_n[2],
            mx_nm: moment_nm[0],
            my_nm: moment_nm[1],
            mz_nm: moment_nm[2],
        }
    }

    /// Builds a wrench from `[fx, fy, fz, mx, my, mz]` (N, N m).
    pub fn from_components(c: [f64; 6]) -> Self {
        Wrench::new([c[0], c[1], c[2]], [c[3], c[4], c[5]])
    }

    /// `[fx, fy, fz, mx, my, mz]` in N and N m.
    pub fn components(&self) -> [f64; 6] {
        [self.fx_n, self.fy_n, self.fz_n, self.mx_nm, self.my_nm, self.mz_nm]
    }

    /// The force part, N.
    pub fn force_n(&self) -> [f64; 3] {
        [self.fx_n, self.fy_n, self.fz_n]
    }

    /// The moment part, N m.
    pub fn moment_nm(&self) -> [f64; 3] {
        [self.mx_nm, self.my_nm, self.mz_nm]
    }

    /// The first non-finite component, as `(name, value)`, if any.
    pub fn first_non_finite(&self) -> Option<(&'static str, f64)> {
        self.components().into_iter().zip(COMPONENT_NAMES).find(|(v, _)| !v.is_finite()).map(|(v, n)| (n, v))
    }

    /// Euclidean norm of the force part, N.
    pub fn force_magnitude_n(&self) -> f64 {
        let [x, y, z] = self.force_n();
        (x * x + y * y + z * z).sqrt()
    }

    /// Moves the moment reference point: given this wrench measured about point `from` (m), returns
    /// the same load expressed about point `to` (m): `M_to = M_from + (from - to) x F`.
    pub fn shifted(&self, from_m: [f64; 3], to_m: [f64; 3]) -> Wrench {
        let r = [from_m[0] - to_m[0], from_m[1] - to_m[1], from_m[2] - to_m[2]];
        let f = self.force_n();
        let c = [r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]];
        Wrench::new(f, [self.mx_nm + c[0], self.my_nm + c[1], self.mz_nm + c[2]])
    }
}

impl std::ops::Add for Wrench {
    type Output = Wrench;
    fn add(self, o: Wrench) -> Wrench {
        let (a, b) = (self.components(), o.components());
        Wrench::from_components(std::array::from_fn(|i| a[i] + b[i]))
    }
}

impl std::ops::Sub for Wrench {
    type Output = Wrench;
    fn sub(self, o: Wrench) -> Wrench {
        let (a, b) = (self.components(), o.components());
        Wrench::from_components(std::array::from_fn(|i| a[i] - b[i]))
    }
}

impl std::ops::Neg for Wrench {
    type Output = Wrench;
    fn neg(self) -> Wrench {
        Wrench::from_components(self.components().map(|v| -v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serialises_with_short_keys() {
        let w = Wrench::new([1.0, 2.0, 3.0], [0.1, 0.2, 0.3]);
        let s = serde_json::to_string(&w).unwrap();
        assert!(s.contains("\"fx\":1.0") && s.contains("\"mz\":0.3"), "{s}");
        let back: Wrench = serde_json::from_str(&s).unwrap();
        assert_eq!(back, w);
    }

    #[test]
    fn shifting_moment_point_adds_lever_arm() {
        // 10 N along -z applied about the origin, seen from a point 0.1 m along +x:
        // M_to = (from - to) x F = (-0.1, 0, 0) x (0, 0, -10) = (0, -1, 0).
        let w = Wrench::new([0.0, 0.0, -10.0], [0.0; 3]);
        let s = w.shifted([0.0; 3], [0.1, 0.0, 0.0]);
        assert!((s.my_nm - -1.0).abs() < 1e-12, "{s:?}");
        assert_eq!(s.mx_nm, 0.0);
    }

    #[test]
    fn finds_non_finite_component() {
        let mut w = Wrench::ZERO;
        assert_eq!(w.first_non_finite(), None);
        w.my_nm = f64::NAN;
        assert_eq!(w.first_non_finite().map(|(n, _)| n), Some("my"));
    }
}
