//! Fuzzy ARTMAP on numpy arrays: the input scaling, training and batch prediction behind the Python estimators
//! `blindfold.SimplifiedFuzzyARTMAP` and `blindfold.FuzzyARTMAP`.
//!
//! # Scaling
//! Fuzzy ART takes inputs in `[0, 1]` (complement coding, eq. 16). The estimators learn a `[low, high]` per feature
//! in `fit` and every input is mapped with `(x - low) / (high - low)`, here, in one pass over the whole array
//! (a feature with `high == low` maps to 0). A non-finite value is an error naming its row and column; a value
//! outside `[low, high]` is an error too unless the caller asked to clip, never a silent clip. With
//! `low = 0, high = 1` the scaling is the identity, bit for bit, so a model fitted on data already in `[0, 1]` is
//! the model `blindfold artmap fit` makes from the same rows.
//!
//! # Copies and threads
//! The array is read in place (C order, `f64`: the Python side converts once if needed) and scaled into one
//! buffer, or used as it is when the bounds are `[0, 1]` (the identity); rows are slices of it, and predictions are
//! written into one vector that becomes the returned numpy array without a copy. The GIL is released while the
//! network trains or predicts. Prediction can split the rows into blocks on `n_jobs` threads: each row's answer
//! depends only on the network, so the result is the same.

use crate::value_error;
use fuzzy_artmap::{
    ArtmapError, BatchReport, Epochs, FuzzyArtParams, FuzzyArtmap, FuzzyArtmapParams, MatchTracking, OverflowPolicy,
    PredictedCategory, SearchRule, SimplifiedArtmap, SimplifiedArtmapParams,
};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::borrow::Cow;

/// Per-feature bounds of the input scaling.
struct Bounds<'a> {
    low: &'a [f64],
    high: &'a [f64],
    clip: bool,
}

impl<'a> Bounds<'a> {
    fn new(low: &'a PyReadonlyArray1<'_, f64>, high: &'a PyReadonlyArray1<'_, f64>, clip: bool) -> PyResult<Self> {
        let low = low.as_slice().map_err(value_error)?;
        let high = high.as_slice().map_err(value_error)?;
        if low.len() != high.len() {
            return Err(value_error(format!("{} low bounds but {} high bounds", low.len(), high.len())));
        }
        for (j, (&l, &h)) in low.iter().zip(high).enumerate() {
            if !(l.is_finite() && h.is_finite() && (h - l).is_finite() && l <= h) {
                return Err(value_error(format!(
                    "bounds of feature {j}: [{l}, {h}] must be finite with low <= high (and high - low finite)"
                )));
            }
        }
        Ok(Bounds { low, high, clip })
    }
}

/// Scales a C-order `rows x dim` array into `[0, 1]` (see the module docs).
fn scale(x: &[f64], dim: usize, b: &Bounds<'_>) -> Result<Vec<f64>, String> {
    if b.low.len() != dim {
        return Err(format!("X has {dim} features, but the model was fitted with {}", b.low.len()));
    }
    // One pass, row by row, the bounds zipped in (no index arithmetic per value); the error is located after.
    let mut out = Vec::with_capacity(x.len());
    let mut bad = None;
    for (i, row) in x.chunks_exact(dim).enumerate() {
        for (j, ((&v, &l), &h)) in row.iter().zip(b.low).zip(b.high).enumerate() {
            let inside = v >= l && v <= h; // false for NaN
            if !inside && (b.clip && v.is_finite()) {
                out.push(if h > l { (v.clamp(l, h) - l) / (h - l) } else { 0.0 });
                continue;
            }
            if !inside {
                bad = Some((i, j, v, l, h));
                break;
            }
            out.push(if h > l { (v - l) / (h - l) } else { 0.0 });
        }
        if bad.is_some() {
            break;
        }
    }
    match bad {
        None => Ok(out),
        Some((i, j, v, _, _)) if !v.is_finite() => {
            Err(format!("X[{i}, {j}] = {v} is not finite (NaN and infinity are not valid inputs)"))
        }
        Some((i, j, v, l, h)) => Err(format!(
            "X[{i}, {j}] = {v} is outside the bounds [{l}, {h}] of feature {j} learned in fit: give wider `bounds`, \
             or out_of_bounds=\"clip\" to clip such values"
        )),
    }
}

