//! [`SimCell`]: the simulated workcell (robot, compliant grasp, peg, chamfered hole, wrist sensor).

use crate::config::{InvalidConfig, NoiseModel, SimConfig};
use crate::contact::{BodyPose, Class, ContactModel, Memory, Sample};
use crate::equilibrium::{
    Answers, Holder, LastSubstep, Settings, Workspace, solve, solve_with_caps_fixed_point, twist_between,
};
use crate::hole::Hole;
use crate::peg::{Peg, cross_section};
use blindfold_core::{
    CellError, ContactState, ForceSensor, Geometry, GroundTruth, PoseIncrement, Robot, TrialSetup, Workcell, Wrench,
};
use nalgebra::{UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

/// A length in metres as millimetres for a message: the simulator's API is in SI units, but people give
/// and read lengths in mm (the CLI, the records). Rounded to 1 um, trailing zeros dropped (`16.5`, not
/// `16.500000000000004`).
fn mm(m: f64) -> String {
    let s = format!("{:.3}", m * 1e3);
    let s = if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.') } else { &s };
    if s == "-0" { "0".to_string() } else { s.to_string() }
}

/// Standard gravity, m/s^2.
const GRAVITY_M_S2: f64 = 9.806_65;
/// Deepest halving of a sub-step that does not converge (1/2^6 of the sub-step).
const MAX_BISECTIONS: u32 = 6;

/// Errors of the simulator's own API (the cell traits report [`CellError`]).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The configuration was rejected.
    #[error(transparent)]
    Config(#[from] InvalidConfig),
    /// A cell operation failed.
    #[error(transparent)]
    Cell(#[from] CellError),
    /// A probe pose was not finite.
    #[error("invalid probe pose: {0}")]
    InvalidPose(String),
}

/// A pose of the peg tip: position (m) and rotation vector (rad).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    /// Position x, m.
    pub x_m: f64,
    /// Position y, m.
    pub y_m: f64,
    /// Position z, m.
    pub z_m: f64,
    /// Rotation vector x, rad.
    pub rx_rad: f64,
    /// Rotation vector y, rad.
    pub ry_rad: f64,
    /// Rotation vector z, rad.
    pub rz_rad: f64,
}

impl Pose {
    /// From `[x, y, z, rx, ry, rz]` (m, rad).
    pub fn from_components(c: [f64; 6]) -> Self {
        Pose { x_m: c[0], y_m: c[1], z_m: c[2], rx_rad: c[3], ry_rad: c[4], rz_rad: c[5] }
    }

    /// `[x, y, z, rx, ry, rz]` (m, rad).
    pub fn components(&self) -> [f64; 6] {
        [self.x_m, self.y_m, self.z_m, self.rx_rad, self.ry_rad, self.rz_rad]
    }

    fn to_body(self) -> BodyPose {
        BodyPose {
            t: Vector3::new(self.x_m, self.y_m, self.z_m),
            q: UnitQuaternion::from_scaled_axis(Vector3::new(self.rx_rad, self.ry_rad, self.rz_rad)),
        }
    }

    fn from_body(b: &BodyPose) -> Self {
        let r = b.q.scaled_axis();
        Pose { x_m: b.t.x, y_m: b.t.y, z_m: b.t.z, rx_rad: r.x, ry_rad: r.y, rz_rad: r.z }
    }
}

/// What the contacts look like now (evaluation and tests; the controller never sees it).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct ContactSummary {
    /// Active contact samples.
    pub points: usize,
    /// Of those, sliding (on the friction cone).
    pub sliding: usize,
    /// Samples on the top face.
    pub top_face: usize,
    /// Samples on the chamfer (or its top edge).
    pub chamfer: usize,
    /// Samples on the hole wall (or the chamfer's bottom edge).
    pub wall: usize,
    /// Wall samples that slide.
    pub wall_sliding: usize,
    /// Wall contacts on opposite sides (horizontal normals more than 120 degrees apart).
    pub two_point: bool,
    /// Total contact force on the peg, N (hole frame).
    pub force_n: [f64; 3],
    /// Total contact moment on the peg about its tip, N m (hole frame).
    pub moment_tip_nm: [f64; 3],
    /// Normal force on the top face, chamfer and wall, N.
    pub normal_by_face_n: [f64; 3],
}

