//! The neural network controller (NNC) of Lopez-Juarez & Howarth, "Knowledge acquisition and
//! learning in unstructured robotic assembly environments": a Fuzzy ARTMAP that inserts a peg
//! guided only by contact forces, starting from a twelve-pattern primitive knowledge base (PKB)
//! and learning on-line into an enhanced knowledge base (EKB).
//!
//! # Design
//! - **The controller sees only the traits.** [`Controller::insert`] is generic over
//!   `Robot + ForceSensor` (`blindfold-core`), so it cannot reach a simulator's ground truth or a
//!   trial's offset; the campaign harness ([`campaign`]) takes a `Workcell`, sets up each trial and
//!   adds offset and ground truth to the record afterwards.
//! - **Patterns** ([`pattern`], section 5.1): each component scaled from its sensor range to
//!   `[0, 1]`, 0.5 = zero load; out of range is a saturation error, never clipped. The network
//!   library complement-codes them.
//! - **Moments about the tool centre point** ([`pattern`]): the reading is re-expressed about
//!   the peg tip (`sensor.tool_length_m`, the F/T tool transform), the point primitive rotations
//!   turn about, so that a moment is relieved by the rotation along it (about the sensor origin a
//!   rotation in the hole reads a moment of the wrong sign, and every lateral push reads as a
//!   moment through the gripper's lever arm).
//! - **F of eq. (2)** ([`pattern`]): computed on range-normalised components and expressed in
//!   newtons, i.e. moments are converted to forces with the characteristic length
//!   `L = R_torque / R_force` (84.7 mm for the ±15 lbf / ±50 lbf in sensor). Each channel counts by
//!   how close it is to its range, which is what `F_limit` protects.
//! - **Free space** ([`selection`]): `F_before` below 3.3 N (0.05 of the range, the level at which
//!   teaching takes a reading as the constraint's answer). Below it a contact is a graze that any
//!   motion relieves, so eq. (1) says nothing about the motion.
//! - **The network** ([`network`], section 4.2, 7): Fuzzy ARTMAP, ARTa on the 6-D pattern, ARTb on
//!   a 6-D signed-direction code of the motion ([`encoding`]), the paper's parameters
//!   (`rho_a_bar = 0.2`, `rho_map = 0.7`, `rho_b = 0.9`, fast learning, MT+) as defaults.
//! - **The pattern-motion selection module is separate** ([`selection`], section 6.1, Fig. 8):
//!   the network never decides what it learns. A pure function of `F_before`, `F_after` and the
//!   motion decides learning (eq. 1, not along Z, not in free space), recall, or error, so each
//!   rule of section 6.1 is unit-tested without a cell, and the controller loop only closes the
//!   switch SW of Fig. 5.
//! - **End condition** ([`controller`], section 7): 50 steps in -Z counted as the *net* descent
//!   (Z- minus Z+), or a step budget (300), which is a failure.
//! - **PKB** ([`teach`], [`knowledge`], section 5.1, Figs. 6-7): taught automatically on any cell
//!   through the traits, each pattern being the first reading in which the constraint answers a
//!   primitive motion with 0.05 of the range; `data/pkb.json`, made on the default simulator, is
//!   embedded ([`Pkb::shipped`]).
//! - **EKB** ([`ekb`]): the pairs with provenance and the trained network, saved atomically as the
//!   insertions finish ([`run_campaign`]) with a schema version and a CRC-32; a corrupt file is an error and is never
//!   overwritten.
//! - **Configuration** ([`config`]): TOML, unknown keys rejected, validated into [`NncConfig`];
//!   `configs/default.toml` documents every key.
//!
//! ```
//! use blindfold_nnc::{Knowledge, NncConfig, Pkb, Scaling};
//! use blindfold_core::{PrimitiveMotion, Wrench};
//!
//! let config = NncConfig::default();
//! let knowledge = Knowledge::from_pkb(&Pkb::shipped()?, config.network())?;
//! let scaling = Scaling::new(config.sensor());
//! // No load: free space, the PKB says go down (Fig. 6c).
//! let p = scaling.pattern(&Wrench::ZERO)?;
//! assert_eq!(knowledge.predict(&p)?.motion, PrimitiveMotion::ZMinus);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Two profiles, one loop
//! [`Controller::insert`] runs the policy `policy.kind` names ([`policy`]): the paper's NNC
//! (`configs/paper.toml`, [`NncConfig::paper`]) or the default exploring controller. With the
//! paper's rule, learning does not pay off on random offsets: the pairs learned are right where
//! they were learned (lateral motions that lifted the peg off the chamfer), but they are chamfer
//! grazes dominated by fz and in the L1 geometry of Fuzzy ART they capture small bore-wall
//! contacts and chamfer contacts of the opposite lateral sign. The default keeps every learned
//! pair a category of its own (`rho_a_bar = 0.999`), learns only corrections, and never lets the
//! knowledge drive the arm back to where it has been. Measurements: `docs/EXPERIMENTS.md`.
#![deny(missing_docs)]

pub mod bench;
pub mod campaign;
pub mod config;
pub mod controller;
pub mod ekb;
pub mod encoding;
pub mod knowledge;
pub mod network;
pub mod pattern;
pub mod policy;
pub mod selection;
pub mod spiral;
pub mod teach;

pub use campaign::{
    CampaignError, CampaignOptions, PlannedInsertion, Protocol, RandomSpec, ResumeError, run_campaign, save_record,
};
pub use config::{ConfigError, NncConfig};
pub use controller::{Controller, ControllerError, InsertionMeta, InsertionRun};
pub use ekb::{Ekb, EkbError};
pub use knowledge::{Knowledge, KnowledgeError, Pkb, PkbEntry};
pub use pattern::{Pattern, PatternError, Scaling};
pub use policy::{Action, ExploringNnc, Observation, PaperNnc, Policy, PolicyError};
pub use spiral::{SpiralConfig, SpiralSearch, SpiralSpec};
pub use teach::{TeachError, teach_pkb};
