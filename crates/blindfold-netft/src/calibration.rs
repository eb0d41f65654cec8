//! Calibration: counts per unit and the units, and the conversion of counts to SI.

use crate::frame::CalibReply;
use blindfold_core::Wrench;

/// Force units of the Net F/T (calibration codes 1 to 6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ForceUnit {
    /// 1: pound-force.
    Lbf,
    /// 2: newton.
    N,
    /// 3: kilopound-force.
    Klbf,
    /// 4: kilonewton.
    KN,
    /// 5: kilogram-force.
    Kgf,
    /// 6: gram-force.
    Gf,
}

/// Torque units of the Net F/T (calibration codes 1 to 6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TorqueUnit {
    /// 1: pound-force inch.
    LbfIn,
    /// 2: pound-force foot.
    LbfFt,
    /// 3: newton metre.
    Nm,
    /// 4: newton millimetre.
    Nmm,
    /// 5: kilogram-force centimetre.
    KgfCm,
    /// 6: kilonewton metre.
    KNm,
}

/// Standard gravity, m/s^2 (defines kgf and gf).
const G0: f64 = 9.806_65;
/// One pound-force in newtons (exact by definition of the avoirdupois pound and g0).
const LBF: f64 = blindfold_core::sensor::LBF_N;

impl ForceUnit {
    /// From the calibration code.
    pub fn from_code(c: u8) -> Option<Self> {
        Some(match c {
            1 => ForceUnit::Lbf,
            2 => ForceUnit::N,
            3 => ForceUnit::Klbf,
            4 => ForceUnit::KN,
            5 => ForceUnit::Kgf,
            6 => ForceUnit::Gf,
            _ => return None,
        })
    }

    /// The calibration code.
    pub fn code(self) -> u8 {
        self as u8 + 1
    }

    /// Newtons per unit.
    pub fn newtons(self) -> f64 {
        match self {
            ForceUnit::Lbf => LBF,
            ForceUnit::N => 1.0,
            ForceUnit::Klbf => 1000.0 * LBF,
            ForceUnit::KN => 1000.0,
            ForceUnit::Kgf => G0,
            ForceUnit::Gf => G0 / 1000.0,
        }
    }
}

impl TorqueUnit {
    /// From the calibration code.
    pub fn from_code(c: u8) -> Option<Self> {
        Some(match c {
            1 => TorqueUnit::LbfIn,
            2 => TorqueUnit::LbfFt,
            3 => TorqueUnit::Nm,
            4 => TorqueUnit::Nmm,
            5 => TorqueUnit::KgfCm,
            6 => TorqueUnit::KNm,
            _ => return None,
        })
    }

    /// The calibration code.
    pub fn code(self) -> u8 {
        self as u8 + 1
    }

    /// Newton metres per unit.
    pub fn newton_metres(self) -> f64 {
        match self {
            TorqueUnit::LbfIn => LBF * 0.0254,
            TorqueUnit::LbfFt => LBF * 0.3048,
            TorqueUnit::Nm => 1.0,
            TorqueUnit::Nmm => 1e-3,
            TorqueUnit::KgfCm => G0 * 0.01,
            TorqueUnit::KNm => 1000.0,
        }
    }
}

/// A rejected calibration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum CalibrationError {
    /// Unknown force unit code.
    #[error("unknown force unit code {0} (expected 1..=6)")]
    ForceUnit(u8),
    /// Unknown torque unit code.
    #[error("unknown torque unit code {0} (expected 1..=6)")]
    TorqueUnit(u8),
    /// Counts per unit must be positive.
    #[error("counts per {0} unit must be > 0")]
    ZeroCounts(&'static str),
}

/// A validated calibration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration {
    /// Force unit.
    pub force_unit: ForceUnit,
    /// Torque unit.
    pub torque_unit: TorqueUnit,
    /// Counts per force unit (> 0).
    pub counts_per_force: u32,
    /// Counts per torque unit (> 0).
    pub counts_per_torque: u32,
}

impl Calibration {
    /// A typical factory calibration of an ATI Nano/Mini sensor in SI: 1,000,000 counts per N and
    /// per N m (the Net F/T's default "counts per unit" for metric calibrations).
    pub const SI_DEFAULT: Calibration = Calibration {
        force_unit: ForceUnit::N,
        torque_unit: TorqueUnit::Nm,
        counts_per_force: 1_000_000,
        counts_per_torque: 1_000_000,
    };

    /// Validates a calibration given by its unit codes.
    ///
    /// # Errors
    /// [`CalibrationError`] for unknown codes or zero counts.
    pub fn new(
        force_units: u8,
        torque_units: u8,
        counts_per_force: u32,
        counts_per_torque: u32,
    ) -> Result<Self, CalibrationError> {
        let force_unit = ForceUnit::from_code(force_units).ok_or(CalibrationError::ForceUnit(force_units))?;
        let torque_unit = TorqueUnit::from_code(torque_units).ok_or(CalibrationError::TorqueUnit(torque_units))?;
        if counts_per_force == 0 {
            return Err(CalibrationError::ZeroCounts("force"));
        }
        if counts_per_torque == 0 {
            return Err(CalibrationError::ZeroCounts("torque"));
        }
        Ok(Calibration { force_unit, torque_unit, counts_per_force, counts_per_torque })
    }

