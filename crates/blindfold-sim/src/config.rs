//! The simulator's configuration: every physical parameter, in SI units, with its default and the
//! reason for it.
//!
//! [`SimConfig`] is a plain serde struct (`deny_unknown_fields`, so a typo in a file is an error,
//! not a silently ignored line); [`SimCell::new`](crate::SimCell::new) validates it with
//! [`SimConfig::check`] and accepts nothing else.
//!
//! # Why these defaults
//! - Parts (paper section 7): 25 mm pegs, 0.1 mm clearance on the diameter/side.
//! - Chamfer: 45 degrees, 4 mm wide. The paper's largest start offset is (-2.5, -2.5) mm, i.e.
//!   3.54 mm radially; a chamfer wider than that catches the peg's rim on the chamfer instead of
//!   the flat top face, so the first contact already carries the lateral force a force-guided
//!   controller needs to find the hole (Whitney 1982: the chamfer turns axial force into lateral).
//! - Peg length 32 mm and start height 1 mm above the top face: with the controller's default
//!   0.5 mm linear step, 50 net Z- steps (the paper's end condition) move the tip 25 mm, i.e.
//!   1 mm of approach plus 24 mm = 3/4 of the peg inside the hole (see
//!   [`SimConfig::steps_to_target`]).
//! - Holder: the peg is held compliantly by gripper, sensor and arm. 20 kN/m laterally, 40 kN/m
//!   axially and 40 N m/rad in tilt, with the compliance centre at the grasp (the top of the peg),
//!   are the stiffnesses of a pneumatic parallel gripper with rubber-padded fingers on a stiff
//!   industrial arm (the arm and an ATI Gamma are 10-100 times stiffer, so the fingers dominate).
//!   One 0.5 mm step pushed into a face then loads the sensor with 10-20 N: well inside the
//!   +/-15 lbf range, as in the paper's force traces.
//! - Contact: 1e7 N/m per sample point, so a 20 N contact penetrates 2 micrometres, 25 times less
//!   than the 50 micrometre radial gap; friction 0.3, lubricated machined aluminium.
//! - Sensor: the paper's +/-15 lbf (66.72 N) force range on every axis and a torque range of
//!   50 lbf in (5.65 N m), the torque range of the 15 lbf ATI Gamma (US-15-50); tared at the start
//!   of every trial, as a user tares a real sensor before an insertion.

use serde::{Deserialize, Serialize};

/// Pounds-force to newtons.
pub const LBF_N: f64 = blindfold_core::sensor::LBF_N;

/// The whole simulator configuration. See the [module docs](self) for why the defaults are what
/// they are.
///
/// ```
/// use blindfold_sim::{SensorConfig, SimConfig};
/// // A noise-free sensor, everything else at the defaults.
/// let config = SimConfig { sensor: SensorConfig { noise_std_n: 0.0, noise_std_nm: 0.0, ..Default::default() }, ..Default::default() };
/// assert!(config.check().is_ok());
/// assert_eq!(config.steps_to_target(0.5e-3), 50);
/// ```
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// Peg and hole dimensions.
    pub parts: PartsConfig,
    /// How the robot holds the peg (compliance).
    pub holder: HolderConfig,
    /// Contact model.
    pub contact: ContactConfig,
    /// Sampling of the peg's surface and the hole's edges.
    pub sampling: SamplingConfig,
    /// The robot: start pose, positioning error.
    pub robot: RobotConfig,
    /// The wrist force/torque sensor.
    pub sensor: SensorConfig,
    /// The quasi-static equilibrium solver.
    pub solver: SolverConfig,
}

