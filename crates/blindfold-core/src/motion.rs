//! The twelve primitive motions (paper section 5.1) and the pose increments they command.

use serde::{Deserialize, Serialize};

/// One of the six Cartesian degrees of freedom.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Axis {
    /// Translation along x.
    X,
    /// Translation along y.
    Y,
    /// Translation along z (the insertion axis).
    Z,
    /// Rotation about x.
    Rx,
    /// Rotation about y.
    Ry,
    /// Rotation about z.
    Rz,
}

impl Axis {
    /// All axes in `[x, y, z, rx, ry, rz]` order (the wrench component order).
    pub const ALL: [Axis; 6] = [Axis::X, Axis::Y, Axis::Z, Axis::Rx, Axis::Ry, Axis::Rz];

    /// Position of this axis in `[x, y, z, rx, ry, rz]`.
    pub fn index(self) -> usize {
        self as usize
    }

    /// Whether this is a translation.
    pub fn is_linear(self) -> bool {
        matches!(self, Axis::X | Axis::Y | Axis::Z)
    }
}

/// Direction along an axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Sign {
    /// Positive direction.
    Plus,
    /// Negative direction.
    Minus,
}

impl Sign {
    /// +1.0 or -1.0.
    pub fn factor(self) -> f64 {
        match self {
            Sign::Plus => 1.0,
            Sign::Minus => -1.0,
        }
    }
}

/// The twelve primitive motions (PM) of the paper: ±X ±Y ±Z ±Rx ±Ry ±Rz.
///
/// The order is the PKB order of the paper's Fig. 7 and is stable: [`PrimitiveMotion::index`] is
/// used in files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum PrimitiveMotion {
    /// +x.
    #[serde(rename = "X+")]
    XPlus,
    /// -x.
    #[serde(rename = "X-")]
    XMinus,
    /// +y.
    #[serde(rename = "Y+")]
    YPlus,
    /// -y.
    #[serde(rename = "Y-")]
    YMinus,
    /// +z (away from the block).
    #[serde(rename = "Z+")]
    ZPlus,
    /// -z (the insertion direction).
    #[serde(rename = "Z-")]
    ZMinus,
    /// Positive rotation about x.
    #[serde(rename = "Rx+")]
    RxPlus,
    /// Negative rotation about x.
    #[serde(rename = "Rx-")]
    RxMinus,
    /// Positive rotation about y.
    #[serde(rename = "Ry+")]
    RyPlus,
    /// Negative rotation about y.
    #[serde(rename = "Ry-")]
    RyMinus,
    /// Positive rotation about z.
    #[serde(rename = "Rz+")]
    RzPlus,
    /// Negative rotation about z.
    #[serde(rename = "Rz-")]
    RzMinus,
}

impl PrimitiveMotion {
    /// All twelve, in PKB order.
    pub const ALL: [PrimitiveMotion; 12] = [
        PrimitiveMotion::XPlus,
        PrimitiveMotion::XMinus,
        PrimitiveMotion::YPlus,
        PrimitiveMotion::YMinus,
        PrimitiveMotion::ZPlus,
        PrimitiveMotion::ZMinus,
        PrimitiveMotion::RxPlus,
        PrimitiveMotion::RxMinus,
        PrimitiveMotion::RyPlus,
        PrimitiveMotion::RyMinus,
        PrimitiveMotion::RzPlus,
        PrimitiveMotion::RzMinus,
    ];

    /// Stable index 0..12 in PKB order.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The motion with this index, if `index < 12`.
    pub fn from_index(index: usize) -> Option<Self> {
        Self::ALL.get(index).copied()
    }

    /// The motion along `axis` in direction `sign`.
    pub fn new(axis: Axis, sign: Sign) -> Self {
        let base = axis.index() * 2;
        Self::ALL[base + usize::from(sign == Sign::Minus)]
    }

    /// The axis it moves along or about.
    pub fn axis(self) -> Axis {
        Axis::ALL[self.index() / 2]
    }

