//! Shared vocabulary of Blindfold.
//!
//! Every other crate speaks in these types. The controller (`blindfold-nnc`) depends only on the
//! [`Robot`] and [`ForceSensor`] traits defined here, never on a concrete cell; the simulator
//! (`blindfold-sim`) and each hardware protocol (`blindfold-rsi`, `blindfold-netft`) implement
//! them in crates of their own (the openrr `arci` pattern). Safety limits are decorators that wrap
//! any implementation and implement the same traits ([`safety`]). Test doubles ship beside the
//! traits ([`doubles`]).
//!
//! # Units and frames
//! SI inside: metres, radians, newtons, newton metres, seconds. Field names carry the unit
//! (`dx_m`, `fz_n`, `mz_nm`). Millimetres and degrees appear only at the user's edge (CLI, reports,
//! the paper's table) and there the names say so (`offset_mm`).
//!
//! The world frame is right-handed and fixed to the female block: origin at the nominal hole centre
//! on the top face, `z` up out of the block, insertion along `-z`. Motion increments are expressed
//! in that frame; rotations are small rotation vectors about the tool centre point (the peg tip).
//! Wrenches are the support wrench the wrist sensor measures, with axes parallel to the world frame
//! and moments taken about the sensor origin.
//!
//! # Example
//! A controller-side loop sees only the traits; a safety limit wraps any cell without it knowing:
//! ```
//! use blindfold_core::doubles::{RecordingRobot, ScriptedSensor};
//! use blindfold_core::safety::ForceLimit;
//! use blindfold_core::{CellError, ForceSensor, PrimitiveMotion, Robot, SplitCell, StepSizes, Wrench};
//!
//! // A peg pressed onto the block reads fz > 0: the relieving motion is Z+.
//! let pressed = Wrench::new([0.0, 0.0, 12.0], [0.0; 3]);
//! let crushed = Wrench::new([0.0, 0.0, 90.0], [0.0; 3]);
//! let cell = SplitCell { robot: RecordingRobot::default(), sensor: ScriptedSensor::new(vec![pressed, crushed]) };
//! let mut cell = ForceLimit::new(cell, 60.0)?;
//! let steps = StepSizes::new(0.5e-3, 0.5f64.to_radians())?;
//!
//! assert_eq!(cell.read_wrench()?.fz_n, 12.0);
//! cell.move_relative(&PrimitiveMotion::ZPlus.increment(&steps))?;
//! assert!(matches!(cell.read_wrench(), Err(CellError::ForceLimitExceeded { .. })));
//! // The limit latches: no further motion reaches the robot until the next trial.
//! assert!(cell.move_relative(&PrimitiveMotion::ZMinus.increment(&steps)).is_err());
//! assert_eq!(cell.inner().robot.moves.len(), 1);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod cell;
pub mod doubles;
pub mod geometry;
pub mod motion;
pub mod paper;
pub mod record;
pub mod safety;
pub mod sensor;
pub mod wrench;

pub use cell::{
    CellError, ContactState, FaultKind, ForceSensor, GroundTruth, LinkStats, Robot, SplitCell, TrialSetup, Workcell,
};
pub use geometry::Geometry;
pub use motion::{Axis, InvalidStepSizes, PoseIncrement, PrimitiveMotion, Sign, StepSizes};
pub use sensor::SensorSpec;
pub use wrench::Wrench;
