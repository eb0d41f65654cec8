//! Emulators of a KUKA RSI controller and an ATI Net F/T sensor, driven by the Blindfold simulator.
//!
//! (Under construction: this crate is being written.)
#![deny(missing_docs)]
