//! Simplified ARTMAP: ARTa and a map from categories to integer class labels (no ARTb module).

use crate::art::{EpochStats, FuzzyArt, Search, check_input, run_epochs};
use crate::hyperparams::{MatchTracking, OverflowPolicy, ValidSimplifiedArtmapParams};
use crate::{ArtmapError, BatchReport, Epochs};
use serde::{Deserialize, Serialize};

/// What one on-line training step of a [`SimplifiedArtmap`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LabelOutcome {
    /// ARTa resonated with a category of this label and learned.
    Learned {
        /// The category that learned `a`.
        category: usize,
        /// Whether it was committed by this input.
        newly_committed: bool,
        /// Label mismatches (match-tracking resets, eq. 36) before resonance.
        match_tracking_resets: u32,
    },
    /// Match tracking drove `rho_a` above 1 ([`OverflowPolicy::Skip`]); nothing was learned.
    Overflow {
        /// The vigilance match tracking reached (> 1).
        rho_a: f64,
        /// Label mismatches before the overflow.
        match_tracking_resets: u32,
    },
}

impl LabelOutcome {
    /// The category that learned, `None` on overflow.
    pub fn category(&self) -> Option<usize> {
        match *self {
            LabelOutcome::Learned { category, .. } => Some(category),
            LabelOutcome::Overflow { .. } => None,
        }
    }
    /// Whether the input overflowed and nothing was learned.
    pub fn overflowed(&self) -> bool {
        matches!(self, LabelOutcome::Overflow { .. })
    }
}

/// A test-mode prediction of a [`SimplifiedArtmap`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LabelPrediction {
    /// `J = argmax_j T_j` over committed categories, ties to the lowest index.
    pub category: usize,
    /// The label of `J`.
    pub label: i64,
    /// `T_J` (eq. 2).
    pub choice: f64,
}

/// Simplified ARTMAP: Fuzzy ARTMAP with the ARTb module replaced by integer class labels. A category's label is
/// the one it was committed with, forever (fast map-field learning); a label mismatch triggers match tracking
/// exactly as a map-field mismatch does in [`FuzzyArtmap`](crate::FuzzyArtmap). Identical inputs with different
/// labels behave as described there (MT+: a pair conflicting with a point category overflows and is not learned).
///
/// ```
/// use fuzzy_artmap::{Epochs, SimplifiedArtmap, SimplifiedArtmapParams};
/// let mut net = SimplifiedArtmap::new(SimplifiedArtmapParams::default().check()?, 2)?;
/// let xs = [[0.1, 0.1], [0.2, 0.15], [0.8, 0.9], [0.9, 0.7]];
/// let ys = [0, 0, 1, 1];
/// let report = net.train_batch(&xs, &ys, Epochs::UntilConverged { max: 10 })?;
/// assert!(report.converged);
/// assert_eq!(net.predict(&[0.85, 0.8])?.label, 1);
/// assert_eq!(net.accuracy(&xs, &ys)?, 1.0);
/// # Ok::<(), fuzzy_artmap::ArtmapError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SimplifiedRaw", into = "SimplifiedRaw")]
pub struct SimplifiedArtmap {
    params: ValidSimplifiedArtmapParams,
    art_a: FuzzyArt,
    labels: Vec<i64>,
}

impl SimplifiedArtmap {
    /// An empty network for raw inputs of dimension `dim >= 1`.
    pub fn new(params: ValidSimplifiedArtmapParams, dim: usize) -> Result<Self, ArtmapError> {
        Ok(Self { art_a: FuzzyArt::with_name(params.art_a, dim, "a")?, params, labels: Vec::new() })
    }

    /// The validated parameters.
    pub fn params(&self) -> ValidSimplifiedArtmapParams {
        self.params
    }

    /// The ARTa module.
    pub fn art_a(&self) -> &FuzzyArt {
        &self.art_a
    }

    /// Raw input dimension.
    pub fn dim(&self) -> usize {
        self.art_a.dim()
    }

    /// Number of committed categories.
    pub fn len(&self) -> usize {
        self.art_a.len()
    }

