//! Controller configuration: a TOML file parsed into raw serde structs that reject unknown keys,
//! then validated into [`NncConfig`], the only type the controller accepts.
//!
//! Every key is optional; an absent key takes the default documented in `configs/default.toml`
//! (the paper's values where the paper gives one). [`NncConfig::default`] is that file.

use blindfold_core::paper;
use blindfold_core::safety::{MotionBounds, SafetyLimits};
use blindfold_core::{InvalidStepSizes, SensorSpec, StepSizes};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// ±50 lbf in in N m: the torque range of the ±15 lbf / ±50 lbf in six-axis sensor class the
/// paper's ±15 lbf range belongs to (ATI Gamma US-15-50), and the simulator's torque range.
pub const DEFAULT_TORQUE_RANGE_NM: f64 = SensorSpec::PAPER.torque_range_nm;

/// A rejected configuration.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The TOML does not parse, has an unknown key or a value of the wrong type.
    #[error("configuration {origin}: {message}")]
    Parse {
        /// File name or `<string>`.
        origin: String,
        /// The parser's message (names the offending key).
        message: String,
    },
    /// The file cannot be read.
    #[error("reading configuration {path}")]
    Io {
        /// The file.
        path: String,
        /// The error.
        source: std::io::Error,
    },
    /// A value is out of its allowed range.
    #[error("invalid configuration value {key} = {value}: {reason}")]
    Invalid {
        /// Dotted key, e.g. `network.rho_b`.
        key: &'static str,
        /// The rejected value.
        value: String,
        /// What is allowed.
        reason: &'static str,
    },
}

impl From<InvalidStepSizes> for ConfigError {
    fn from(e: InvalidStepSizes) -> Self {
        ConfigError::Invalid { key: "motion", value: e.value.to_string(), reason: "step sizes must be finite and > 0" }
    }
}

/// Raw `[sensor]` table.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawSensor {
    /// Force range ±R, N.
    pub force_range_n: Option<f64>,
    /// Torque range ±R, N m.
    pub torque_range_nm: Option<f64>,
    /// Bias the sensor (subtract the first reading) at the start of every insertion.
    pub tare: Option<bool>,
    /// Distance from the sensor origin down to the tool centre point (peg tip), m.
    pub tool_length_m: Option<f64>,
}

/// Raw `[network]` table.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawNetwork {
    /// Baseline ARTa vigilance.
    pub rho_a_bar: Option<f64>,
    /// Map-field vigilance.
    pub rho_map: Option<f64>,
    /// ARTb vigilance.
    pub rho_b: Option<f64>,
    /// Learning rate (1 = fast learning).
    pub beta: Option<f64>,
    /// Choice parameter.
    pub alpha: Option<f64>,
    /// MT+ epsilon.
    pub match_tracking_epsilon: Option<f64>,
    /// ARTa input: `scaled` (the paper's pattern) or `direction` (see [`InputEncoding`]).
    pub input: Option<InputKind>,
    /// Smallest lateral load the `direction` input normalises by, as a fraction of the ranges.
    pub direction_floor: Option<f64>,
}

/// The ARTa input as written in `[network] input`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum InputKind {
    /// The scaled pattern itself (paper section 5.1).
    Scaled,
    /// The off-axis components normalised by their largest one (see [`InputEncoding::Direction`]).
    Direction,
}

/// Raw `[selection]` table.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawSelection {
    /// Eq. (1) ratio.
    pub learning_ratio: Option<f64>,
    /// F_limit as a fraction of the force range.
    pub force_limit_fraction: Option<f64>,
    /// Free-space threshold on F_before, N-equivalent.
    pub free_space_threshold_n: Option<f64>,
}

/// Raw `[motion]` table.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawMotion {
    /// Linear step, mm.
    pub linear_step_mm: Option<f64>,
    /// Angular step, degrees.
    pub angular_step_deg: Option<f64>,
    /// Settle delay after each motion, s.
    pub settle_delay_s: Option<f64>,
}

/// Raw `[insertion]` table.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawInsertion {
    /// Net Z- steps that end an insertion.
    pub end_condition_z_steps: Option<usize>,
    /// Motions allowed before the insertion is declared failed.
    pub step_budget: Option<usize>,
    /// Visits of one commanded pose that make a limit cycle (0: no detection).
    pub limit_cycle_visits: Option<usize>,
    /// Lift-and-retry recoveries from a limit cycle or the error zone before giving up.
    pub recovery_attempts: Option<usize>,
    /// Z+ steps of one recovery lift.
    pub recovery_lift_steps: Option<usize>,
}

/// Raw `[policy]` table.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawPolicy {
    /// `exploring` (the default controller) or `paper` (the paper's NNC).
    pub kind: Option<PolicyKind>,
    /// Halve a lateral or angular step that reverses the previous one on its axis.
    pub refine_steps: Option<bool>,
    /// Refine angular steps too (else rotations always move a whole primitive step).
    pub refine_angular: Option<bool>,
    /// Smallest refined step, as a fraction of the primitive step.
    pub min_step_fraction: Option<f64>,
    /// Consecutive Z- steps after which refined steps return to full size.
    pub refine_reset_z_steps: Option<usize>,
    /// Never command a motion that returns to a pose already visited in this insertion.
    pub avoid_revisits: Option<bool>,
    /// Skip learned categories whose recalls misled more often than they helped.
    pub prune_misleading: Option<bool>,
    /// Misleading recalls before a learned category can be pruned.
    pub prune_min_failures: Option<u32>,
    /// A recall helped when F_after < this ratio x F_before (1: any fall of F).
    pub prune_confirm_ratio: Option<f64>,
    /// Recall a learned category's motion at the step size that earned it.
    pub recall_step_fraction: Option<bool>,
    /// Recall a learned category only within this many net Z- steps of where it was learned
    /// (0: anywhere).
    pub recall_depth_window: Option<usize>,
    /// Recall a learned category only where the load along its motion's own axis has the sign
    /// it had when the pair was earned.
    pub recall_sign_check: Option<bool>,
    /// A rotation the exploring policy takes as a ranked alternative turns the way the moment
    /// last felt in contact about its axis pushes, when that moment is at least this many N m
    /// (0: off).
    pub turn_with_moment_nm: Option<f64>,
    /// In contact, insert (Z-) whenever the axial load is less than this fraction of the lateral
    /// load: the contact's normal is near horizontal (a wall), and sliding along it does not
    /// resist insertion (0: off).
    pub slide_axial_ratio: Option<f64>,
    /// In contact, on a mostly axial load, turn about Z the way a moment |mz| of at least this
    /// many N m pushes (0: off).
    pub twist_moment_nm: Option<f64>,
    /// `eq1` (every pair eq. 1 accepts), `alternatives` (only pairs whose motion was not the
    /// network's first choice) or `corrections` (those, and first choices at a bisected size).
    pub learn: Option<LearnRule>,
}