/// Solver counters since the cell was created (diagnostics).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct SolverStats {
    /// Sub-steps solved.
    pub substeps: u64,
    /// Newton iterations.
    pub iterations: u64,
    /// Contact evaluations (each Newton iterate and each line-search trial is one): the solver's
    /// cost in a unit that, unlike time, does not vary from run to run.
    pub evaluations: u64,
    /// Sub-steps that were halved because Newton did not converge.
    pub bisections: u64,
    /// Sub-steps that reached the last resort at the deepest halving, the fixed point on the
    /// friction caps.
    pub fixed_point: u64,
    /// Sub-steps accepted unconverged even so (the best iterate is kept).
    pub unconverged: u64,
    /// The largest force residual of those, N.
    pub worst_residual_n: f64,
}

/// The result of [`SimCell::probe`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ProbeResult {
    /// The sensor wrench (world axes, about the sensor origin), tared, noise-free unless the
    /// configuration has noise. Never clipped: see `saturated`.
    pub wrench: Wrench,
    /// The contact state.
    pub state: ContactState,
    /// Depth of the tip below the top face, m.
    pub depth_m: f64,
    /// The first component at or beyond the sensor's range, if any (a real sensor would report
    /// an error).
    pub saturated: Option<&'static str>,
}

/// The simulated cell: implements [`Robot`], [`ForceSensor`] and [`Workcell`].
///
/// Frames: the robot's world frame is the one it believes (origin at the nominal hole centre on
/// the top face); the hole is displaced from it by the trial's offset, which only the simulator
/// knows. Every motion is solved to quasi-static equilibrium before `move_relative` returns.
///
/// ```
/// use blindfold_core::{ForceSensor, Geometry, PrimitiveMotion, Robot, StepSizes, TrialSetup, Workcell};
/// use blindfold_sim::{SimCell, SimConfig};
/// let mut cell = SimCell::new(SimConfig::default()).unwrap();
/// cell.begin_trial(&TrialSetup { geometry: Geometry::Circular, dx_m: -0.8e-3, dy_m: -0.4e-3, drz_rad: 0.0, seed: 1 })
///     .unwrap();
/// let steps = StepSizes::new(0.5e-3, 0.5f64.to_radians()).unwrap();
/// for _ in 0..10 {
///     cell.move_relative(&PrimitiveMotion::ZMinus.increment(&steps)).unwrap();
/// }
/// let w = cell.read_wrench().unwrap();
/// assert!(w.fz_n > 1.0, "the peg presses on the chamfer: {w:?}");
/// assert!(cell.ground_truth().unwrap().depth_m > 0.0);
/// ```
#[derive(Debug)]
pub struct SimCell {
    config: SimConfig,
    models: [Option<ContactModel>; 3],
    geometry: Geometry,
    holder: Holder,
    memory: Memory,
    scratch: Memory,
    /// The solver's buffers.
    workspace: Workspace,
    /// Actual peg pose, hole frame.
    actual: BodyPose,
    /// Pose the holder pulls towards (commanded plus positioning errors), hole frame.
    target: BodyPose,
    /// The last solved sub-step since the peg was placed: the solver's secant predictor.
    last_substep: Option<LastSubstep>,
    /// The sub-steps solved since the peg was placed: one that repeats starts where it ended.
    answers: Answers,
    /// Commanded pose as the robot believes it, world frame.
    commanded: BodyPose,
    /// World -> hole: p_h = rot * p_w + offset.
    rot: UnitQuaternion<f64>,
    offset: Vector3<f64>,
    robot_rng: ChaCha8Rng,
    /// The positioning error of the pose reached last (translation m, rotation rad; world frame),
    /// for `NoiseModel::PerPose`.
    pose_error: (Vector3<f64>, Vector3<f64>),
    sensor_rng: ChaCha8Rng,
    bias: [f64; 6],
    tare: [f64; 6],
    summary: ContactSummary,
    /// The last commanded motion moved the peg less than a tenth of the command.
    stuck: bool,
    peak_force_n: f64,
    stats: SolverStats,
}

/// Where the model of `g` is cached; `None` for a cross-section this simulator does not model.
fn known_slot(g: Geometry) -> Option<usize> {
    match g {
        Geometry::Circular => Some(0),
        Geometry::Square => Some(1),
        Geometry::RadiusedSquare => Some(2),
        _ => None,
    }
}

/// The slot of the current geometry, which `begin_trial` has checked.
fn geometry_slot(g: Geometry) -> usize {
    known_slot(g).unwrap_or(0)
}

