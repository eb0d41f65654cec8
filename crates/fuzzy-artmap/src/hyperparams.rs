//! Parameters, and their validation into the types the algorithms accept (the linfa `check()` pattern).
//!
//! A `*Params` struct is plain data (serde, public fields). [`FuzzyArtParams::check`] and friends validate it into a
//! `Valid*Params` whose fields are private: the algorithms only accept the valid type, so a network can never run
//! with parameters that were changed after validation.

use crate::ArtmapError;
use serde::{Deserialize, Serialize};

/// Which committed categories an input may be searched against (1992 paper, eq. 17 and the text around it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SearchRule {
    /// The paper's rule (default): the uncommitted node, with `w = 1` (eq. 17), takes part in the competition with
    /// `T_u = M / (alpha + 2M)`. A committed category whose `T_j < T_u` is never searched: the uncommitted node wins
    /// first and always resonates. Ties go to the committed node (lower index).
    #[default]
    Paper,
    /// Search every committed category (in decreasing `T_j`) before committing a new one, as several popular
    /// implementations do. Gives fewer, larger categories on noisy or high-dimensional data.
    Exhaustive,
}

/// Parameters of one Fuzzy ART module (1992 paper, section II).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FuzzyArtParams {
    /// Choice parameter `alpha > 0` (eq. 2). Small values (0.001) favour the category with the best fit.
    pub alpha: f64,
    /// Learning rate `beta` in (0, 1] (eq. 11). `1` is fast learning; `< 1` is fast-commit slow-recode (a new
    /// category always learns with `beta = 1`).
    pub beta: f64,
    /// Vigilance `rho` in [0, 1] (eq. 7). For ARTa in an ARTMAP this is the baseline `rho_a_bar`.
    pub rho: f64,
    /// Which categories the search visits.
    #[serde(default)]
    pub search: SearchRule,
}

impl Default for FuzzyArtParams {
    /// `alpha = 0.001`, `beta = 1` (fast learning), `rho = 0`, the paper's search rule.
    fn default() -> Self {
        Self { alpha: 0.001, beta: 1.0, rho: 0.0, search: SearchRule::Paper }
    }
}

/// Validated [`FuzzyArtParams`]. Obtain one with [`FuzzyArtParams::check`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "FuzzyArtParams", into = "FuzzyArtParams")]
pub struct ValidFuzzyArtParams(FuzzyArtParams);

fn invalid(name: &'static str, value: f64, requirement: &'static str) -> ArtmapError {
    ArtmapError::InvalidParameter { name, value, requirement }
}

impl FuzzyArtParams {
    /// Validates: `alpha` finite and `> 0`, `beta` in (0, 1], `rho` in [0, 1].
    pub fn check(self) -> Result<ValidFuzzyArtParams, ArtmapError> {
        if !(self.alpha.is_finite() && self.alpha > 0.0) {
            return Err(invalid("alpha", self.alpha, "finite and > 0"));
        }
        if !(self.beta > 0.0 && self.beta <= 1.0) {
            return Err(invalid("beta", self.beta, "in (0, 1]"));
        }
        if !(0.0..=1.0).contains(&self.rho) {
            return Err(invalid("rho", self.rho, "in [0, 1]"));
        }
        Ok(ValidFuzzyArtParams(self))
    }
}

impl TryFrom<FuzzyArtParams> for ValidFuzzyArtParams {
    type Error = ArtmapError;
    fn try_from(p: FuzzyArtParams) -> Result<Self, ArtmapError> {
        p.check()
    }
}

impl From<ValidFuzzyArtParams> for FuzzyArtParams {
    fn from(v: ValidFuzzyArtParams) -> Self {
        v.0
    }
}

impl ValidFuzzyArtParams {
    /// Choice parameter `alpha`.
    pub fn alpha(&self) -> f64 {
        self.0.alpha
    }
    /// Learning rate `beta`.
    pub fn beta(&self) -> f64 {
        self.0.beta
    }
    /// Vigilance `rho` (baseline `rho_a_bar` for ARTa).
    pub fn rho(&self) -> f64 {
        self.0.rho
    }
    /// The search rule.
    pub fn search(&self) -> SearchRule {
        self.0.search
    }
    /// The plain parameters, e.g. to modify and re-check.
    pub fn params(&self) -> FuzzyArtParams {
        self.0
    }
}