    /// Whether no category is committed.
    pub fn is_empty(&self) -> bool {
        self.art_a.is_empty()
    }

    /// The label of category `j`, `None` if it does not exist.
    pub fn label(&self, j: usize) -> Option<i64> {
        self.labels.get(j).copied()
    }

    /// The labels of all categories, by index.
    pub fn labels(&self) -> &[i64] {
        &self.labels
    }

    /// One on-line training step on `(a, label)`.
    pub fn train_one(&mut self, a: &[f64], label: i64) -> Result<LabelOutcome, ArtmapError> {
        check_input(a, self.dim(), "a")?;
        self.step(a, label).map(|(o, _, _)| o)
    }

    fn step(&mut self, a: &[f64], label: i64) -> Result<(LabelOutcome, bool, u32), ArtmapError> {
        let labels = &self.labels;
        match self.art_a.search(a, Some(self.params.match_tracking), |j| labels[j] == label) {
            Search::Overflow { rho, mt_resets, vigilance_resets } => match self.params.overflow {
                OverflowPolicy::Error => Err(ArtmapError::MatchTrackingOverflow { rho_a: rho, resets: mt_resets }),
                _ => Ok((
                    LabelOutcome::Overflow { rho_a: rho, match_tracking_resets: mt_resets },
                    false,
                    vigilance_resets,
                )),
            },
            Search::Resonance { category, vigilance_resets, mt_resets } => {
                let l = self.art_a.learn(a, category);
                if l.newly_committed {
                    self.labels.push(label);
                }
                let o = LabelOutcome::Learned {
                    category: l.category,
                    newly_committed: l.newly_committed,
                    match_tracking_resets: mt_resets,
                };
                Ok((o, l.changed, vigilance_resets))
            }
        }
    }

    /// Batch training on `(inputs[i], labels[i])` in order, for a number of epochs; all inputs are validated first.
    pub fn train_batch<A: AsRef<[f64]>>(
        &mut self,
        inputs: &[A],
        labels: &[i64],
        epochs: Epochs,
    ) -> Result<BatchReport, ArtmapError> {
        if inputs.len() != labels.len() {
            return Err(ArtmapError::BatchLengthMismatch { inputs: inputs.len(), targets: labels.len() });
        }
        for a in inputs {
            check_input(a.as_ref(), self.dim(), "a")?;
        }
        let mut err = None;
        let report = run_epochs(epochs, || {
            let mut e = EpochStats::default();
            if err.is_some() {
                return e;
            }
            for (a, &y) in inputs.iter().zip(labels) {
                match self.step(a.as_ref(), y) {
                    Ok((o, changed, vig)) => {
                        let (new, mt) = match o {
                            LabelOutcome::Learned { newly_committed, match_tracking_resets, .. } => {
                                (newly_committed, match_tracking_resets)
                            }
                            LabelOutcome::Overflow { match_tracking_resets, .. } => (false, match_tracking_resets),
                        };
                        e.add(new, changed, vig, mt, o.overflowed());
                    }
                    Err(x) => {
                        // The error is the result: this epoch's counters are never reported.
                        err = Some(x);
                        return e;
                    }
                }
            }
            e
        })?;
        match err {
            Some(e) => Err(e),
            None => Ok(report),
        }
    }

    /// Test mode: the label of `J = argmax_j T_j` (no vigilance test, no learning); [`ArtmapError::Untrained`]
    /// without categories. Allocation-free.
    pub fn predict(&self, a: &[f64]) -> Result<LabelPrediction, ArtmapError> {
        check_input(a, self.dim(), "a")?;
        let c = self.art_a.choose_unchecked(a).ok_or(ArtmapError::Untrained)?;
        Ok(LabelPrediction { category: c.category, label: self.labels[c.category], choice: c.choice })
    }

