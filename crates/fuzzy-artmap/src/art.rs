//! Fuzzy ART (Carpenter, Grossberg & Rosen 1991; the ARTa and ARTb modules of the 1992 Fuzzy ARTMAP paper).

use crate::hyperparams::{MatchTracking, SearchRule, ValidFuzzyArtParams};
use crate::{ArtmapError, Epochs, kernel};
use serde::{Deserialize, Serialize};

/// Checks that `x` is a valid raw input of dimension `dim`: right length, finite, in [0, 1]. Never clips.
pub(crate) fn check_input(x: &[f64], dim: usize, input: &'static str) -> Result<(), ArtmapError> {
    if x.len() != dim {
        return Err(ArtmapError::DimensionMismatch { input, expected: dim, found: x.len() });
    }
    for (index, &value) in x.iter().enumerate() {
        if !value.is_finite() {
            return Err(ArtmapError::NonFinite { input, index, value });
        }
        if !(0.0..=1.0).contains(&value) {
            return Err(ArtmapError::OutOfRange { input, index, value });
        }
    }
    Ok(())
}

/// The error of the first value of a row-major batch that is not finite or not in [0, 1] (the value
/// [`check_input`] would reject), with its position in the whole slice as `index`; `None` when all are valid.
/// The common all-valid case is one vectorised pass, a small fraction of the cost of predicting the batch.
pub(crate) fn first_invalid(x: &[f64], input: &'static str) -> Option<(usize, ArtmapError)> {
    if kernel::all_in_unit(x) {
        return None;
    }
    let (index, &value) = x.iter().enumerate().find(|(_, v)| !(0.0..=1.0).contains(*v))?;
    let e = if value.is_finite() {
        ArtmapError::OutOfRange { input, index, value }
    } else {
        ArtmapError::NonFinite { input, index, value }
    };
    Some((index, e))
}

/// `|x|`, summed left to right (the order every other sum of the crate uses).
fn l1(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |s, &v| s + v)
}

/// Result of one unsupervised Fuzzy ART presentation ([`FuzzyArt::train_one`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArtOutcome {
    /// The category that resonated and learned the input.
    pub category: usize,
    /// Whether that category was committed by this input.
    pub newly_committed: bool,
    /// How many categories were reset by the vigilance test (eq. 7) before resonance.
    pub vigilance_resets: u32,
}

/// The winning category of a test-mode choice ([`FuzzyArt::choose`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Choice {
    /// `J = argmax_j T_j` over committed categories, ties to the lowest index.
    pub category: usize,
    /// `T_J` (eq. 2).
    pub choice: f64,
}

/// Outcome of a search, before any learning.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Search {
    /// `Some(j)`: committed category `j` resonates; `None`: the uncommitted node does.
    Resonance { category: Option<usize>, vigilance_resets: u32, mt_resets: u32 },
    /// Match tracking drove the vigilance above 1.
    Overflow { rho: f64, vigilance_resets: u32, mt_resets: u32 },
}

/// What [`FuzzyArt::learn`] did.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Learned {
    pub(crate) category: usize,
    pub(crate) newly_committed: bool,
    /// Some weight changed (always true for a new category).
    pub(crate) changed: bool,
}

/// Reusable per-input buffers, so that training allocates nothing per input (only when a category is committed
/// and the buffers grow by one).
#[derive(Debug, Clone, Default)]
struct Scratch {
    /// `s_j = |I ∧ w_j|`, computed once per category and input and reused for choice (eq. 2) and match (eq. 7).
    s: Vec<f64>,
    /// Approximate `T_j` (`s_j / (alpha + |w_j|)` by a multiplication, see `kernel`).
    t: Vec<f64>,
    /// The remaining search order after a reset: `(exact T_j, j)`, decreasing `T_j`, ties to the lowest index.
    order: Vec<(f64, usize)>,
}