/// Match tracking: how ARTa's vigilance is raised after a map-field mismatch (eq. 36):
/// `rho_a <- |A ∧ w_J| / |A| + epsilon`, then the search goes on with `J` reset. `rho_a` returns to its baseline
/// `rho_a_bar` at the start of every input.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum MatchTracking {
    /// MT+ (the 1992 paper): `epsilon > 0`. An input identical to a category's hyperbox corner set (match 1) that
    /// predicts the wrong class drives `rho_a` above 1: see [`OverflowPolicy`].
    Plus {
        /// Small positive increment, `0 < epsilon < 1`.
        epsilon: f64,
    },
    /// MT- (Boston University reference code): `epsilon < 0`. Allows a new category identical to an existing one,
    /// so identical inputs with different labels each get a category.
    Minus {
        /// Small negative increment, `-1 < epsilon < 0`.
        epsilon: f64,
    },
    /// MT0: `epsilon = 0`; `rho_a` is raised to exactly the match of the reset category.
    Zero,
}

impl MatchTracking {
    /// The `epsilon` of eq. 36 (0 for MT0).
    pub fn epsilon(&self) -> f64 {
        match *self {
            MatchTracking::Plus { epsilon } | MatchTracking::Minus { epsilon } => epsilon,
            MatchTracking::Zero => 0.0,
        }
    }

    fn check(self) -> Result<Self, ArtmapError> {
        match self {
            MatchTracking::Plus { epsilon } if !(epsilon > 0.0 && epsilon < 1.0) => {
                Err(invalid("epsilon", epsilon, "in (0, 1) for MT+"))
            }
            MatchTracking::Minus { epsilon } if !(epsilon < 0.0 && epsilon > -1.0) => {
                Err(invalid("epsilon", epsilon, "in (-1, 0) for MT-"))
            }
            mt => Ok(mt),
        }
    }
}

impl Default for MatchTracking {
    /// MT+ with `epsilon = 0.001`.
    fn default() -> Self {
        MatchTracking::Plus { epsilon: 0.001 }
    }
}

/// What happens when match tracking drives `rho_a` above 1, so that no ARTa category, not even an uncommitted one,
/// can resonate. With MT+ this happens exactly when an input falls inside (or on) the hyperbox of a category that
/// predicts something else, e.g. identical inputs with different labels.
///
/// Under either policy nothing is learned for that input: no ARTa or ARTb category is committed or changed and the
/// map field is untouched (in particular no duplicate category is created). The network is exactly as before.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum OverflowPolicy {
    /// The paper: F2 shuts down for this input and nothing is learned; `train_one` returns an outcome that says so.
    #[default]
    Skip,
    /// Nothing is learned and `train_one` returns [`ArtmapError::MatchTrackingOverflow`].
    Error,
}

/// Parameters of a full Fuzzy ARTMAP (ARTa, ARTb, map field).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FuzzyArtmapParams {
    /// ARTa; its `rho` is the baseline vigilance `rho_a_bar`.
    pub art_a: FuzzyArtParams,
    /// ARTb.
    pub art_b: FuzzyArtParams,
    /// Map-field vigilance `rho_ab` in [0, 1] (eq. 35). With fast learning every value in (0, 1] behaves the same
    /// (a category predicts one ARTb category or none); `0` disables the map-field reset.
    pub rho_ab: f64,
    /// Match-tracking variant.
    pub match_tracking: MatchTracking,
    /// Overflow policy.
    #[serde(default)]
    pub overflow: OverflowPolicy,
}

/// Validated [`FuzzyArtmapParams`]. Obtain one with [`FuzzyArtmapParams::check`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "FuzzyArtmapParams", into = "FuzzyArtmapParams")]
pub struct ValidFuzzyArtmapParams {
    pub(crate) art_a: ValidFuzzyArtParams,
    pub(crate) art_b: ValidFuzzyArtParams,
    pub(crate) rho_ab: f64,
    pub(crate) match_tracking: MatchTracking,
    pub(crate) overflow: OverflowPolicy,
}

impl FuzzyArtmapParams {
    /// Validates both modules, `rho_ab` in [0, 1] and the match-tracking `epsilon`.
    pub fn check(self) -> Result<ValidFuzzyArtmapParams, ArtmapError> {
        let art_a = self.art_a.check()?;
        let art_b = self.art_b.check()?;
        if !(0.0..=1.0).contains(&self.rho_ab) {
            return Err(invalid("rho_ab", self.rho_ab, "in [0, 1]"));
        }
        let match_tracking = self.match_tracking.check()?;
        Ok(ValidFuzzyArtmapParams { art_a, art_b, rho_ab: self.rho_ab, match_tracking, overflow: self.overflow })
    }
}

impl TryFrom<FuzzyArtmapParams> for ValidFuzzyArtmapParams {
    type Error = ArtmapError;
    fn try_from(p: FuzzyArtmapParams) -> Result<Self, ArtmapError> {
        p.check()
    }
}

impl From<ValidFuzzyArtmapParams> for FuzzyArtmapParams {
    fn from(v: ValidFuzzyArtmapParams) -> Self {
        v.params()
    }
}