/// The scaled input: `x` itself when the bounds are `[0, 1]` for every feature and nothing is clipped (the identity,
/// so no copy; the library then checks every value), else a scaled copy.
fn scaled<'x>(x: &'x [f64], dim: usize, b: &Bounds<'_>) -> Result<Cow<'x, [f64]>, String> {
    if b.low.len() == dim && !b.clip && b.low.iter().all(|&l| l == 0.0) && b.high.iter().all(|&h| h == 1.0) {
        Ok(Cow::Borrowed(x))
    } else {
        scale(x, dim, b).map(Cow::Owned)
    }
}

/// A library error on row-major input, with the row and column it names (rows counted from `first_row`).
fn located(e: ArtmapError, dim: usize, first_row: usize) -> String {
    match e {
        ArtmapError::NonFinite { index, value, .. } => format!(
            "X[{}, {}] = {value} is not finite (NaN and infinity are not valid inputs)",
            first_row + index / dim,
            index % dim
        ),
        ArtmapError::OutOfRange { index, value, .. } => format!(
            "X[{}, {}] = {value} is outside the bounds [0, 1] of feature {} learned in fit: give wider `bounds`, \
             or out_of_bounds=\"clip\" to clip such values",
            first_row + index / dim,
            index % dim,
            index % dim
        ),
        e => e.to_string(),
    }
}

/// Runs `f(first_row, rows_of_x, rows_of_out)` on up to `threads` contiguous blocks of rows at once; the first
/// error in row order wins. Each row's result does not depend on the others, so the split changes nothing but the
/// time.
fn by_blocks<T: Send>(
    x: &[f64],
    dim: usize,
    out: &mut [T],
    threads: usize,
    f: impl Fn(&[f64], &mut [T]) -> Result<(), ArtmapError> + Sync,
) -> Result<(), String> {
    // Below a few thousand rows a thread costs more than it saves.
    let threads = threads.clamp(1, (out.len() / 2048).max(1));
    if threads == 1 {
        return f(x, out).map_err(|e| located(e, dim, 0));
    }
    let per = out.len().div_ceil(threads);
    let results: Vec<Result<(), String>> = std::thread::scope(|s| {
        let handles: Vec<_> = out
            .chunks_mut(per)
            .zip(x.chunks(per * dim))
            .enumerate()
            .map(|(k, (o, xs))| {
                let f = &f;
                s.spawn(move || f(xs, o).map_err(|e| located(e, dim, k * per)))
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap_or_else(|_| Err("a prediction thread panicked".into()))).collect()
    });
    results.into_iter().collect()
}

/// Worker threads for `n_jobs` (scikit-learn's convention: 1 for `None`, every core for -1, `cores + 1 + n` below).
///
/// The core count is asked only for a negative `n_jobs`, once per process: `available_parallelism` reads the
/// cgroup quota files on Linux, some 40 us, which every `predict` call paid before (an eighth of predicting 10,000
/// rows).
fn threads(n_jobs: Option<i64>) -> PyResult<usize> {
    static CORES: std::sync::OnceLock<i64> = std::sync::OnceLock::new();
    match n_jobs {
        None => Ok(1),
        Some(0) => Err(value_error("n_jobs = 0: give None, a positive number, or -1 for every core")),
        Some(n) if n > 0 => Ok(n as usize),
        Some(n) => {
            let cores = *CORES.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get()) as i64);
            Ok((cores + 1 + n).max(1) as usize)
        }
    }
}

/// A C-order `f64` matrix as one slice, with its shape.
fn matrix<'a>(x: &'a PyReadonlyArray2<'_, f64>) -> PyResult<(&'a [f64], usize, usize)> {
    let shape = x.shape();
    let (rows, dim) = (shape[0], shape[1]);
    if dim == 0 {
        return Err(value_error("X has 0 features: at least one is required"));
    }
    let flat = x.as_slice().map_err(|_| value_error("X must be a C-contiguous float64 array"))?;
    Ok((flat, rows, dim))
}

fn match_tracking(kind: &str, epsilon: Option<f64>) -> PyResult<MatchTracking> {
    match (kind.to_ascii_lowercase().as_str(), epsilon) {
        ("mt+", e) => Ok(MatchTracking::Plus { epsilon: e.unwrap_or(0.001) }),
        ("mt-", e) => Ok(MatchTracking::Minus { epsilon: e.unwrap_or(-0.001) }),
        ("mt0", None) => Ok(MatchTracking::Zero),
        ("mt0", Some(e)) => Err(value_error(format!("epsilon = {e} has no meaning with match_tracking=\"mt0\""))),
        (other, _) => Err(value_error(format!("match_tracking = {other:?}: expected \"mt+\", \"mt-\" or \"mt0\""))),
    }
}

