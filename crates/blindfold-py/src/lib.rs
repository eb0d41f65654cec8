//! Python bindings of Blindfold (the `blindfold._native` extension module of the `blindfold` Python package).
//!
//! The scikit-learn estimators, the Gymnasium environment and the `Nnc` policy are written in Python
//! (`python/blindfold`); this crate holds only what must be fast or must be *the same code* as the Rust side:
//!
//! - [`artmap`]: the input scaling (min/max per feature, learned in Python's `fit`), training and batch
//!   prediction of [`fuzzy_artmap::SimplifiedArtmap`] and [`fuzzy_artmap::FuzzyArtmap`] on whole numpy arrays, with
//!   the GIL released, and the library's JSON (with the estimator's data in the envelope's `metadata` member).
//! - [`env`](mod@env): one step of the simulated cell as the controller sees it: [`blindfold_sim::SimCell`] inside the safety
//!   decorators ([`blindfold_cell::open_sim`]), set up with
//!   [`blindfold_core::TrialSetup::from_mm_deg`] exactly as `blindfold insert` does, the reading scaled with
//!   [`blindfold_nnc::Scaling`], the end condition and the error zone of [`blindfold_nnc::Controller::insert`].
//! - [`nnc`]: the controller's own decision policy ([`Policy`]: the paper's NNC or the default exploring
//!   controller) driven one step at a time, with the step context it tracks itself, and the profile ->
//!   configuration mapping.
//!
//! Every error a caller can cause comes back as a Python `ValueError` with the library's message; nothing here
//! panics on input (a panic would surface as `pyo3_runtime.PanicException`).
//!
//! [`Policy`]: blindfold_nnc::Policy
#![deny(missing_docs)]

pub mod artmap;
pub mod env;
pub mod nnc;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Turns any displayable error into a Python `ValueError`.
pub(crate) fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The extension module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<artmap::SimplifiedModel>()?;
    m.add_class::<artmap::FullModel>()?;
    m.add_class::<env::SimEnv>()?;
    m.add_class::<nnc::NncPolicy>()?;
    m.add_function(wrap_pyfunction!(env::bench_rust_steps, m)?)?;
    m.add_function(wrap_pyfunction!(nnc::profile_toml, m)?)?;
    m.add("MOTION_NAMES", blindfold_core::PrimitiveMotion::ALL.map(|p| p.name()).to_vec())?;
    Ok(())
}
