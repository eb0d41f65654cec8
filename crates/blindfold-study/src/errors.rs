//! What stops a study.

use blindfold_nnc::{ControllerError, KnowledgeError};

/// Errors of [`crate::StudySpec::check`] and [`crate::run_study`].
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    /// A study parameter was rejected.
    #[error("invalid study parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// The parameter (the CLI flag without dashes).
        name: &'static str,
        /// Its value, as given.
        value: String,
        /// What it must be.
        reason: &'static str,
    },
    /// The simulator rejected its configuration or a trial.
    #[error("simulator: {0}")]
    Sim(#[from] blindfold_sim::SimError),
    /// The simulated cell could not be opened inside its safety decorators.
    #[error("opening the simulated cell: {0}")]
    Cell(#[from] blindfold_cell::OpenError),
    /// The cell could not set up a trial.
    #[error("{phase} trial {index} (seed {seed:#018x}): setting up: {source}")]
    Setup {
        /// `training` or `test`.
        phase: &'static str,
        /// The trial's 1-based index in its sequence.
        index: usize,
        /// The trial's seed.
        seed: u64,
        /// The cell's error.
        source: blindfold_core::CellError,
    },
    /// The controller failed (a network failure; cell failures are outcomes, not errors).
    #[error(transparent)]
    Controller(#[from] ControllerError),
    /// The PKB could not be trained into a network.
    #[error(transparent)]
    Knowledge(#[from] KnowledgeError),
    /// A held-out test trial has the setup of a training trial (same seed): the test set would not
    /// be held out. Seeds are 64-bit draws, so this means a seed-derivation bug.
    #[error("held-out trial {test_index} has the setup of training trial {train_index} of run {run}")]
    HeldOutOverlap {
        /// The test trial, 1-based.
        test_index: usize,
        /// The run, 0-based.
        run: usize,
        /// The training trial, 1-based.
        train_index: usize,
    },
    /// A study record could not be read back.
    #[error("{origin}: {reason}")]
    Record {
        /// The file (or `<record>`).
        origin: String,
        /// What is wrong.
        reason: String,
    },
}
