//! Fuzzy ARTMAP: ARTa, ARTb and the map field (1992 paper, section III).

use crate::art::{EpochStats, FuzzyArt, Search, check_input, run_epochs};
use crate::hyperparams::{MatchTracking, OverflowPolicy, ValidFuzzyArtmapParams};
use crate::{ArtmapError, BatchReport, Epochs};
use serde::{Deserialize, Serialize};

/// What one on-line training step did ([`FuzzyArtmap::train_one`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TrainOutcome {
    /// ARTa and ARTb resonated and learned.
    Learned {
        /// The ARTa category that learned `a`.
        art_a_category: usize,
        /// Whether it was committed by this input.
        art_a_new: bool,
        /// The ARTb category that learned `b`.
        art_b_category: usize,
        /// Whether it was committed by this input.
        art_b_new: bool,
        /// Map-field mismatches (match-tracking resets, eqs. 35-36) before resonance.
        match_tracking_resets: u32,
    },
    /// Match tracking drove `rho_a` above 1 ([`OverflowPolicy::Skip`]): F2 shut down and nothing was learned,
    /// neither in ARTa, nor in ARTb, nor in the map field.
    Overflow {
        /// The ARTa vigilance match tracking reached (> 1).
        rho_a: f64,
        /// Map-field mismatches before the overflow.
        match_tracking_resets: u32,
    },
}

impl TrainOutcome {
    /// The ARTa category that learned, `None` on overflow.
    pub fn art_a_category(&self) -> Option<usize> {
        match *self {
            TrainOutcome::Learned { art_a_category, .. } => Some(art_a_category),
            TrainOutcome::Overflow { .. } => None,
        }
    }
    /// The ARTb category that learned, `None` on overflow.
    pub fn art_b_category(&self) -> Option<usize> {
        match *self {
            TrainOutcome::Learned { art_b_category, .. } => Some(art_b_category),
            TrainOutcome::Overflow { .. } => None,
        }
    }
    /// Whether a new ARTa category was committed.
    pub fn art_a_new(&self) -> bool {
        matches!(self, TrainOutcome::Learned { art_a_new: true, .. })
    }
    /// Whether a new ARTb category was committed.
    pub fn art_b_new(&self) -> bool {
        matches!(self, TrainOutcome::Learned { art_b_new: true, .. })
    }
    /// Map-field mismatches (match-tracking resets).
    pub fn match_tracking_resets(&self) -> u32 {
        match *self {
            TrainOutcome::Learned { match_tracking_resets, .. }
            | TrainOutcome::Overflow { match_tracking_resets, .. } => match_tracking_resets,
        }
    }
    /// Whether the input overflowed and nothing was learned.
    pub fn overflowed(&self) -> bool {
        matches!(self, TrainOutcome::Overflow { .. })
    }
}

/// A test-mode prediction ([`FuzzyArtmap::predict`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// `J = argmax_j T_j` over committed ARTa categories (eq. 2), ties to the lowest index.
    pub art_a_category: usize,
    /// The ARTb category `J` maps to.
    pub art_b_category: usize,
    /// The ARTb category's prototype: the first half of its complement-coded weight, i.e. the lower corner of its
    /// hyperbox (`dim_b` values). With `rho_b = 1` or a single pattern per ARTb category it is that pattern.
    pub prototype: Vec<f64>,
    /// `T_J` (eq. 2).
    pub choice: f64,
}

/// A prediction without the prototype ([`FuzzyArtmap::predict_category`]): allocation-free.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictedCategory {
    /// `J = argmax_j T_j` over committed ARTa categories.
    pub art_a_category: usize,
    /// The ARTb category `J` maps to.
    pub art_b_category: usize,
    /// `T_J` (eq. 2).
    pub choice: f64,
}