    /// Validates a READCALINFO reply.
    ///
    /// # Errors
    /// As [`Calibration::new`].
    pub fn from_reply(r: &CalibReply) -> Result<Self, CalibrationError> {
        Self::new(r.force_units, r.torque_units, r.counts_per_force, r.counts_per_torque)
    }

    /// As a READCALINFO reply (scale factors 1).
    pub fn to_reply(&self) -> CalibReply {
        CalibReply {
            force_units: self.force_unit.code(),
            torque_units: self.torque_unit.code(),
            counts_per_force: self.counts_per_force,
            counts_per_torque: self.counts_per_torque,
            scale_factors: [1; 6],
        }
    }

    /// Newtons per count.
    pub fn n_per_count(&self) -> f64 {
        self.force_unit.newtons() / f64::from(self.counts_per_force)
    }

    /// Newton metres per count.
    pub fn nm_per_count(&self) -> f64 {
        self.torque_unit.newton_metres() / f64::from(self.counts_per_torque)
    }

    /// Counts -> wrench in N and N m: force = counts / counts_per_force, in the force unit, then
    /// to SI (likewise torque).
    pub fn to_wrench(&self, counts: &[i32; 6]) -> Wrench {
        let (f, t) = (self.n_per_count(), self.nm_per_count());
        Wrench::from_components(std::array::from_fn(|i| f64::from(counts[i]) * if i < 3 { f } else { t }))
    }

    /// Wrench (N, N m) -> counts, rounded and saturated at the i32 range (the emulator's side).
    pub fn to_counts(&self, w: &Wrench) -> [i32; 6] {
        let (f, t) = (self.n_per_count(), self.nm_per_count());
        let c = w.components();
        std::array::from_fn(|i| {
            let v = (c[i] / if i < 3 { f } else { t }).round();
            if v.is_nan() { 0 } else { v.clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32 }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_codes_round_trip() {
        for c in 1..=6 {
            assert_eq!(ForceUnit::from_code(c).unwrap().code(), c);
            assert_eq!(TorqueUnit::from_code(c).unwrap().code(), c);
        }
        assert!(ForceUnit::from_code(0).is_none() && TorqueUnit::from_code(7).is_none());
    }

    #[test]
    fn converts_imperial_counts_to_si() {
        // 1 lbf = 4.448 N; 1 lbf in = 0.112985 N m.
        let c = Calibration::new(1, 1, 1_000_000, 1_000_000).unwrap();
        let w = c.to_wrench(&[1_000_000, 0, -2_000_000, 1_000_000, 0, 0]);
        assert!((w.fx_n - 4.448_221_615_260_5).abs() < 1e-12);
        assert!((w.fz_n + 2.0 * 4.448_221_615_260_5).abs() < 1e-12);
        assert!((w.mx_nm - 0.112_984_829_027_617).abs() < 1e-12);
    }

    #[test]
    fn each_unit_has_its_si_factor() {
        let f = [4.448_221_615_260_5, 1.0, 4_448.221_615_260_5, 1000.0, 9.806_65, 0.009_806_65];
        let t = [0.112_984_829_027_616_7, 1.355_817_948_331_400_4, 1.0, 0.001, 0.098_066_5, 1000.0];
        for k in 0..6 {
            assert!((ForceUnit::from_code(k as u8 + 1).unwrap().newtons() - f[k]).abs() < 1e-9 * f[k]);
            assert!((TorqueUnit::from_code(k as u8 + 1).unwrap().newton_metres() - t[k]).abs() < 1e-9 * t[k]);
        }
    }

    #[test]
    fn counts_round_trip_and_saturate() {
        let c = Calibration::SI_DEFAULT;
        let w = Wrench::new([1.5, -2.25, 10.0], [0.01, 0.0, -0.3]);
        assert_eq!(c.to_wrench(&c.to_counts(&w)), w);
        let big = c.to_counts(&Wrench::new([1e9, -1e9, f64::NAN], [0.0; 3]));
        assert_eq!(&big[..3], &[i32::MAX, i32::MIN, 0]);
    }

    #[test]
    fn rejects_unknown_force_unit() {
        assert_eq!(Calibration::new(9, 3, 1, 1), Err(CalibrationError::ForceUnit(9)));
    }

    #[test]
    fn rejects_unknown_torque_unit() {
        assert_eq!(Calibration::new(2, 0, 1, 1), Err(CalibrationError::TorqueUnit(0)));
    }

    #[test]
    fn rejects_zero_counts() {
        assert_eq!(Calibration::new(2, 3, 0, 1), Err(CalibrationError::ZeroCounts("force")));
        assert_eq!(Calibration::new(2, 3, 1, 0), Err(CalibrationError::ZeroCounts("torque")));
    }
}