/// A Fuzzy ART module: complement coding, choice (eq. 2), vigilance (eq. 7), learning (eq. 11), fast learning or
/// fast-commit slow-recode. Usable alone for clustering, and as ARTa and ARTb inside
/// [`FuzzyArtmap`](crate::FuzzyArtmap) and [`SimplifiedArtmap`](crate::SimplifiedArtmap).
///
/// Inputs are raw vectors `a` in `[0, 1]^M`; the module complement-codes them into `I = (a, 1 - a)` (eq. 16), so
/// `|I| = M` for every input and the weights it exposes have `2M` components. A category's weight
/// `w_j = (u_j, v_j^c)` codes the hyperbox with lower corner `u_j` and upper corner `v_j` (eq. 32 of the 1991 paper).
///
/// ```
/// use fuzzy_artmap::{FuzzyArt, FuzzyArtParams, SearchRule};
/// let params = FuzzyArtParams { alpha: 0.001, beta: 1.0, rho: 0.8, search: SearchRule::Paper }.check()?;
/// let mut art = FuzzyArt::new(params, 2)?;
/// for x in [[0.25, 0.25], [0.375, 0.25], [0.875, 0.75]] {
///     art.train_one(&x)?;
/// }
/// assert_eq!(art.len(), 2); // two clusters
/// assert_eq!(art.weights(0), &[0.25, 0.25, 0.625, 0.75]); // complement-coded (u, 1 - v)
/// assert_eq!(art.lower_corner(0), &[0.25, 0.25]);
/// assert_eq!(art.upper_corner(0), vec![0.375, 0.25]);
/// assert_eq!(art.counts(0), 2);
/// assert_eq!(art.choose(&[0.3, 0.25])?.category, 0);
/// # Ok::<(), fuzzy_artmap::ArtmapError>(())
/// ```
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "FuzzyArtRaw", into = "FuzzyArtRaw")]
pub struct FuzzyArt {
    params: ValidFuzzyArtParams,
    /// Raw input dimension `M` (weights have `2M` components).
    dim: usize,
    /// Canonical storage, row-major: category `j` is `weights[j * 2M .. (j + 1) * 2M]`.
    weights: Vec<f64>,
    /// Patterns absorbed by each category (presentations in which it resonated and learned).
    counts: Vec<u64>,
    /// Column-major mirror of `weights`, one flat allocation: component `k` of category `j` is
    /// `cols[k * stride + j]`; the layout the SIMD kernel reads. Categories `len()..denom.len()` are padding
    /// (`w = 0`), see `kernel`. Derived.
    cols: Vec<f64>,
    /// Capacity of each column of `cols`, a multiple of `kernel::LANES`, doubled when full (amortised O(1) commit).
    stride: usize,
    /// `alpha + |w_j|`, the denominator of eq. 2, computed once when `w_j` changes (1 for padding), padded to a
    /// multiple of `kernel::LANES`. Derived.
    denom: Vec<f64>,
    /// `1 / denom[j]`, for the cheap approximate choice that filters which `T_j` need the exact division. Derived.
    recip: Vec<f64>,
    scratch: Scratch,
}

impl PartialEq for FuzzyArt {
    /// Equal parameters, dimension, weights (bitwise-equal as f64 values) and counts.
    fn eq(&self, other: &Self) -> bool {
        self.params == other.params
            && self.dim == other.dim
            && self.weights == other.weights
            && self.counts == other.counts
    }
}

impl FuzzyArt {
    /// An empty module for raw inputs of dimension `dim >= 1`.
    pub fn new(params: ValidFuzzyArtParams, dim: usize) -> Result<Self, ArtmapError> {
        Self::with_name(params, dim, "a")
    }

    pub(crate) fn with_name(params: ValidFuzzyArtParams, dim: usize, input: &'static str) -> Result<Self, ArtmapError> {
        if dim == 0 {
            return Err(ArtmapError::ZeroDimension { input });
        }
        // Every size below is a product of `2 * dim` and a category count; bounding `dim` here (and the category
        // count in `add_padding_chunk`) is what keeps that arithmetic from wrapping, for a dimension asked by a
        // caller or read from a file.
        if dim > crate::MAX_DIM {
            return Err(ArtmapError::DimensionTooLarge { input, dim, max: crate::MAX_DIM });
        }
        Ok(Self {
            params,
            dim,
            weights: Vec::new(),
            counts: Vec::new(),
            cols: Vec::new(),
            stride: 0,
            denom: Vec::new(),
            recip: Vec::new(),
            scratch: Scratch::default(),
        })
    }

    /// The validated parameters.
    pub fn params(&self) -> ValidFuzzyArtParams {
        self.params
    }

    /// Raw input dimension `M`.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of committed categories.
    pub fn len(&self) -> usize {
        self.counts.len()
    }

    /// Whether no category is committed yet.
    pub fn is_empty(&self) -> bool {
        self.counts.is_empty()
    }

    /// Complement-coded weight `w_j` (`2M` values): the first `M` are the hyperbox's lower corner `u_j`, the last
    /// `M` are `1 - v_j` for its upper corner `v_j`.
    ///
    /// # Panics
    /// If `j >= self.len()`, like slice indexing. Use [`FuzzyArt::get_weights`] for a checked version.
    pub fn weights(&self, j: usize) -> &[f64] {
        let w = 2 * self.dim;
        &self.weights[j * w..(j + 1) * w]
    }

    /// Checked [`FuzzyArt::weights`].
    pub fn get_weights(&self, j: usize) -> Option<&[f64]> {
        (j < self.len()).then(|| self.weights(j))
    }

    /// All weights, row-major: category `j` is `[j * 2M, (j + 1) * 2M)`.
    pub fn all_weights(&self) -> &[f64] {
        &self.weights
    }

    /// Lower corner `u_j` of category `j`'s hyperbox (the first half of `w_j`). Panics if `j >= len()`.
    pub fn lower_corner(&self, j: usize) -> &[f64] {
        &self.weights(j)[..self.dim]
    }

    /// Upper corner `v_j = 1 - (second half of w_j)` of category `j`'s hyperbox. Panics if `j >= len()`.
    pub fn upper_corner(&self, j: usize) -> Vec<f64> {
        self.weights(j)[self.dim..].iter().map(|&w| 1.0 - w).collect()
    }

    /// `|w_j|`. A category's hyperbox has size `M - |w_j|` (sum of its side lengths). Panics if `j >= len()`.
    pub fn norm(&self, j: usize) -> f64 {
        l1(self.weights(j))
    }

    /// Number of training patterns category `j` absorbed (resonated with and learned, including the one that
    /// committed it). Panics if `j >= len()`.
    pub fn counts(&self, j: usize) -> u64 {
        self.counts[j]
    }