/// Fuzzy ARTMAP (Carpenter, Grossberg, Markuzon, Reynolds & Rosen 1992): supervised, on-line, stable.
///
/// Training presents a pair `(a, b)`. ARTb codes `b` into category `K` (its own search with `rho_b`). ARTa searches
/// for a category `J` that resonates with `a` (baseline vigilance `rho_a_bar`) and whose map-field weight predicts
/// `K` (`|x^ab| >= rho_ab |y^b|`, eqs. 34-35); on a map-field mismatch match tracking raises `rho_a` to
/// `|A ∧ w_J| / |A| + epsilon` (eq. 36) and the search goes on. `rho_a` returns to `rho_a_bar` for every input.
/// With fast learning the map field is one-to-one and permanent: a category maps to the ARTb category it was
/// committed with (eq. 39: `w^ab` starts at 1, and learns `x^ab = y^b ∧ w^ab`).
///
/// Learning is transactional per input: the ARTb search happens first but ARTb only learns once ARTa resonated,
/// so on overflow ([`OverflowPolicy`]) the whole network is left exactly as it was.
///
/// Identical inputs `a` with different targets. The match of an input inside category `J`'s hyperbox is
/// `|w_J| / M`, which is 1 only when `J` is still the point box of that very input. With MT+ a conflicting pair
/// whose input equals such a point category (to within about `M * epsilon` in L1) drives `rho_a` above 1 and
/// overflows: nothing is learned and no duplicate is created, the first target is kept. If the first category
/// has already grown into a larger box, match tracking stops below 1 and the conflicting pair gets its own point
/// category, which from then on wins test mode for that input (`T = M / (alpha + M)` is the largest possible
/// choice value), and later presentations of the first pair overflow against it. With MT0 or MT- the
/// uncommitted node always still passes (`rho_a <= 1`): a second category with the same weights is committed
/// and test mode picks the lower index (the older one) among equal `T_j`.
///
/// ```
/// use fuzzy_artmap::{FuzzyArtParams, FuzzyArtmap, FuzzyArtmapParams, MatchTracking, OverflowPolicy, SearchRule};
/// let params = FuzzyArtmapParams {
///     art_a: FuzzyArtParams { alpha: 0.001, beta: 1.0, rho: 0.2, search: SearchRule::Paper },
///     art_b: FuzzyArtParams { alpha: 0.001, beta: 1.0, rho: 0.9, search: SearchRule::Paper },
///     rho_ab: 0.7,
///     match_tracking: MatchTracking::Plus { epsilon: 0.001 },
///     overflow: OverflowPolicy::default(),
/// }
/// .check()?;
/// let mut net = FuzzyArtmap::new(params, 2, 1)?;
/// net.train_one(&[0.1, 0.2], &[0.0])?;
/// net.train_one(&[0.9, 0.8], &[1.0])?;
/// let p = net.predict(&[0.85, 0.9])?;
/// assert_eq!(p.prototype, vec![1.0]);
/// assert_eq!(net.map_field(p.art_a_category), Some(p.art_b_category));
///
/// let saved = net.to_json_string();
/// let loaded = FuzzyArtmap::from_json_str(&saved)?;
/// assert_eq!(loaded.predict(&[0.85, 0.9])?, p);
/// # Ok::<(), fuzzy_artmap::ArtmapError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "FuzzyArtmapRaw", into = "FuzzyArtmapRaw")]
pub struct FuzzyArtmap {
    params: ValidFuzzyArtmapParams,
    art_a: FuzzyArt,
    art_b: FuzzyArt,
    /// `map[j]`: the ARTb category ARTa category `j` predicts; `None` once its map-field weight was cleared (only
    /// possible with `rho_ab = 0`).
    map: Vec<Option<usize>>,
}

/// Internal result of one presentation, with what batch training needs.
struct Step {
    outcome: TrainOutcome,
    changed: bool,
    vigilance_resets: u32,
}

impl FuzzyArtmap {
    /// An empty network for raw inputs `a` of dimension `dim_a` and targets `b` of dimension `dim_b` (both >= 1).
    /// Both are complement-coded inside.
    pub fn new(params: ValidFuzzyArtmapParams, dim_a: usize, dim_b: usize) -> Result<Self, ArtmapError> {
        Ok(Self {
            art_a: FuzzyArt::with_name(params.art_a, dim_a, "a")?,
            art_b: FuzzyArt::with_name(params.art_b, dim_b, "b")?,
            params,
            map: Vec::new(),
        })
    }

    /// The validated parameters.
    pub fn params(&self) -> ValidFuzzyArtmapParams {
        self.params
    }

    /// The ARTa module (categories, weights, counts).
    pub fn art_a(&self) -> &FuzzyArt {
        &self.art_a
    }

    /// The ARTb module.
    pub fn art_b(&self) -> &FuzzyArt {
        &self.art_b
    }

    /// The ARTb category ARTa category `j` predicts; `None` if `j` does not exist or its map-field weight was
    /// cleared (`rho_ab = 0` only).
    pub fn map_field(&self, j: usize) -> Option<usize> {
        self.map.get(j).copied().flatten()
    }

    /// The whole map field: entry `j` is [`FuzzyArtmap::map_field`]`(j)`, one per ARTa category (for a caller that
    /// walks every category, as a ranking of the predictions does).
    pub fn map_fields(&self) -> &[Option<usize>] {
        &self.map
    }

    /// One on-line training step on the pair `(a, b)`, `a` in `[0, 1]^dim_a`, `b` in `[0, 1]^dim_b`. Both are
    /// validated before anything is learned.
    pub fn train_one(&mut self, a: &[f64], b: &[f64]) -> Result<TrainOutcome, ArtmapError> {
        check_input(a, self.art_a.dim(), "a")?;
        check_input(b, self.art_b.dim(), "b")?;
        self.step(a, b).map(|s| s.outcome)
    }

