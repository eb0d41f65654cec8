//! The simulated cell as one Gymnasium step: the engine of `blindfold.PegInHoleEnv`.
//!
//! One [`SimEnv`] step is one iteration of [`blindfold_nnc::Controller::insert`] without the decision: the
//! motion the agent chose at the step fraction it chose (1 = the primitive step; the default controller halves
//! reversing steps), `PrimitiveMotion::increment` with the controller's step sizes, a reading scaled with
//! [`Scaling`] (tare, moments about the TCP, eq. 2's F), the error zone of [`selection::is_error`], and the end
//! condition counted as the controller counts it (net Z- steps). `reset` sets the trial up with
//! [`TrialSetup::from_mm_deg`] and the seed, as `blindfold insert` does, so with the same configuration, seed and
//! offset an agent that makes the controller's motions sees the controller's readings bit for bit.
//!
//! The cell is the one `blindfold insert` drives: [`blindfold_cell::open_sim`] opens it inside every safety
//! decorator with the configuration's `[safety]` limits (hard force and moment limits below saturation, the
//! workspace box, the largest increment), re-armed at each reset. An agent that pushes past a hard limit or
//! wanders out of the box ends its episode on a cell fault whose kind `info["fault_kind"]` names
//! (`"force-limit"`, `"workspace-limit"`, ...), as a real cell would stop it.
//!
//! Rewards: `-0.01` per motion, `+1` on insertion, `-1` when the episode ends in the error zone or on a cell
//! fault. `terminated` on insertion, error zone or fault; `truncated` at the step budget.

use crate::value_error;
use blindfold_core::safety::Guarded;
use blindfold_core::{
    CellError, FaultKind, ForceSensor, Geometry, PoseIncrement, PrimitiveMotion, Robot, StepSizes, TrialSetup,
    Workcell, Wrench,
};
use blindfold_nnc::pattern::{Pattern, PatternError};
use blindfold_nnc::{NncConfig, Scaling, selection};
use blindfold_sim::{SimCell, SimConfig};
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::time::Instant;

/// Reward per motion.
pub const STEP_REWARD: f64 = -0.01;
/// Reward added when the end condition is reached.
pub const INSERTED_REWARD: f64 = 1.0;
/// Reward added when the episode ends in the error zone or on a cell fault.
pub const FAILURE_REWARD: f64 = -1.0;

/// How an episode stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Status {
    Running,
    Inserted,
    ErrorZone,
    StepBudget,
    CellFault,
}

impl Status {
    fn name(self) -> &'static str {
        match self {
            Status::Running => "running",
            Status::Inserted => "inserted",
            Status::ErrorZone => "error_zone",
            Status::StepBudget => "step_budget",
            Status::CellFault => "cell_fault",
        }
    }
}

/// One reading as the controller sees it.
enum Reading {
    Ok { wrench: Wrench, force: f64, pattern: Pattern },
    Saturated { force: f64 },
    Fault(FaultKind, String),
}

/// The engine behind `blindfold.PegInHoleEnv`.
#[pyclass(module = "blindfold._native")]
pub struct SimEnv {
    cell: Guarded<SimCell>,
    cfg: NncConfig,
    scaling: Scaling,
    max_steps: usize,
    bias: Wrench,
    wrench: Wrench,
    force: f64,
    pattern: Pattern,
    saturated: bool,
    net_descent: i64,
    motions: usize,
    status: Option<Status>,
    fault: Option<(FaultKind, String)>,
}

impl SimEnv {
    fn read(&mut self) -> Reading {
        match self.cell.read_wrench() {
            Ok(raw) => {
                let wrench = self.scaling.at_tcp(&(raw - self.bias));
                let force = self.scaling.force(&wrench);
                match self.scaling.pattern(&wrench) {
                    Ok(pattern) => Reading::Ok { wrench, force, pattern },
                    Err(PatternError::OutOfRange { .. }) => Reading::Saturated { force },
                    Err(e) => Reading::Fault(FaultKind::InvalidReading, e.to_string()),
                }
            }
            // As the controller: the true load is at least the saturated component.
            Err(CellError::Saturated { value, range, .. }) => {
                Reading::Saturated { force: value.abs() / range * self.scaling.force_range_n() }
            }
            Err(e) => Reading::Fault(e.kind(), e.to_string()),
        }
    }