    /// Checks a raw input without presenting it.
    pub fn check_input(&self, a: &[f64]) -> Result<(), ArtmapError> {
        check_input(a, self.dim, "a")
    }

    /// Presents one input on-line: search, resonance and learning. Cannot overflow (`rho <= 1` and the
    /// uncommitted node always matches perfectly).
    pub fn train_one(&mut self, a: &[f64]) -> Result<ArtOutcome, ArtmapError> {
        self.check_input(a)?;
        match self.search(a, None, |_| true) {
            Search::Resonance { category, vigilance_resets, .. } => {
                let l = self.learn(a, category);
                Ok(ArtOutcome { category: l.category, newly_committed: l.newly_committed, vigilance_resets })
            }
            Search::Overflow { .. } => unreachable!("no match tracking in unsupervised Fuzzy ART"),
        }
    }

    /// Trains on `inputs` in order for a number of epochs. Every input is validated before any is learned.
    /// Converged means an epoch in which every input resonated with its first choice and nothing changed.
    pub fn train_batch<A: AsRef<[f64]>>(&mut self, inputs: &[A], epochs: Epochs) -> Result<BatchReport, ArtmapError> {
        for a in inputs {
            self.check_input(a.as_ref())?;
        }
        run_epochs(epochs, || {
            let mut e = EpochStats::default();
            for a in inputs {
                let a = a.as_ref();
                if let Search::Resonance { category, vigilance_resets, .. } = self.search(a, None, |_| true) {
                    let l = self.learn(a, category);
                    e.add(l.newly_committed, l.changed, vigilance_resets, 0, false);
                }
            }
            e
        })
    }

    /// Test mode: `J = argmax_j T_j` over the committed categories (eq. 2), ties to the lowest index, without a
    /// vigilance test and without learning. [`ArtmapError::Untrained`] when no category is committed.
    /// Allocation-free.
    pub fn choose(&self, a: &[f64]) -> Result<Choice, ArtmapError> {
        self.check_input(a)?;
        self.choose_unchecked(a).ok_or(ArtmapError::Untrained)
    }

    /// The choice value `T_j = |I ∧ w_j| / (alpha + |w_j|)` (eq. 2) of every committed category for the raw input
    /// `a`, written to `out` (cleared, then `len()` values, index = category): the whole ranking that
    /// [`FuzzyArt::choose`] takes the maximum of, for callers that need the runners-up (e.g. trying the
    /// second-ranked category when the first has failed). Uses the same SIMD kernel as `choose`; allocation-free
    /// once `out` has the capacity. `T_j` agree with `choose`'s `T_J` to rounding (the sums are accumulated in
    /// another order).
    pub fn choices_into(&self, a: &[f64], out: &mut Vec<f64>) -> Result<(), ArtmapError> {
        self.check_input(a)?;
        let n = self.len();
        let padded = self.denom.len();
        out.clear();
        out.resize(2 * padded, 0.0);
        let (s, t) = out.split_at_mut(padded);
        kernel::scores(&self.cols, self.stride, &self.denom, &self.recip, a, s, t);
        for (sj, d) in s[..n].iter_mut().zip(&self.denom) {
            *sj /= d;
        }
        out.truncate(n);
        Ok(())
    }

    /// Test mode for a batch: `out[i]` is what [`FuzzyArt::choose`] returns for row `i` of `inputs`, bit for bit
    /// (same category, same ties to the lowest index, same `T_J`), several times faster.
    ///
    /// `inputs` is row-major, `out.len()` rows of `dim()` values. Errors: [`ArtmapError::BatchShapeMismatch`]
    /// when `inputs.len() != out.len() * dim()`; otherwise the first error calling `choose` on the rows in order
    /// would return, with the `index` of [`ArtmapError::NonFinite`] and [`ArtmapError::OutOfRange`] counted in the
    /// whole `inputs` slice (row `index / dim()`), and `out` then holds the results of the rows before the
    /// rejected one. Allocation-free for `dim() <= 8` and `dim() == 12` (one small buffer per call otherwise).
    ///
    /// The inputs are processed in blocks of 16 in SIMD lanes against each category's weights; see the crate
    /// documentation (*Batch prediction*).
    pub fn choose_batch(&self, inputs: &[f64], out: &mut [Choice]) -> Result<(), ArtmapError> {
        let rows = out.len();
        self.choose_batch_with(inputs, rows, |i, a, j| {
            out[i] = Choice { category: j, choice: self.choice_of(a, j) };
        })
    }

    /// The exact `T_j` (eq. 2) of a valid input, bit-identical to the `T_J` [`FuzzyArt::choose`] reports for `j`.
    pub(crate) fn choice_of(&self, a: &[f64], j: usize) -> f64 {
        kernel::choice_of(self.weights(j), a, self.denom[j])
    }