    fn step(&mut self, a: &[f64], b: &[f64]) -> Result<Step, ArtmapError> {
        // ARTb first: its search does not depend on ARTa. Learning is deferred until ARTa resonates.
        let kb = match self.art_b.search(b, None, |_| true) {
            Search::Resonance { category, .. } => category,
            Search::Overflow { .. } => unreachable!("ARTb has no match tracking"),
        };
        let k = kb.unwrap_or(self.art_b.len());
        let rho_ab = self.params.rho_ab;
        let map = &self.map;
        // Map field (eqs. 34-35): with fast learning w_J^ab is e_K' (J predicts K'), 0 (cleared) or 1
        // (uncommitted), so |x^ab| = |y^b ∧ w_J^ab| is 1 when J predicts K and 0 otherwise; |y^b| = 1.
        let accept = |j: usize| {
            let x_ab = if map[j] == Some(k) { 1.0 } else { 0.0 };
            x_ab >= rho_ab
        };
        match self.art_a.search(a, Some(self.params.match_tracking), accept) {
            Search::Overflow { rho, mt_resets, vigilance_resets } => match self.params.overflow {
                OverflowPolicy::Error => Err(ArtmapError::MatchTrackingOverflow { rho_a: rho, resets: mt_resets }),
                _ => Ok(Step {
                    outcome: TrainOutcome::Overflow { rho_a: rho, match_tracking_resets: mt_resets },
                    changed: false,
                    vigilance_resets,
                }),
            },
            Search::Resonance { category, vigilance_resets, mt_resets } => {
                let lb = self.art_b.learn(b, kb);
                let la = self.art_a.learn(a, category);
                let mut changed = la.changed || lb.changed;
                if la.newly_committed {
                    self.map.push(Some(lb.category)); // w^ab = y^b ∧ 1 = e_K
                } else if self.map[la.category].is_some_and(|k| k != lb.category) {
                    // w^ab = e_K ∧ e_K' = 0 (rho_ab = 0 only). Once 0 it stays 0: clearing it again is no change,
                    // or a batch with a cleared map field could never converge.
                    self.map[la.category] = None;
                    changed = true;
                }
                Ok(Step {
                    outcome: TrainOutcome::Learned {
                        art_a_category: la.category,
                        art_a_new: la.newly_committed,
                        art_b_category: lb.category,
                        art_b_new: lb.newly_committed,
                        match_tracking_resets: mt_resets,
                    },
                    changed,
                    vigilance_resets,
                })
            }
        }
    }