impl SimCell {
    /// A cell with a validated `config`, set up for a centred circular trial with seed 0.
    pub fn new(config: SimConfig) -> Result<SimCell, SimError> {
        config.check()?;
        let holder = Holder {
            k_lin: Vector3::from(config.holder.stiffness_n_per_m),
            k_rot: Vector3::from(config.holder.stiffness_nm_per_rad),
            centre_m: config.holder.compliance_centre_m,
            weight_n: 0.0,
            com_m: 0.5 * config.parts.peg_length_m,
        };
        let identity = BodyPose { t: Vector3::zeros(), q: UnitQuaternion::identity() };
        let mut cell = SimCell {
            config,
            models: [None, None, None],
            geometry: Geometry::Circular,
            holder,
            memory: Memory { peg: Vec::new(), edge: Vec::new(), peg_cap: Vec::new(), edge_cap: Vec::new() },
            scratch: Memory { peg: Vec::new(), edge: Vec::new(), peg_cap: Vec::new(), edge_cap: Vec::new() },
            workspace: Workspace::default(),
            actual: identity,
            target: identity,
            last_substep: None,
            answers: Answers::default(),
            commanded: identity,
            rot: UnitQuaternion::identity(),
            offset: Vector3::zeros(),
            robot_rng: ChaCha8Rng::seed_from_u64(0),
            pose_error: (Vector3::zeros(), Vector3::zeros()),
            sensor_rng: ChaCha8Rng::seed_from_u64(0),
            bias: [0.0; 6],
            tare: [0.0; 6],
            summary: ContactSummary::default(),
            stuck: false,
            peak_force_n: 0.0,
            stats: SolverStats::default(),
        };
        cell.begin_trial(&TrialSetup { geometry: Geometry::Circular, dx_m: 0.0, dy_m: 0.0, drz_rad: 0.0, seed: 0 })?;
        Ok(cell)
    }

