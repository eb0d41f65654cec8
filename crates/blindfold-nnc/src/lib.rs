//! The neural network controller of Lopez-Juarez & Howarth: PKB, pattern-motion selection, on-line learning, EKB, campaigns.
//!
//! (Under construction: this crate is being written.)
#![deny(missing_docs)]