/// Peg and hole dimensions (paper section 7), m and rad.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PartsConfig {
    /// Peg diameter (circular) or side (square, radiused-square). Default 25 mm (paper).
    pub peg_size_m: f64,
    /// Radius of the one rounded corner of the radiused-square peg. Default 12.5 mm (paper).
    pub corner_radius_m: f64,
    /// Clearance on the diameter/side: the hole is the peg cross-section grown by half of it.
    /// Default 0.1 mm (paper).
    pub clearance_m: f64,
    /// Peg length from tip (bottom face) to top. Default 32 mm: see [`SimConfig::steps_to_target`].
    pub peg_length_m: f64,
    /// Chamfer angle measured from the hole axis (Whitney's alpha). Default 45 degrees.
    pub chamfer_angle_rad: f64,
    /// Chamfer width measured across the top face (radial). Default 4 mm: wider than the
    /// paper's largest radial start offset, 3.54 mm.
    pub chamfer_width_m: f64,
    /// Radius of the hole's two convex edges (top face/chamfer, chamfer/wall), as left by
    /// deburring. Default 0.1 mm. Besides being real, the rounding keeps the contact normal
    /// continuous as the peg's rim slides over an edge, which the equilibrium solver needs.
    pub edge_radius_m: f64,
    /// Block thickness; the hole goes through it. Default 50 mm, deeper than any insertion.
    /// Laterally the block is unbounded: its edges are tens of millimetres from any contact.
    pub block_thickness_m: f64,
    /// Density of the peg, kg/m^3. Default 2700 (aluminium, paper section 7).
    pub peg_density_kg_m3: f64,
    /// Fraction of the peg length inside the hole that ends an insertion. Default 3/4 (paper).
    pub target_depth_fraction: f64,
}

/// The compliant grasp: a 6x6 diagonal stiffness between the commanded and the actual peg pose,
/// acting at the compliance centre.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HolderConfig {
    /// Translational stiffness along x, y, z, N/m. Default `[2e4, 2e4, 4e4]`.
    pub stiffness_n_per_m: [f64; 3],
    /// Rotational stiffness about x, y, z, N m/rad. Default `[40, 40, 40]`.
    pub stiffness_nm_per_rad: [f64; 3],
    /// Height of the compliance centre above the peg tip, along the peg axis, m. Default 32 mm:
    /// the grasp at the top of the peg. (Whitney's remote centre compliance would put it near the
    /// tip; a plain gripper does not.)
    pub compliance_centre_m: f64,
}

/// Penalty contact with Coulomb friction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactConfig {
    /// Normal penalty stiffness per sample point, N/m. Default 1e7.
    pub stiffness_n_per_m: f64,
    /// Tangential (stick) stiffness as a fraction of the normal one. Default 1.
    pub tangential_ratio: f64,
    /// Coulomb friction coefficient. Default 0.3.
    pub friction: f64,
}

/// How densely the peg's surface and the hole's edges are sampled.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SamplingConfig {
    /// Points on the bottom rim of the peg. Default 96 (0.8 mm apart on the 25 mm circle).
    /// Between two samples a curved rim can sink `r (1 - cos(pi / n))` into a wall before a
    /// sample touches: 6.7 micrometres here, an eighth of the 50 micrometre radial gap; each
    /// doubling of `n` divides it by four (straight edges have no such error).
    pub rim_points: usize,
    /// Rings of points on the peg's side wall above the rim. Default 8 (4 mm apart).
    pub wall_rings: usize,
    /// Points per side-wall ring. Default 48.
    pub wall_points_per_ring: usize,
    /// Grid spacing of points on the bottom face inside the rim, m. Default 4 mm.
    pub face_spacing_m: f64,
    /// Points on each of the hole's two convex edges (chamfer top, chamfer bottom), tested against
    /// the peg so an edge pressing on the peg's side is found exactly. Default 96.
    pub edge_points: usize,
}