fn search(rule: &str) -> PyResult<SearchRule> {
    match rule.to_ascii_lowercase().as_str() {
        "paper" => Ok(SearchRule::Paper),
        "exhaustive" => Ok(SearchRule::Exhaustive),
        other => Err(value_error(format!("search = {other:?}: expected \"paper\" or \"exhaustive\""))),
    }
}

fn epochs(n: usize, until_converged: bool) -> PyResult<Epochs> {
    if n == 0 {
        return Err(value_error("epochs = 0 trains nothing: give at least 1"));
    }
    Ok(if until_converged { Epochs::UntilConverged { max: n } } else { Epochs::Fixed(n) })
}

fn report<'py>(py: Python<'py>, r: &BatchReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("epochs", r.epochs)?;
    d.set_item("converged", r.converged)?;
    d.set_item("categories_committed", r.categories_committed)?;
    d.set_item("match_tracking_resets", r.match_tracking_resets)?;
    d.set_item("overflows", r.overflows)?;
    Ok(d)
}

/// The library's JSON with `metadata` (a JSON text) as the envelope's `metadata` member.
fn with_metadata(json: String, metadata: Option<&str>) -> PyResult<String> {
    let Some(meta) = metadata else { return Ok(json) };
    serde_json::from_str::<serde_json::Value>(meta).map_err(|e| value_error(format!("metadata is not JSON: {e}")))?;
    let body = json.trim_end().strip_suffix('}').ok_or_else(|| value_error("unexpected model JSON"))?;
    Ok(format!("{},\n  \"metadata\": {meta}\n}}\n", body.trim_end()))
}

/// The envelope's `metadata` member as JSON text, if any.
fn metadata_of(json: &str) -> PyResult<Option<String>> {
    let v: serde_json::Value = serde_json::from_str(json).map_err(value_error)?;
    Ok(v.get("metadata").map(|m| m.to_string()))
}

fn weights_array<'py>(py: Python<'py>, art: &fuzzy_artmap::FuzzyArt) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let cols = 2 * art.dim();
    let a = Array2::from_shape_vec((art.len(), cols), art.all_weights().to_vec()).map_err(value_error)?;
    Ok(a.into_pyarray(py))
}

/// Simplified ARTMAP (ARTa + integer labels): what `blindfold artmap fit` makes.
#[pyclass(module = "blindfold._native")]
pub struct SimplifiedModel {
    net: SimplifiedArtmap,
}

#[pymethods]
impl SimplifiedModel {
    /// An empty network for `dim` features.
    #[new]
    #[pyo3(signature = (dim, rho_a_bar, alpha, beta, search_rule, match_tracking_kind, epsilon=None))]
    fn new(
        dim: usize,
        rho_a_bar: f64,
        alpha: f64,
        beta: f64,
        search_rule: &str,
        match_tracking_kind: &str,
        epsilon: Option<f64>,
    ) -> PyResult<Self> {
        let params = SimplifiedArtmapParams {
            art_a: FuzzyArtParams { alpha, beta, rho: rho_a_bar, search: search(search_rule)? },
            match_tracking: match_tracking(match_tracking_kind, epsilon)?,
            overflow: OverflowPolicy::Skip,
        }
        .check()
        .map_err(value_error)?;
        Ok(SimplifiedModel { net: SimplifiedArtmap::new(params, dim).map_err(value_error)? })
    }

