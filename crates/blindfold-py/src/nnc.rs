//! The NNC as a policy: the decide and learn halves of [`blindfold_nnc::Controller::insert`], for an agent loop
//! written in Python (`blindfold.Nnc`).
//!
//! `act` is `Knowledge::predict` on the pattern (the controller's decision); `learn` is the pattern-motion
//! selection module ([`selection::classify`], eq. 1, never along Z, never in free space, never in the error zone)
//! followed by `Knowledge::learn`, with F of eq. (2) from the environment's reading when given, else recomputed
//! from the patterns. Run on `blindfold.PegInHoleEnv` with the same configuration, this makes the motions
//! `blindfold insert` makes.

use crate::value_error;
use blindfold_core::record::Provenance;
use blindfold_core::{Geometry, PrimitiveMotion};
use blindfold_nnc::pattern::Pattern;
use blindfold_nnc::selection::{self, Verdict};
use blindfold_nnc::{Knowledge, NncConfig, Pkb, Scaling};
use numpy::PyReadonlyArray1;
use pyo3::prelude::*;

/// `configs/paper.toml` at build time, empty when the repository has none (see `build.rs`).
const PAPER_TOML: &str = include_str!(concat!(env!("OUT_DIR"), "/paper.toml"));

/// The controller configuration of a named profile, as TOML text; `None` means [`NncConfig::default`].
///
/// The one place that maps a profile to its configuration: `"paper"` is `configs/paper.toml` when the repository
/// has it (else the defaults, which are the paper's), `"default"` the controller's defaults.
pub fn profile_config_text(profile: &str) -> Result<Option<&'static str>, String> {
    match profile {
        "paper" if !PAPER_TOML.trim().is_empty() => Ok(Some(PAPER_TOML)),
        "paper" | "default" => Ok(None),
        other => Err(format!("profile {other:?} is unknown: expected \"default\" or \"paper\"")),
    }
}

fn config(toml: Option<&str>) -> PyResult<NncConfig> {
    match toml {
        Some(t) => NncConfig::from_toml_str(t).map_err(value_error),
        None => Ok(NncConfig::default()),
    }
}

/// The TOML text of a profile's configuration (`None`: the defaults), so the environment can use the same.
#[pyfunction]
pub fn profile_toml(profile: &str) -> PyResult<Option<&'static str>> {
    profile_config_text(profile).map_err(value_error)
}

fn pattern(p: &PyReadonlyArray1<'_, f64>, name: &str) -> PyResult<Pattern> {
    let s = p.as_slice().map_err(value_error)?;
    let p: Pattern = s.try_into().map_err(|_| value_error(format!("{name} has {} values, expected 6", s.len())))?;
    if let Some((i, v)) = p.iter().enumerate().find(|(_, v)| !(0.0..=1.0).contains(*v)) {
        return Err(value_error(format!("{name}[{i}] = {v} is not a pattern value in [0, 1]")));
    }
    Ok(p)
}

/// The NNC's knowledge, scaling and selection module.
#[pyclass(module = "blindfold._native")]
pub struct NncPolicy {
    cfg: NncConfig,
    scaling: Scaling,
    knowledge: Knowledge,
    learning: bool,
    episode: usize,
    step: usize,
    geometry: Geometry,
}

#[pymethods]
impl NncPolicy {
    /// A policy with the configuration `nnc_toml` (default: the defaults) and the PKB `pkb_json` (default: the
    /// shipped one), checked against the configuration's scaling.
    #[new]
    #[pyo3(signature = (nnc_toml=None, pkb_json=None, learning=true))]
    fn new(nnc_toml: Option<&str>, pkb_json: Option<&str>, learning: bool) -> PyResult<Self> {
        let cfg = config(nnc_toml)?;
        let (pkb, origin) = match pkb_json {
            Some(text) => (Pkb::from_json(text, "<pkb>").map_err(value_error)?, "<pkb>"),
            None => (Pkb::shipped().map_err(value_error)?, "<shipped PKB>"),
        };
        pkb.check_scaling(cfg.sensor(), origin).map_err(value_error)?;
        let knowledge = Knowledge::from_pkb(&pkb, cfg.network()).map_err(value_error)?;
        Ok(NncPolicy {
            scaling: Scaling::new(cfg.sensor()),
            cfg,
            knowledge,
            learning,
            episode: 0,
            step: 0,
            geometry: Geometry::Circular,
        })
    }

    /// The motion (index in PKB order) the network predicts for a pattern.
    fn act(&self, obs: PyReadonlyArray1<'_, f64>) -> PyResult<usize> {
        let p = pattern(&obs, "obs")?;
        Ok(self.knowledge.predict(&p).map_err(value_error)?.motion.index())
    }

    /// The selection module's verdict on `(obs, action, obs_after)`, and learning of the pair when it says so;
    /// returns whether the pair was learned. `force_before` and `force_after` are F of eq. (2) of the readings
    /// (the environment's `info["force_n"]`); without them F is recomputed from the patterns.
    #[pyo3(signature = (obs, action, obs_after, force_before=None, force_after=None))]
    fn learn(
        &mut self,
        obs: PyReadonlyArray1<'_, f64>,
        action: usize,
        obs_after: PyReadonlyArray1<'_, f64>,
        force_before: Option<f64>,
        force_after: Option<f64>,
    ) -> PyResult<bool> {
        let (before, after) = (pattern(&obs, "obs")?, pattern(&obs_after, "obs_after")?);
        let motion = PrimitiveMotion::from_index(action)
            .ok_or_else(|| value_error(format!("action {action} is not a primitive motion: expected 0..12")))?;
        let f = |p: &Pattern| self.scaling.force(&self.scaling.wrench(p));
        let fb = force_before.unwrap_or_else(|| f(&before));
        let fa = force_after.unwrap_or_else(|| f(&after));
        for (name, v) in [("force_before", fb), ("force_after", fa)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(value_error(format!("{name} = {v} must be a finite F >= 0")));
            }
        }
        let step = self.step;
        self.step += 1;
        if selection::classify(self.cfg.selection(), fb, fa, motion, self.learning) != Verdict::Learn {
            return Ok(false);
        }
        let provenance = Provenance::Learned { insertion: self.episode.max(1), geometry: self.geometry, step };
        let t = self.knowledge.learn(before, motion, provenance).map_err(value_error)?;
        Ok(t.category.is_some())
    }

    /// Starts the next episode: the number and geometry recorded with the pairs learned in it (provenance only,
    /// the policy never sees the geometry otherwise); the knowledge is kept.
    #[pyo3(signature = (geometry_name=None))]
    fn new_episode(&mut self, geometry_name: Option<&str>) -> PyResult<()> {
        if let Some(g) = geometry_name {
            self.geometry = crate::env::geometry(g)?;
        }
        self.episode += 1;
        self.step = 0;
        Ok(())
    }

    /// Committed ARTa categories.
    #[getter]
    fn categories(&self) -> usize {
        self.knowledge.categories()
    }

    /// Pairs learned on-line so far.
    #[getter]
    fn learned_pairs(&self) -> usize {
        self.knowledge.learned().len()
    }

    /// Whether on-line learning is on.
    #[getter]
    fn learning(&self) -> bool {
        self.learning
    }
}