/// The robot: where a trial starts and how precisely it moves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotConfig {
    /// Height of the peg tip above the top face at the start of a trial, m. Default 1 mm.
    pub start_height_m: f64,
    /// Standard deviation of the positioning error, per axis, m (see `noise_model` for what it
    /// applies to). Default 0 (off): a KUKA-class arm repeats to about 0.02-0.05 mm, small next
    /// to a 0.5 mm step; turn it on to test robustness.
    pub position_noise_std_m: f64,
    /// Standard deviation of the rotation error, per axis, rad. Default 0 (off).
    pub rotation_noise_std_rad: f64,
    /// What the positioning errors apply to. Default `per-increment`.
    pub noise_model: NoiseModel,
    /// Largest single increment accepted: translation, m. Default 5 mm.
    pub max_increment_m: f64,
    /// Largest single increment accepted: rotation, rad. Default 5 degrees.
    pub max_increment_rad: f64,
}

/// How the robot's positioning errors combine over a trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NoiseModel {
    /// Every executed increment carries its own independent error, so the errors add up: the
    /// peg's pose is a random walk around the commanded one (0.03 mm per step is 0.23 mm per axis
    /// after 60 motions). A robot driven by relative corrections without absolute feedback, or a
    /// pessimistic bound.
    #[default]
    PerIncrement,
    /// Every reached pose carries an independent error around the commanded pose (what a
    /// robot's repeatability, ISO 9283, specifies): the error does not accumulate, the executed
    /// increment is the commanded one plus the difference of two successive pose errors.
    PerPose,
}

/// The wrist force/torque sensor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorConfig {
    /// Distance of the sensor origin above the peg tip along the peg axis, m. Default 0.1 m
    /// (32 mm peg + a 68 mm gripper).
    pub height_m: f64,
    /// Measuring range of each force component, N. Default 15 lbf = 66.72 N (paper section 5.1).
    pub force_range_n: f64,
    /// Measuring range of each torque component, N m. Default 50 lbf in = 5.65 N m (ATI Gamma
    /// US-15-50, the 15 lbf Gamma).
    pub torque_range_nm: f64,
    /// Standard deviation of the Gaussian noise on each force component, N. Default 0.03 N
    /// (a Gamma's resolution is 1/80 N; the rest is electrical and vibration noise).
    pub noise_std_n: f64,
    /// Standard deviation of the Gaussian noise on each torque component, N m. Default 0.001.
    pub noise_std_nm: f64,
    /// Standard deviation of a per-trial zero offset of each force component, N. Default 0.
    /// A tare removes it; without a tare it stays in every reading.
    pub bias_std_n: f64,
    /// Standard deviation of a per-trial zero offset of each torque component, N m. Default 0.
    pub bias_std_nm: f64,
    /// Mass of the gripper hanging below the sensor, kg (its centre of mass midway between the
    /// sensor and the grasp). Default 0.3 kg. Its weight and the peg's are in every raw reading.
    pub gripper_mass_kg: f64,
    /// Tare at the start of every trial: subtract the free-space reading (weights and zero
    /// offset), as a user does before an insertion. Default true. Saturation is checked on the
    /// raw, untared signal, as in a real sensor.
    pub tare: bool,
}

impl SensorConfig {
    /// The sensor's specification (its ranges), as the rest of the system checks it against.
    pub fn spec(&self) -> blindfold_core::SensorSpec {
        blindfold_core::SensorSpec { force_range_n: self.force_range_n, torque_range_nm: self.torque_range_nm }
    }
}

/// The quasi-static equilibrium solver.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverConfig {
    /// Largest translation of one continuation sub-step when in contact, m. Default 0.25 mm:
    /// friction is path-dependent, so a 0.5 mm step is followed in 2 sub-steps (free-space
    /// motions in 1). Smaller is closer to the continuous path and proportionally slower.
    pub max_substep_m: f64,
    /// Largest rotation of one continuation sub-step when in contact, rad. Default 0.25 degree.
    pub max_substep_rad: f64,
    /// Newton iterations per sub-step before it is halved. Default 40.
    pub max_iterations: usize,
    /// Force residual at which a sub-step has converged, N (moments: this times 10 mm).
    /// Default 1e-4 N, 300 times below the sensor noise.
    pub tolerance_n: f64,
}