    /// The batch machinery behind every `*_batch` method: checks the shape, validates the values, and calls
    /// `emit(row, input, J)` for every row before the first invalid one, in row order, `J` being the exact
    /// `argmax_j T_j` (ties to the lowest index). Then returns the first error the per-row loop would give:
    /// `Untrained` if there are valid rows but no category, else the first invalid value's error.
    pub(crate) fn choose_batch_with(
        &self,
        inputs: &[f64],
        rows: usize,
        mut emit: impl FnMut(usize, &[f64], usize),
    ) -> Result<(), ArtmapError> {
        let dim = self.dim;
        if rows.checked_mul(dim) != Some(inputs.len()) {
            return Err(ArtmapError::BatchShapeMismatch { input: "a", rows, dim, found: inputs.len() });
        }
        let invalid = first_invalid(inputs, "a");
        let valid_rows = invalid.as_ref().map_or(rows, |(index, _)| index / dim);
        if valid_rows > 0 {
            if self.is_empty() {
                return Err(ArtmapError::Untrained);
            }
            let c = kernel::Categories {
                weights: &self.weights,
                cols: &self.cols,
                stride: self.stride,
                denom: &self.denom,
                recip: &self.recip,
            };
            let mut scratch = Vec::new();
            let mut winners = [0usize; kernel::BLOCK];
            for (b, block) in inputs[..valid_rows * dim].chunks(kernel::BLOCK * dim).enumerate() {
                kernel::best_block(&c, dim, block, &mut scratch, &mut winners);
                for (p, a) in block.chunks_exact(dim).enumerate() {
                    emit(b * kernel::BLOCK + p, a, winners[p]);
                }
            }
        }
        invalid.map_or(Ok(()), |(_, e)| Err(e))
    }

    pub(crate) fn choose_unchecked(&self, a: &[f64]) -> Option<Choice> {
        kernel::best(&self.cols, self.stride, &self.denom, &self.recip, a)
            .map(|(category, choice)| Choice { category, choice })
    }

    /// `T_u = |I ∧ 1| / (alpha + |1|) = M / (alpha + 2M)`: the choice of the uncommitted node (eq. 17).
    pub fn uncommitted_choice(&self) -> f64 {
        let m = self.dim as f64;
        m / (self.params.alpha() + 2.0 * m)
    }

    /// The search of one presentation, without learning. `mt`: match tracking on a rejection by `accept` (ARTMAP);
    /// `None` means `accept` is always true. The baseline vigilance `rho` is restored here for every input.
    pub(crate) fn search(
        &mut self,
        a: &[f64],
        mt: Option<MatchTracking>,
        mut accept: impl FnMut(usize) -> bool,
    ) -> Search {
        let n = self.len();
        let m = self.dim as f64;
        // The paper's rule: committed nodes with T_j < T_u lose to the uncommitted node, which always resonates, so
        // they are never searched. Exhaustive: every committed node is (T_j >= 0).
        let floor = match self.params.search() {
            SearchRule::Paper => self.uncommitted_choice(),
            SearchRule::Exhaustive => 0.0,
        };
        let Scratch { s, t, order } = &mut self.scratch;
        // |I ∧ w_j| once per category (reused for eq. 2 and eq. 7), the first choice J = argmax T_j (eq. 2).
        let first = kernel::scores(&self.cols, self.stride, &self.denom, &self.recip, a, s, t);
        let mut next = first;
        // After the first reset the remaining candidates are visited in decreasing exact T_j, ties to the lowest
        // index: the same order as repeating the argmax, sorted once instead of one O(n) scan per reset. Only the
        // candidates that can pass eq. 7 at the vigilance of that moment are sorted: with MT+ and MT0 the
        // vigilance never falls during a search (rho <- |I ∧ w_J| / |I| + epsilon with the match >= rho), so a
        // node below it now is reset whenever it is reached and changes nothing but the count of vigilance
        // resets, which `skipped_before` adds back exactly. At a high vigilance (the default controller runs ARTa
        // at 0.999) this turns an O(n log n) sort of every category into an O(n) filter. MT- (epsilon < 0) can
        // lower the vigilance below its value at the sort, so it sorts every candidate.
        let vigilance_can_fall = mt.is_some_and(|mt| mt.epsilon() < 0.0);
        let mut sorted: Option<usize> = None;
        let mut rho_at_sort = 0.0;
        let mut rho = self.params.rho();
        let (mut vigilance_resets, mut mt_resets) = (0u32, 0u32);
        let j_first = first.map_or(usize::MAX, |f| f.0);
        // Vigilance resets of the candidates left out of `order` that rank before `(t_k, k)` (all of them for
        // `None`): the ones the full search would have visited first.
        let skipped_before = |s: &[f64], bound: Option<(f64, usize)>, rho_at_sort: f64, sorted: bool| -> u32 {
            if !sorted {
                return 0;
            }
            let mut count = 0u32;
            for (i, (&si, &di)) in s[..n].iter().zip(&self.denom[..n]).enumerate() {
                let ti = si / di;
                let before = bound.is_none_or(|(tk, k)| ti > tk || (ti == tk && i < k));
                if i != j_first && ti >= floor && si / m < rho_at_sort && before {
                    count = count.saturating_add(1);
                }
            }
            count
        };
        loop {
            if rho > 1.0 {
                // No node, committed (match <= 1) or not (match = 1), can pass eq. 7 any more. The last node
                // visited is the one whose match tracking raised the vigilance.
                let last = sorted.and_then(|p| p.checked_sub(2)).and_then(|p| order.get(p)).copied();
                vigilance_resets += skipped_before(s, last, rho_at_sort, sorted.is_some() && last.is_some());
                return Search::Overflow { rho, vigilance_resets, mt_resets };
            }
            let Some((j, tj)) = next else {
                vigilance_resets += skipped_before(s, None, rho_at_sort, sorted.is_some());
                return Search::Resonance { category: None, vigilance_resets, mt_resets };
            };
            if tj < floor {
                // The uncommitted node wins the competition; its match |I ∧ 1| / |I| = 1 >= rho.
                return Search::Resonance { category: None, vigilance_resets, mt_resets };
            }
            let match_j = s[j] / m; // |I ∧ w_J| / |I|, |I| = M (eq. 7)
            if match_j < rho {
                vigilance_resets += 1;
            } else if accept(j) {
                vigilance_resets += skipped_before(s, Some((tj, j)), rho_at_sort, sorted.is_some());
                return Search::Resonance { category: Some(j), vigilance_resets, mt_resets };
            } else {
                // Map-field mismatch: match tracking (eq. 36); J stays reset for the rest of this input.
                mt_resets += 1;
                rho = match_j + mt.map_or(0.0, |mt| mt.epsilon());
            }
            // J is reset: on to the next candidate.
            let pos = match sorted {
                Some(p) => p,
                None => {
                    order.clear();
                    rho_at_sort = if vigilance_can_fall { f64::NEG_INFINITY } else { rho };
                    for (i, (&si, &di)) in s[..n].iter().zip(&self.denom[..n]).enumerate() {
                        let ti = si / di; // exact T_i (eq. 2)
                        if ti >= floor && i != j_first && si / m >= rho_at_sort {
                            order.push((ti, i));
                        }
                    }
                    order.sort_unstable_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
                    0
                }
            };
            next = order.get(pos).map(|&(ti, i)| (i, ti));
            sorted = Some(pos + 1);
        }
    }