/// Which decision policy the controller runs (see [`crate::policy`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum PolicyKind {
    /// The paper's NNC: the network's first choice, learning by eq. (1) (`configs/paper.toml`).
    Paper,
    /// The default controller: the network's ranking, explored where a motion would revisit a
    /// pose, refined steps after a reversal, misleading learned categories pruned.
    Exploring,
}

/// Which executed pairs the exploring policy offers to the selection module.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LearnRule {
    /// Every pair eq. (1) accepts (the paper's rule).
    Eq1,
    /// Only pairs eq. (1) accepts whose motion was not the network's first choice, or was its
    /// first choice at a size the bisection of reversed steps found.
    Corrections,
    /// Only pairs eq. (1) accepts whose motion was not the network's first choice (a ranked
    /// alternative): knowledge the network did not already have. A first choice at a bisected
    /// size is not learned: the size that finished one trial's alignment depends on where that
    /// trial's hole was, which the reading does not tell (the default; see [`crate::ExploringNnc`]).
    Alternatives,
}

/// Raw `[teach]` table.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawTeach {
    /// Push until the taught component reaches this fraction of its range.
    pub target_fraction: Option<f64>,
    /// Most pushing steps per pattern before teaching gives up.
    pub max_push_steps: Option<usize>,
    /// Depth of the partial insertion for the in-hole patterns, in linear steps.
    pub insert_depth_steps: Option<usize>,
    /// Lateral distance from the hole axis to the spot on the top face pressed for fz, mm.
    pub beside_hole_mm: Option<f64>,
}

/// Raw `[safety]` table: the hard limits every cell is opened with (millimetres and degrees here;
/// [`SafetyLimits`] in SI).
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawSafety {
    /// Hard limit on the force magnitude, N.
    pub max_force_n: Option<f64>,
    /// Hard limit on each force component, N (below the force range).
    pub max_force_component_n: Option<f64>,
    /// Hard limit on each moment component, N m (below the torque range).
    pub max_moment_component_nm: Option<f64>,
    /// Half-widths of the workspace box around the approach pose along x, y, z, mm.
    pub workspace_mm: Option<[f64; 3]>,
    /// Largest rotation from the approach pose about x, y, z, degrees.
    pub workspace_deg: Option<[f64; 3]>,
    /// Largest translation of one commanded increment, mm.
    pub max_step_mm: Option<f64>,
    /// Largest rotation of one commanded increment, degrees.
    pub max_step_deg: Option<f64>,
}

/// The configuration file as written: every key optional, unknown keys rejected.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawConfig {
    /// `[sensor]`.
    #[serde(default)]
    pub sensor: RawSensor,
    /// `[network]`.
    #[serde(default)]
    pub network: RawNetwork,
    /// `[selection]`.
    #[serde(default)]
    pub selection: RawSelection,
    /// `[motion]`.
    #[serde(default)]
    pub motion: RawMotion,
    /// `[insertion]`.
    #[serde(default)]
    pub insertion: RawInsertion,
    /// `[teach]`.
    #[serde(default)]
    pub teach: RawTeach,
    /// `[policy]`.
    #[serde(default)]
    pub policy: RawPolicy,
    /// `[safety]`.
    #[serde(default)]
    pub safety: RawSafety,
}

/// Validated sensor scaling.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SensorConfig {
    force_range_n: f64,
    torque_range_nm: f64,
    tare: bool,
    tool_length_m: f64,
}

impl SensorConfig {
    /// The sensor these ranges describe.
    pub fn spec(&self) -> SensorSpec {
        SensorSpec { force_range_n: self.force_range_n, torque_range_nm: self.torque_range_nm }
    }

    /// Force range ±R, N (default ±15 lbf, section 5.1).
    pub fn force_range_n(&self) -> f64 {
        self.force_range_n
    }
    /// Torque range ±R, N m (default [`DEFAULT_TORQUE_RANGE_NM`]).
    pub fn torque_range_nm(&self) -> f64 {
        self.torque_range_nm
    }
    /// Whether each insertion subtracts its first (free-space) reading.
    pub fn tare(&self) -> bool {
        self.tare
    }
    /// Distance from the sensor origin down (-z) to the tool centre point, m: moments are
    /// re-expressed about the TCP (see [`crate::pattern`]).
    pub fn tool_length_m(&self) -> f64 {
        self.tool_length_m
    }
}

/// Validated Fuzzy ARTMAP parameters (section 7).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NetworkConfig {
    /// Baseline ARTa vigilance (paper 0.2).
    pub rho_a_bar: f64,
    /// Map-field vigilance (paper 0.7).
    pub rho_map: f64,
    /// ARTb vigilance (paper 0.9).
    pub rho_b: f64,
    /// Learning rate (paper: fast learning, 1).
    pub beta: f64,
    /// Choice parameter (0.001).
    pub alpha: f64,
    /// MT+ epsilon (0.001).
    pub match_tracking_epsilon: f64,
    /// What ARTa sees of a pattern.
    pub input: InputEncoding,
}

