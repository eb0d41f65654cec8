//! Quasi-static peg-in-hole simulator with a wrist force/torque sensor: the embedded default cell
//! of Blindfold.
//!
//! # Design
//! The controller only ever sees a six-axis wrench and only ever commands small Cartesian
//! motions, so the simulator's one job is to make that wrench physically honest
//! (`/work/shared/notes/contact-model.md`):
//! - **Exact geometry.** The hole is an analytic signed distance field: a convex 2-D cross-section
//!   ([`shape::Shape2d`]: circle, square, radiused-square, any rounded convex polygon) widened
//!   linearly by the chamfer, in a slab ([`hole`]). Exact at micrometres, so the 0.05 mm radial
//!   gap is resolved; no meshes.
//! - **Sampled penalty contact with friction memory.** Points on the peg's rim, bottom face and
//!   side, and on the hole's two convex edges, push with `k * depth` along the exact normal;
//!   Coulomb friction is an elastic-plastic spring per sample that remembers where it stuck
//!   ([`contact`]).
//! - **Quasi-static equilibrium of a compliantly held peg.** A 6x6 stiffness (gripper, sensor,
//!   arm) joins the commanded and the actual pose; every motion is followed in sub-steps, each
//!   solved by damped Newton ([`equilibrium`]). Tilting, sliding down the chamfer, one- and
//!   two-point contact, jamming and wedging are not rules: they come out of the contacts.
//! - **A sensor like a real one.** The wrench at the sensor origin, the weights, a tare, seeded
//!   noise and zero offsets, and saturation reported as [`CellError::Saturated`](blindfold_core::CellError),
//!   never a clipped value.
//! - **Ground truth stays inside.** The true hole pose and contact state are reachable only through
//!   [`Workcell::ground_truth`](blindfold_core::Workcell::ground_truth) and the evaluation methods
//!   of [`SimCell`], which a controller generic over `Robot + ForceSensor` cannot call.
//!
//! The defaults and their reasons are in [`config`].
//!
//! # Validation
//! `tests/oracles.rs` compares the simulator with closed forms (Whitney 1982) and prints each
//! measured value beside its formula (`cargo test -p blindfold-sim -- --nocapture`):
//! free space reads exactly zero after the tare; a centred peg reaches 3/4 depth with no lateral
//! force; offsets below the 0.05 mm radial clearance never touch; mirrored poses give mirrored
//! wrenches (to the solver tolerance); a peg sliding on the chamfer carries
//! `F_ax / F_lat = (tan a + mu) / (1 - mu tan a)`; one sliding on the wall `F_x / F_z = 1 / mu`
//! and `M = mu r N`; two-point contact begins `c D / theta` below the wall's top and the peg
//! wedges, staying stuck when released, exactly when that depth is below `mu D`; a square peg with
//! an orientation error feels a restoring `mz`. `tests/closed_loop.rs` shows a plain force-guided
//! rule inserting every Table 1 offset of every geometry; `tests/properties.rs` that no random
//! trial or motion sequence yields NaN; `tests/replay_golden.rs` that recorded campaign motions
//! give the contact states and readings of the first landing's simulator.
//!
//! # Performance
//! Two benchmarks. `benches/step.rs` times one benign state: a controller step (a 0.5 mm motion
//! in two sub-steps, the equilibrium, a sensor read) with the peg in one-point contact sliding
//! down the wall, tens of microseconds at the default sampling (500 peg samples, 96 edge
//! samples), under a microsecond in free space; its cost grows less than linearly with the
//! sampling density because the broad phase skips whole rings above the block.
//!
//! What campaigns pay is measured by [`replay`] (`benches/replay.rs`, `blindfold sim bench`):
//! the motions of recorded Table 1 and random campaigns replayed through the cell. There a motion
//! costs about 0.058 ms on average (about 17,000 motions per second on one core of a 2-core Xeon,
//! `blindfold sim bench --passes 3`; median 4 us), dominated by the one-point contact steps,
//! because the controller drives the peg into states where the equilibrium is hard: on the
//! recorded set a sub-step takes 6 Newton iterations on average and a motion about 39 contact
//! evaluations (about 1.5 us each); the expensive sub-steps are those whose first exact-law
//! attempt fails and that go through the fallback or are halved (see [`equilibrium`]). The
//! recorded failures are limit cycles, whose repeated sub-steps start where they ended the last
//! time round. Campaigns of today's default controller do not cycle; recorded and replayed
//! ([`replay::recorded_default`], `blindfold sim bench --set default`) they run at about 25,000
//! motions per second.

//! An evaluation is kept cheap by the analytic distance fields and by broad phases that skip,
//! without computing a distance, levels of samples above the block or clear of the wall, and
//! chunks of eight samples (peg rings, the rim, the face, the hole's edge) whose position is
//! surely clear of the wall or of the peg: in one-point contact only the chunks facing the
//! touched wall are looked at, tilted or not (a rotation's sideways motion of a sample is bounded
//! by the horizontal block of `R - I`, second order in a tilt). Samples in the hole or in the
//! chamfer's mouth are rejected inline before the penetration call, and the tangent stiffness is
//! assembled from the evaluation's active contacts only when the solver needs it. Every skip is
//! conservative (a skipped sample would have been found clear by the exact test), so the readings
//! do not depend on it, bit for bit.
//!
//! ```
//! use blindfold_core::{Geometry, TrialSetup, Workcell};
//! use blindfold_sim::{SimCell, SimConfig};
//! let mut cell = SimCell::new(SimConfig::default())?;
//! cell.begin_trial(&TrialSetup { geometry: Geometry::Square, dx_m: -2.5e-3, dy_m: -2.5e-3, drz_rad: 0.0, seed: 7 })?;
//! assert_eq!(cell.ground_truth().unwrap().depth_m, 0.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

mod cell;
pub mod config;
pub mod contact;
pub mod equilibrium;
pub mod hole;
pub mod peg;
pub mod replay;
pub mod shape;

pub use cell::{ContactSummary, MAX_SWEEP_POINTS, Pose, ProbeResult, SimCell, SimError, SolverStats, SweepPoint};
pub use config::{
    ContactConfig, HolderConfig, InvalidConfig, NoiseModel, PartsConfig, RobotConfig, SamplingConfig, SensorConfig,
    SimConfig, SolverConfig,
};
