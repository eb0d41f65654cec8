//! Quasi-static peg-in-hole simulator with a wrist force/torque sensor: the embedded default cell of Blindfold.
//!
//! (Under construction: this crate is being written.)
#![deny(missing_docs)]