    /// The validated configuration.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    fn model(&self) -> &ContactModel {
        self.models[geometry_slot(self.geometry)].as_ref().expect("model built in begin_trial")
    }

    fn build_model(config: &SimConfig, geometry: Geometry) -> ContactModel {
        let p = &config.parts;
        let hole = Hole::new(
            cross_section(geometry, p, 0.5 * p.clearance_m),
            p.chamfer_width_m,
            p.chamfer_angle_rad,
            p.block_thickness_m,
            p.edge_radius_m,
        );
        let peg = Peg::new(geometry, p, &config.sampling);
        let c = &config.contact;
        ContactModel::new(
            hole,
            peg,
            0.5 * p.clearance_m,
            config.sampling.edge_points,
            c.stiffness_n_per_m,
            c.tangential_ratio,
            c.friction,
        )
    }

    /// The pose the robot was commanded, as it believes it (world frame): the start pose plus
    /// every increment. Positioning errors and the grasp's compliance are not in it.
    pub fn commanded_pose(&self) -> Pose {
        Pose::from_body(&self.commanded)
    }

    /// The actual pose of the peg tip in the robot's world frame.
    pub fn actual_pose(&self) -> Pose {
        let inv = self.rot.inverse();
        Pose::from_body(&BodyPose { t: inv * (self.actual.t - self.offset), q: inv * self.actual.q })
    }

    /// The actual pose of the peg tip relative to the hole (hole frame): evaluation only.
    pub fn actual_pose_in_hole(&self) -> Pose {
        Pose::from_body(&self.actual)
    }

    /// The contacts now (evaluation only).
    pub fn contact_summary(&self) -> ContactSummary {
        self.summary
    }

    /// Solver counters (diagnostics).
    pub fn solver_stats(&self) -> SolverStats {
        SolverStats { evaluations: self.workspace.evaluations, ..self.stats }
    }

    /// Net Z- steps of `linear_step_m` to the target depth: see [`SimConfig::steps_to_target`].
    pub fn steps_to_target(&self, linear_step_m: f64) -> usize {
        self.config.steps_to_target(linear_step_m)
    }

    /// Places the peg rigidly (no contact memory) at `pose` in the hole frame, commanded there too.
    fn place(&mut self, pose: BodyPose) {
        self.actual = pose;
        self.target = pose;
        self.last_substep = None;
        self.answers.clear();
        self.memory.clear();
        // Settle under gravity and any contact from there.
        self.advance_to(pose);
    }

    /// Moves the holder's target to `target` in continuation sub-steps, solving and committing
    /// each.
    fn advance_to(&mut self, target: BodyPose) {
        let from = self.target;
        let dt = target.t - from.t;
        let dq = target.q * from.q.inverse();
        let dphi = dq.scaled_axis();
        let in_contact = self.summary.points > 0 || self.near_block(&target) || self.near_block(&self.actual);
        let n = if in_contact {
            let s = &self.config.solver;
            // (Less a hair, so a 0.5 mm step at 0.25 mm is 2 sub-steps, not 3 by rounding.)
            (((dt.norm() / s.max_substep_m).max(dphi.norm() / s.max_substep_rad) - 1e-9).ceil() as usize).max(1)
        } else {
            1
        };
        for i in 1..=n {
            let f = i as f64 / n as f64;
            let sub = BodyPose { t: from.t + dt * f, q: UnitQuaternion::from_scaled_axis(dphi * f) * from.q };
            self.substep(sub, 0, Some(i - 1));
        }
        self.target = target;
    }

    /// Whether the peg at `pose` is within 1 mm of the block's top face (broad phase for the
    /// continuation: free-space motions need no sub-steps).
    fn near_block(&self, pose: &BodyPose) -> bool {
        let r = pose.rotation();
        let lowest = pose.t.z - self.model().peg.bounding_radius() * r[(2, 0)].hypot(r[(2, 1)]);
        lowest < 1e-3
    }

    /// Solves and commits one sub-step to `sub`: the `index`-th of its motion, or `None` for a
    /// half of a halved one (`depth` halvings deep).
    fn substep(&mut self, sub: BodyPose, depth: u32, index: Option<usize>) {
        let model = self.models[geometry_slot(self.geometry)].as_ref().expect("model built");
        let s = &self.config.solver;
        let prev = self.actual;
        // Try the exact law straight away (a short Newton on the residual, started where the same
        // sub-step from the same pose ended before, `Answers`, else where the last sub-step's
        // motion predicts the peg, `predicted_start`); only if that fails, go
        // through the robust energy phase first from the previous equilibrium (the previous
        // sub-step's friction caps held fixed, so every force is an energy gradient), then the
        // exact law from there. See `equilibrium`.
        let ws = &mut self.workspace;
        let settings = Settings::new(s);
        let command = twist_between(&self.target, &sub);
        let start = self.answers.start(&prev, self.last_substep.as_ref(), index, &command);
        let mut solved = solve(model, &self.holder, &start, &sub, &prev, &self.memory, true, &settings, ws);
        self.stats.iterations += solved.iterations as u64;
        if !solved.converged {
            let loose = Settings { tolerance_n: (10.0 * s.tolerance_n).max(1e-2), ..settings };
            let first = solve(model, &self.holder, &prev, &sub, &prev, &self.memory, false, &loose, ws);
            self.stats.iterations += first.iterations as u64;
            let start = if first.converged { first.pose } else { prev };
            solved = solve(model, &self.holder, &start, &sub, &prev, &self.memory, true, &settings, ws);
            self.stats.iterations += solved.iterations as u64;
        }
        self.stats.substeps += 1;
        if !solved.converged {
            if depth < MAX_BISECTIONS {
                self.stats.bisections += 1;
                let start = self.target;
                let mid = BodyPose { t: 0.5 * (start.t + sub.t), q: start.q.nlerp(&sub.q, 0.5) };
                self.substep(mid, depth + 1, None);
                self.substep(sub, depth + 1, None);
                return;
            }
            // Last resort: a fixed point on the friction caps (see `equilibrium`).
            self.stats.fixed_point += 1;
            let last = solve_with_caps_fixed_point(
                model,
                &self.holder,
                &solved,
                &sub,
                &prev,
                &self.memory,
                &mut self.scratch,
                &settings,
                ws,
            );
            self.stats.iterations += last.iterations as u64;
            solved = last;
        }
        if !solved.converged {
            self.stats.unconverged += 1;
            self.stats.worst_residual_n = self.stats.worst_residual_n.max(solved.residual_n);
        }
        self.last_substep = Some(LastSubstep { from: prev, command });
        self.answers.remember(index, command, &prev, &solved.pose);
        self.commit(solved.pose);
        self.target = sub;
    }

    fn commit(&mut self, pose: BodyPose) {
        let model = self.models[geometry_slot(self.geometry)].as_ref().expect("model built");
        let prev = self.actual;
        let mut summary = ContactSummary::default();
        let mut force = Vector3::zeros();
        let mut moment = Vector3::zeros();
        // Two-point contact: some wall contact pushes against the first one found.
        let mut first_wall: Option<Vector3<f64>> = None;
        let mut two_point = false;
        let mut normal_by_face = [0.0; 3];
        model.commit(&pose, &prev, &self.memory, &mut self.scratch, |s: &Sample| {
            let f = s.force();
            force += f;
            moment += (s.point - pose.t).cross(&f);
            summary.points += 1;
            if !s.stick {
                summary.sliding += 1;
            }
            match s.class {
                Class::TopFace => {
                    summary.top_face += 1;
                    normal_by_face[0] += s.f_n;
                }
                Class::Chamfer => {
                    summary.chamfer += 1;
                    normal_by_face[1] += s.f_n;
                }
                Class::Wall | Class::Bottom => {
                    summary.wall += 1;
                    normal_by_face[2] += s.f_n;
                    if !s.stick {
                        summary.wall_sliding += 1;
                    }
                    let h = Vector3::new(s.normal.x, s.normal.y, 0.0);
                    if let Some(n) = h.try_normalize(1e-9) {
                        match first_wall {
                            None => first_wall = Some(n),
                            Some(f0) => two_point |= n.dot(&f0) < -0.5,
                        }
                    }
                }
            }
        });
        summary.two_point = two_point;
        summary.force_n = force.into();
        summary.moment_tip_nm = moment.into();
        summary.normal_by_face_n = normal_by_face;
        std::mem::swap(&mut self.memory, &mut self.scratch);
        self.actual = pose;
        self.summary = summary;
        self.peak_force_n = self.peak_force_n.max(force.norm());
    }

    /// The load the environment applies to everything below the sensor (contacts, the peg's and
    /// the gripper's weights), about the sensor origin, world axes; no noise, bias or tare.
    fn true_load(&self) -> [f64; 6] {
        let axis = self.actual.rotation().column(2).into_owned();
        let h_s = self.config.sensor.height_m;
        let s = &self.summary;
        let f_c = Vector3::from(s.force_n);
        let m_tip = Vector3::from(s.moment_tip_nm);
        let w_peg = Vector3::new(0.0, 0.0, -self.holder.weight_n);
        let w_grip = Vector3::new(0.0, 0.0, -self.config.sensor.gripper_mass_kg * GRAVITY_M_S2);
        let grip_com = 0.5 * (self.config.parts.peg_length_m + h_s);
        // About the sensor origin, levers from it.
        let to_tip = -axis * h_s;
        let force = f_c + w_peg + w_grip;
        let moment = m_tip
            + to_tip.cross(&f_c)
            + (axis * (self.holder.com_m - h_s)).cross(&w_peg)
            + (axis * (grip_com - h_s)).cross(&w_grip);
        let inv = self.rot.inverse();
        let (f, m) = (inv * force, inv * moment);
        [f.x, f.y, f.z, m.x, m.y, m.z]
    }

    /// The raw reading: load plus zero offset plus noise.
    fn raw_reading(&mut self) -> [f64; 6] {
        let load = self.true_load();
        let sn = self.config.sensor.noise_std_n;
        let sm = self.config.sensor.noise_std_nm;
        let mut out = [0.0; 6];
        for (i, v) in out.iter_mut().enumerate() {
            let std = if i < 3 { sn } else { sm };
            let noise = if std > 0.0 {
                Normal::new(0.0, std).map(|d| d.sample(&mut self.sensor_rng)).unwrap_or(0.0)
            } else {
                0.0
            };
            *v = load[i] + self.bias[i] + noise;
        }
        out
    }

    /// The contact state, derived from the contacts, never prescribed:
    /// - `Inserted`: the tip is at least the target depth (3/4 of the peg) below the top face;
    /// - `Free`: no sample touches;
    /// - a sample touches the hole wall (or the rounded edge atop it): `TwoPoint` if two wall
    ///   contacts push against each other (horizontal normals more than 120 degrees apart),
    ///   `Jammed` if moreover the last commanded motion moved the peg less than a tenth as far
    ///   (jammed or wedged), else `OnePoint`;
    /// - otherwise `Chamfer` or `TopFace`, whichever carries the larger normal force.
    fn state(&self) -> ContactState {
        let s = &self.summary;
        let depth = self.depth_m();
        if depth >= self.config.target_depth_m() {
            return ContactState::Inserted;
        }
        if s.points == 0 {
            return ContactState::Free;
        }
        if s.wall > 0 {
            if s.two_point {
                return if self.stuck { ContactState::Jammed } else { ContactState::TwoPoint };
            }
            return ContactState::OnePoint;
        }
        if s.normal_by_face_n[1] >= s.normal_by_face_n[0] { ContactState::Chamfer } else { ContactState::TopFace }
    }

    fn depth_m(&self) -> f64 {
        (-self.actual.t.z).max(0.0)
    }

    /// Sets the peg tip's commanded pose relative to the hole (hole frame, m and rad) by lowering
    /// it along -z from a safe height above the block at that lateral offset and orientation,
    /// in 0.1 mm steps with the full equilibrium and friction solve, and reports the sensor
    /// reading there. This is what the robot would feel after a vertical approach to that pose.
    /// The cell starts a fresh trial (same geometry, no offset, seed 0) for every probe: see
    /// [`SimCell::probe_seeded`] for another seed.
    ///
    /// Rejected: a pose that is not finite, and a tip deeper below the top face than the peg is
    /// long (the gripper would have entered the block, which is not modelled; the approach from
    /// above would also take an unbounded number of 0.1 mm steps). A reading that comes out not
    /// finite is an error, never a wrench with NaN in it.
    pub fn probe(&mut self, pose: &Pose) -> Result<ProbeResult, SimError> {
        self.probe_seeded(pose, 0)
    }

    /// [`SimCell::probe`] with the trial's `seed` (the sensor's noise and bias, the robot's
    /// positioning errors, when the configuration has any). The same seed gives the same reading.
    pub fn probe_seeded(&mut self, pose: &Pose, seed: u64) -> Result<ProbeResult, SimError> {
        if !pose.components().iter().all(|v| v.is_finite()) {
            return Err(SimError::InvalidPose(format!("{pose:?}")));
        }
        let peg_length_m = self.config.parts.peg_length_m;
        if -pose.z_m > peg_length_m {
            return Err(SimError::InvalidPose(format!(
                "tip depth {} mm is more than the peg's length {} mm: the gripper would enter the block",
                mm(-pose.z_m),
                mm(peg_length_m)
            )));
        }
        self.begin_trial(&TrialSetup { geometry: self.geometry, dx_m: 0.0, dy_m: 0.0, drz_rad: 0.0, seed })?;
        let goal = pose.to_body();
        let r = goal.rotation();
        let reach = self.model().peg.bounding_radius() * r[(2, 0)].hypot(r[(2, 1)]);
        let start_z = goal.t.z.max(reach + self.config.robot.start_height_m);
        let start = BodyPose { t: Vector3::new(goal.t.x, goal.t.y, start_z), q: goal.q };
        self.commanded = start;
        self.place(start);
        let steps = ((start_z - goal.t.z) / 1e-4).ceil() as usize;
        for i in 1..=steps {
            let f = i as f64 / steps as f64;
            let t = BodyPose { t: Vector3::new(goal.t.x, goal.t.y, start_z + (goal.t.z - start_z) * f), q: goal.q };
            self.advance_to(t);
        }
        self.commanded = goal;
        let raw = self.raw_reading();
        // A probe reports saturation instead of failing on it; a non-finite reading is an error.
        let saturated = match self.config.sensor.spec().check(&Wrench::from_components(raw)) {
            Ok(()) => None,
            Err(CellError::Saturated { component, .. }) => Some(component),
            Err(e) => return Err(SimError::Cell(e)),
        };
        let values: [f64; 6] = std::array::from_fn(|i| raw[i] - self.tare[i]);
        Ok(ProbeResult {
            wrench: Wrench::from_components(values),
            state: self.state(),
            depth_m: self.depth_m(),
            saturated,
        })
    }
}