    /// Test mode for a batch: `out[i]` is the label [`SimplifiedArtmap::predict`] gives for row `i` of `inputs`,
    /// bit for bit the same decision (same category, ties to the lowest index), several times faster.
    ///
    /// `inputs` is row-major: `out.len()` rows of `dim()` values (for `Vec<[f64; M]>` data, `as_flattened()`).
    /// Errors: [`ArtmapError::BatchShapeMismatch`] when `inputs.len() != out.len() * dim()`; otherwise the first
    /// error calling `predict` on the rows in order would return, with the `index` of [`ArtmapError::NonFinite`]
    /// and [`ArtmapError::OutOfRange`] counted in the whole `inputs` slice (row `index / dim()`), and `out` then
    /// holds the labels of the rows before the rejected one. Allocation-free for `dim() <= 8` and `dim() == 12`.
    ///
    /// ```
    /// use fuzzy_artmap::{Epochs, SimplifiedArtmap, SimplifiedArtmapParams};
    /// let mut net = SimplifiedArtmap::new(SimplifiedArtmapParams::default().check()?, 2)?;
    /// net.train_batch(&[[0.1, 0.1], [0.9, 0.8]], &[0, 1], Epochs::Fixed(1))?;
    /// let points = [[0.15, 0.1], [0.85, 0.9], [0.2, 0.3]];
    /// let mut labels = [0i64; 3];
    /// net.predict_batch(points.as_flattened(), &mut labels)?;
    /// assert_eq!(labels, [0, 1, 0]);
    /// # Ok::<(), fuzzy_artmap::ArtmapError>(())
    /// ```
    pub fn predict_batch(&self, inputs: &[f64], out: &mut [i64]) -> Result<(), ArtmapError> {
        let rows = out.len();
        let labels = &self.labels;
        self.art_a.choose_batch_with(inputs, rows, |i, _, j| out[i] = labels[j])
    }

    /// Fraction of `inputs` whose predicted label equals `labels` (1.0 for an empty set).
    pub fn accuracy<A: AsRef<[f64]>>(&self, inputs: &[A], labels: &[i64]) -> Result<f64, ArtmapError> {
        if inputs.len() != labels.len() {
            return Err(ArtmapError::BatchLengthMismatch { inputs: inputs.len(), targets: labels.len() });
        }
        if inputs.is_empty() {
            return Ok(1.0);
        }
        let mut right = 0usize;
        for (a, &y) in inputs.iter().zip(labels) {
            right += usize::from(self.predict(a.as_ref())?.label == y);
        }
        Ok(right as f64 / inputs.len() as f64)
    }

    /// The match-tracking variant in use.
    pub fn match_tracking(&self) -> MatchTracking {
        self.params.match_tracking
    }

    /// Saves as human-readable JSON with a schema version (see [`crate::persist`]).
    pub fn to_json_string(&self) -> String {
        crate::persist::to_json(crate::persist::Kind::SimplifiedArtmap, self)
    }

    /// Loads what [`SimplifiedArtmap::to_json_string`] wrote; the loaded network predicts bit-identically.
    pub fn from_json_str(s: &str) -> Result<Self, ArtmapError> {
        crate::persist::from_json(crate::persist::Kind::SimplifiedArtmap, s)
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SimplifiedRaw {
    match_tracking: MatchTracking,
    overflow: OverflowPolicy,
    art_a: FuzzyArt,
    labels: Vec<i64>,
}

impl From<SimplifiedArtmap> for SimplifiedRaw {
    fn from(n: SimplifiedArtmap) -> Self {
        SimplifiedRaw {
            match_tracking: n.params.match_tracking,
            overflow: n.params.overflow,
            art_a: n.art_a,
            labels: n.labels,
        }
    }
}

impl TryFrom<SimplifiedRaw> for SimplifiedArtmap {
    type Error = ArtmapError;
    fn try_from(r: SimplifiedRaw) -> Result<Self, ArtmapError> {
        let params = crate::SimplifiedArtmapParams {
            art_a: r.art_a.params().params(),
            match_tracking: r.match_tracking,
            overflow: r.overflow,
        }
        .check()?;
        if r.labels.len() != r.art_a.len() {
            return Err(ArtmapError::InconsistentModel {
                reason: format!("{} labels for {} categories", r.labels.len(), r.art_a.len()),
            });
        }
        Ok(SimplifiedArtmap { params, art_a: r.art_a, labels: r.labels })
    }
}
