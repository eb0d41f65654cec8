//! PKB formation by teaching (paper section 5.1, Fig. 6), automated, on any cell through the
//! [`Workcell`] trait.
//!
//! The paper shows the robot how to react to each single F/T component: move the workpiece against
//! a rigid object until the component appears, and pair that reading with the primitive motion
//! that relieves it, which (with the sensor sign convention of `blindfold-core`) moves *along* the
//! component. Our procedure, each from a fresh trial with the peg centred over the hole
//! (`TrialSetup` offset 0), pushing with primitive motions:
//!
//! | pattern | how it is produced | relieving motion |
//! |---|---|---|
//! | `Z-` | the first reading in free space (Fig. 6c: "minimum constraint forces") | Z- |
//! | `Z+` | move `beside_hole_mm` to the side, press Z- onto the top face: `fz > 0` | Z+ |
//! | `X±`, `Y±` | descend `insert_depth_steps` into the hole (no contact, centred), push ∓X / ∓Y into the wall | X± / Y± |
//! | `Rx±`, `Ry±` | same depth, rotate ∓ about x / y until the peg wedges: `mx`, `my` | Rx± / Ry± |
//! | `Rz±` | square peg, same depth, rotate ∓ about z: `mz` | Rz± |
//!
//! Each push stops at the first reading whose taught component has the relieving sign and reaches
//! `target_fraction` of its range (default 0.05: 3.3 N, 0.28 N m, well above noise and grazes);
//! the pattern is that reading, scaled: what the constraint answers to one primitive motion, which
//! is what the controller will see during an insertion ("while the arm is in constraint motion,
//! the F/T pattern will be acquired", section 5.1). Pushing further would make every pattern as
//! large as the teacher chooses; stopping at the first clear answer makes each pattern's size the
//! stiffness of its constraint to one step: 20 N for pressing onto the top face, 7 N for a wall
//! in the hole, 0.5 N m for a twist.
//!
//! Two departures from Fig. 6, both forced by physics and documented in the PKB file:
//! - Fig. 6(d)-(e) rotate the arm *in free space* so the payload's weight gives `mx`, `my`. A
//!   25 mm x 32 mm aluminium peg tilted by a few degrees changes the moment by millinewton metres,
//!   a thousandth of the range and buried in the sensor noise (a tared sensor shows only the
//!   change). We rotate with the peg partly in the hole instead, where the walls resist the
//!   rotation with a pure couple.
//! - Readings are taken about the tool centre point ([`crate::pattern`]), so the lever arm of the
//!   gripper does not turn a lateral push into a moment. Rotating in the hole still produces a
//!   lateral force as well as the moment (the walls resist the peg's body swinging sideways); the
//!   `Rx±`/`Ry±` patterns carry it, as the sensor reads it.

use crate::config::NncConfig;
use crate::knowledge::{PKB_FORMAT, PKB_SCHEMA_VERSION, Pkb, PkbEntry};
use crate::pattern::{PatternError, Scaling};
use blindfold_core::{Axis, CellError, Geometry, PoseIncrement, PrimitiveMotion, Sign, TrialSetup, Workcell, Wrench};

/// Teaching failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TeachError {
    /// The cell reported an error.
    #[error("teaching {motion}: {what}")]
    Cell {
        /// The pattern being taught.
        motion: PrimitiveMotion,
        /// The phase.
        what: &'static str,
        /// The cell's error.
        source: CellError,
    },
    /// A reading could not be scaled (out of range).
    #[error("teaching {motion}")]
    Pattern {
        /// The pattern being taught.
        motion: PrimitiveMotion,
        /// The scaling error.
        source: PatternError,
    },
    /// The component never reached the target within the push budget.
    #[error(
        "teaching {motion}: {component} reached {best:.3} of its range after {steps} push steps, target {target:.3}"
    )]
    TargetNotReached {
        /// The pattern being taught.
        motion: PrimitiveMotion,
        /// The component pushed for.
        component: &'static str,
        /// Best fraction of the range reached with the relieving sign.
        best: f64,
        /// The target fraction.
        target: f64,
        /// Push steps made.
        steps: usize,
    },
    /// F reached F_limit before the component reached the target.
    #[error("teaching {motion}: F = {force:.2} reached F_limit {limit:.2} before the target")]
    ForceLimit {
        /// The pattern being taught.
        motion: PrimitiveMotion,
        /// F.
        force: f64,
        /// F_limit.
        limit: f64,
    },
    /// Contact where there should be none (the descent into the hole touched something).
    #[error("teaching {motion}: unexpected contact while {what} (F = {force:.2} N)")]
    UnexpectedContact {
        /// The pattern being taught.
        motion: PrimitiveMotion,
        /// The phase.
        what: &'static str,
        /// F.
        force: f64,
    },
}