    fn take(&mut self, r: Reading) -> Option<Status> {
        match r {
            Reading::Ok { wrench, force, pattern } => {
                (self.wrench, self.force, self.pattern, self.saturated) = (wrench, force, pattern, false);
                None
            }
            Reading::Saturated { force } => {
                // The observation keeps the last valid pattern; `info["saturated"]` says so.
                (self.force, self.saturated) = (force, true);
                Some(Status::ErrorZone)
            }
            Reading::Fault(kind, e) => {
                self.fault = Some((kind, e));
                Some(Status::CellFault)
            }
        }
    }

    fn begin(&mut self, setup: &TrialSetup) -> Result<(), String> {
        self.cell.begin_trial(setup).map_err(|e| format!("setting up the trial: {e}"))?;
        (self.net_descent, self.motions, self.fault, self.saturated) = (0, 0, None, false);
        (self.wrench, self.force, self.pattern) = (Wrench::ZERO, 0.0, [0.5; 6]);
        self.bias = Wrench::ZERO;
        self.status = Some(Status::Running);
        if self.cfg.sensor().tare() {
            match self.cell.read_wrench() {
                Ok(w) => self.bias = w,
                Err(e) => {
                    self.fault = Some((e.kind(), format!("tare: {e}")));
                    self.status = Some(Status::CellFault);
                    return Ok(());
                }
            }
        }
        let r = self.read();
        if let Some(s) = self.take(r) {
            // The episode ends at the first step, without a motion (the controller's first check).
            self.status = Some(s);
        }
        Ok(())
    }

    /// One motion at `fraction` of the primitive step (as [`blindfold_nnc::policy::Action::increment`] scales it);
    /// returns the reward and the status after it. Errors only when the episode is over.
    fn advance(&mut self, motion: PrimitiveMotion, fraction: f64) -> Result<(f64, Status), String> {
        let status = self.status.ok_or("call reset() before step()")?;
        if status != Status::Running {
            return Err(format!("the episode is over ({}): call reset()", status.name()));
        }
        let sel = *self.cfg.selection();
        let ins = *self.cfg.insertion();
        let end = |s: Status| {
            let r = if matches!(s, Status::Running | Status::StepBudget) {
                0.0
            } else if s == Status::Inserted {
                INSERTED_REWARD
            } else {
                FAILURE_REWARD
            };
            (r, s)
        };
        let (extra, status) = if self.saturated || selection::is_error(&sel, self.force) {
            end(Status::ErrorZone)
        } else if let Err(e) = self.cell.move_relative(&increment(motion, fraction, self.cfg.steps())) {
            self.fault = Some((e.kind(), format!("move {motion}: {e}")));
            end(Status::CellFault)
        } else {
            self.motions += 1;
            match motion {
                PrimitiveMotion::ZMinus => self.net_descent += 1,
                PrimitiveMotion::ZPlus => self.net_descent -= 1,
                _ => {}
            }
            let r = self.read();
            match self.take(r) {
                Some(s) => end(s),
                None if selection::is_error(&sel, self.force) => end(Status::ErrorZone),
                None if self.net_descent >= ins.end_condition_z_steps as i64 => end(Status::Inserted),
                None if self.motions >= self.max_steps => end(Status::StepBudget),
                None => end(Status::Running),
            }
        };
        self.status = Some(status);
        Ok((STEP_REWARD + extra, status))
    }

    /// The controller configuration of the environment.
    pub(crate) fn config(&self) -> &NncConfig {
        &self.cfg
    }