/// What ARTa sees of a scaled pattern (`[network] input`).
///
/// Fuzzy ART compares patterns in the L1 geometry of the unit cube, so a channel weighs in
/// proportion to its share of the range. In contact the insertion-axis force dominates: a square
/// peg turned 2 degrees on the chamfer reads fz at 0.37 of the scale from zero load and mz at
/// 0.02, so the mz that says which way to turn is lost in the fz differences between readings, and
/// the nearest category is chosen by how hard the peg presses, not by where the load comes from.
/// `Direction` separates the two: fz stays as scaled (how hard), and the five off-axis components
/// (fx, fy, mx, my, mz, range-normalised to [-1, 1]) are divided by the largest of them, or by
/// `floor` when that is smaller, and mapped back to [0, 1] (which way). The floor keeps a graze or
/// sensor noise from being blown up to a full-scale direction. The stored pairs (PKB, EKB, records)
/// keep the scaled pattern: the encoding is applied on the way into the network, so one EKB can be
/// retrained under either.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum InputEncoding {
    /// The scaled pattern (the paper).
    #[default]
    Scaled,
    /// Off-axis load direction plus fz (see the type's docs).
    Direction {
        /// Smallest normaliser, fraction of the range, in (0, 1].
        floor: f64,
    },
}

impl InputEncoding {
    /// The network input for scaled pattern `p`.
    pub fn encode(&self, p: &[f64; 6]) -> [f64; 6] {
        match *self {
            InputEncoding::Scaled => *p,
            InputEncoding::Direction { floor } => {
                let v = p.map(|x| 2.0 * (x - 0.5));
                let largest = [0, 1, 3, 4, 5].iter().fold(floor, |m, &i| m.max(v[i].abs()));
                let mut out = *p;
                for i in [0, 1, 3, 4, 5] {
                    // |v_i| <= largest, so the result stays in [0, 1].
                    out[i] = (0.5 + 0.5 * v[i] / largest).clamp(0.0, 1.0);
                }
                out
            }
        }
    }
}

/// Validated pattern-motion selection thresholds (section 6.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SelectionConfig {
    /// Learn when F_after < ratio * F_before (eq. 1, paper 0.1).
    pub learning_ratio: f64,
    /// Error zone: F >= F_limit, N-equivalent.
    pub force_limit_n: f64,
    /// Free space: F_before below this, N-equivalent: never learned.
    pub free_space_threshold_n: f64,
}

/// Validated insertion loop settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct InsertionConfig {
    /// Net Z- steps (Z- minus Z+) that end an insertion (paper 50).
    pub end_condition_z_steps: usize,
    /// Motions before the insertion is declared failed.
    pub step_budget: usize,
    /// Settle delay after every motion.
    pub settle_delay: std::time::Duration,
    /// A commanded pose visited this many times is a limit cycle (0: not detected).
    pub limit_cycle_visits: usize,
    /// Lift-and-retry recoveries (limit cycle, error zone) before the insertion stops.
    pub recovery_attempts: usize,
    /// Z+ primitive steps of one recovery lift.
    pub recovery_lift_steps: usize,
}

/// Validated decision-policy settings (see [`crate::policy`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PolicyConfig {
    /// The policy.
    pub kind: PolicyKind,
    /// Halve a step that reverses the previous one on its axis.
    pub refine_steps: bool,
    /// Refine angular steps too.
    pub refine_angular: bool,
    /// Smallest refined step, fraction of the primitive step, in (0, 1].
    pub min_step_fraction: f64,
    /// Consecutive Z- steps that restore full steps.
    pub refine_reset_z_steps: usize,
    /// Never command a motion back to a pose visited in this insertion.
    pub avoid_revisits: bool,
    /// Skip misleading learned categories.
    pub prune_misleading: bool,
    /// Misleading recalls before a learned category can be pruned.
    pub prune_min_failures: u32,
    /// A recall helped when F_after < this ratio x F_before (1: any fall of F; eq. 1's ratio: the
    /// relief that earned the pair).
    pub prune_confirm_ratio: f64,
    /// Which pairs are offered to the selection module.
    pub learn: LearnRule,
    /// Recall a learned category's motion at the step size that earned it.
    pub recall_step_fraction: bool,
    /// Recall a learned category only within this many net Z- steps of where it was learned
    /// (0: anywhere).
    pub recall_depth_window: usize,
    /// Recall a learned category only where the reading's component along its motion's axis has
    /// the sign of the category's box (see [`crate::Knowledge::load_sign_agrees`]).
    pub recall_sign_check: bool,
    /// Explored rotations turn with the moment last felt in contact about their axis when it is
    /// at least this many N m (0: off; see [`crate::ExploringNnc`]).
    pub turn_with_moment_nm: f64,
    /// In contact, insert (Z-) whenever |fz| is less than this fraction of the lateral load
    /// (0: off; see [`crate::ExploringNnc`]).
    pub slide_axial_ratio: f64,
    /// In contact, on a mostly axial load, turn about Z with a moment |mz| of at least this many
    /// N m (0: off; see [`crate::ExploringNnc`]).
    pub twist_moment_nm: f64,
}

/// Validated teaching procedure settings (section 5.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TeachConfig {
    /// Push in primitive steps until |component| / range reaches this.
    pub target_fraction: f64,
    /// Most pushing steps per pattern.
    pub max_push_steps: usize,
    /// Partial insertion depth for the in-hole patterns, linear steps.
    pub insert_depth_steps: usize,
    /// Distance from the hole axis to the pressed spot on the top face, m.
    pub beside_hole_m: f64,
}

/// The validated controller configuration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NncConfig {
    sensor: SensorConfig,
    network: NetworkConfig,
    selection: SelectionConfig,
    steps: StepSizes,
    insertion: InsertionConfig,
    teach: TeachConfig,
    policy: PolicyConfig,
    safety: SafetyLimits,
}

impl Default for NncConfig {
    fn default() -> Self {
        NncConfig::from_raw(RawConfig::default()).expect("the defaults are valid")
    }
}

fn check(key: &'static str, value: f64, ok: bool, reason: &'static str) -> Result<f64, ConfigError> {
    if value.is_finite() && ok {
        Ok(value)
    } else {
        Err(ConfigError::Invalid { key, value: value.to_string(), reason })
    }
}

fn check_count(key: &'static str, value: usize, reason: &'static str) -> Result<usize, ConfigError> {
    if value > 0 { Ok(value) } else { Err(ConfigError::Invalid { key, value: value.to_string(), reason }) }
}