struct Teacher<'a, C> {
    cell: &'a mut C,
    cfg: &'a NncConfig,
    scaling: Scaling,
    seed: u64,
}

impl<C: Workcell> Teacher<'_, C> {
    fn cell_err(motion: PrimitiveMotion, what: &'static str) -> impl FnOnce(CellError) -> TeachError {
        move |source| TeachError::Cell { motion, what, source }
    }

    fn begin(&mut self, motion: PrimitiveMotion, geometry: Geometry) -> Result<(), TeachError> {
        let setup = TrialSetup { geometry, dx_m: 0.0, dy_m: 0.0, drz_rad: 0.0, seed: self.seed };
        self.cell.begin_trial(&setup).map_err(Self::cell_err(motion, "starting the trial"))
    }

    /// Reads the wrench as the controller uses it: about the TCP.
    fn read(&mut self, motion: PrimitiveMotion, what: &'static str) -> Result<Wrench, TeachError> {
        let w = self.cell.read_wrench().map_err(Self::cell_err(motion, what))?;
        Ok(self.scaling.at_tcp(&w))
    }

    /// Moves `n` times by `inc` without expecting contact.
    fn travel(
        &mut self,
        motion: PrimitiveMotion,
        inc: PoseIncrement,
        n: usize,
        what: &'static str,
    ) -> Result<(), TeachError> {
        for _ in 0..n {
            self.cell.move_relative(&inc).map_err(Self::cell_err(motion, what))?;
            let w = self.read(motion, what)?;
            let force = self.scaling.force(&w);
            if force >= self.cfg.selection().free_space_threshold_n {
                return Err(TeachError::UnexpectedContact { motion, what, force });
            }
        }
        Ok(())
    }

    /// Pushes with `push` until `component` shows the sign that `motion` relieves and reaches
    /// the target.
    fn push_until(&mut self, motion: PrimitiveMotion, push: PrimitiveMotion) -> Result<Wrench, TeachError> {
        let component = motion.axis().index();
        let range = self.scaling.ranges()[component];
        let sign = motion.sign().factor();
        let target = self.cfg.teach().target_fraction;
        let limit = self.cfg.selection().force_limit_n;
        let inc = push.increment(self.cfg.steps());
        let budget = self.cfg.teach().max_push_steps;
        let mut best = 0.0f64;
        for _ in 0..budget {
            self.cell.move_relative(&inc).map_err(Self::cell_err(motion, "pushing"))?;
            let w = self.read(motion, "pushing")?;
            self.scaling.pattern(&w).map_err(|source| TeachError::Pattern { motion, source })?;
            let force = self.scaling.force(&w);
            // The error zone first: a reading at F_limit is never taught, even if the pushed
            // component has reached its target (another component may carry the load).
            if force >= limit {
                return Err(TeachError::ForceLimit { motion, force, limit });
            }
            let fraction = sign * w.components()[component] / range;
            best = best.max(fraction);
            if fraction >= target {
                return Ok(w);
            }
        }
        Err(TeachError::TargetNotReached {
            motion,
            component: blindfold_core::wrench::COMPONENT_NAMES[component],
            best,
            target,
            steps: budget,
        })
    }

    fn descend_into_hole(&mut self, motion: PrimitiveMotion) -> Result<(), TeachError> {
        let down = PrimitiveMotion::ZMinus.increment(self.cfg.steps());
        self.travel(motion, down, self.cfg.teach().insert_depth_steps, "descending into the hole")
    }

    fn entry(&self, motion: PrimitiveMotion, w: Wrench, taught_by: String) -> Result<PkbEntry, TeachError> {
        let pattern = self.scaling.pattern(&w).map_err(|source| TeachError::Pattern { motion, source })?;
        Ok(PkbEntry { motion, pattern, wrench: w, taught_by })
    }

    fn teach(&mut self, motion: PrimitiveMotion) -> Result<PkbEntry, TeachError> {
        let t = *self.cfg.teach();
        let depth_mm = t.insert_depth_steps as f64 * self.cfg.steps().linear_m() * 1e3;
        match motion.axis() {
            Axis::Z if motion.sign() == Sign::Minus => {
                self.begin(motion, Geometry::Circular)?;
                let w = self.read(motion, "reading in free space")?;
                self.entry(motion, w, "free space at the approach pose (Fig. 6c)".into())
            }
            Axis::Z => {
                self.begin(motion, Geometry::Circular)?;
                let side = PoseIncrement { dx_m: self.cfg.steps().linear_m(), ..PoseIncrement::ZERO };
                let n = (t.beside_hole_m / self.cfg.steps().linear_m()).ceil() as usize;
                self.travel(motion, side, n, "moving beside the hole")?;
                let w = self.push_until(motion, PrimitiveMotion::ZMinus)?;
                self.entry(
                    motion,
                    w,
                    format!("pressed Z- onto the top face {:.1} mm beside the hole (Fig. 6c)", t.beside_hole_m * 1e3),
                )
            }
            axis => {
                let geometry = if axis == Axis::Rz { Geometry::Square } else { Geometry::Circular };
                self.begin(motion, geometry)?;
                self.descend_into_hole(motion)?;
                let push = motion.opposite();
                let w = self.push_until(motion, push)?;
                let what = if axis.is_linear() { "pushed" } else { "rotated" };
                self.entry(
                    motion,
                    w,
                    format!(
                        "{geometry} peg {depth_mm:.1} mm below the approach pose in the hole, {what} {push} (Fig. 6)"
                    ),
                )
            }
        }
    }
}

