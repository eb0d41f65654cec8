//! KUKA RobotSensorInterface (Ethernet RSI, XML over UDP): the robot side of Blindfold's hardware
//! path, implementing core's [`blindfold_core::Robot`].
//!
//! # Design: a slave that keeps the robot fed
//! RSI is strict: once streaming, the robot sends a datagram every cycle (4 ms) and needs the
//! answer within the cycle, or it counts a late reply and, after 100 of them, stops. The paper
//! (section 2) solved the same problem with a slave computer that fed the robot's ALTER mode
//! while the host decided. Here the slave is a thread ([`streamer`]): [`RsiRobot`]'s `move_relative`
//! posts one motion and blocks; the streamer spreads it over cycles within a per-cycle limit,
//! answers zero corrections when idle (never a repeat of the last one), reports completion, and
//! latches a fault when the robot falls silent (watchdog), which halts the controller.
//!
//! # Layers
//! - [`frame`]: bytes <-> typed messages, a cheap completeness check before the parse, a size
//!   limit; no allocation (a small tokenizer written for the flat RSI subset, not a general XML
//!   parser, because general parsers keep their element stack on the heap).
//! - [`connection`]: the UDP socket, source-address filtering, replies to the sender.
//! - [`plan`] and [`rotation`]: typed commands, from a [`blindfold_core::PoseIncrement`] (m, rad,
//!   rotation vector) to per-cycle RKorr parts (mm, degrees, A/B/C about Z, Y', X'').
//! - [`streamer`] and [`RsiRobot`]: timing, watchdog, statistics ([`stats`]).
//!
//! # Units
//! RSI speaks mm and degrees; Blindfold metres and radians. The conversion happens once, in
//! [`plan::to_units`]; the small-angle mapping of rotations is documented in [`rotation`].
#![deny(missing_docs)]

pub mod clock;
pub mod config;
pub mod connection;
pub mod error;
pub mod frame;
pub mod plan;
pub mod realtime;
pub mod robot;
pub mod rotation;
pub mod stats;
pub mod streamer;
mod xml;

pub use config::{RsiConfig, RsiSettings};
pub use error::{ConfigError, RsiError};
pub use frame::{Cartesian, FrameError, ReplyWriter, RobotFrame, RobotFrameWriter, SensorReply};
pub use robot::RsiRobot;
pub use stats::{LatencyHistogram, RsiStats};
pub use streamer::Fault;
