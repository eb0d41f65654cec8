//! Fuzzy ART, Fuzzy ARTMAP and simplified ARTMAP (Carpenter, Grossberg, Markuzon, Reynolds & Rosen, IEEE Trans.
//! Neural Networks 3(5), 1992): incremental, stable, fast, with persistence.
//!
//! Equation numbers in this crate are the 1992 paper's.
//!
//! # Overview
//! - [`FuzzyArt`]: one unsupervised module (clustering): complement coding (eq. 16), choice (eq. 2), vigilance
//!   (eq. 7), learning (eq. 11) with fast learning (`beta = 1`) or fast-commit slow-recode (`beta < 1`).
//! - [`FuzzyArtmap`]: ARTa -> map field -> ARTb, with match tracking (eqs. 34-36); what the peg-in-hole controller
//!   uses (`rho_a_bar = 0.2`, `rho_b = 0.9`, `rho_ab = 0.7`, `beta = 1`).
//! - [`SimplifiedArtmap`]: ARTa with integer class labels instead of ARTb (what `blindfold artmap` fits).
//! - Parameters are plain structs validated by `check()` into `Valid*` types ([`FuzzyArtParams::check`],
//!   [`FuzzyArtmapParams::check`], [`SimplifiedArtmapParams::check`]); the algorithms only take the valid types.
//! - Every input is checked (length, finite, in [0, 1]) and rejected with an [`ArtmapError`], never clipped.
//! - Introspection: [`FuzzyArt::len`], [`FuzzyArt::weights`] (the hyperbox, [`FuzzyArt::lower_corner`],
//!   [`FuzzyArt::upper_corner`]), [`FuzzyArt::counts`] (patterns absorbed), [`FuzzyArtmap::map_field`].
//! - Persistence: serde on every model, and `to_json_string` / `from_json_str` with a schema version
//!   ([`persist`]); a loaded model predicts bit-identically.
//! - [`datasets::circle_in_square`] and [`benchmark::circle_bench`] for the paper's benchmark.
//!
//! ```
//! use fuzzy_artmap::{datasets, Epochs, SimplifiedArtmap, SimplifiedArtmapParams};
//! let train = datasets::circle_in_square(1_000, 1);
//! let test = datasets::circle_in_square(1_000, 2);
//! let mut net = SimplifiedArtmap::new(SimplifiedArtmapParams::default().check()?, 2)?;
//! net.train_batch(&train.inputs, &train.labels, Epochs::Fixed(1))?;
//! assert!(net.accuracy(&test.inputs, &test.labels)? > 0.85);
//! # Ok::<(), fuzzy_artmap::ArtmapError>(())
//! ```
//!
//! # Design decisions
//! **Search rule.** In the paper the uncommitted node takes part in the choice competition with
//! `T_u = M / (alpha + 2M)` (eq. 17 with `w = 1`): a committed category with `T_j < T_u` is never searched, because
//! the uncommitted node wins first and always resonates. That is the default, [`SearchRule::Paper`]. Many
//! implementations instead try every committed category before committing a new one; that is
//! [`SearchRule::Exhaustive`]. The two give different networks whenever a category with `T_j < T_u` would pass
//! the vigilance test (large `alpha`, low vigilance, noisy data). Ties in `T_j` go to the lowest index, and
//! categories are numbered in commitment order.
//!
//! **Match tracking.** [`MatchTracking::Plus`] (MT+, the paper, `epsilon > 0`), [`MatchTracking::Minus`] (MT-,
//! the Boston University code, `epsilon < 0`) and [`MatchTracking::Zero`] (MT0). After a map-field mismatch on
//! `J`, `rho_a <- |A ∧ w_J| / |A| + epsilon` (eq. 36), `J` stays reset, and the search continues; the baseline
//! `rho_a_bar` is restored at the start of every input.
//!
//! **Overflow.** When match tracking drives `rho_a` above 1 no category can resonate (not even an uncommitted one,
//! whose match is exactly 1). As in the paper F2 shuts down for that input and *nothing* is learned: no ARTa or
//! ARTb category is committed or changed, so no duplicate is ever created. [`OverflowPolicy::Skip`] (default)
//! reports it in the outcome; [`OverflowPolicy::Error`] returns [`ArtmapError::MatchTrackingOverflow`]. With
//! MT+ this happens when an input equals (to within about `M * epsilon`) a point category of another class, e.g.
//! identical inputs with different labels: the first label is kept (details on [`FuzzyArtmap`]). An input inside
//! a larger box of another class has match `|w_J| / M < 1` and gets a category of its own.
//!
//! **Memory layout.** Each module keeps its weights twice: row-major (`weights(j)` is one contiguous slice, what
//! persistence and introspection use) and column-major, a structure of arrays in one flat allocation
//! (`cols[k * stride + j]`), padded to a multiple of 8 categories with dummies that can never win, plus the
//! precomputed denominators `alpha + |w_j|` (eq. 2) and their reciprocals. The choice of every category for one
//! input is then a loop over chunks of 8 categories, each lane doing `2M` branch-free min/add, unrolled for
//! `M <= 8` and `M = 12`, which the compiler vectorises (AVX2 when the CPU has it, detected at run time, else SSE2).
//! `|I ∧ w_j|` is computed once per category and input and reused for the choice (eq. 2) and the match (eq. 7).
//! The complement-coded input is never materialised.
//!
//! **Exact choice, cheap.** Division is the slowest operation of the loop, so each lane first computes the
//! approximate `s_j * (1 / (alpha + |w_j|))`, and the exact `T_j = s_j / (alpha + |w_j|)` is only evaluated for
//! chunks holding a category that could beat or tie the best exact `T` so far (the approximation is within
//! 3 ulp, the filter margin is 1e-14 relative). The winner, the search order and every tie are therefore exactly
//! those of eq. 2 evaluated by division, whatever the instruction set: all paths sum each category's terms in
//! the same order with IEEE operations and no fused multiply-add.
//!
//! **Storage is `f64`**, the type of the inputs, so a saved and loaded model is bit-identical with no conversion
//! argument (JSON floats are written shortest-round-trip and parsed with serde_json's `float_roundtrip`).
//!
//! **No allocation per input.** Prediction ([`FuzzyArtmap::predict_category`], [`SimplifiedArtmap::predict`],
//! [`FuzzyArt::choose`]) takes `&self` and streams an argmax without any buffer, so one model can serve several
//! threads. Training reuses per-module scratch buffers; memory only grows when a category is committed (the
//! column capacity doubles, amortised O(1)). [`FuzzyArtmap::predict`] allocates only the returned prototype.
//!
//! **Batch prediction.** [`SimplifiedArtmap::predict_batch`], [`FuzzyArtmap::predict_category_batch`] and
//! [`FuzzyArt::choose_batch`] take a row-major slice of inputs and give, bit for bit, what one call per input gives
//! (same winner, same ties, same `T_J`, same errors in the same order), about twice as fast at the benchmark's
//! tens of categories. Blocks of 16 inputs sit in SIMD lanes and every category's weights are broadcast once per
//! block; one branch-free, division-free pass keeps per lane the top two approximate choices `s_j * (1 / (alpha +
//! |w_j|))`, each carrying its category index in its 20 lowest mantissa bits (so one `max` tracks value and index,
//! ties to the lowest index). When the runner-up is below the top by more than `1e-8` relative, far beyond the
//! roundings and the index bits, the top category is the exact argmax of eq. 2; otherwise (a tie or near tie, rare
//! except for duplicate categories) that input is recomputed by the single-input kernel. Inputs are validated in
//! one vectorised pass first; nothing is allocated per input. The block pass has AVX-512F and AVX2 forms, the widest
//! the CPU has chosen at run time (with AVX-512F the 16 lanes are two registers and the running top two never leave
//! the register file: about 1.5x the AVX2 form's speed), and a portable one; all give the same winners.
//!
//! **Paper search rule, fast.** Under [`SearchRule::Paper`] a committed category with `T_j < T_u` is never
//! searched: the search stops at the first candidate below `T_u` and commits the uncommitted node. The first
//! candidate comes out of the same pass that computes the `|I ∧ w_j|`; only after a reset are the remaining
//! candidates (`T_j >= T_u` only, under the paper's rule) sorted once by decreasing exact `T_j`, ties to the lowest
//! index, which is the order repeated argmax searches would visit, at `O(n log n)` instead of `O(n)` per reset.
//! `tests/reference.rs` checks the whole optimised search against a textbook implementation, bit for bit.
//!
//! **Test mode.** Prediction picks `argmax_j T_j` over committed ARTa categories without a vigilance test (as the
//! paper's test mode), and returns [`ArtmapError::Untrained`] when none is committed, never a sentinel index.
#![deny(missing_docs)]