/// `[safety]` validated: defaults from the sensor ([`SafetyLimits::defaults_for`]), every limit
/// below the sensor's range, and room for what the controller itself commands (its primitive
/// steps, and the descent of the end condition inside the box).
fn safety_limits(
    r: &RawSafety,
    sensor: &SensorConfig,
    steps: &StepSizes,
    ins: &InsertionConfig,
) -> Result<SafetyLimits, ConfigError> {
    let spec = sensor.spec();
    let d = SafetyLimits::defaults_for(&spec);
    let m = &d.motion;
    let limits = SafetyLimits {
        max_force_n: r.max_force_n.unwrap_or(d.max_force_n),
        max_force_component_n: r.max_force_component_n.unwrap_or(d.max_force_component_n),
        max_moment_component_nm: r.max_moment_component_nm.unwrap_or(d.max_moment_component_nm),
        motion: MotionBounds {
            max_step_m: r.max_step_mm.map_or(m.max_step_m, |v| v * 1e-3),
            max_step_rad: r.max_step_deg.map_or(m.max_step_rad, f64::to_radians),
            max_travel_m: r.workspace_mm.map_or(m.max_travel_m, |v| v.map(|x| x * 1e-3)),
            max_travel_rad: r.workspace_deg.map_or(m.max_travel_rad, |v| v.map(f64::to_radians)),
        },
    };
    let m = &limits.motion;
    check("safety.max_force_n", limits.max_force_n, limits.max_force_n > 0.0, "must be > 0")?;
    let (f, t) = (limits.max_force_component_n, limits.max_moment_component_nm);
    check(
        "safety.max_force_component_n",
        f,
        f > 0.0 && f < spec.force_range_n,
        "must be > 0 and below sensor.force_range_n",
    )?;
    check(
        "safety.max_moment_component_nm",
        t,
        t > 0.0 && t < spec.torque_range_nm,
        "must be > 0 and below sensor.torque_range_nm",
    )?;
    for v in m.max_travel_m {
        check("safety.workspace_mm", v * 1e3, v > 0.0, "every half-width must be > 0")?;
    }
    for v in m.max_travel_rad {
        check("safety.workspace_deg", v.to_degrees(), v > 0.0, "every bound must be > 0")?;
    }
    check(
        "safety.max_step_mm",
        m.max_step_m * 1e3,
        m.max_step_m >= steps.linear_m(),
        "must be at least motion.linear_step_mm",
    )?;
    check(
        "safety.max_step_deg",
        m.max_step_rad.to_degrees(),
        m.max_step_rad >= steps.angular_rad(),
        "must be at least motion.angular_step_deg",
    )?;
    let descent_m = ins.end_condition_z_steps as f64 * steps.linear_m();
    check(
        "safety.workspace_mm",
        m.max_travel_m[2] * 1e3,
        m.max_travel_m[2] > descent_m,
        "its z must exceed the descent of the end condition (insertion.end_condition_z_steps x motion.linear_step_mm)",
    )?;
    // Everything `validate` checks has been checked above with the key's name.
    limits.validate(&spec).map_err(|e| ConfigError::Invalid {
        key: "safety",
        value: e.to_string(),
        reason: "invalid safety limits",
    })?;
    Ok(limits)
}