    /// Trains on the rows of `x` (scaled with the bounds) and `labels`, in order.
    #[allow(clippy::too_many_arguments)]
    fn train<'py>(
        &mut self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
        low: PyReadonlyArray1<'py, f64>,
        high: PyReadonlyArray1<'py, f64>,
        clip: bool,
        labels: PyReadonlyArray1<'py, i64>,
        n_epochs: usize,
        until_converged: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (flat, rows, dim) = matrix(&x)?;
        let bounds = Bounds::new(&low, &high, clip)?;
        let labels = labels.as_slice().map_err(value_error)?;
        if labels.len() != rows {
            return Err(value_error(format!("X has {rows} rows but y has {} labels", labels.len())));
        }
        let epochs = epochs(n_epochs, until_converged)?;
        let net = &mut self.net;
        let r = py.detach(|| {
            let scaled = scaled(flat, dim, &bounds)?;
            let rows: Vec<&[f64]> = scaled.chunks_exact(dim).collect();
            net.train_batch(&rows, labels, epochs).map_err(|e| located(e, dim, 0))
        });
        report(py, &r.map_err(value_error)?)
    }

    /// The label of every row of `x`, on `n_jobs` threads (see [`threads`]).
    fn predict<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
        low: PyReadonlyArray1<'py, f64>,
        high: PyReadonlyArray1<'py, f64>,
        clip: bool,
        n_jobs: Option<i64>,
    ) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let (flat, rows, dim) = matrix(&x)?;
        let bounds = Bounds::new(&low, &high, clip)?;
        let threads = threads(n_jobs)?;
        let net = &self.net;
        let out = py.detach(|| {
            let scaled = scaled(flat, dim, &bounds)?;
            let mut out = vec![0i64; rows];
            by_blocks(&scaled, dim, &mut out, threads, |x, o| net.predict_batch(x, o))?;
            Ok::<_, String>(out)
        });
        Ok(out.map_err(value_error)?.into_pyarray(py))
    }

    /// Committed ARTa categories.
    #[getter]
    fn categories(&self) -> usize {
        self.net.len()
    }

    /// Raw input dimension.
    #[getter]
    fn dim(&self) -> usize {
        self.net.dim()
    }

    /// The label of every category.
    fn labels<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        self.net.labels().to_vec().into_pyarray(py)
    }

    /// ARTa's complement-coded weights, one row per category.
    fn weights<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        weights_array(py, self.net.art_a())
    }

    /// The parameters as a dict (`alpha`, `beta`, `rho_a_bar`, `search`, `match_tracking`, `epsilon`).
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let p = self.net.params().params();
        art_params(py, &p.art_a, p.match_tracking)
    }

    /// The library's JSON (what `blindfold artmap predict` reads), with `metadata` in the envelope.
    #[pyo3(signature = (metadata=None))]
    fn to_json(&self, metadata: Option<&str>) -> PyResult<String> {
        with_metadata(self.net.to_json_string(), metadata)
    }

    /// Loads the library's JSON; returns the model and the envelope's metadata (JSON text) if any.
    #[staticmethod]
    fn from_json(json: &str) -> PyResult<(Self, Option<String>)> {
        let net = SimplifiedArtmap::from_json_str(json).map_err(value_error)?;
        Ok((SimplifiedModel { net }, metadata_of(json)?))
    }
}

fn art_params<'py>(py: Python<'py>, a: &FuzzyArtParams, mt: MatchTracking) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("alpha", a.alpha)?;
    d.set_item("beta", a.beta)?;
    d.set_item("rho_a_bar", a.rho)?;
    d.set_item("search", if a.search == SearchRule::Paper { "paper" } else { "exhaustive" })?;
    let (kind, eps) = match mt {
        MatchTracking::Plus { epsilon } => ("mt+", Some(epsilon)),
        MatchTracking::Minus { epsilon } => ("mt-", Some(epsilon)),
        MatchTracking::Zero => ("mt0", None),
    };
    d.set_item("match_tracking", kind)?;
    d.set_item("epsilon", eps)?;
    Ok(d)
}

/// Full Fuzzy ARTMAP (ARTa, ARTb, map field) as a classifier: ARTb codes the one-hot vector of the class index.
#[pyclass(module = "blindfold._native")]
pub struct FullModel {
    net: FuzzyArtmap,
}

