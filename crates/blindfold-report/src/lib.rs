//! Reports for Blindfold runs: the paper's figures as SVG/PNG and a self-contained HTML page.
//!
//! (Under construction: this crate is being written.)
#![deny(missing_docs)]