impl NncConfig {
    /// Parses and validates TOML text.
    ///
    /// # Errors
    /// [`ConfigError::Parse`] (syntax, unknown key, wrong type) or [`ConfigError::Invalid`].
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        Self::parse(text, "<string>")
    }

    /// Reads, parses and validates a TOML file.
    ///
    /// # Errors
    /// As [`NncConfig::from_toml_str`], plus [`ConfigError::Io`].
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| ConfigError::Io { path: path.display().to_string(), source })?;
        Self::parse(&text, &path.display().to_string())
    }

    fn parse(text: &str, origin: &str) -> Result<Self, ConfigError> {
        let raw: RawConfig = toml::from_str(text)
            .map_err(|e| ConfigError::Parse { origin: origin.to_string(), message: e.to_string() })?;
        Self::from_raw(raw)
    }

    /// Validates a raw configuration, filling defaults.
    ///
    /// # Errors
    /// [`ConfigError::Invalid`] naming the first bad key.
    pub fn from_raw(raw: RawConfig) -> Result<Self, ConfigError> {
        let s = &raw.sensor;
        let force_range_n = check(
            "sensor.force_range_n",
            s.force_range_n.unwrap_or(paper::SENSOR_RANGE_N),
            s.force_range_n.unwrap_or(paper::SENSOR_RANGE_N) > 0.0,
            "must be > 0",
        )?;
        let t = s.torque_range_nm.unwrap_or(DEFAULT_TORQUE_RANGE_NM);
        let torque_range_nm = check("sensor.torque_range_nm", t, t > 0.0, "must be > 0")?;
        let tool = s.tool_length_m.unwrap_or(DEFAULT_TOOL_LENGTH_M);
        let tool_length_m = check("sensor.tool_length_m", tool, (0.0..=1.0).contains(&tool), "must be in [0, 1] m")?;
        let sensor = SensorConfig { force_range_n, torque_range_nm, tare: s.tare.unwrap_or(false), tool_length_m };

        let n = &raw.network;
        let unit = |key, v: f64| check(key, v, (0.0..=1.0).contains(&v), "must be in [0, 1]");
        let network = NetworkConfig {
            rho_a_bar: unit("network.rho_a_bar", n.rho_a_bar.unwrap_or(DEFAULT_RHO_A_BAR))?,
            rho_map: unit("network.rho_map", n.rho_map.unwrap_or(paper::RHO_MAP))?,
            rho_b: unit("network.rho_b", n.rho_b.unwrap_or(paper::RHO_B))?,
            beta: {
                let b = n.beta.unwrap_or(1.0);
                check("network.beta", b, b > 0.0 && b <= 1.0, "must be in (0, 1]")?
            },
            alpha: {
                let a = n.alpha.unwrap_or(0.001);
                check("network.alpha", a, a > 0.0, "must be > 0")?
            },
            match_tracking_epsilon: {
                let e = n.match_tracking_epsilon.unwrap_or(0.001);
                check("network.match_tracking_epsilon", e, e > 0.0 && e < 1.0, "MT+ needs 0 < epsilon < 1")?
            },
            input: {
                let floor = n.direction_floor.unwrap_or(DEFAULT_DIRECTION_FLOOR);
                let floor = check("network.direction_floor", floor, floor > 0.0 && floor <= 1.0, "must be in (0, 1]")?;
                match n.input.unwrap_or(InputKind::Scaled) {
                    InputKind::Scaled => InputEncoding::Scaled,
                    InputKind::Direction => InputEncoding::Direction { floor },
                }
            },
        };

        let sel = &raw.selection;
        let ratio = sel.learning_ratio.unwrap_or(paper::LEARNING_RATIO);
        let ratio = check("selection.learning_ratio", ratio, ratio > 0.0 && ratio < 1.0, "must be in (0, 1)")?;
        let frac = sel.force_limit_fraction.unwrap_or(0.8);
        let frac = check(
            "selection.force_limit_fraction",
            frac,
            frac > 0.0 && frac <= 1.0,
            "must be in (0, 1]: F_limit cannot exceed the sensor range",
        )?;
        let force_limit_n = frac * force_range_n;
        let free = sel.free_space_threshold_n.unwrap_or(DEFAULT_FREE_SPACE_N);
        let free = check(
            "selection.free_space_threshold_n",
            free,
            free >= 0.0 && free < force_limit_n,
            "must be >= 0 and below F_limit",
        )?;
        let selection = SelectionConfig { learning_ratio: ratio, force_limit_n, free_space_threshold_n: free };

        let m = &raw.motion;
        let lin = m.linear_step_mm.unwrap_or(0.5);
        let lin = check("motion.linear_step_mm", lin, lin > 0.0 && lin <= 5.0, "must be in (0, 5] mm")?;
        let ang = m.angular_step_deg.unwrap_or(0.5);
        let ang = check("motion.angular_step_deg", ang, ang > 0.0 && ang <= 5.0, "must be in (0, 5] degrees")?;
        let steps = StepSizes::new(lin * 1e-3, ang.to_radians())?;
        let settle = m.settle_delay_s.unwrap_or(0.0);
        let settle = check("motion.settle_delay_s", settle, (0.0..=60.0).contains(&settle), "must be in [0, 60] s")?;

        let i = &raw.insertion;
        let end = check_count(
            "insertion.end_condition_z_steps",
            i.end_condition_z_steps.unwrap_or(paper::END_CONDITION_Z_STEPS),
            "must be > 0",
        )?;
        let budget = check_count("insertion.step_budget", i.step_budget.unwrap_or(300), "must be > 0")?;
        if budget < end {
            return Err(ConfigError::Invalid {
                key: "insertion.step_budget",
                value: budget.to_string(),
                reason: "must be at least insertion.end_condition_z_steps",
            });
        }
        let visits = i.limit_cycle_visits.unwrap_or(DEFAULT_LIMIT_CYCLE_VISITS);
        if visits == 1 {
            return Err(ConfigError::Invalid {
                key: "insertion.limit_cycle_visits",
                value: visits.to_string(),
                reason: "must be 0 (off) or at least 2: every pose is visited once",
            });
        }
        let recovery_attempts = i.recovery_attempts.unwrap_or(DEFAULT_RECOVERY_ATTEMPTS);
        if recovery_attempts > 100 {
            return Err(ConfigError::Invalid {
                key: "insertion.recovery_attempts",
                value: recovery_attempts.to_string(),
                reason: "must be at most 100",
            });
        }
        let lift = check_count("insertion.recovery_lift_steps", i.recovery_lift_steps.unwrap_or(6), "must be > 0")?;
        if lift > 200 {
            return Err(ConfigError::Invalid {
                key: "insertion.recovery_lift_steps",
                value: lift.to_string(),
                reason: "must be at most 200",
            });
        }
        let insertion = InsertionConfig {
            end_condition_z_steps: end,
            step_budget: budget,
            settle_delay: std::time::Duration::from_secs_f64(settle),
            limit_cycle_visits: visits,
            recovery_attempts,
            recovery_lift_steps: lift,
        };

        let p = &raw.policy;
        let min_frac = p.min_step_fraction.unwrap_or(0.125);
        let min_step_fraction =
            check("policy.min_step_fraction", min_frac, (0.01..=1.0).contains(&min_frac), "must be in [0.01, 1]")?;
        let policy = PolicyConfig {
            kind: p.kind.unwrap_or(PolicyKind::Exploring),
            refine_steps: p.refine_steps.unwrap_or(true),
            refine_angular: p.refine_angular.unwrap_or(false),
            min_step_fraction,
            refine_reset_z_steps: check_count(
                "policy.refine_reset_z_steps",
                p.refine_reset_z_steps.unwrap_or(3),
                "must be > 0",
            )?,
            avoid_revisits: p.avoid_revisits.unwrap_or(true),
            prune_misleading: p.prune_misleading.unwrap_or(true),
            prune_min_failures: {
                let f = p.prune_min_failures.unwrap_or(2);
                if f == 0 {
                    return Err(ConfigError::Invalid {
                        key: "policy.prune_min_failures",
                        value: f.to_string(),
                        reason: "must be > 0",
                    });
                }
                f
            },
            prune_confirm_ratio: {
                let r = p.prune_confirm_ratio.unwrap_or(1.0);
                check("policy.prune_confirm_ratio", r, r > 0.0 && r <= 1.0, "must be in (0, 1]")?
            },
            learn: p.learn.unwrap_or(LearnRule::Alternatives),
            recall_step_fraction: p.recall_step_fraction.unwrap_or(false),
            recall_depth_window: {
                let w = p.recall_depth_window.unwrap_or(DEFAULT_RECALL_DEPTH_WINDOW);
                if w > 1000 {
                    return Err(ConfigError::Invalid {
                        key: "policy.recall_depth_window",
                        value: w.to_string(),
                        reason: "must be at most 1000 steps",
                    });
                }
                w
            },
            recall_sign_check: p.recall_sign_check.unwrap_or(true),
            turn_with_moment_nm: {
                let m = p.turn_with_moment_nm.unwrap_or(0.03);
                check("policy.turn_with_moment_nm", m, m >= 0.0, "must be >= 0 (N m; 0 = off)")?
            },
            slide_axial_ratio: {
                let r = p.slide_axial_ratio.unwrap_or(DEFAULT_SLIDE_AXIAL_RATIO);
                check("policy.slide_axial_ratio", r, (0.0..1.0).contains(&r), "must be in [0, 1) (0 = off)")?
            },
            twist_moment_nm: {
                let m = p.twist_moment_nm.unwrap_or(DEFAULT_TWIST_MOMENT_NM);
                check("policy.twist_moment_nm", m, m >= 0.0, "must be >= 0 (N m; 0 = off)")?
            },
        };

        let t = &raw.teach;
        let target = t.target_fraction.unwrap_or(DEFAULT_TEACH_FRACTION);
        let target = check(
            "teach.target_fraction",
            target,
            target > 0.0 && target < frac,
            "must be > 0 and below selection.force_limit_fraction",
        )?;
        let beside = t.beside_hole_mm.unwrap_or(35.0);
        let beside = check("teach.beside_hole_mm", beside, beside > 0.0 && beside <= 200.0, "must be in (0, 200] mm")?;
        let teach = TeachConfig {
            target_fraction: target,
            max_push_steps: check_count("teach.max_push_steps", t.max_push_steps.unwrap_or(100), "must be > 0")?,
            insert_depth_steps: check_count(
                "teach.insert_depth_steps",
                t.insert_depth_steps.unwrap_or(20),
                "must be > 0",
            )?,
            beside_hole_m: beside * 1e-3,
        };
        let safety = safety_limits(&raw.safety, &sensor, &steps, &insertion)?;
        Ok(NncConfig { sensor, network, selection, steps, insertion, teach, policy, safety })
    }

    /// The hard safety limits every cell is opened with (`[safety]`).
    pub fn safety(&self) -> &SafetyLimits {
        &self.safety
    }

    /// The sensor this configuration scales by, for checking against the cell's.
    pub fn sensor_spec(&self) -> SensorSpec {
        self.sensor.spec()
    }

    /// Sensor scaling.
    pub fn sensor(&self) -> &SensorConfig {
        &self.sensor
    }
    /// Network parameters.
    pub fn network(&self) -> &NetworkConfig {
        &self.network
    }
    /// Selection thresholds.
    pub fn selection(&self) -> &SelectionConfig {
        &self.selection
    }
    /// Primitive motion step sizes.
    pub fn steps(&self) -> &StepSizes {
        &self.steps
    }
    /// Insertion loop settings.
    pub fn insertion(&self) -> &InsertionConfig {
        &self.insertion
    }
    /// Teaching settings.
    pub fn teach(&self) -> &TeachConfig {
        &self.teach
    }
    /// Decision-policy settings.
    pub fn policy(&self) -> &PolicyConfig {
        &self.policy
    }

    /// The paper's controller (`configs/paper.toml`, embedded): the NNC of sections 5-7 with the
    /// paper's parameters, no exploration, no step refinement, no limit-cycle detection.
    pub fn paper() -> Self {
        Self::from_toml_str(PAPER_TOML).expect("configs/paper.toml is valid")
    }

    /// The configuration file that gives this configuration, with every key written out: what a
    /// record stores so that a run can be traced back and repeated (`--config` of the TOML of it
    /// gives the same configuration, to rounding of the mm/degree and fraction keys).
    pub fn to_raw(&self) -> RawConfig {
        let (s, n, sel, ins, t, p) =
            (&self.sensor, &self.network, &self.selection, &self.insertion, &self.teach, &self.policy);
        RawConfig {
            sensor: RawSensor {
                force_range_n: Some(s.force_range_n),
                torque_range_nm: Some(s.torque_range_nm),
                tare: Some(s.tare),
                tool_length_m: Some(s.tool_length_m),
            },
            network: RawNetwork {
                rho_a_bar: Some(n.rho_a_bar),
                rho_map: Some(n.rho_map),
                rho_b: Some(n.rho_b),
                beta: Some(n.beta),
                alpha: Some(n.alpha),
                match_tracking_epsilon: Some(n.match_tracking_epsilon),
                input: Some(match n.input {
                    InputEncoding::Scaled => InputKind::Scaled,
                    InputEncoding::Direction { .. } => InputKind::Direction,
                }),
                direction_floor: Some(match n.input {
                    InputEncoding::Direction { floor } => floor,
                    InputEncoding::Scaled => DEFAULT_DIRECTION_FLOOR,
                }),
            },
            selection: RawSelection {
                learning_ratio: Some(sel.learning_ratio),
                force_limit_fraction: Some(sel.force_limit_n / s.force_range_n),
                free_space_threshold_n: Some(sel.free_space_threshold_n),
            },
            motion: RawMotion {
                linear_step_mm: Some(self.steps.linear_m() * 1e3),
                angular_step_deg: Some(self.steps.angular_rad().to_degrees()),
                settle_delay_s: Some(ins.settle_delay.as_secs_f64()),
            },
            insertion: RawInsertion {
                end_condition_z_steps: Some(ins.end_condition_z_steps),
                step_budget: Some(ins.step_budget),
                limit_cycle_visits: Some(ins.limit_cycle_visits),
                recovery_attempts: Some(ins.recovery_attempts),
                recovery_lift_steps: Some(ins.recovery_lift_steps),
            },
            teach: RawTeach {
                target_fraction: Some(t.target_fraction),
                max_push_steps: Some(t.max_push_steps),
                insert_depth_steps: Some(t.insert_depth_steps),
                beside_hole_mm: Some(t.beside_hole_m * 1e3),
            },
            policy: RawPolicy {
                kind: Some(p.kind),
                refine_steps: Some(p.refine_steps),
                refine_angular: Some(p.refine_angular),
                min_step_fraction: Some(p.min_step_fraction),
                refine_reset_z_steps: Some(p.refine_reset_z_steps),
                avoid_revisits: Some(p.avoid_revisits),
                prune_misleading: Some(p.prune_misleading),
                prune_min_failures: Some(p.prune_min_failures),
                prune_confirm_ratio: Some(p.prune_confirm_ratio),
                recall_step_fraction: Some(p.recall_step_fraction),
                recall_depth_window: Some(p.recall_depth_window),
                recall_sign_check: Some(p.recall_sign_check),
                turn_with_moment_nm: Some(p.turn_with_moment_nm),
                slide_axial_ratio: Some(p.slide_axial_ratio),
                twist_moment_nm: Some(p.twist_moment_nm),
                learn: Some(p.learn),
            },
            safety: {
                let l = &self.safety;
                let m = &l.motion;
                RawSafety {
                    max_force_n: Some(l.max_force_n),
                    max_force_component_n: Some(l.max_force_component_n),
                    max_moment_component_nm: Some(l.max_moment_component_nm),
                    workspace_mm: Some(m.max_travel_m.map(|v| v * 1e3)),
                    workspace_deg: Some(m.max_travel_rad.map(f64::to_degrees)),
                    max_step_mm: Some(m.max_step_m * 1e3),
                    max_step_deg: Some(m.max_step_rad.to_degrees()),
                }
            },
        }
    }

    /// A copy with learning-loop settings replaced (used by tests and the CLI).
    pub fn with_insertion(mut self, insertion: InsertionConfig) -> Self {
        self.insertion = insertion;
        self
    }
}