impl Default for PartsConfig {
    fn default() -> Self {
        PartsConfig {
            peg_size_m: 0.025,
            corner_radius_m: 0.0125,
            clearance_m: 1e-4,
            peg_length_m: 0.032,
            chamfer_angle_rad: 45f64.to_radians(),
            chamfer_width_m: 0.004,
            edge_radius_m: 1e-4,
            block_thickness_m: 0.05,
            peg_density_kg_m3: 2700.0,
            target_depth_fraction: 0.75,
        }
    }
}

impl Default for HolderConfig {
    fn default() -> Self {
        HolderConfig { stiffness_n_per_m: [2e4, 2e4, 4e4], stiffness_nm_per_rad: [40.0; 3], compliance_centre_m: 0.032 }
    }
}

impl Default for ContactConfig {
    fn default() -> Self {
        ContactConfig { stiffness_n_per_m: 1e7, tangential_ratio: 1.0, friction: 0.3 }
    }
}

impl Default for SamplingConfig {
    fn default() -> Self {
        SamplingConfig {
            rim_points: 96,
            wall_rings: 8,
            wall_points_per_ring: 48,
            face_spacing_m: 0.004,
            edge_points: 96,
        }
    }
}

impl SamplingConfig {
    /// This sampling made `factor` times denser along every direction (rim, rings, points per
    /// ring, edges; the face spacing divided by it), for studies of cost and accuracy against
    /// sampling density. Counts are rounded down and kept at their validated minima.
    pub fn scaled(&self, factor: f64) -> SamplingConfig {
        let n = |v: usize, min: usize| ((v as f64 * factor) as usize).max(min);
        SamplingConfig {
            rim_points: n(self.rim_points, 8),
            wall_rings: n(self.wall_rings, 1),
            wall_points_per_ring: n(self.wall_points_per_ring, 8),
            face_spacing_m: self.face_spacing_m / factor,
            edge_points: n(self.edge_points, 8),
        }
    }
}

impl Default for RobotConfig {
    fn default() -> Self {
        RobotConfig {
            start_height_m: 0.001,
            position_noise_std_m: 0.0,
            rotation_noise_std_rad: 0.0,
            noise_model: NoiseModel::PerIncrement,
            max_increment_m: 0.005,
            max_increment_rad: 5f64.to_radians(),
        }
    }
}

impl Default for SensorConfig {
    fn default() -> Self {
        SensorConfig {
            height_m: 0.1,
            force_range_n: 15.0 * LBF_N,
            torque_range_nm: 50.0 * LBF_N * 0.0254,
            noise_std_n: 0.03,
            noise_std_nm: 0.001,
            bias_std_n: 0.0,
            bias_std_nm: 0.0,
            gripper_mass_kg: 0.3,
            tare: true,
        }
    }
}

impl Default for SolverConfig {
    fn default() -> Self {
        SolverConfig {
            max_substep_m: 2.5e-4,
            max_substep_rad: 0.25f64.to_radians(),
            max_iterations: 40,
            tolerance_n: 1e-4,
        }
    }
}

/// A rejected configuration value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid simulator configuration: {field} = {value}: {reason}")]
pub struct InvalidConfig {
    /// Which field (dotted path).
    pub field: &'static str,
    /// Its value.
    pub value: f64,
    /// What it must be.
    pub reason: &'static str,
}

fn positive(field: &'static str, value: f64) -> Result<(), InvalidConfig> {
    if value.is_finite() && value > 0.0 { Ok(()) } else { Err(InvalidConfig { field, value, reason: "must be > 0" }) }
}

fn non_negative(field: &'static str, value: f64) -> Result<(), InvalidConfig> {
    if value.is_finite() && value >= 0.0 { Ok(()) } else { Err(InvalidConfig { field, value, reason: "must be >= 0" }) }
}