/// Teaches the twelve-pattern PKB on `cell` (see the module docs).
///
/// # Errors
/// [`TeachError`] naming the pattern and the phase that failed.
pub fn teach_pkb<C: Workcell>(cell: &mut C, cfg: &NncConfig, seed: u64, source: &str) -> Result<Pkb, TeachError> {
    let mut teacher = Teacher { cell, cfg, scaling: Scaling::new(cfg.sensor()), seed };
    let mut entries = Vec::with_capacity(12);
    for motion in PrimitiveMotion::ALL {
        entries.push(teacher.teach(motion)?);
    }
    Ok(Pkb {
        format: PKB_FORMAT.to_string(),
        schema_version: PKB_SCHEMA_VERSION,
        force_range_n: cfg.sensor().force_range_n(),
        torque_range_nm: cfg.sensor().torque_range_nm(),
        source: format!(
            "{source}; taught with target {:.2} of the range, seed {seed} (blindfold pkb teach)",
            cfg.teach().target_fraction
        ),
        entries,
    })
}

/// The PKB of Fig. 6 and 7 as the paper draws it: each pattern a *single* component, what a
/// teacher reads pressing the peg against a rigid flat object with its face square to the push
/// and the contact at the tool centre point, at `teach.target_fraction` of the range with the
/// relieving sign (the motion moves along the component); `Z-` is the free-space pattern (all
/// 0.5). No cell is needed: it is the idealisation of the paper's teaching, offered to study what
/// the paper's PKB does in the chamfer (its answer to a chamfer contact, fz with a smaller lateral
/// force, is the `Z+` of pressing onto a face, as in the paper's learning-off insertions, Table 1
/// rows 15-16).
pub fn single_component_pkb(cfg: &NncConfig) -> Pkb {
    let scaling = Scaling::new(cfg.sensor());
    let target = cfg.teach().target_fraction;
    let entries = PrimitiveMotion::ALL
        .iter()
        .map(|&motion| {
            let mut pattern = [0.5; 6];
            if motion != PrimitiveMotion::ZMinus {
                pattern[motion.axis().index()] = 0.5 + 0.5 * target * motion.sign().factor();
            }
            PkbEntry {
                motion,
                pattern,
                wrench: scaling.wrench(&pattern),
                taught_by: if motion == PrimitiveMotion::ZMinus {
                    "free space: no load".to_string()
                } else {
                    format!(
                        "single component {} at {target:.2} of its range (Fig. 6, rigid flat object)",
                        ["fx", "fy", "fz", "mx", "my", "mz"][motion.axis().index()]
                    )
                },
            }
        })
        .collect();
    Pkb {
        format: PKB_FORMAT.to_string(),
        schema_version: PKB_SCHEMA_VERSION,
        force_range_n: cfg.sensor().force_range_n(),
        torque_range_nm: cfg.sensor().torque_range_nm(),
        source: format!(
            "single-component PKB of Fig. 6/7, target {target:.2} of the range (blindfold pkb teach --single-component)"
        ),
        entries,
    }
}
