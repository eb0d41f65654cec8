//! ATI Net F/T Raw Data Transfer (RDT over UDP): the force sensor of Blindfold's hardware path,
//! implementing core's [`blindfold_core::ForceSensor`].
//!
//! # Design
//! Three layers, as in the RSI crate:
//! - [`frame`]: 8-byte requests, 36-byte records (several per datagram in buffered mode), the
//!   20/24-byte READCALINFO exchange; length and header are checked first, errors are typed.
//! - [`client`]: the UDP socket and a receiver thread that tracks [`sequence`] numbers (loss,
//!   reordering, duplicates, with wrap-around), status words and liveness (`ft_sequence`).
//! - [`NetFtSensor`]: the typed commands (start, stop, bias) and `read_wrench`, which returns the
//!   newest valid sample converted to SI by the [`calibration`].
//!
//! Safety first: a non-zero status word, a sensor whose `ft_sequence` stops advancing and a
//! stream that stops arriving all latch a fault, so `read_wrench` fails from then on and the
//! controller stops ([`blindfold_core::CellError::SensorFault`] or `SensorStale`). Malformed datagrams are
//! counted and dropped, never a panic.
//!
//! # Sign convention
//! The Net F/T reports the load on the sensor in its own frame. Blindfold's [`ForceSensor`]
//! convention (see `blindfold-core`) is the load the environment applies to the peg, in world
//! axes; mount the sensor with its axes parallel to the world frame (or configure its tool
//! transform on the Net F/T web page) so the two agree. The emulator streams the simulator's
//! wrench unchanged.
//!
//! [`ForceSensor`]: blindfold_core::ForceSensor
#![deny(missing_docs)]

pub mod calibration;
pub mod client;
pub mod error;
pub mod frame;
pub mod sequence;

pub use calibration::{Calibration, CalibrationError, ForceUnit, TorqueUnit};
pub use client::{
    CALIB_PORT, CalibrationSource, NetFtSensor, NetFtSettings, NetFtStats, RDT_PORT, Sample, StreamMode,
    query_calibration,
};
pub use error::NetFtError;
pub use frame::{Command, FrameError, Record, Request};
pub use sequence::{SequenceTracker, Verdict};
