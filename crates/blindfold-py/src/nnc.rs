//! The NNC as a policy for an agent loop written in Python (`blindfold.Nnc`): the controller's own
//! [`Policy`] ([`policy::owned_for_config`]: the paper's NNC or the default exploring controller, as the
//! configuration's `policy.kind` says), driven one step at a time.
//!
//! [`blindfold_nnc::Controller::insert`] tracks where the insertion stands ([`StepContext`]: step number, the sum
//! of the increments it commanded, net descent) and hands it to [`Policy::decide`]; here [`NncPolicy`] tracks the
//! same from the actions it returned (proprioception: the robot's own commands, nothing from the cell), and
//! [`Policy::learn`] gets the [`Transition`] of the action `act` returned. Run on `blindfold.PegInHoleEnv` with
//! the same configuration, stepping each action at its step fraction, this makes the motions `blindfold insert`
//! makes, as long as the insertion loop's own interventions (a lift-and-retry recovery from the error zone or a
//! limit cycle, the limit-cycle stop, a stop by the safety decorators of its cell) do not happen: those are the
//! loop's, not the policy's. `NncPolicy::insert` runs that loop itself ([`Controller::insert_with`], the code of
//! `blindfold insert`) with this policy on the environment's simulator, the interventions included.

use crate::value_error;
use blindfold_core::{Geometry, PrimitiveMotion};
use blindfold_core::{TrialSetup, Workcell};
use blindfold_nnc::config::PAPER_TOML;
use blindfold_nnc::pattern::Pattern;
use blindfold_nnc::policy::{self, Action, Observation, Policy, StepContext, Transition};
use blindfold_nnc::{Controller, InsertionMeta, Knowledge, NncConfig, Pkb, Scaling};
use numpy::PyReadonlyArray1;
use pyo3::prelude::*;

/// The one place that maps a profile name to its controller configuration: `"default"` is the default
/// (exploring) controller, [`NncConfig::default`]; `"paper"` the paper's NNC, [`NncConfig::paper`]
/// (`configs/paper.toml`).
pub fn profile(name: &str) -> Result<NncConfig, String> {
    match name {
        "default" => Ok(NncConfig::default()),
        "paper" => Ok(NncConfig::paper()),
        other => Err(format!("profile {other:?} is unknown: expected \"default\" or \"paper\"")),
    }
}

/// The TOML text of a profile's configuration, so the environment can use the same: `configs/paper.toml` for
/// `"paper"`, `None` (every key at its default) for `"default"`.
#[pyfunction]
pub fn profile_toml(name: &str) -> PyResult<Option<&'static str>> {
    profile(name).map_err(value_error)?;
    Ok((name == "paper").then_some(PAPER_TOML))
}

fn pattern(p: &PyReadonlyArray1<'_, f64>, name: &str) -> PyResult<Pattern> {
    let s = p.as_slice().map_err(value_error)?;
    let p: Pattern = s.try_into().map_err(|_| value_error(format!("{name} has {} values, expected 6", s.len())))?;
    if let Some((i, v)) = p.iter().enumerate().find(|(_, v)| !(0.0..=1.0).contains(*v)) {
        return Err(value_error(format!("{name}[{i}] = {v} is not a pattern value in [0, 1]")));
    }
    Ok(p)
}

/// The decision the policy made last, waiting for its outcome.
struct Pending {
    action: Action,
    /// Where the insertion stood when deciding.
    context: StepContext,
}

/// The controller's policy, owning its knowledge, with the per-insertion context it tracks itself.
#[pyclass(module = "blindfold._native")]
pub struct NncPolicy {
    cfg: NncConfig,
    scaling: Scaling,
    policy: Box<dyn Policy + Send + Sync>,
    meta: InsertionMeta,
    context: StepContext,
    pending: Option<Pending>,
}

impl NncPolicy {
    fn knowledge(&self) -> &Knowledge {
        self.policy.knowledge().expect("the controller's policies hold their knowledge")
    }

    /// The reading as the controller uses it: the pattern, and F of eq. (2) as given or recomputed from it.
    fn observation(&self, p: Pattern, force: Option<f64>, name: &str) -> PyResult<Observation> {
        let wrench = self.scaling.wrench(&p);
        let force_n = force.unwrap_or_else(|| self.scaling.force(&wrench));
        if !(force_n.is_finite() && force_n >= 0.0) {
            return Err(value_error(format!("{name} = {force_n} must be a finite F >= 0")));
        }
        Ok(Observation { wrench, force_n, pattern: p })
    }
}