#[pymethods]
impl FullModel {
    /// An empty network for `dim` features and `n_classes` classes.
    #[new]
    #[pyo3(signature = (dim, n_classes, rho_a_bar, rho_b, rho_ab, alpha, beta, search_rule, match_tracking_kind, epsilon=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        dim: usize,
        n_classes: usize,
        rho_a_bar: f64,
        rho_b: f64,
        rho_ab: f64,
        alpha: f64,
        beta: f64,
        search_rule: &str,
        match_tracking_kind: &str,
        epsilon: Option<f64>,
    ) -> PyResult<Self> {
        let rule = search(search_rule)?;
        let params = FuzzyArtmapParams {
            art_a: FuzzyArtParams { alpha, beta, rho: rho_a_bar, search: rule },
            // ARTb sees one-hot codes: fast learning keeps each class a point category (rho_b > 1 - 2/K).
            art_b: FuzzyArtParams { alpha, beta: 1.0, rho: rho_b, search: rule },
            rho_ab,
            match_tracking: match_tracking(match_tracking_kind, epsilon)?,
            overflow: OverflowPolicy::Skip,
        }
        .check()
        .map_err(value_error)?;
        Ok(FullModel { net: FuzzyArtmap::new(params, dim, n_classes).map_err(value_error)? })
    }

    /// Trains on the rows of `x` (scaled with the bounds) and the class indices `codes` (0..n_classes), in order.
    #[allow(clippy::too_many_arguments)]
    fn train<'py>(
        &mut self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
        low: PyReadonlyArray1<'py, f64>,
        high: PyReadonlyArray1<'py, f64>,
        clip: bool,
        codes: PyReadonlyArray1<'py, i64>,
        n_epochs: usize,
        until_converged: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (flat, rows, dim) = matrix(&x)?;
        let bounds = Bounds::new(&low, &high, clip)?;
        let codes = codes.as_slice().map_err(value_error)?;
        if codes.len() != rows {
            return Err(value_error(format!("X has {rows} rows but y has {} labels", codes.len())));
        }
        let k = self.net.art_b().dim();
        let mut onehot = vec![0.0; rows * k];
        for (i, &c) in codes.iter().enumerate() {
            let c = usize::try_from(c).ok().filter(|&c| c < k).ok_or_else(|| {
                value_error(format!(
                    "class index {c} at row {i} is outside 0..{k} (the classes given to the first fit)"
                ))
            })?;
            onehot[i * k + c] = 1.0;
        }
        let epochs = epochs(n_epochs, until_converged)?;
        let net = &mut self.net;
        let r = py.detach(|| {
            let scaled = scaled(flat, dim, &bounds)?;
            let a: Vec<&[f64]> = scaled.chunks_exact(dim).collect();
            let b: Vec<&[f64]> = onehot.chunks_exact(k).collect();
            net.train_batch(&a, &b, epochs).map_err(|e| located(e, dim, 0))
        });
        report(py, &r.map_err(value_error)?)
    }

    /// The class index of every ARTb category (-1 for a category that merged several classes' codes).
    fn class_of_art_b<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let b = self.net.art_b();
        let classes: Vec<i64> = (0..b.len())
            .map(|j| {
                let lower = b.lower_corner(j);
                let ones: Vec<usize> = (0..lower.len()).filter(|&i| lower[i] == 1.0).collect();
                match ones[..] {
                    [c] if lower.iter().filter(|&&v| v != 0.0).count() == 1 => c as i64,
                    _ => -1,
                }
            })
            .collect();
        classes.into_pyarray(py)
    }

    /// The ARTb category predicted for every row of `x`, on `n_jobs` threads.
    fn predict<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
        low: PyReadonlyArray1<'py, f64>,
        high: PyReadonlyArray1<'py, f64>,
        clip: bool,
        n_jobs: Option<i64>,
    ) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let (flat, rows, dim) = matrix(&x)?;
        let bounds = Bounds::new(&low, &high, clip)?;
        let threads = threads(n_jobs)?;
        let net = &self.net;
        let out = py.detach(|| {
            let scaled = scaled(flat, dim, &bounds)?;
            let empty = PredictedCategory { art_a_category: 0, art_b_category: 0, choice: 0.0 };
            let mut out = vec![empty; rows];
            by_blocks(&scaled, dim, &mut out, threads, |x, o| net.predict_category_batch(x, o))?;
            Ok::<_, String>(out.iter().map(|p| p.art_b_category as i64).collect::<Vec<i64>>())
        });
        Ok(out.map_err(value_error)?.into_pyarray(py))
    }

    /// Committed ARTa categories.
    #[getter]
    fn categories(&self) -> usize {
        self.net.art_a().len()
    }

    /// Committed ARTb categories.
    #[getter]
    fn art_b_categories(&self) -> usize {
        self.net.art_b().len()
    }

    /// Raw input dimension.
    #[getter]
    fn dim(&self) -> usize {
        self.net.art_a().dim()
    }

    /// Number of classes (ARTb's dimension).
    #[getter]
    fn n_classes(&self) -> usize {
        self.net.art_b().dim()
    }

    /// ARTa's complement-coded weights, one row per category.
    fn weights<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        weights_array(py, self.net.art_a())
    }

    /// The parameters as a dict (ARTa's, plus `rho_b` and `rho_ab`).
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let p = self.net.params().params();
        let d = art_params(py, &p.art_a, p.match_tracking)?;
        d.set_item("rho_b", p.art_b.rho)?;
        d.set_item("rho_ab", p.rho_ab)?;
        Ok(d)
    }

    /// The library's JSON, with `metadata` in the envelope.
    #[pyo3(signature = (metadata=None))]
    fn to_json(&self, metadata: Option<&str>) -> PyResult<String> {
        with_metadata(self.net.to_json_string(), metadata)
    }

    /// Loads the library's JSON; returns the model and the envelope's metadata (JSON text) if any.
    #[staticmethod]
    fn from_json(json: &str) -> PyResult<(Self, Option<String>)> {
        let net = FuzzyArtmap::from_json_str(json).map_err(value_error)?;
        Ok((FullModel { net }, metadata_of(json)?))
    }
}
