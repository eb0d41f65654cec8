//! Fuzzy ART, Fuzzy ARTMAP and simplified ARTMAP (Carpenter et al. 1992): incremental, stable, fast, with persistence.
//!
//! (Under construction: this crate is being written.)
#![deny(missing_docs)]