/// `configs/paper.toml`: the paper's profile.
pub const PAPER_TOML: &str = include_str!("../../../configs/paper.toml");
/// Default baseline ARTa vigilance: 0.999 keeps every learned pair a category of its own (the
/// paper's 0.2 lets learned chamfer grazes grow the PKB's boxes toward zero load; see
/// docs/EXPERIMENTS.md).
pub const DEFAULT_RHO_A_BAR: f64 = 0.999;
/// Default floor of the `direction` ARTa input: 0.02 of the ranges, 1.3 N or 0.11 N m (a tenth of
/// the 0.5 mm step's typical contact load).
pub const DEFAULT_DIRECTION_FLOOR: f64 = 0.02;
/// Default axial-to-lateral load ratio below which a contact is a wall to slide along
/// (`policy.slide_axial_ratio`): between the friction coefficient (0.3: a wall, where the axial
/// load is the friction) and 1 (the 45-degree chamfer); see [`crate::ExploringNnc`].
pub const DEFAULT_SLIDE_AXIAL_RATIO: f64 = 0.5;
/// Default smallest moment about the insertion axis that turns the peg on a mostly axial load
/// (`policy.twist_moment_nm`): above the moments about the axis that the contacts of a peg that
/// is not turned read (at 0.03 N m the twist fired on those and cost the lateral campaigns
/// motions), a tenth of the 0.53 N m of the PKB's own Rz patterns; see [`crate::ExploringNnc`]
/// and docs/EXPERIMENTS.md.
pub const DEFAULT_TWIST_MOMENT_NM: f64 = 0.05;
/// Default depth window of a learned category's recall, net Z- steps.
pub const DEFAULT_RECALL_DEPTH_WINDOW: usize = 8;
/// Default visits of one commanded pose that make a limit cycle.
pub const DEFAULT_LIMIT_CYCLE_VISITS: usize = 3;
/// Default lift-and-retry recoveries.
pub const DEFAULT_RECOVERY_ATTEMPTS: usize = 2;