#[pymethods]
impl NncPolicy {
    /// The policy of the configuration `nnc_toml` (TOML text), else of the profile `profile`, over the PKB
    /// `pkb_json` (default: the shipped one), checked against the configuration's scaling.
    #[new]
    #[pyo3(signature = (nnc_toml=None, pkb_json=None, learning=true, profile_name="default"))]
    fn new(nnc_toml: Option<&str>, pkb_json: Option<&str>, learning: bool, profile_name: &str) -> PyResult<Self> {
        let cfg = match nnc_toml {
            Some(t) => NncConfig::from_toml_str(t).map_err(value_error)?,
            None => profile(profile_name).map_err(value_error)?,
        };
        let (pkb, origin) = match pkb_json {
            Some(text) => (Pkb::from_json(text, "<pkb>").map_err(value_error)?, "<pkb>"),
            None => (Pkb::shipped().map_err(value_error)?, "<shipped PKB>"),
        };
        pkb.check_scaling(cfg.sensor(), origin).map_err(value_error)?;
        let knowledge = Knowledge::from_pkb(&pkb, cfg.network()).map_err(value_error)?;
        let mut policy = policy::owned_for_config(&cfg, knowledge);
        // Until the first `new_episode`: insertion 1 (as the record numbers insertions).
        let meta = InsertionMeta { index: 1, geometry: Geometry::Circular, learning, seed: 0 };
        policy.begin(&meta);
        Ok(NncPolicy {
            scaling: Scaling::new(cfg.sensor()),
            cfg,
            policy,
            meta: InsertionMeta { index: 0, ..meta },
            context: StepContext { step: 0, commanded: [0.0; 6], net_descent: 0 },
            pending: None,
        })
    }

    /// The policy's decision on a reading: `(motion index in PKB order, step fraction in (0, 1])`. The action is
    /// taken as executed: the commanded pose moves by its increment. `force_n` is F of eq. (2) of the reading (the
    /// environment's `info["force_n"]`); without it F is recomputed from the pattern.
    #[pyo3(signature = (obs, force_n=None))]
    fn act(&mut self, obs: PyReadonlyArray1<'_, f64>, force_n: Option<f64>) -> PyResult<(usize, f64)> {
        let now = self.observation(pattern(&obs, "obs")?, force_n, "force_n")?;
        let action = self.policy.decide(&now, &self.context).map_err(value_error)?;
        let decided_in = self.context;
        // Proprioception, as the insertion loop counts it.
        let inc = action.increment(self.cfg.steps()).components();
        for (c, d) in self.context.commanded.iter_mut().zip(inc) {
            *c += d;
        }
        match action.motion {
            PrimitiveMotion::ZMinus => self.context.net_descent += 1,
            PrimitiveMotion::ZPlus => self.context.net_descent -= 1,
            _ => {}
        }
        self.context.step += 1;
        self.pending = Some(Pending { action, context: decided_in });
        Ok((action.motion.index(), action.step_fraction))
    }

    /// The outcome of the action `act` returned last: the policy learns from `(obs, action, obs_after)` what the
    /// selection module lets it; returns whether a pair was learned. `force_before` and `force_after` are F of
    /// eq. (2) of the readings; without them F is recomputed from the patterns.
    #[pyo3(signature = (obs, action, obs_after, force_before=None, force_after=None))]
    fn learn(
        &mut self,
        obs: PyReadonlyArray1<'_, f64>,
        action: usize,
        obs_after: PyReadonlyArray1<'_, f64>,
        force_before: Option<f64>,
        force_after: Option<f64>,
    ) -> PyResult<bool> {
        let motion = PrimitiveMotion::from_index(action)
            .ok_or_else(|| value_error(format!("action {action} is not a primitive motion: expected 0..12")))?;
        let before = self.observation(pattern(&obs, "obs")?, force_before, "force_before")?;
        let after = self.observation(pattern(&obs_after, "obs_after")?, force_after, "force_after")?;
        let pending = match &self.pending {
            Some(p) if p.action.motion == motion => self.pending.take().expect("checked"),
            Some(p) => {
                return Err(value_error(format!(
                    "action {action} ({motion}) is not the action act() returned last ({} ({}))",
                    p.action.motion.index(),
                    p.action.motion
                )));
            }
            None => return Err(value_error("learn() needs the action of a preceding act(), once")),
        };
        let t = Transition { before: &before, action: &pending.action, after: &after, context: &pending.context };
        let learned = self.policy.learn(&t).map_err(value_error)?;
        Ok(learned.pair.is_some())
    }