    /// Its direction.
    pub fn sign(self) -> Sign {
        if self.index().is_multiple_of(2) { Sign::Plus } else { Sign::Minus }
    }

    /// The motion in the opposite direction.
    pub fn opposite(self) -> Self {
        Self::ALL[self.index() ^ 1]
    }

    /// Whether it moves along the insertion axis (Z+ or Z-): such motions are never learned
    /// (paper section 6.1).
    pub fn is_insertion_axis(self) -> bool {
        self.axis() == Axis::Z
    }

    /// Whether it is an alignment motion in the paper's Table 1 sense: any motion other than Z-.
    pub fn is_alignment(self) -> bool {
        self != PrimitiveMotion::ZMinus
    }

    /// The short name used by the paper: `X+`, `Rz-`, ...
    pub fn name(self) -> &'static str {
        const NAMES: [&str; 12] = ["X+", "X-", "Y+", "Y-", "Z+", "Z-", "Rx+", "Rx-", "Ry+", "Ry-", "Rz+", "Rz-"];
        NAMES[self.index()]
    }

    /// The pose increment this motion commands with the given step sizes.
    pub fn increment(self, steps: &StepSizes) -> PoseIncrement {
        let mut v = [0.0; 6];
        let magnitude = if self.axis().is_linear() { steps.linear_m() } else { steps.angular_rad() };
        v[self.axis().index()] = self.sign().factor() * magnitude;
        PoseIncrement::from_components(v)
    }
}

impl std::fmt::Display for PrimitiveMotion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Error for an unknown motion name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown primitive motion `{0}`: expected one of X+ X- Y+ Y- Z+ Z- Rx+ Rx- Ry+ Ry- Rz+ Rz-")]
pub struct UnknownMotion(pub String);

impl std::str::FromStr for PrimitiveMotion {
    type Err = UnknownMotion;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL.into_iter().find(|m| m.name().eq_ignore_ascii_case(s)).ok_or_else(|| UnknownMotion(s.to_string()))
    }
}

/// A small relative Cartesian motion of the tool: translation in metres and a small rotation vector
/// in radians about the tool centre point (the peg tip), both in the world frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseIncrement {
    /// Translation along x, m.
    pub dx_m: f64,
    /// Translation along y, m.
    pub dy_m: f64,
    /// Translation along z, m.
    pub dz_m: f64,
    /// Rotation about x, rad.
    pub drx_rad: f64,
    /// Rotation about y, rad.
    pub dry_rad: f64,
    /// Rotation about z, rad.
    pub drz_rad: f64,
}

impl PoseIncrement {
    /// No motion.
    pub const ZERO: PoseIncrement =
        PoseIncrement { dx_m: 0.0, dy_m: 0.0, dz_m: 0.0, drx_rad: 0.0, dry_rad: 0.0, drz_rad: 0.0 };

    /// From `[dx, dy, dz, drx, dry, drz]` (m, rad).
    pub fn from_components(c: [f64; 6]) -> Self {
        PoseIncrement { dx_m: c[0], dy_m: c[1], dz_m: c[2], drx_rad: c[3], dry_rad: c[4], drz_rad: c[5] }
    }

    /// `[dx, dy, dz, drx, dry, drz]` (m, rad).
    pub fn components(&self) -> [f64; 6] {
        [self.dx_m, self.dy_m, self.dz_m, self.drx_rad, self.dry_rad, self.drz_rad]
    }

    /// Translation part, m.
    pub fn translation_m(&self) -> [f64; 3] {
        [self.dx_m, self.dy_m, self.dz_m]
    }

    /// Rotation part, rad.
    pub fn rotation_rad(&self) -> [f64; 3] {
        [self.drx_rad, self.dry_rad, self.drz_rad]
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.components().iter().all(|v| v.is_finite())
    }

    /// This increment scaled by `k`.
    pub fn scaled(&self, k: f64) -> Self {
        Self::from_components(self.components().map(|v| v * k))
    }
}