/// Largest number of sample points of one set (rim, wall, each edge): 100,000 (defaults: 96, 384, 96).
pub const MAX_POINTS_PER_SET: usize = 100_000;
/// Largest number of wall rings (default 8).
pub const MAX_WALL_RINGS: usize = 10_000;
/// Largest peg side over face spacing (default 25 mm / 4 mm, about 6): at most 500^2 grid points.
pub const MAX_FACE_POINTS_PER_SIDE: f64 = 500.0;
/// Largest number of solver iterations per sub-step.
pub const MAX_SOLVER_ITERATIONS: usize = 100_000;
/// Largest number of sub-steps of one motion (largest increment over the sub-step; default 5 mm / 0.25 mm).
pub const MAX_SUBSTEPS: f64 = 10_000.0;

fn at_most(field: &'static str, value: f64, max: f64, reason: &'static str) -> Result<(), InvalidConfig> {
    if value <= max { Ok(()) } else { Err(InvalidConfig { field, value, reason }) }
}

fn at_least(field: &'static str, value: usize, min: usize) -> Result<(), InvalidConfig> {
    if value >= min {
        Ok(())
    } else {
        Err(InvalidConfig { field, value: value as f64, reason: "too few sample points (rim/edges >= 8, rings >= 1)" })
    }
}