    /// Starts the next episode ([`Policy::begin`]): its number, and the geometry and seed recorded with the pairs
    /// learned in it (provenance only: the policy never sees the geometry otherwise); the commanded pose, step
    /// count and net descent restart at 0, the knowledge is kept.
    #[pyo3(signature = (geometry_name=None, seed=None))]
    fn new_episode(&mut self, geometry_name: Option<&str>, seed: Option<u64>) -> PyResult<()> {
        if let Some(g) = geometry_name {
            self.meta.geometry = crate::env::geometry(g)?;
        }
        if let Some(s) = seed {
            self.meta.seed = s;
        }
        self.meta.index += 1;
        self.policy.begin(&self.meta);
        self.context = StepContext { step: 0, commanded: [0.0; 6], net_descent: 0 };
        self.pending = None;
        Ok(())
    }

    /// One whole insertion on the environment's simulator by the insertion loop of `blindfold insert`
    /// ([`Controller::insert_with`] with this policy): the cell opened inside the safety decorators and set up for
    /// the trial as the command line does, then read, error zone and limit-cycle checks with their lift-and-retry
    /// recoveries, decide, move, read, learn, until the loop ends. Starts the next episode first (as
    /// `new_episode(geometry_name, seed)`); the knowledge keeps what was learned. Returns the insertion record as
    /// JSON (what `blindfold insert --json` writes, without the run information). The environment's own episode
    /// is over afterwards (its `step` needs a `reset`). The environment's controller configuration must be this
    /// policy's.
    #[allow(clippy::too_many_arguments)]
    fn insert(
        &mut self,
        py: Python<'_>,
        env: &mut crate::env::SimEnv,
        geometry_name: &str,
        dx_mm: f64,
        dy_mm: f64,
        rz_deg: f64,
        seed: u64,
    ) -> PyResult<String> {
        if *env.config() != self.cfg {
            return Err(value_error(
                "the environment's controller configuration is not this policy's: make both from the same profile \
                 (or configuration)",
            ));
        }
        for (name, v) in [("offset_mm[0]", dx_mm), ("offset_mm[1]", dy_mm), ("rz_deg", rz_deg)] {
            if !v.is_finite() {
                return Err(value_error(format!("{name} = {v} is not finite")));
            }
        }
        let geometry = crate::env::geometry(geometry_name)?;
        self.new_episode(Some(geometry_name), Some(seed))?;
        let setup = TrialSetup::from_mm_deg(geometry, [dx_mm, dy_mm], rz_deg, seed);
        let (meta, cfg, policy) = (self.meta, self.cfg, &mut self.policy);
        let record = py.detach(|| {
            let mut cell = env.guarded_trial(&setup)?;
            let run = Controller::new(cfg).insert_with(&mut cell, policy.as_mut(), &meta).map_err(|e| e.to_string())?;
            let record = run.into_record([dx_mm, dy_mm], rz_deg, cell.ground_truth());
            serde_json::to_string(&record).map_err(|e| e.to_string())
        });
        self.pending = None;
        record.map_err(value_error)
    }

    /// The policy's name: `"exploring"` (the default controller) or `"paper"`.
    #[getter]
    fn policy_name(&self) -> &'static str {
        self.policy.name()
    }

    /// Committed ARTa categories.
    #[getter]
    fn categories(&self) -> usize {
        self.knowledge().categories()
    }

    /// Pairs learned on-line so far.
    #[getter]
    fn learned_pairs(&self) -> usize {
        self.knowledge().learned().len()
    }

    /// Whether on-line learning is on.
    #[getter]
    fn learning(&self) -> bool {
        self.meta.learning
    }

    /// Steps in this episode (actions returned by `act`).
    #[getter]
    fn step(&self) -> usize {
        self.context.step
    }

    /// The commanded pose relative to the episode's start: the sum of the increments of the actions returned,
    /// `[x, y, z]` in m and `[rx, ry, rz]` in rad.
    #[getter]
    fn commanded(&self) -> Vec<f64> {
        self.context.commanded.to_vec()
    }

    /// Net descent of the actions returned: Z- steps minus Z+ steps.
    #[getter]
    fn net_descent(&self) -> i64 {
        self.context.net_descent
    }
}