/// The size of one primitive motion step: validated, positive and finite.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawStepSizes", into = "RawStepSizes")]
pub struct StepSizes {
    linear_m: f64,
    angular_rad: f64,
}

/// Unvalidated form of [`StepSizes`] used for (de)serialisation.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStepSizes {
    linear_m: f64,
    angular_rad: f64,
}

impl TryFrom<RawStepSizes> for StepSizes {
    type Error = InvalidStepSizes;
    fn try_from(r: RawStepSizes) -> Result<Self, Self::Error> {
        StepSizes::new(r.linear_m, r.angular_rad)
    }
}

impl From<StepSizes> for RawStepSizes {
    fn from(s: StepSizes) -> Self {
        RawStepSizes { linear_m: s.linear_m, angular_rad: s.angular_rad }
    }
}

/// Rejected step sizes.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid step size {name} = {value}: must be finite and > 0")]
pub struct InvalidStepSizes {
    /// Which parameter.
    pub name: &'static str,
    /// Its rejected value.
    pub value: f64,
}

impl StepSizes {
    /// Validates the linear step (m) and angular step (rad).
    pub fn new(linear_m: f64, angular_rad: f64) -> Result<Self, InvalidStepSizes> {
        for (name, value) in [("linear_m", linear_m), ("angular_rad", angular_rad)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(InvalidStepSizes { name, value });
            }
        }
        Ok(StepSizes { linear_m, angular_rad })
    }

    /// Linear step, m.
    pub fn linear_m(&self) -> f64 {
        self.linear_m
    }

    /// Angular step, rad.
    pub fn angular_rad(&self) -> f64 {
        self.angular_rad
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_axis_sign_are_consistent() {
        for (i, m) in PrimitiveMotion::ALL.into_iter().enumerate() {
            assert_eq!(m.index(), i);
            assert_eq!(PrimitiveMotion::from_index(i), Some(m));
            assert_eq!(PrimitiveMotion::new(m.axis(), m.sign()), m);
            assert_eq!(m.opposite().opposite(), m);
            assert_ne!(m.opposite(), m);
            assert_eq!(m.name().parse::<PrimitiveMotion>().unwrap(), m);
        }
        assert_eq!(PrimitiveMotion::from_index(12), None);
    }

    #[test]
    fn insertion_axis_and_alignment() {
        assert!(PrimitiveMotion::ZPlus.is_insertion_axis());
        assert!(PrimitiveMotion::ZMinus.is_insertion_axis());
        assert!(!PrimitiveMotion::RzPlus.is_insertion_axis());
        assert!(PrimitiveMotion::ZPlus.is_alignment());
        assert!(!PrimitiveMotion::ZMinus.is_alignment());
    }

    #[test]
    fn increment_uses_the_right_step() {
        let s = StepSizes::new(1e-4, 0.01).unwrap();
        assert_eq!(PrimitiveMotion::YMinus.increment(&s).dy_m, -1e-4);
        assert_eq!(PrimitiveMotion::RzPlus.increment(&s).drz_rad, 0.01);
        assert_eq!(PrimitiveMotion::RzPlus.increment(&s).dx_m, 0.0);
    }

    #[test]
    fn rejects_non_positive_linear_step() {
        assert!(StepSizes::new(0.0, 0.01).is_err());
    }

    #[test]
    fn rejects_nan_angular_step() {
        assert!(StepSizes::new(1e-4, f64::NAN).is_err());
    }

    #[test]
    fn serde_validates_step_sizes() {
        let bad: Result<StepSizes, _> = serde_json::from_str(r#"{"linear_m": -1.0, "angular_rad": 0.1}"#);
        assert!(bad.is_err());
        let unknown: Result<StepSizes, _> =
            serde_json::from_str(r#"{"linear_m": 1.0, "angular_rad": 0.1, "extra": 1}"#);
        assert!(unknown.is_err());
    }
}