    /// Batch training: the pairs `(inputs[i], targets[i])` in order, for a number of epochs. All pairs are
    /// validated before any is learned. Under [`OverflowPolicy::Error`] the first overflow stops training with
    /// the error (earlier pairs stay learned).
    pub fn train_batch<A: AsRef<[f64]>, B: AsRef<[f64]>>(
        &mut self,
        inputs: &[A],
        targets: &[B],
        epochs: Epochs,
    ) -> Result<BatchReport, ArtmapError> {
        if inputs.len() != targets.len() {
            return Err(ArtmapError::BatchLengthMismatch { inputs: inputs.len(), targets: targets.len() });
        }
        for (a, b) in inputs.iter().zip(targets) {
            check_input(a.as_ref(), self.art_a.dim(), "a")?;
            check_input(b.as_ref(), self.art_b.dim(), "b")?;
        }
        let mut err = None;
        let report = run_epochs(epochs, || {
            let mut e = EpochStats::default();
            if err.is_some() {
                return e;
            }
            for (a, b) in inputs.iter().zip(targets) {
                match self.step(a.as_ref(), b.as_ref()) {
                    Ok(s) => {
                        e.add(
                            s.outcome.art_a_new(),
                            s.changed,
                            s.vigilance_resets,
                            s.outcome.match_tracking_resets(),
                            s.outcome.overflowed(),
                        );
                        e.committed += usize::from(s.outcome.art_b_new());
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

    /// Test mode: the ARTb category, and its prototype, predicted by `J = argmax_j T_j` over committed ARTa
    /// categories (no vigilance test, no learning). [`ArtmapError::Untrained`] when no ARTa category is committed.
    pub fn predict(&self, a: &[f64]) -> Result<Prediction, ArtmapError> {
        let p = self.predict_category(a)?;
        Ok(Prediction {
            art_a_category: p.art_a_category,
            art_b_category: p.art_b_category,
            prototype: self.art_b.lower_corner(p.art_b_category).to_vec(),
            choice: p.choice,
        })
    }

    /// [`FuzzyArtmap::predict`] without the prototype; allocation-free (read the prototype with
    /// `net.art_b().lower_corner(k)`).
    pub fn predict_category(&self, a: &[f64]) -> Result<PredictedCategory, ArtmapError> {
        check_input(a, self.art_a.dim(), "a")?;
        let c = self.art_a.choose_unchecked(a).ok_or(ArtmapError::Untrained)?;
        let k = self.map[c.category].ok_or(ArtmapError::NoPrediction { art_a_category: c.category })?;
        Ok(PredictedCategory { art_a_category: c.category, art_b_category: k, choice: c.choice })
    }

    /// Test mode for a batch: `out[i]` is what [`FuzzyArtmap::predict_category`] returns for row `i` of `inputs`,
    /// bit for bit (same ARTa category, ties to the lowest index, same `T_J`), several times faster.
    ///
    /// `inputs` is row-major: `out.len()` rows of `dim_a` values. Errors: [`ArtmapError::BatchShapeMismatch`]
    /// when `inputs.len() != out.len() * dim_a`; otherwise the first error calling `predict_category` on the rows
    /// in order would return (the `index` of [`ArtmapError::NonFinite`] and [`ArtmapError::OutOfRange`] counted in
    /// the whole `inputs` slice), and `out` then holds the results of the rows before the failing one.
    pub fn predict_category_batch(&self, inputs: &[f64], out: &mut [PredictedCategory]) -> Result<(), ArtmapError> {
        let rows = out.len();
        let (art_a, map) = (&self.art_a, &self.map);
        let mut unmapped = None;
        let r = art_a.choose_batch_with(inputs, rows, |i, a, j| match map[j] {
            _ if unmapped.is_some() => {}
            Some(k) => {
                out[i] = PredictedCategory { art_a_category: j, art_b_category: k, choice: art_a.choice_of(a, j) }
            }
            None => unmapped = Some(j),
        });
        // A row without prediction comes before any invalid row (only the valid prefix is emitted).
        match unmapped {
            Some(art_a_category) => Err(ArtmapError::NoPrediction { art_a_category }),
            None => r,
        }
    }

    /// The match-tracking variant in use.
    pub fn match_tracking(&self) -> MatchTracking {
        self.params.match_tracking
    }

    /// Saves as human-readable JSON with a schema version (see [`crate::persist`]).
    pub fn to_json_string(&self) -> String {
        crate::persist::to_json(crate::persist::Kind::FuzzyArtmap, self)
    }

    /// Loads what [`FuzzyArtmap::to_json_string`] wrote; the loaded network predicts bit-identically. Corrupt,
    /// truncated, inconsistent or other-version files give a typed error.
    pub fn from_json_str(s: &str) -> Result<Self, ArtmapError> {
        crate::persist::from_json(crate::persist::Kind::FuzzyArtmap, s)
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FuzzyArtmapRaw {
    rho_ab: f64,
    match_tracking: MatchTracking,
    overflow: OverflowPolicy,
    art_a: FuzzyArt,
    art_b: FuzzyArt,
    map_field: Vec<Option<usize>>,
}

impl From<FuzzyArtmap> for FuzzyArtmapRaw {
    fn from(n: FuzzyArtmap) -> Self {
        FuzzyArtmapRaw {
            rho_ab: n.params.rho_ab,
            match_tracking: n.params.match_tracking,
            overflow: n.params.overflow,
            art_a: n.art_a,
            art_b: n.art_b,
            map_field: n.map,
        }
    }
}

impl TryFrom<FuzzyArtmapRaw> for FuzzyArtmap {
    type Error = ArtmapError;
    fn try_from(r: FuzzyArtmapRaw) -> Result<Self, ArtmapError> {
        let params = crate::FuzzyArtmapParams {
            art_a: r.art_a.params().params(),
            art_b: r.art_b.params().params(),
            rho_ab: r.rho_ab,
            match_tracking: r.match_tracking,
            overflow: r.overflow,
        }
        .check()?;
        let bad = |reason: String| ArtmapError::InconsistentModel { reason };
        if r.map_field.len() != r.art_a.len() {
            return Err(bad(format!(
                "map_field has {} entries for {} ARTa categories",
                r.map_field.len(),
                r.art_a.len()
            )));
        }
        if let Some((j, k)) =
            r.map_field.iter().enumerate().find_map(|(j, k)| k.filter(|&k| k >= r.art_b.len()).map(|k| (j, k)))
        {
            return Err(bad(format!("ARTa category {j} maps to ARTb category {k}, but ARTb has {}", r.art_b.len())));
        }
        Ok(FuzzyArtmap { params, art_a: r.art_a, art_b: r.art_b, map: r.map_field })
    }
}