impl SimConfig {
    /// Checks every value; the first rejected one is returned.
    pub fn check(&self) -> Result<(), InvalidConfig> {
        let p = &self.parts;
        positive("parts.peg_size_m", p.peg_size_m)?;
        non_negative("parts.corner_radius_m", p.corner_radius_m)?;
        if p.corner_radius_m > 0.5 * p.peg_size_m {
            return Err(InvalidConfig {
                field: "parts.corner_radius_m",
                value: p.corner_radius_m,
                reason: "must be at most half the peg side",
            });
        }
        positive("parts.clearance_m", p.clearance_m)?;
        positive("parts.peg_length_m", p.peg_length_m)?;
        positive("parts.chamfer_angle_rad", p.chamfer_angle_rad)?;
        if p.chamfer_angle_rad >= 80f64.to_radians() {
            return Err(InvalidConfig {
                field: "parts.chamfer_angle_rad",
                value: p.chamfer_angle_rad,
                reason: "must be below 80 degrees from the hole axis",
            });
        }
        non_negative("parts.chamfer_width_m", p.chamfer_width_m)?;
        positive("parts.edge_radius_m", p.edge_radius_m)?;
        if p.edge_radius_m > 1e-3 || (p.chamfer_width_m > 0.0 && p.edge_radius_m > p.chamfer_width_m) {
            return Err(InvalidConfig {
                field: "parts.edge_radius_m",
                value: p.edge_radius_m,
                reason: "must be at most 1 mm and at most the chamfer width",
            });
        }
        positive("parts.block_thickness_m", p.block_thickness_m)?;
        if p.chamfer_width_m / p.chamfer_angle_rad.tan() >= p.block_thickness_m {
            return Err(InvalidConfig {
                field: "parts.chamfer_width_m",
                value: p.chamfer_width_m,
                reason: "the chamfer must be shallower than the block",
            });
        }
        positive("parts.peg_density_kg_m3", p.peg_density_kg_m3)?;
        positive("parts.target_depth_fraction", p.target_depth_fraction)?;
        if p.target_depth_fraction > 1.0 {
            return Err(InvalidConfig {
                field: "parts.target_depth_fraction",
                value: p.target_depth_fraction,
                reason: "must be at most 1",
            });
        }
        let h = &self.holder;
        for (field, v) in [
            ("holder.stiffness_n_per_m[x]", h.stiffness_n_per_m[0]),
            ("holder.stiffness_n_per_m[y]", h.stiffness_n_per_m[1]),
            ("holder.stiffness_n_per_m[z]", h.stiffness_n_per_m[2]),
            ("holder.stiffness_nm_per_rad[x]", h.stiffness_nm_per_rad[0]),
            ("holder.stiffness_nm_per_rad[y]", h.stiffness_nm_per_rad[1]),
            ("holder.stiffness_nm_per_rad[z]", h.stiffness_nm_per_rad[2]),
        ] {
            positive(field, v)?;
        }
        non_negative("holder.compliance_centre_m", h.compliance_centre_m)?;
        let c = &self.contact;
        positive("contact.stiffness_n_per_m", c.stiffness_n_per_m)?;
        positive("contact.tangential_ratio", c.tangential_ratio)?;
        non_negative("contact.friction", c.friction)?;
        let s = &self.sampling;
        at_least("sampling.rim_points", s.rim_points, 8)?;
        at_least("sampling.wall_rings", s.wall_rings, 1)?;
        at_least("sampling.wall_points_per_ring", s.wall_points_per_ring, 8)?;
        at_least("sampling.edge_points", s.edge_points, 8)?;
        positive("sampling.face_spacing_m", s.face_spacing_m)?;
        // Upper bounds: every count below sizes an allocation or a loop per motion, so a configuration that
        // passes `check` must not be able to ask for gigabytes (a face spacing of 1e-300 m did) or for a solve
        // that never ends. Each bound is a hundred times or more the default.
        at_most("sampling.rim_points", s.rim_points as f64, MAX_POINTS_PER_SET as f64, "must be at most 100000")?;
        at_most(
            "sampling.wall_points_per_ring",
            s.wall_points_per_ring as f64,
            MAX_POINTS_PER_SET as f64,
            "must be at most 100000",
        )?;
        at_most("sampling.edge_points", s.edge_points as f64, MAX_POINTS_PER_SET as f64, "must be at most 100000")?;
        at_most("sampling.wall_rings", s.wall_rings as f64, MAX_WALL_RINGS as f64, "must be at most 10000")?;
        if s.wall_rings.saturating_mul(s.wall_points_per_ring) > MAX_POINTS_PER_SET {
            return Err(InvalidConfig {
                field: "sampling.wall_points_per_ring",
                value: s.wall_points_per_ring as f64,
                reason: "wall_rings x wall_points_per_ring must be at most 100000 points",
            });
        }
        // The face grid spans the peg's bounding square: (peg side / spacing)^2 candidate points.
        if p.peg_size_m / s.face_spacing_m > MAX_FACE_POINTS_PER_SIDE {
            return Err(InvalidConfig {
                field: "sampling.face_spacing_m",
                value: s.face_spacing_m,
                reason: "must be at least the peg side / 500 (the face grid would be too large)",
            });
        }
        let r = &self.robot;
        non_negative("robot.start_height_m", r.start_height_m)?;
        non_negative("robot.position_noise_std_m", r.position_noise_std_m)?;
        non_negative("robot.rotation_noise_std_rad", r.rotation_noise_std_rad)?;
        positive("robot.max_increment_m", r.max_increment_m)?;
        positive("robot.max_increment_rad", r.max_increment_rad)?;
        let n = &self.sensor;
        non_negative("sensor.height_m", n.height_m)?;
        positive("sensor.force_range_n", n.force_range_n)?;
        positive("sensor.torque_range_nm", n.torque_range_nm)?;
        non_negative("sensor.noise_std_n", n.noise_std_n)?;
        non_negative("sensor.noise_std_nm", n.noise_std_nm)?;
        non_negative("sensor.bias_std_n", n.bias_std_n)?;
        non_negative("sensor.bias_std_nm", n.bias_std_nm)?;
        non_negative("sensor.gripper_mass_kg", n.gripper_mass_kg)?;
        let v = &self.solver;
        positive("solver.max_substep_m", v.max_substep_m)?;
        positive("solver.max_substep_rad", v.max_substep_rad)?;
        at_least("solver.max_iterations", v.max_iterations, 1)?;
        at_most(
            "solver.max_iterations",
            v.max_iterations as f64,
            MAX_SOLVER_ITERATIONS as f64,
            "must be at most 100000",
        )?;
        // A motion is solved in sub-steps of at most max_substep: the largest increment over it is the most
        // sub-steps one motion can take.
        if r.max_increment_m / v.max_substep_m > MAX_SUBSTEPS || r.max_increment_rad / v.max_substep_rad > MAX_SUBSTEPS
        {
            return Err(InvalidConfig {
                field: "solver.max_substep_m",
                value: v.max_substep_m,
                reason: "the largest increment over a sub-step (translation or rotation) must be at most 10000 sub-steps",
            });
        }
        positive("solver.tolerance_n", v.tolerance_n)?;
        Ok(())
    }