    /// The cell set up for the trial `setup` as `blindfold insert` sets up its simulator (the environment's
    /// cell, inside every safety decorator, re-armed by the new trial). The environment's own episode is over:
    /// `step` needs a `reset` after this.
    pub(crate) fn guarded_trial(&mut self, setup: &TrialSetup) -> Result<&mut Guarded<SimCell>, String> {
        self.status = None;
        self.cell.begin_trial(setup).map_err(|e| format!("setting up the trial: {e}"))?;
        Ok(&mut self.cell)
    }

    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let status = self.status.unwrap_or(Status::Running);
        d.set_item("outcome", status.name())?;
        if let Some(gt) = self.cell.ground_truth() {
            let state = serde_json::to_value(gt.state).map_err(value_error)?;
            d.set_item("contact_state", state.as_str().unwrap_or("unknown"))?;
            d.set_item("depth_mm", gt.depth_m * 1e3)?;
            d.set_item("peak_contact_force_n", gt.peak_contact_force_n)?;
        }
        d.set_item("force_n", self.force)?;
        d.set_item("wrench", self.wrench.components().to_vec())?;
        d.set_item("saturated", self.saturated)?;
        d.set_item("net_descent", self.net_descent)?;
        d.set_item("motions", self.motions)?;
        if let Some((kind, f)) = &self.fault {
            d.set_item("fault", f)?;
            d.set_item("fault_kind", kind.name())?;
        }
        Ok(d)
    }
}

/// The increment of `motion` at `fraction` of its step, computed as the controller computes it.
fn increment(motion: PrimitiveMotion, fraction: f64, steps: &StepSizes) -> PoseIncrement {
    let inc = motion.increment(steps);
    if fraction == 1.0 { inc } else { inc.scaled(fraction) }
}

pub(crate) fn geometry(name: &str) -> PyResult<Geometry> {
    name.parse::<Geometry>().map_err(|_| {
        let names: Vec<&str> = Geometry::ALL.iter().map(|g| g.name()).collect();
        value_error(format!("geometry {name:?} is unknown: expected one of {names:?}"))
    })
}

fn configs(nnc_toml: Option<&str>, sim_toml: Option<&str>) -> PyResult<(NncConfig, SimConfig)> {
    let cfg = match nnc_toml {
        Some(t) => NncConfig::from_toml_str(t).map_err(value_error)?,
        None => NncConfig::default(),
    };
    let sim = match sim_toml {
        Some(t) => toml::from_str(t).map_err(|e| value_error(format!("simulator configuration: {e}")))?,
        None => SimConfig::default(),
    };
    Ok((cfg, sim))
}

#[pymethods]
impl SimEnv {
    /// A cell with the simulator configuration `sim_toml` (TOML text, default the simulator's defaults) and the
    /// controller configuration `nnc_toml` (scaling, step sizes, error zone, end condition).
    #[new]
    #[pyo3(signature = (nnc_toml=None, sim_toml=None, max_steps=None))]
    fn new(nnc_toml: Option<&str>, sim_toml: Option<&str>, max_steps: Option<usize>) -> PyResult<Self> {
        let (cfg, sim) = configs(nnc_toml, sim_toml)?;
        let max_steps = max_steps.unwrap_or(cfg.insertion().step_budget);
        if max_steps == 0 {
            return Err(value_error("max_steps must be at least 1"));
        }
        // As `blindfold insert` opens it: the controller's sensor checked against the simulator's, the limits
        // validated, every safety decorator around the simulator.
        let cell = blindfold_cell::open_sim(sim, &cfg.sensor_spec(), cfg.safety()).map_err(value_error)?;
        Ok(SimEnv {
            cell,
            scaling: Scaling::new(cfg.sensor()),
            cfg,
            max_steps,
            bias: Wrench::ZERO,
            wrench: Wrench::ZERO,
            force: 0.0,
            pattern: [0.5; 6],
            saturated: false,
            net_descent: 0,
            motions: 0,
            status: None,
            fault: None,
        })
    }