mod art;
mod artmap;
pub mod benchmark;
pub mod datasets;
mod errors;
mod hyperparams;
mod kernel;
pub mod persist;
mod simplified;
#[cfg(feature = "csv")]
pub mod table;

pub use art::{ArtOutcome, BatchReport, Choice, FuzzyArt};
pub use artmap::{FuzzyArtmap, PredictedCategory, Prediction, TrainOutcome};
pub use errors::ArtmapError;
pub use hyperparams::{
    FuzzyArtParams, FuzzyArtmapParams, MatchTracking, OverflowPolicy, SearchRule, SimplifiedArtmapParams,
    ValidFuzzyArtParams, ValidFuzzyArtmapParams, ValidSimplifiedArtmapParams,
};
pub use simplified::{LabelOutcome, LabelPrediction, SimplifiedArtmap};

/// The largest raw input dimension a module accepts (2^24 features). Far above any use of Fuzzy ART, and low
/// enough that every size the crate computes from it (`2 * dim` weights per category, times the category count)
/// stays far from `usize::MAX`: a model file that declares a dimension near 2^63 is refused on load with
/// [`ArtmapError::DimensionTooLarge`] instead of wrapping into a division by zero or an out-of-bounds index.
pub const MAX_DIM: usize = 1 << 24;

/// How long batch training runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Epochs {
    /// Exactly this many epochs.
    Fixed(usize),
    /// Until an epoch is quiet (nothing committed or changed, no reset: see [`BatchReport::converged`]), at most
    /// `max` epochs.
    UntilConverged {
        /// Upper bound on the number of epochs.
        max: usize,
    },
}