/// Most grid points [`SimCell::sweep`] probes (a 317 x 317 grid): each probe is a full approach
/// from above, milliseconds of solving, so this is already minutes of work.
pub const MAX_SWEEP_POINTS: usize = 100_000;

/// One grid point of [`SimCell::sweep`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SweepPoint {
    /// Commanded lateral offset of the tip from the hole axis, x, m.
    pub x_m: f64,
    /// Commanded lateral offset, y, m.
    pub y_m: f64,
    /// What the probe found there.
    pub probe: ProbeResult,
}

impl SimCell {
    /// Probes a square grid of lateral offsets `-range..=range` (step `step_m`, m) at the commanded
    /// tip depth `depth_m` below the top face, peg aligned (rotation `rz_rad` about the axis):
    /// the force field a robot feels after a vertical approach to each offset. Row-major, y outer.
    ///
    /// Grid point `k` (in output order) is probed with seed `seed + k` (wrapping), so noise, when
    /// configured, is independent from point to point and the same sweep gives the same grid.
    /// (With one seed for all, every point got the same six noise samples: a constant offset.)
    ///
    /// At most [`MAX_SWEEP_POINTS`] grid points: the grid size is checked before anything is
    /// allocated or probed, so a tiny step over a wide range is an error, not an overflow.
    pub fn sweep(
        &mut self,
        depth_m: f64,
        range_m: f64,
        step_m: f64,
        rz_rad: f64,
        seed: u64,
    ) -> Result<Vec<SweepPoint>, SimError> {
        if !(step_m.is_finite() && step_m > 0.0 && range_m.is_finite() && range_m >= 0.0 && depth_m.is_finite()) {
            return Err(SimError::InvalidPose(format!(
                "sweep needs finite depth, range >= 0 and step > 0 (got {depth_m}, {range_m}, {step_m})"
            )));
        }
        // In f64 first: `range / step` can be anything up to infinity (never NaN: both are
        // finite and step > 0).
        let half = (range_m / step_m + 1e-9).floor();
        let side = 2.0 * half + 1.0;
        if side * side > MAX_SWEEP_POINTS as f64 {
            return Err(SimError::InvalidPose(format!(
                "a sweep of range {} mm in steps of {} mm is {side} x {side} points; at most \
                 {MAX_SWEEP_POINTS} (use a larger step)",
                mm(range_m),
                mm(step_m)
            )));
        }
        let n = half as i64;
        let mut out = Vec::with_capacity(((2 * n + 1) * (2 * n + 1)) as usize);
        for j in -n..=n {
            for i in -n..=n {
                let (x, y) = (i as f64 * step_m, j as f64 * step_m);
                let pose = Pose { x_m: x, y_m: y, z_m: -depth_m, rx_rad: 0.0, ry_rad: 0.0, rz_rad };
                let point_seed = seed.wrapping_add(out.len() as u64);
                out.push(SweepPoint { x_m: x, y_m: y, probe: self.probe_seeded(&pose, point_seed)? });
            }
        }
        Ok(out)
    }
}