    /// Learning in resonance (eq. 11): commits a new category `w = I` (fast commit, `I ∧ 1 = I`) or recodes `j`:
    /// `w <- beta (I ∧ w) + (1 - beta) w`. With slow recode the result is capped at the old weight, so rounding
    /// can never make a weight grow (the monotone decrease the stability results rest on).
    pub(crate) fn learn(&mut self, a: &[f64], category: Option<usize>) -> Learned {
        let dim = self.dim;
        let width = 2 * dim;
        let comp = |k: usize| if k < dim { a[k] } else { 1.0 - a[k - dim] };
        match category {
            None => {
                let j = self.len();
                if j == self.denom.len() {
                    self.add_padding_chunk();
                }
                for k in 0..width {
                    let v = comp(k);
                    self.weights.push(v);
                    self.cols[k * self.stride + j] = v;
                }
                let d = self.params.alpha() + l1(self.weights(j));
                self.denom[j] = d;
                self.recip[j] = 1.0 / d;
                self.counts.push(1);
                Learned { category: j, newly_committed: true, changed: true }
            }
            Some(j) => {
                let beta = self.params.beta();
                let mut changed = false;
                for k in 0..width {
                    let old = self.weights[j * width + k];
                    let meet = if comp(k) < old { comp(k) } else { old };
                    let new = if beta == 1.0 || meet == old {
                        meet
                    } else {
                        let v = beta * meet + (1.0 - beta) * old;
                        if v < old { v } else { old }
                    };
                    if new != old {
                        changed = true;
                        self.weights[j * width + k] = new;
                        self.cols[k * self.stride + j] = new;
                    }
                }
                if changed {
                    let d = self.params.alpha() + l1(self.weights(j));
                    self.denom[j] = d;
                    self.recip[j] = 1.0 / d;
                }
                self.counts[j] += 1;
                Learned { category: j, newly_committed: false, changed }
            }
        }
    }

    /// Saves as human-readable JSON with a schema version (see [`crate::persist`]).
    pub fn to_json_string(&self) -> String {
        crate::persist::to_json(crate::persist::Kind::FuzzyArt, self)
    }

    /// Loads what [`FuzzyArt::to_json_string`] wrote. The loaded module is identical (bitwise weights).
    pub fn from_json_str(s: &str) -> Result<Self, ArtmapError> {
        crate::persist::from_json(crate::persist::Kind::FuzzyArt, s)
    }

    /// Appends `kernel::LANES` padding categories (`w = 0`, denominator 1: `T = 0`, never chosen) to the mirror,
    /// doubling the column capacity when it is full.
    fn add_padding_chunk(&mut self) {
        let width = 2 * self.dim;
        let padded = self.denom.len() + kernel::LANES;
        if padded > self.stride {
            let stride = (2 * self.stride).max(kernel::LANES);
            let mut cols = vec![0.0; width * stride];
            for k in 0..width {
                cols[k * stride..][..self.stride].copy_from_slice(&self.cols[k * self.stride..][..self.stride]);
            }
            self.cols = cols;
            self.stride = stride;
        }
        self.denom.resize(padded, 1.0);
        self.recip.resize(padded, 1.0);
        self.scratch.s.resize(padded, 0.0);
        self.scratch.t.resize(padded, 0.0);
    }

    /// Rebuilds the mirror, denominators and scratch from `weights` with the arithmetic of training.
    fn rebuild_derived(&mut self) {
        let width = 2 * self.dim;
        let n = self.weights.len() / width;
        let padded = n.div_ceil(kernel::LANES) * kernel::LANES;
        self.stride = padded;
        self.cols = vec![0.0; width * padded];
        for j in 0..n {
            for k in 0..width {
                self.cols[k * padded + j] = self.weights[j * width + k];
            }
        }
        self.denom = (0..n).map(|j| self.params.alpha() + l1(self.weights(j))).collect();
        self.denom.resize(padded, 1.0);
        self.recip = self.denom.iter().map(|d| 1.0 / d).collect();
        self.scratch = Scratch { s: vec![0.0; padded], t: vec![0.0; padded], order: Vec::new() };
    }
}