    /// Target insertion depth of the tip below the top face, m: `target_depth_fraction` of the
    /// peg length (paper: 3/4).
    pub fn target_depth_m(&self) -> f64 {
        self.parts.target_depth_fraction * self.parts.peg_length_m
    }

    /// Net Z- steps of `linear_step_m` from the start pose that bring the tip (free of any
    /// compliance) to the target depth: `(start height + target depth) / step`, rounded. With the
    /// defaults and a 0.5 mm step this is the paper's 50 (1 mm + 24 mm = 25 mm).
    ///
    /// The commanded pose is what these steps reach. The actual tip lags it by the holder's axial
    /// deflection, `F_z / k_z` (0.1 mm under 4 N of friction), so a peg that slides down a wall
    /// is just short of [`ContactState::Inserted`](blindfold_core::ContactState) after exactly
    /// this many steps, as a real one would be.
    pub fn steps_to_target(&self, linear_step_m: f64) -> usize {
        ((self.robot.start_height_m + self.target_depth_m()) / linear_step_m).round() as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_give_the_papers_fifty_steps() {
        let c = SimConfig::default();
        c.check().unwrap();
        assert_eq!(c.steps_to_target(0.5e-3), 50);
        assert!((c.sensor.force_range_n - 66.723).abs() < 1e-3);
        // The chamfer catches the largest offset of Table 1, (-2.5, -2.5) mm.
        assert!(c.parts.chamfer_width_m > 2.5e-3 * 2f64.sqrt());
    }

    /// Regression (fuzzing): a tiny face spacing passed `check` and then asked for gigabytes of sample points.
    #[test]
    fn every_size_is_bounded_by_check() {
        let with = |f: &dyn Fn(&mut SimConfig)| {
            let mut c = SimConfig::default();
            f(&mut c);
            c.check().map_err(|e| e.field)
        };
        assert_eq!(with(&|c| c.sampling.face_spacing_m = 1e-300), Err("sampling.face_spacing_m"));
        assert_eq!(with(&|c| c.sampling.face_spacing_m = 25e-3 / 499.0), Ok(()));
        assert_eq!(with(&|c| c.sampling.rim_points = usize::MAX), Err("sampling.rim_points"));
        assert_eq!(with(&|c| c.sampling.edge_points = 100_001), Err("sampling.edge_points"));
        assert_eq!(with(&|c| c.sampling.wall_rings = 10_001), Err("sampling.wall_rings"));
        assert_eq!(
            with(&|c| {
                c.sampling.wall_rings = 1_000;
                c.sampling.wall_points_per_ring = 1_000;
            }),
            Err("sampling.wall_points_per_ring")
        );
        assert_eq!(with(&|c| c.solver.max_iterations = usize::MAX), Err("solver.max_iterations"));
        assert_eq!(with(&|c| c.solver.max_substep_m = 1e-300), Err("solver.max_substep_m"));
        assert_eq!(with(&|c| c.solver.max_substep_rad = 1e-300), Err("solver.max_substep_m"));
        // The densest sampling the bench studies (4x) stays valid.
        let mut dense = SimConfig::default();
        dense.sampling = dense.sampling.scaled(4.0);
        assert_eq!(dense.check(), Ok(()));
    }

    #[test]
    fn serde_round_trip_and_unknown_fields() {
        let c = SimConfig::default();
        let s = serde_json::to_string(&c).unwrap();
        let back: SimConfig = serde_json::from_str(&s).unwrap();
        assert_eq!(back, c);
        let partial: SimConfig = serde_json::from_str(r#"{"contact": {"friction": 0.1}}"#).unwrap();
        assert_eq!(partial.contact.friction, 0.1);
        assert_eq!(partial.parts, PartsConfig::default());
        assert!(serde_json::from_str::<SimConfig>(r#"{"contact": {"fricton": 0.1}}"#).is_err());
        assert!(serde_json::from_str::<SimConfig>(r#"{"extra": 1}"#).is_err());
    }

    #[test]
    fn toml_round_trip_as_the_cli_reads_it() {
        let c = SimConfig::default();
        let text = toml::to_string(&c).unwrap();
        assert_eq!(toml::from_str::<SimConfig>(&text).unwrap(), c);
        let partial: SimConfig = toml::from_str("[holder]\nstiffness_n_per_m = [1e4, 1e4, 2e4]\n").unwrap();
        assert_eq!(partial.holder.stiffness_n_per_m, [1e4, 1e4, 2e4]);
        assert!(toml::from_str::<SimConfig>("[sensor]\nrange = 3\n").is_err());
    }

    fn rejected(f: impl FnOnce(&mut SimConfig)) -> &'static str {
        let mut c = SimConfig::default();
        f(&mut c);
        c.check().unwrap_err().field
    }

    #[test]
    fn rejects_non_positive_peg_size() {
        assert_eq!(rejected(|c| c.parts.peg_size_m = 0.0), "parts.peg_size_m");
    }

    #[test]
    fn rejects_corner_radius_above_half_side() {
        assert_eq!(rejected(|c| c.parts.corner_radius_m = 0.02), "parts.corner_radius_m");
    }

    #[test]
    fn rejects_zero_clearance() {
        assert_eq!(rejected(|c| c.parts.clearance_m = 0.0), "parts.clearance_m");
    }

    #[test]
    fn rejects_nan_peg_length() {
        assert_eq!(rejected(|c| c.parts.peg_length_m = f64::NAN), "parts.peg_length_m");
    }

    #[test]
    fn rejects_flat_chamfer() {
        assert_eq!(rejected(|c| c.parts.chamfer_angle_rad = 1.5), "parts.chamfer_angle_rad");
    }

    #[test]
    fn rejects_chamfer_deeper_than_block() {
        assert_eq!(rejected(|c| c.parts.chamfer_width_m = 0.06), "parts.chamfer_width_m");
    }

    #[test]
    fn rejects_zero_edge_radius() {
        assert_eq!(rejected(|c| c.parts.edge_radius_m = 0.0), "parts.edge_radius_m");
    }

    #[test]
    fn rejects_target_fraction_above_one() {
        assert_eq!(rejected(|c| c.parts.target_depth_fraction = 1.5), "parts.target_depth_fraction");
    }

    #[test]
    fn rejects_zero_holder_stiffness() {
        assert_eq!(rejected(|c| c.holder.stiffness_nm_per_rad[2] = 0.0), "holder.stiffness_nm_per_rad[z]");
    }

    #[test]
    fn rejects_negative_friction() {
        assert_eq!(rejected(|c| c.contact.friction = -0.1), "contact.friction");
    }

    #[test]
    fn rejects_too_few_rim_points() {
        assert_eq!(rejected(|c| c.sampling.rim_points = 3), "sampling.rim_points");
    }

    #[test]
    fn rejects_negative_noise() {
        assert_eq!(rejected(|c| c.sensor.noise_std_n = -1.0), "sensor.noise_std_n");
    }

    #[test]
    fn rejects_zero_sensor_range() {
        assert_eq!(rejected(|c| c.sensor.torque_range_nm = 0.0), "sensor.torque_range_nm");
    }

    #[test]
    fn rejects_zero_substep() {
        assert_eq!(rejected(|c| c.solver.max_substep_m = 0.0), "solver.max_substep_m");
    }
}