impl Robot for SimCell {
    fn move_relative(&mut self, increment: &PoseIncrement) -> Result<(), CellError> {
        if !increment.is_finite() {
            return Err(CellError::InvalidMotion { reason: format!("not finite: {increment:?}") });
        }
        let t = Vector3::from(increment.translation_m());
        let phi = Vector3::from(increment.rotation_rad());
        let r = &self.config.robot;
        if t.norm() > r.max_increment_m || phi.norm() > r.max_increment_rad {
            return Err(CellError::InvalidMotion {
                reason: format!(
                    "|translation| = {:.6} m (max {}), |rotation| = {:.6} rad (max {})",
                    t.norm(),
                    r.max_increment_m,
                    phi.norm(),
                    r.max_increment_rad
                ),
            });
        }
        // The robot's belief.
        self.commanded =
            BodyPose { t: self.commanded.t + t, q: UnitQuaternion::from_scaled_axis(phi) * self.commanded.q };
        // What it executes: the increment plus a seeded positioning error (per increment: a new
        // error on every increment; per pose: the reached pose's error replaces the last one's).
        let (sp, sr) = (r.position_noise_std_m, r.rotation_noise_std_rad);
        let per_pose = r.noise_model == NoiseModel::PerPose;
        let mut t_exec = t;
        let mut phi_exec = phi;
        if sp > 0.0 {
            let d = Normal::new(0.0, sp).map_err(|e| CellError::Unsupported(e.to_string()))?;
            let e = Vector3::new(
                d.sample(&mut self.robot_rng),
                d.sample(&mut self.robot_rng),
                d.sample(&mut self.robot_rng),
            );
            t_exec += if per_pose { e - self.pose_error.0 } else { e };
            self.pose_error.0 = e;
        }
        if sr > 0.0 {
            let d = Normal::new(0.0, sr).map_err(|e| CellError::Unsupported(e.to_string()))?;
            let e = Vector3::new(
                d.sample(&mut self.robot_rng),
                d.sample(&mut self.robot_rng),
                d.sample(&mut self.robot_rng),
            );
            phi_exec += if per_pose { e - self.pose_error.1 } else { e };
            self.pose_error.1 = e;
        }
        let target = BodyPose {
            t: self.target.t + self.rot * t_exec,
            q: UnitQuaternion::from_scaled_axis(self.rot * phi_exec) * self.target.q,
        };
        let before = self.actual;
        self.advance_to(target);
        // Did the peg follow? Compare its motion with the command's (rotations weighed at 10 mm).
        let commanded = t.norm() + 0.01 * phi.norm();
        if commanded > 1e-9 {
            let moved = (self.actual.t - before.t).norm() + 0.01 * (self.actual.q * before.q.inverse()).angle();
            self.stuck = moved < 0.1 * commanded;
        }
        Ok(())
    }
}