impl ValidFuzzyArtmapParams {
    /// ARTa parameters.
    pub fn art_a(&self) -> ValidFuzzyArtParams {
        self.art_a
    }
    /// ARTb parameters.
    pub fn art_b(&self) -> ValidFuzzyArtParams {
        self.art_b
    }
    /// Map-field vigilance.
    pub fn rho_ab(&self) -> f64 {
        self.rho_ab
    }
    /// Match-tracking variant.
    pub fn match_tracking(&self) -> MatchTracking {
        self.match_tracking
    }
    /// Overflow policy.
    pub fn overflow(&self) -> OverflowPolicy {
        self.overflow
    }
    /// The plain parameters.
    pub fn params(&self) -> FuzzyArtmapParams {
        FuzzyArtmapParams {
            art_a: self.art_a.params(),
            art_b: self.art_b.params(),
            rho_ab: self.rho_ab,
            match_tracking: self.match_tracking,
            overflow: self.overflow,
        }
    }
}

/// Parameters of a simplified ARTMAP: one Fuzzy ART module (ARTa) whose categories map to integer class labels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimplifiedArtmapParams {
    /// ARTa; its `rho` is the baseline vigilance `rho_a_bar`.
    pub art_a: FuzzyArtParams,
    /// Match-tracking variant.
    pub match_tracking: MatchTracking,
    /// Overflow policy.
    #[serde(default)]
    pub overflow: OverflowPolicy,
}

impl Default for SimplifiedArtmapParams {
    /// `alpha = 0.001`, `beta = 1`, `rho_a_bar = 0`, paper search rule, MT+ with `epsilon = 0.001`, skip on overflow.
    fn default() -> Self {
        Self {
            art_a: FuzzyArtParams::default(),
            match_tracking: MatchTracking::default(),
            overflow: OverflowPolicy::Skip,
        }
    }
}

/// Validated [`SimplifiedArtmapParams`]. Obtain one with [`SimplifiedArtmapParams::check`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SimplifiedArtmapParams", into = "SimplifiedArtmapParams")]
pub struct ValidSimplifiedArtmapParams {
    pub(crate) art_a: ValidFuzzyArtParams,
    pub(crate) match_tracking: MatchTracking,
    pub(crate) overflow: OverflowPolicy,
}

impl SimplifiedArtmapParams {
    /// Validates ARTa and the match-tracking `epsilon`.
    pub fn check(self) -> Result<ValidSimplifiedArtmapParams, ArtmapError> {
        Ok(ValidSimplifiedArtmapParams {
            art_a: self.art_a.check()?,
            match_tracking: self.match_tracking.check()?,
            overflow: self.overflow,
        })
    }
}

impl TryFrom<SimplifiedArtmapParams> for ValidSimplifiedArtmapParams {
    type Error = ArtmapError;
    fn try_from(p: SimplifiedArtmapParams) -> Result<Self, ArtmapError> {
        p.check()
    }
}

impl From<ValidSimplifiedArtmapParams> for SimplifiedArtmapParams {
    fn from(v: ValidSimplifiedArtmapParams) -> Self {
        v.params()
    }
}