    /// Starts a trial; returns `(pattern, wrench, info)`.
    #[allow(clippy::type_complexity)]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        geometry_name: &str,
        dx_mm: f64,
        dy_mm: f64,
        rz_deg: f64,
        seed: u64,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyDict>)> {
        for (name, v) in [("offset_mm[0]", dx_mm), ("offset_mm[1]", dy_mm), ("rz_deg", rz_deg)] {
            if !v.is_finite() {
                return Err(value_error(format!("{name} = {v} is not finite")));
            }
        }
        let setup = TrialSetup::from_mm_deg(geometry(geometry_name)?, [dx_mm, dy_mm], rz_deg, seed);
        self.begin(&setup).map_err(value_error)?;
        Ok((self.pattern.to_vec().into_pyarray(py), self.wrench.components().to_vec().into_pyarray(py), self.info(py)?))
    }

    /// One motion (index 0..12 in PKB order) at `fraction` of the primitive step, in (0, 1]; returns `(pattern,
    /// wrench, reward, terminated, truncated, info)`. A fractional step counts as one motion, and a Z step as one
    /// step of the net descent, as the controller counts them.
    #[allow(clippy::type_complexity)]
    #[pyo3(signature = (action, fraction=1.0))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: usize,
        fraction: f64,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, f64, bool, bool, Bound<'py, PyDict>)> {
        let motion = PrimitiveMotion::from_index(action)
            .ok_or_else(|| value_error(format!("action {action} is not a primitive motion: expected 0..12")))?;
        if !(fraction > 0.0 && fraction <= 1.0) {
            return Err(value_error(format!("fraction = {fraction} is not a step fraction in (0, 1]")));
        }
        let (reward, status) = self.advance(motion, fraction).map_err(value_error)?;
        let terminated = matches!(status, Status::Inserted | Status::ErrorZone | Status::CellFault);
        let truncated = status == Status::StepBudget;
        let info = self.info(py)?;
        info.set_item("motion", motion.name())?;
        info.set_item("step_fraction", fraction)?;
        Ok((
            self.pattern.to_vec().into_pyarray(py),
            self.wrench.components().to_vec().into_pyarray(py),
            reward,
            terminated,
            truncated,
            info,
        ))
    }

    /// The measuring range of each component `[fx .. mz]`, N and N m (the bounds of the wrench observation).
    #[getter]
    fn ranges(&self) -> Vec<f64> {
        self.scaling.ranges().to_vec()
    }

    /// The step budget of an episode.
    #[getter]
    fn max_steps(&self) -> usize {
        self.max_steps
    }

    /// Net Z- steps that end an episode as inserted.
    #[getter]
    fn end_condition_z_steps(&self) -> usize {
        self.cfg.insertion().end_condition_z_steps
    }
}

/// Times `episodes` episodes of the motion sequence `actions` (restarted from the reset whenever it ends or the
/// episode ends) entirely in Rust with the same step code as [`SimEnv`]; returns `(steps, seconds)` of the steps
/// alone (resets excluded). The reference for the Python step's overhead.
#[pyfunction]
#[pyo3(signature = (actions, geometry_name, dx_mm, dy_mm, rz_deg, seed, episodes, nnc_toml=None, sim_toml=None))]
#[allow(clippy::too_many_arguments)]
pub fn bench_rust_steps(
    py: Python<'_>,
    actions: Vec<usize>,
    geometry_name: &str,
    dx_mm: f64,
    dy_mm: f64,
    rz_deg: f64,
    seed: u64,
    episodes: usize,
    nnc_toml: Option<&str>,
    sim_toml: Option<&str>,
) -> PyResult<(usize, f64)> {
    let mut env = SimEnv::new(nnc_toml, sim_toml, None)?;
    let motions: Vec<PrimitiveMotion> = actions
        .iter()
        .map(|&a| PrimitiveMotion::from_index(a).ok_or_else(|| value_error(format!("action {a} is not 0..12"))))
        .collect::<PyResult<_>>()?;
    let setup = TrialSetup::from_mm_deg(geometry(geometry_name)?, [dx_mm, dy_mm], rz_deg, seed);
    py.detach(|| {
        let (mut steps, mut secs) = (0usize, 0.0f64);
        for _ in 0..episodes {
            env.begin(&setup)?;
            let t0 = Instant::now();
            for &m in &motions {
                let (_, status) = env.advance(m, 1.0)?;
                steps += 1;
                if status != Status::Running {
                    break;
                }
            }
            secs += t0.elapsed().as_secs_f64();
        }
        Ok::<_, String>((steps, secs))
    })
    .map_err(value_error)
}