impl ForceSensor for SimCell {
    fn read_wrench(&mut self) -> Result<Wrench, CellError> {
        let raw = self.raw_reading();
        self.config.sensor.spec().check(&Wrench::from_components(raw))?;
        Ok(Wrench::from_components(std::array::from_fn(|i| raw[i] - self.tare[i])))
    }
}

impl Workcell for SimCell {
    fn begin_trial(&mut self, setup: &TrialSetup) -> Result<(), CellError> {
        for (name, v) in [("dx_m", setup.dx_m), ("dy_m", setup.dy_m), ("drz_rad", setup.drz_rad)] {
            if !v.is_finite() {
                return Err(CellError::Unsupported(format!("{name} = {v} is not finite")));
            }
        }
        let limit = self.config.parts.chamfer_width_m + 0.5 * self.config.parts.peg_size_m;
        if setup.dx_m.hypot(setup.dy_m) > limit {
            return Err(CellError::Unsupported(format!(
                "offset ({} mm, {} mm) is farther than {} mm from the hole: the peg would start off the block's \
                 chamfer",
                mm(setup.dx_m),
                mm(setup.dy_m),
                mm(limit)
            )));
        }
        let Some(slot) = known_slot(setup.geometry) else {
            return Err(CellError::Unsupported(format!("no model of the {} cross-section", setup.geometry)));
        };
        if self.models[slot].is_none() {
            self.models[slot] = Some(Self::build_model(&self.config, setup.geometry));
        }
        self.geometry = setup.geometry;
        let model = self.models[slot].as_ref().expect("just built");
        self.memory = model.memory();
        self.scratch = model.memory();
        let p = &self.config.parts;
        self.holder.weight_n = p.peg_density_kg_m3 * model.peg.area_m2 * p.peg_length_m * GRAVITY_M_S2;
        // The hole is what is offset: the peg, at the world origin's vertical, sits at
        // (dx, dy, h, rz = drz) relative to the hole.
        self.rot = UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, setup.drz_rad));
        self.offset = Vector3::new(setup.dx_m, setup.dy_m, 0.0);
        self.robot_rng = ChaCha8Rng::seed_from_u64(setup.seed);
        self.robot_rng.set_stream(1);
        self.pose_error = (Vector3::zeros(), Vector3::zeros());
        self.sensor_rng = ChaCha8Rng::seed_from_u64(setup.seed);
        self.sensor_rng.set_stream(2);
        let s = &self.config.sensor;
        self.bias = [0.0; 6];
        for i in 0..6 {
            let std = if i < 3 { s.bias_std_n } else { s.bias_std_nm };
            if std > 0.0 {
                self.bias[i] = Normal::new(0.0, std)
                    .map_err(|e| CellError::Unsupported(e.to_string()))?
                    .sample(&mut self.sensor_rng);
            }
        }
        self.summary = ContactSummary::default();
        self.stuck = false;
        self.peak_force_n = 0.0;
        let h = self.config.robot.start_height_m;
        self.commanded = BodyPose { t: Vector3::new(0.0, 0.0, h), q: UnitQuaternion::identity() };
        let start = BodyPose { t: self.rot * self.commanded.t + self.offset, q: self.rot };
        self.place(start);
        // Tare: a real tare averages many readings, so it removes the weights and zero offset,
        // not the noise.
        self.tare = if self.config.sensor.tare {
            let load = self.true_load();
            std::array::from_fn(|i| load[i] + self.bias[i])
        } else {
            [0.0; 6]
        };
        self.peak_force_n = 0.0;
        Ok(())
    }

    fn ground_truth(&self) -> Option<GroundTruth> {
        Some(GroundTruth { depth_m: self.depth_m(), state: self.state(), peak_contact_force_n: self.peak_force_n })
    }
}