impl ValidSimplifiedArtmapParams {
    /// ARTa parameters.
    pub fn art_a(&self) -> ValidFuzzyArtParams {
        self.art_a
    }
    /// Match-tracking variant.
    pub fn match_tracking(&self) -> MatchTracking {
        self.match_tracking
    }
    /// Overflow policy.
    pub fn overflow(&self) -> OverflowPolicy {
        self.overflow
    }
    /// The plain parameters.
    pub fn params(&self) -> SimplifiedArtmapParams {
        SimplifiedArtmapParams {
            art_a: self.art_a.params(),
            match_tracking: self.match_tracking,
            overflow: self.overflow,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn art(alpha: f64, beta: f64, rho: f64) -> FuzzyArtParams {
        FuzzyArtParams { alpha, beta, rho, search: SearchRule::Paper }
    }

    fn map(rho_ab: f64, match_tracking: MatchTracking) -> FuzzyArtmapParams {
        FuzzyArtmapParams {
            art_a: art(0.001, 1.0, 0.2),
            art_b: art(0.001, 1.0, 0.9),
            rho_ab,
            match_tracking,
            overflow: OverflowPolicy::default(),
        }
    }

    fn rejected(r: Result<impl std::fmt::Debug, ArtmapError>) -> &'static str {
        match r {
            Err(ArtmapError::InvalidParameter { name, .. }) => name,
            other => panic!("expected InvalidParameter, got {other:?}"),
        }
    }

    #[test]
    fn accepts_the_papers_controller_parameters() {
        map(0.7, MatchTracking::Plus { epsilon: 0.001 }).check().unwrap();
        map(0.0, MatchTracking::Zero).check().unwrap();
        map(1.0, MatchTracking::Minus { epsilon: -0.001 }).check().unwrap();
        art(1e-9, 1e-9, 1.0).check().unwrap();
    }

    #[test]
    fn rejects_zero_alpha() {
        assert_eq!(rejected(art(0.0, 1.0, 0.5).check()), "alpha");
    }
    #[test]
    fn rejects_negative_alpha() {
        assert_eq!(rejected(art(-0.1, 1.0, 0.5).check()), "alpha");
    }
    #[test]
    fn rejects_nan_alpha() {
        assert_eq!(rejected(art(f64::NAN, 1.0, 0.5).check()), "alpha");
    }
    #[test]
    fn rejects_infinite_alpha() {
        assert_eq!(rejected(art(f64::INFINITY, 1.0, 0.5).check()), "alpha");
    }
    #[test]
    fn rejects_zero_beta() {
        assert_eq!(rejected(art(0.001, 0.0, 0.5).check()), "beta");
    }
    #[test]
    fn rejects_beta_above_one() {
        assert_eq!(rejected(art(0.001, 1.0 + 1e-12, 0.5).check()), "beta");
    }
    #[test]
    fn rejects_nan_beta() {
        assert_eq!(rejected(art(0.001, f64::NAN, 0.5).check()), "beta");
    }
    #[test]
    fn rejects_negative_rho() {
        assert_eq!(rejected(art(0.001, 1.0, -0.01).check()), "rho");
    }
    #[test]
    fn rejects_rho_above_one() {
        assert_eq!(rejected(art(0.001, 1.0, 1.01).check()), "rho");
    }
    #[test]
    fn rejects_nan_rho() {
        assert_eq!(rejected(art(0.001, 1.0, f64::NAN).check()), "rho");
    }
    #[test]
    fn rejects_invalid_art_b_parameters() {
        let mut p = map(0.7, MatchTracking::default());
        p.art_b.rho = 2.0;
        assert_eq!(rejected(p.check()), "rho");
    }
    #[test]
    fn rejects_negative_rho_ab() {
        assert_eq!(rejected(map(-0.1, MatchTracking::default()).check()), "rho_ab");
    }
    #[test]
    fn rejects_rho_ab_above_one() {
        assert_eq!(rejected(map(1.5, MatchTracking::default()).check()), "rho_ab");
    }
    #[test]
    fn rejects_nan_rho_ab() {
        assert_eq!(rejected(map(f64::NAN, MatchTracking::default()).check()), "rho_ab");
    }
    #[test]
    fn rejects_non_positive_epsilon_for_mt_plus() {
        assert_eq!(rejected(map(0.7, MatchTracking::Plus { epsilon: 0.0 }).check()), "epsilon");
        assert_eq!(rejected(map(0.7, MatchTracking::Plus { epsilon: -0.001 }).check()), "epsilon");
    }
    #[test]
    fn rejects_large_epsilon_for_mt_plus() {
        assert_eq!(rejected(map(0.7, MatchTracking::Plus { epsilon: 1.0 }).check()), "epsilon");
    }
    #[test]
    fn rejects_nan_epsilon() {
        assert_eq!(rejected(map(0.7, MatchTracking::Plus { epsilon: f64::NAN }).check()), "epsilon");
        assert_eq!(rejected(map(0.7, MatchTracking::Minus { epsilon: f64::NAN }).check()), "epsilon");
    }
    #[test]
    fn rejects_non_negative_epsilon_for_mt_minus() {
        assert_eq!(rejected(map(0.7, MatchTracking::Minus { epsilon: 0.001 }).check()), "epsilon");
        assert_eq!(rejected(map(0.7, MatchTracking::Minus { epsilon: 0.0 }).check()), "epsilon");
    }
    #[test]
    fn rejects_large_negative_epsilon_for_mt_minus() {
        assert_eq!(rejected(map(0.7, MatchTracking::Minus { epsilon: -1.0 }).check()), "epsilon");
    }
    #[test]
    fn simplified_params_are_checked_too() {
        let mut p = SimplifiedArtmapParams::default();
        p.check().unwrap();
        p.art_a.alpha = 0.0;
        assert_eq!(rejected(p.check()), "alpha");
        let p = SimplifiedArtmapParams { match_tracking: MatchTracking::Plus { epsilon: 2.0 }, ..Default::default() };
        assert_eq!(rejected(p.check()), "epsilon");
    }
    #[test]
    fn deserialising_revalidates() {
        let bad = r#"{"alpha":0.0,"beta":1.0,"rho":0.5,"search":"paper"}"#;
        assert!(serde_json::from_str::<ValidFuzzyArtParams>(bad).is_err());
        let good = r#"{"alpha":0.001,"beta":1.0,"rho":0.5}"#;
        assert_eq!(serde_json::from_str::<ValidFuzzyArtParams>(good).unwrap().rho(), 0.5);
    }
}