/// Per-epoch counters of batch training.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct EpochStats {
    pub(crate) committed: usize,
    pub(crate) changed: usize,
    pub(crate) resets: u64,
    pub(crate) mt_resets: u64,
    pub(crate) overflows: usize,
}

impl EpochStats {
    pub(crate) fn add(
        &mut self,
        committed: bool,
        changed: bool,
        vigilance_resets: u32,
        mt_resets: u32,
        overflow: bool,
    ) {
        self.committed += usize::from(committed);
        self.changed += usize::from(changed);
        self.resets += u64::from(vigilance_resets) + u64::from(mt_resets);
        self.mt_resets += u64::from(mt_resets);
        self.overflows += usize::from(overflow);
    }

    /// Nothing changed and every input resonated with its first choice: the next epoch would be identical, and
    /// test-mode prediction (the first choice) reproduces every training target.
    fn quiet(&self) -> bool {
        self.committed == 0 && self.changed == 0 && self.resets == 0 && self.overflows == 0
    }
}

/// What batch training did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub struct BatchReport {
    /// Epochs run.
    pub epochs: usize,
    /// Whether the last epoch was quiet: no category committed, no weight changed, no reset and no overflow, i.e.
    /// every input resonated with its first choice. The network is then a fixed point of training and predicts
    /// every training target.
    pub converged: bool,
    /// Categories committed over all epochs.
    pub categories_committed: usize,
    /// Map-field mismatches (match-tracking resets) over all epochs.
    pub match_tracking_resets: u64,
    /// Inputs skipped by the overflow policy over all epochs (in the last epoch alone: `last_epoch_overflows`).
    pub overflows: usize,
    /// Inputs skipped by the overflow policy in the last epoch.
    pub last_epoch_overflows: usize,
}

pub(crate) fn run_epochs(epochs: Epochs, mut epoch: impl FnMut() -> EpochStats) -> Result<BatchReport, ArtmapError> {
    let (max, stop_when_converged) = match epochs {
        Epochs::Fixed(n) => (n, false),
        Epochs::UntilConverged { max } => (max, true),
    };
    let mut r = BatchReport {
        epochs: 0,
        converged: false,
        categories_committed: 0,
        match_tracking_resets: 0,
        overflows: 0,
        last_epoch_overflows: 0,
    };
    while r.epochs < max {
        let e = epoch();
        r.epochs += 1;
        r.converged = e.quiet();
        r.categories_committed += e.committed;
        r.match_tracking_resets += e.mt_resets;
        r.overflows += e.overflows;
        r.last_epoch_overflows = e.overflows;
        if stop_when_converged && r.converged {
            break;
        }
    }
    Ok(r)
}

/// The serialised form: parameters, dimension and one entry per category. Derived arrays are rebuilt on load with
/// the same arithmetic, so the loaded module is bit-identical.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FuzzyArtRaw {
    params: ValidFuzzyArtParams,
    dim: usize,
    categories: Vec<CategoryRaw>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct CategoryRaw {
    /// Complement-coded weight, `2 * dim` values in [0, 1].
    w: Vec<f64>,
    /// Patterns absorbed.
    count: u64,
}

impl From<FuzzyArt> for FuzzyArtRaw {
    fn from(art: FuzzyArt) -> Self {
        let categories =
            (0..art.len()).map(|j| CategoryRaw { w: art.weights(j).to_vec(), count: art.counts[j] }).collect();
        FuzzyArtRaw { params: art.params, dim: art.dim, categories }
    }
}