/// Default free-space threshold on F, N-equivalent (see `configs/default.toml`).
pub const DEFAULT_FREE_SPACE_N: f64 = 3.3;
/// Default teaching target (fraction of the range): the first reading in which the constraint
/// clearly answers a primitive motion (see [`crate::teach`]).
pub const DEFAULT_TEACH_FRACTION: f64 = 0.05;
/// Default sensor-to-TCP distance, m: the simulator's 68 mm gripper plus the 32 mm peg.
pub const DEFAULT_TOOL_LENGTH_M: f64 = 0.1;

#[cfg(test)]
mod tests {
    use super::*;

    fn invalid(toml: &str) -> &'static str {
        match NncConfig::from_toml_str(toml) {
            Err(ConfigError::Invalid { key, .. }) => key,
            other => panic!("expected an invalid value, got {other:?}"),
        }
    }

    #[test]
    fn the_paper_profile_has_the_papers_values() {
        let c = NncConfig::paper();
        assert_eq!(c.policy().kind, PolicyKind::Paper);
        assert_eq!(c.insertion().limit_cycle_visits, 0);
        assert_eq!(c.insertion().recovery_attempts, 0);
        assert_eq!(c.network().rho_a_bar, 0.2);
        assert_eq!(c.network().rho_map, 0.7);
        assert_eq!(c.network().rho_b, 0.9);
        assert_eq!(c.network().beta, 1.0);
        assert_eq!(c.selection().learning_ratio, 0.1);
        assert_eq!(c.insertion().end_condition_z_steps, 50);
        assert!((c.steps().linear_m() - 0.5e-3).abs() < 1e-15);
        assert!((c.sensor().force_range_n() - 66.723).abs() < 1e-3);
    }

    #[test]
    fn shipped_default_toml_equals_the_defaults() {
        let text = include_str!("../../../configs/default.toml");
        assert_eq!(NncConfig::from_toml_str(text).unwrap(), NncConfig::default());
    }

    #[test]
    fn the_written_out_configuration_reads_back_as_the_same() {
        for c in [NncConfig::default(), NncConfig::paper()] {
            let raw = c.to_raw();
            let text = toml::to_string(&raw).unwrap();
            let back = NncConfig::from_toml_str(&text).unwrap();
            // Exact for every key stored as given; the derived SI values to rounding.
            assert_eq!(back.network, c.network);
            assert_eq!(back.policy, c.policy);
            assert_eq!(back.insertion, c.insertion);
            assert!((back.safety.max_force_component_n - c.safety.max_force_component_n).abs() < 1e-12);
            assert!((back.safety.motion.max_travel_m[2] - c.safety.motion.max_travel_m[2]).abs() < 1e-15);
            assert!((back.selection.force_limit_n - c.selection.force_limit_n).abs() < 1e-12);
            assert!((back.steps.linear_m() - c.steps.linear_m()).abs() < 1e-15);
            assert!((back.steps.angular_rad() - c.steps.angular_rad()).abs() < 1e-15);
            assert_eq!(back.to_raw().network.rho_a_bar, raw.network.rho_a_bar);
        }
    }

    #[test]
    fn rejects_unknown_top_level_table() {
        assert!(matches!(NncConfig::from_toml_str("[netwrok]\nrho_b = 0.9\n"), Err(ConfigError::Parse { .. })));
    }

    #[test]
    fn rejects_unknown_key_in_a_table() {
        let e = NncConfig::from_toml_str("[network]\nrho_c = 0.9\n").unwrap_err();
        assert!(e.to_string().contains("rho_c"), "{e}");
    }

    #[test]
    fn rejects_wrong_type() {
        assert!(matches!(NncConfig::from_toml_str("[network]\nrho_b = \"high\"\n"), Err(ConfigError::Parse { .. })));
    }

    #[test]
    fn rejects_rho_a_bar_above_one() {
        assert_eq!(invalid("[network]\nrho_a_bar = 1.5\n"), "network.rho_a_bar");
    }
    #[test]
    fn rejects_negative_rho_map() {
        assert_eq!(invalid("[network]\nrho_map = -0.1\n"), "network.rho_map");
    }
    #[test]
    fn rejects_nan_rho_b() {
        assert_eq!(invalid("[network]\nrho_b = nan\n"), "network.rho_b");
    }
    #[test]
    fn rejects_zero_beta() {
        assert_eq!(invalid("[network]\nbeta = 0.0\n"), "network.beta");
    }
    #[test]
    fn rejects_zero_alpha() {
        assert_eq!(invalid("[network]\nalpha = 0.0\n"), "network.alpha");
    }
    #[test]
    fn rejects_non_positive_epsilon() {
        assert_eq!(invalid("[network]\nmatch_tracking_epsilon = 0.0\n"), "network.match_tracking_epsilon");
    }
    #[test]
    fn rejects_learning_ratio_of_one() {
        assert_eq!(invalid("[selection]\nlearning_ratio = 1.0\n"), "selection.learning_ratio");
    }
    #[test]
    fn rejects_force_limit_beyond_the_range() {
        assert_eq!(invalid("[selection]\nforce_limit_fraction = 1.2\n"), "selection.force_limit_fraction");
    }
    #[test]
    fn rejects_safety_limits_the_sensor_or_the_controller_cannot_live_with() {
        // At the range: it could never trip before saturation.
        assert_eq!(invalid("[safety]\nmax_force_component_n = 66.7233242289075\n"), "safety.max_force_component_n");
        assert_eq!(invalid("[safety]\nmax_moment_component_nm = -1.0\n"), "safety.max_moment_component_nm");
        // Below the primitive step: every motion would be refused.
        assert_eq!(invalid("[safety]\nmax_step_mm = 0.4\n"), "safety.max_step_mm");
        assert_eq!(invalid("[safety]\nmax_step_deg = nan\n"), "safety.max_step_deg");
        // The box must hold the descent of the end condition (50 x 0.5 mm).
        assert_eq!(invalid("[safety]\nworkspace_mm = [10.0, 10.0, 20.0]\n"), "safety.workspace_mm");
        assert_eq!(invalid("[safety]\nworkspace_deg = [15.0, 0.0, 15.0]\n"), "safety.workspace_deg");
        // The defaults follow the sensor: a smaller sensor gets limits below its own range.
        let c = NncConfig::from_toml_str("[sensor]\nforce_range_n = 30.0\n").unwrap();
        assert!((c.safety().max_force_component_n - 28.5).abs() < 1e-12);
    }

    #[test]
    fn rejects_free_space_threshold_above_the_limit() {
        assert_eq!(invalid("[selection]\nfree_space_threshold_n = 100.0\n"), "selection.free_space_threshold_n");
    }
    #[test]
    fn rejects_zero_force_range() {
        assert_eq!(invalid("[sensor]\nforce_range_n = 0.0\n"), "sensor.force_range_n");
    }
    #[test]
    fn rejects_negative_torque_range() {
        assert_eq!(invalid("[sensor]\ntorque_range_nm = -1.0\n"), "sensor.torque_range_nm");
    }
    #[test]
    fn rejects_negative_tool_length() {
        assert_eq!(invalid("[sensor]\ntool_length_m = -0.1\n"), "sensor.tool_length_m");
    }
    #[test]
    fn rejects_zero_linear_step() {
        assert_eq!(invalid("[motion]\nlinear_step_mm = 0.0\n"), "motion.linear_step_mm");
    }
    #[test]
    fn rejects_huge_angular_step() {
        assert_eq!(invalid("[motion]\nangular_step_deg = 90.0\n"), "motion.angular_step_deg");
    }
    #[test]
    fn rejects_negative_settle_delay() {
        assert_eq!(invalid("[motion]\nsettle_delay_s = -1.0\n"), "motion.settle_delay_s");
    }
    #[test]
    fn rejects_zero_end_condition() {
        assert_eq!(invalid("[insertion]\nend_condition_z_steps = 0\n"), "insertion.end_condition_z_steps");
    }
    #[test]
    fn rejects_budget_below_the_end_condition() {
        assert_eq!(invalid("[insertion]\nstep_budget = 10\n"), "insertion.step_budget");
    }
    #[test]
    fn rejects_teach_target_above_the_limit() {
        assert_eq!(invalid("[teach]\ntarget_fraction = 0.9\n"), "teach.target_fraction");
    }
    #[test]
    fn rejects_zero_push_steps() {
        assert_eq!(invalid("[teach]\nmax_push_steps = 0\n"), "teach.max_push_steps");
    }
    #[test]
    fn rejects_zero_insert_depth() {
        assert_eq!(invalid("[teach]\ninsert_depth_steps = 0\n"), "teach.insert_depth_steps");
    }
    #[test]
    fn rejects_beside_hole_of_zero() {
        assert_eq!(invalid("[teach]\nbeside_hole_mm = 0.0\n"), "teach.beside_hole_mm");
    }
}