impl TryFrom<FuzzyArtRaw> for FuzzyArt {
    type Error = ArtmapError;
    fn try_from(raw: FuzzyArtRaw) -> Result<Self, ArtmapError> {
        let bad = |reason: String| ArtmapError::InconsistentModel { reason };
        if raw.dim == 0 {
            return Err(bad("dim is 0".into()));
        }
        // Rejects a dimension above MAX_DIM (e.g. near 2^63, where `2 * dim` would wrap) before any arithmetic.
        let mut art = FuzzyArt::new(raw.params, raw.dim)?;
        for (j, c) in raw.categories.into_iter().enumerate() {
            if c.w.len() != 2 * raw.dim {
                return Err(bad(format!("category {j} has {} weights, expected {}", c.w.len(), 2 * raw.dim)));
            }
            if let Some((k, v)) = c.w.iter().enumerate().find(|(_, v)| !(0.0..=1.0).contains(*v)) {
                return Err(bad(format!("category {j} weight {k} = {v} is outside [0, 1]")));
            }
            // Complement coding keeps every box the right way up: w_k <= a_k and w_{k+M} <= 1 - a_k for every
            // pattern learned, so w_k + w_{k+M} <= 1 (up to rounding, hence the 1e-9). A file that breaks it
            // holds a box whose lower corner is above its upper one, which no training can produce.
            if let Some(k) = (0..raw.dim).find(|&k| c.w[k] + c.w[k + raw.dim] > 1.0 + 1e-9) {
                let (lower, upper) = (c.w[k], 1.0 - c.w[k + raw.dim]);
                return Err(bad(format!(
                    "category {j} weights {k} and {} sum to more than 1: its box's lower corner {lower} is above \
                     its upper corner {upper}",
                    k + raw.dim
                )));
            }
            if c.count == 0 {
                return Err(bad(format!("category {j} absorbed 0 patterns (a committed category absorbed >= 1)")));
            }
            art.weights.extend_from_slice(&c.w);
            art.counts.push(c.count);
        }
        art.rebuild_derived();
        Ok(art)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::FuzzyArtParams;

    fn art(rho: f64, search: SearchRule, alpha: f64) -> FuzzyArt {
        FuzzyArt::new(FuzzyArtParams { alpha, beta: 1.0, rho, search }.check().unwrap(), 1).unwrap()
    }

    #[test]
    fn complement_coding_and_fast_commit() {
        let mut a = art(0.5, SearchRule::Paper, 0.001);
        let o = a.train_one(&[0.25]).unwrap();
        assert!(o.newly_committed);
        assert_eq!(a.weights(0), &[0.25, 0.75]);
        assert_eq!(a.counts(0), 1);
    }

    #[test]
    fn rejects_bad_inputs_without_learning() {
        let mut a = art(0.5, SearchRule::Paper, 0.001);
        assert!(matches!(a.train_one(&[f64::NAN]), Err(ArtmapError::NonFinite { index: 0, .. })));
        assert!(matches!(a.train_one(&[1.5]), Err(ArtmapError::OutOfRange { index: 0, .. })));
        assert!(matches!(a.train_one(&[-0.1]), Err(ArtmapError::OutOfRange { .. })));
        assert!(matches!(a.train_one(&[0.1, 0.2]), Err(ArtmapError::DimensionMismatch { expected: 1, found: 2, .. })));
        assert!(a.is_empty());
        assert_eq!(a.choose(&[0.5]), Err(ArtmapError::Untrained));
        assert!(matches!(
            FuzzyArt::new(FuzzyArtParams::default().check().unwrap(), 0),
            Err(ArtmapError::ZeroDimension { .. })
        ));
    }

    /// A committed category with `T_j < T_u` but enough match: the paper's rule commits a new category, the
    /// exhaustive rule lets the old one learn.
    #[test]
    fn paper_and_exhaustive_search_rules_differ_where_t_j_is_below_t_u() {
        // alpha = 1: w = (0.1, 0.9), I = (0.5, 0.5): |I ∧ w| = 0.6, T = 0.6 / 2 = 0.3 < T_u = 1 / 3; match 0.6 >= 0.5.
        let mut paper = art(0.5, SearchRule::Paper, 1.0);
        let mut exh = art(0.5, SearchRule::Exhaustive, 1.0);
        for a in [&mut paper, &mut exh] {
            a.train_one(&[0.1]).unwrap();
        }
        let p = paper.train_one(&[0.5]).unwrap();
        let e = exh.train_one(&[0.5]).unwrap();
        assert!(p.newly_committed);
        assert_eq!(paper.len(), 2);
        assert!(!e.newly_committed);
        assert_eq!(exh.len(), 1);
        assert_eq!(exh.weights(0), &[0.1, 0.5]);
        // With a small alpha T_j > T_u and the two rules agree.
        let mut paper = art(0.5, SearchRule::Paper, 0.001);
        paper.train_one(&[0.1]).unwrap();
        assert!(!paper.train_one(&[0.5]).unwrap().newly_committed);
    }

    #[test]
    fn ties_go_to_the_lowest_index() {
        // Two identical point boxes can only arise with rho = 1 and identical inputs... which resonate with the
        // first. Build symmetric boxes instead: 0.4 and 0.6 are equidistant from 0.5.
        let mut a = art(1.0, SearchRule::Paper, 0.001);
        a.train_one(&[0.4]).unwrap();
        a.train_one(&[0.6]).unwrap();
        assert_eq!(a.len(), 2);
        let c = a.choose(&[0.5]).unwrap();
        assert_eq!(c.category, 0);
    }

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn kernel_paths_agree_bitwise_with_the_textbook_formula() {
        let params = FuzzyArtParams { alpha: 0.001, beta: 1.0, rho: 0.97, search: SearchRule::Paper }.check().unwrap();
        let mut a = FuzzyArt::new(params, 3).unwrap();
        let mut x = 0.123_f64;
        let mut next = || {
            x = (x * 3.7 + 0.31).fract();
            x
        };
        for _ in 0..300 {
            let v = [next(), next(), next()];
            a.train_one(&v).unwrap();
        }
        let n = a.len();
        assert!(n > 2 * kernel::LANES && !n.is_multiple_of(kernel::LANES), "need chunks and padding: {n}");
        // Exact ties in T (a duplicate category) must go to the lowest index in every path.
        let dup: Vec<f64> = a.weights(n - 1).to_vec();
        a.weights.extend_from_slice(&dup);
        a.counts.push(1);
        a.rebuild_derived();
        let n = a.len();
        for probe in 0..80 {
            let v = if probe == 0 {
                let w = a.weights(n - 1);
                [w[0], w[1], w[2]]
            } else {
                [next(), next(), next()]
            };
            let dispatched = kernel::best(&a.cols, a.stride, &a.denom, &a.recip, &v);
            assert_eq!(dispatched, kernel::best_baseline(&a.cols, a.stride, &a.denom, &a.recip, &v));
            let (mut s1, mut t1) = (vec![0.0; a.denom.len()], vec![0.0; a.denom.len()]);
            let stored = kernel::scores(&a.cols, a.stride, &a.denom, &a.recip, &v, &mut s1, &mut t1);
            assert_eq!(stored, dispatched);
            assert_eq!(kernel::next_best(&s1[..n], &t1[..n], &a.denom[..n]), dispatched);
            // The textbook formula on the row-major weights, dividing for every category.
            let mut best = (0, f64::NEG_INFINITY);
            for i in 0..n {
                let w = a.weights(i);
                let i_vec = [v[0], v[1], v[2], 1.0 - v[0], 1.0 - v[1], 1.0 - v[2]];
                let meet = i_vec.iter().zip(w).fold(0.0, |s, (x, w)| s + x.min(*w));
                assert_eq!(meet, s1[i]);
                let ti = meet / (0.001 + l1(w));
                if ti > best.1 {
                    best = (i, ti);
                }
            }
            assert_eq!(dispatched, Some(best));
            if probe == 0 {
                assert_eq!(best.0, n - 2, "tie between the duplicates goes to the lower index");
            }
        }
    }
    /// The batch kernel (dispatched and baseline, every unrolled dimension and the generic one, full and partial
    /// blocks) picks exactly the category of the single-input kernel, including exact ties between duplicates.
    #[test]
    fn batch_kernel_paths_agree_with_the_single_input_kernel() {
        let mut x = 0.377_f64;
        let mut next = || {
            x = (x * 3.7 + 0.31).fract();
            // A coarse grid now and then, for exact ties between different categories.
            if x < 0.2 { (x * 20.0).floor() / 4.0 } else { x }
        };
        for dim in [1usize, 2, 3, 4, 5, 6, 7, 8, 9, 12, 13] {
            let params =
                FuzzyArtParams { alpha: 0.001, beta: 1.0, rho: 0.9, search: SearchRule::Paper }.check().unwrap();
            let mut a = FuzzyArt::new(params, dim).unwrap();
            for _ in 0..60 {
                let v: Vec<f64> = (0..dim).map(|_| next()).collect();
                a.train_one(&v).unwrap();
            }
            // Duplicates of a few categories (exact ties in T).
            for j in [0, a.len() / 2, a.len() - 1] {
                let dup = a.weights(j).to_vec();
                a.weights.extend_from_slice(&dup);
                a.counts.push(1);
            }
            a.rebuild_derived();
            let c = kernel::Categories {
                weights: &a.weights,
                cols: &a.cols,
                stride: a.stride,
                denom: &a.denom,
                recip: &a.recip,
            };
            let mut probes: Vec<f64> = (0..37 * dim).map(|_| next()).collect();
            // Probes equal to duplicated categories' lower corners.
            probes.extend_from_slice(a.lower_corner(0));
            probes.extend_from_slice(a.lower_corner(a.len() - 1));
            let mut scratch = Vec::new();
            for block in probes.chunks(kernel::BLOCK * dim) {
                let (mut fast, mut base) = ([usize::MAX; kernel::BLOCK], [usize::MAX; kernel::BLOCK]);
                kernel::best_block(&c, dim, block, &mut scratch, &mut fast);
                kernel::best_block_baseline(&c, dim, block, &mut scratch, &mut base);
                let simd = kernel::best_block_simd_paths(&c, dim, block, &mut scratch);
                for (p, v) in block.chunks_exact(dim).enumerate() {
                    let want = kernel::best(&a.cols, a.stride, &a.denom, &a.recip, v).unwrap();
                    assert_eq!((fast[p], base[p]), (want.0, want.0), "dim {dim}, probe {v:?}");
                    for (path, out) in &simd {
                        assert_eq!(out[p], want.0, "{path}: dim {dim}, probe {v:?}");
                    }
                    assert_eq!(a.choice_of(v, fast[p]).to_bits(), want.1.to_bits());
                }
            }
        }
    }

    #[test]
    fn batch_choice_is_exact_past_the_index_bits_of_the_packed_pass() {
        // More categories than the packed pass has index bits for (2^20): point categories spread over [0, 1],
        // the last ones winning the probes near 1. Every SIMD path takes the exact kernel then.
        let params = FuzzyArtParams { alpha: 0.001, beta: 1.0, rho: 0.9, search: SearchRule::Paper }.check().unwrap();
        let mut a = FuzzyArt::new(params, 1).unwrap();
        let n = (1usize << 20) + 3;
        a.weights = (0..n)
            .flat_map(|j| {
                let v = j as f64 / (n - 1) as f64;
                [v, 1.0 - v]
            })
            .collect();
        a.counts = vec![1; n];
        a.rebuild_derived();
        let probes = [1.0, 0.0, 0.5, 1.0 - 1e-7, 0.999_999_5];
        let mut out = vec![Choice { category: usize::MAX, choice: 0.0 }; probes.len()];
        a.choose_batch(&probes, &mut out).unwrap();
        for (&x, got) in probes.iter().zip(&out) {
            let want = a.choose(&[x]).unwrap();
            assert_eq!((got.category, got.choice.to_bits()), (want.category, want.choice.to_bits()), "probe {x}");
        }
        assert_eq!(out[0].category, n - 1, "the last category wins at 1");
    }
}
