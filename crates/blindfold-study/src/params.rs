//! What a study runs: [`StudySpec`] as given, validated by [`StudySpec::check`] into
//! [`StudyParams`], the only form [`crate::run_study`] accepts.

use crate::errors::StudyError;
use blindfold_core::Geometry;
use blindfold_nnc::spiral::{SpiralConfig, SpiralSpec};
use blindfold_nnc::{NncConfig, RandomSpec};
use blindfold_sim::SimConfig;
use serde::{Deserialize, Serialize};

/// One arm of a study: a controller and whether it learns during training.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ArmKind {
    /// The PKB alone: the default controller with learning off throughout (the baseline that
    /// tells what the learning buys).
    Pkb,
    /// The paper's NNC ([`NncConfig::paper`]), learning on during training.
    Paper,
    /// The default controller (the study's `default_config`), learning on during training.
    Default,
    /// The spiral-search baseline of industrial force control ([`blindfold_nnc::spiral`]),
    /// through the same insertion loop with the `default_config`'s steps, budget and safety; it
    /// learns nothing, so its curve is flat.
    Spiral,
}

impl ArmKind {
    /// Every arm.
    pub const ALL: [ArmKind; 4] = [ArmKind::Pkb, ArmKind::Paper, ArmKind::Default, ArmKind::Spiral];

    /// The arms a study runs when none are named: the three NNC profiles.
    pub const DEFAULT: [ArmKind; 3] = [ArmKind::Pkb, ArmKind::Paper, ArmKind::Default];

    /// The arm's name (`pkb`, `paper`, `default`, `spiral`).
    pub fn name(self) -> &'static str {
        match self {
            ArmKind::Pkb => "pkb",
            ArmKind::Paper => "paper",
            ArmKind::Default => "default",
            ArmKind::Spiral => "spiral",
        }
    }
}

impl std::str::FromStr for ArmKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        ArmKind::ALL
            .into_iter()
            .find(|a| a.name() == s)
            .ok_or_else(|| format!("unknown arm `{s}` (expected one of: pkb, paper, default, spiral)"))
    }
}

/// An arm with its full controller configuration, as recorded in the study.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Arm {
    /// Which arm.
    pub kind: ArmKind,
    /// Whether training insertions learn (test insertions never do).
    pub learning: bool,
    /// The controller (for `spiral`: the loop's steps, budget and safety limits).
    pub config: NncConfig,
    /// The spiral search (the `spiral` arm only).
    pub spiral: Option<SpiralConfig>,
}

/// The task distribution, at the user's units (mm, degrees, N): what
/// [`blindfold_nnc::Protocol::random_with`] draws (offset, orientation), which parts, and the
/// physical knobs that live in the simulator's configuration. The defaults are the random protocol
/// of `blindfold campaign`; a knob left `None` keeps the simulator configuration's value.
/// [`StudySpec::check`] writes the knobs into the study's simulator configuration (SI), which the
/// record carries in full.
///
/// Also the `[task]` section of a study file ([`StudyFile`]): every key optional, unknown keys
/// rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TaskSpec {
    /// The parts drawn, uniformly (default all three). With all three the draws are those of the
    /// campaign's random protocol; with fewer, each trial's parts (and orientation error) come
    /// from a stream of their own.
    pub geometries: Vec<Geometry>,
    /// Offsets uniform in the disc of this radius, mm.
    pub max_offset_mm: f64,
    /// Orientation errors uniform in `[-D, D]` degrees (square and radiused-square pegs).
    pub max_rz_deg: f64,
    /// Robot positioning noise: standard deviation per axis of every increment, mm.
    pub position_noise_mm: Option<f64>,
    /// Sensor noise: standard deviation of each force component, N.
    pub sensor_noise_n: Option<f64>,
    /// Sensor noise: standard deviation of each torque component, N m.
    pub sensor_noise_nm: Option<f64>,
    /// Sensor bias: standard deviation of a per-trial zero offset of each force component, N.
    pub sensor_bias_n: Option<f64>,
    /// Sensor bias: standard deviation of a per-trial zero offset of each torque component, N m.
    pub sensor_bias_nm: Option<f64>,
    /// Coulomb friction drawn per trial, uniform in `[lo, hi]` (`None`: the simulator's, fixed).
    pub friction: Option<[f64; 2]>,
    /// Clearance of the hole on the diameter/side, mm.
    pub clearance_mm: Option<f64>,
}

impl Default for TaskSpec {
    fn default() -> Self {
        let r = RandomSpec::default();
        TaskSpec {
            geometries: Geometry::ALL.to_vec(),
            max_offset_mm: r.max_offset_mm,
            max_rz_deg: r.max_rz_deg,
            position_noise_mm: None,
            sensor_noise_n: None,
            sensor_noise_nm: None,
            sensor_bias_n: None,
            sensor_bias_nm: None,
            friction: None,
            clearance_mm: None,
        }
    }
}

impl TaskSpec {
    /// As the campaign module's type.
    pub fn random_spec(&self) -> RandomSpec {
        RandomSpec { max_offset_mm: self.max_offset_mm, max_rz_deg: self.max_rz_deg }
    }

    /// Whether the parts are drawn as the campaign's random protocol draws them (all three).
    pub fn all_geometries(&self) -> bool {
        self.geometries == Geometry::ALL
    }

    /// Validates the task and writes its physical knobs into `sim` (SI).
    fn apply(&self, sim: &mut SimConfig) -> Result<(), StudyError> {
        let t = self;
        if t.geometries.is_empty() {
            return Err(invalid("geometries", "[]", "at least one geometry"));
        }
        if t.geometries.iter().enumerate().any(|(i, g)| t.geometries[..i].contains(g)) {
            let names: Vec<&str> = t.geometries.iter().map(|g| g.name()).collect();
            return Err(invalid("geometries", names.join(","), "each geometry once"));
        }
        if !(t.max_offset_mm.is_finite() && (0.0..=10.0).contains(&t.max_offset_mm)) {
            return Err(invalid("max-offset-mm", t.max_offset_mm, "in [0, 10] mm"));
        }
        if !(t.max_rz_deg.is_finite() && (0.0..=10.0).contains(&t.max_rz_deg)) {
            return Err(invalid("max-rz-deg", t.max_rz_deg, "in [0, 10] degrees"));
        }
        let std_dev = |name: &'static str, v: Option<f64>, max: f64, reason: &'static str| match v {
            Some(v) if !(v.is_finite() && (0.0..=max).contains(&v)) => Err(invalid(name, v, reason)),
            v => Ok(v),
        };
        if let Some(mm) = std_dev("position-noise-mm", t.position_noise_mm, 1.0, "a standard deviation in [0, 1] mm")? {
            sim.robot.position_noise_std_m = mm * 1e-3;
        }
        if let Some(n) = std_dev("sensor-noise-n", t.sensor_noise_n, 10.0, "a standard deviation in [0, 10] N")? {
            sim.sensor.noise_std_n = n;
        }
        if let Some(nm) = std_dev("sensor-noise-nm", t.sensor_noise_nm, 1.0, "a standard deviation in [0, 1] N m")? {
            sim.sensor.noise_std_nm = nm;
        }
        if let Some(n) = std_dev("sensor-bias-n", t.sensor_bias_n, 10.0, "a standard deviation in [0, 10] N")? {
            sim.sensor.bias_std_n = n;
        }
        if let Some(nm) = std_dev("sensor-bias-nm", t.sensor_bias_nm, 1.0, "a standard deviation in [0, 1] N m")? {
            sim.sensor.bias_std_nm = nm;
        }
        if let Some([lo, hi]) = t.friction
            && !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo <= hi && hi <= 2.0)
        {
            return Err(invalid("friction", format!("{lo},{hi}"), "0 <= lo <= hi <= 2"));
        }
        if let Some(mm) = t.clearance_mm {
            if !(mm.is_finite() && mm > 0.0 && mm <= 2.0) {
                return Err(invalid("clearance-mm", mm, "in (0, 2] mm"));
            }
            sim.parts.clearance_m = mm * 1e-3;
        }
        Ok(())
    }
}

/// A study file (TOML): the task distribution and the spiral baseline's parameters, each
/// section optional, unknown keys rejected. Command-line flags override the file.
///
/// ```
/// let file = blindfold_study::StudyFile::parse(
///     "[task]\ngeometries = [\"square\"]\nfriction = [0.2, 0.4]\n[spiral]\npitch_mm = 1.5\n",
/// )?;
/// assert_eq!(file.task.geometries, vec![blindfold_core::Geometry::Square]);
/// assert_eq!(file.spiral.pitch_mm, 1.5);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StudyFile {
    /// `[task]`.
    pub task: TaskSpec,
    /// `[spiral]`.
    pub spiral: SpiralSpec,
}

impl StudyFile {
    /// Parses a study file's text.
    pub fn parse(text: &str) -> Result<Self, toml::de::Error> {
        toml::from_str(text)
    }
}

/// A study as given (by the CLI or a test); [`StudySpec::check`] validates it.
#[derive(Debug, Clone, PartialEq)]
pub struct StudySpec {
    /// Independent learning runs.
    pub runs: usize,
    /// Training insertions per run.
    pub train: usize,
    /// Held-out test trials, the same for every run, checkpoint and arm.
    pub test: usize,
    /// Evaluation checkpoints (training insertions done); `None` = [`default_checkpoints`].
    pub checkpoints: Option<Vec<usize>>,
    /// The arms, in report order.
    pub arms: Vec<ArmKind>,
    /// The study seed: every run's and the test set's seeds derive from it.
    pub seed: u64,
    /// The task distribution.
    pub task: TaskSpec,
    /// The controller of the `pkb` and `default` arms (the `paper` arm is always
    /// [`NncConfig::paper`]).
    pub default_config: NncConfig,
    /// The simulator every trial runs on (a fresh cell per trial); the task's knobs override it.
    pub sim: SimConfig,
    /// The spiral baseline (the `spiral` arm).
    pub spiral: SpiralSpec,
    /// Bootstrap resamples per interval.
    pub bootstrap_resamples: usize,
}

impl Default for StudySpec {
    fn default() -> Self {
        StudySpec {
            runs: 5,
            train: 30,
            test: 20,
            checkpoints: None,
            arms: ArmKind::DEFAULT.to_vec(),
            seed: 1,
            task: TaskSpec::default(),
            default_config: NncConfig::default(),
            sim: SimConfig::default(),
            spiral: SpiralSpec::default(),
            bootstrap_resamples: 2000,
        }
    }
}

/// The default checkpoints for `train` training insertions: 0, 5, 10, 20, 30, ... (every 10 after
/// 10), and `train` itself. Dense early, where a learning curve bends.
pub fn default_checkpoints(train: usize) -> Vec<usize> {
    let mut c: Vec<usize> =
        [0, 5].into_iter().chain((1..).map(|k| 10 * k).take_while(|&k| k <= train)).filter(|&k| k <= train).collect();
    if c.last() != Some(&train) {
        c.push(train);
    }
    c
}

/// A validated study ([`StudySpec::check`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StudyParams {
    runs: usize,
    train: usize,
    test: usize,
    checkpoints: Vec<usize>,
    arms: Vec<Arm>,
    seed: u64,
    task: TaskSpec,
    sim: SimConfig,
    bootstrap_resamples: usize,
}

fn invalid(name: &'static str, value: impl ToString, reason: &'static str) -> StudyError {
    StudyError::InvalidParameter { name, value: value.to_string(), reason }
}

impl StudySpec {
    /// Validates the study.
    ///
    /// # Errors
    /// [`StudyError::InvalidParameter`] naming the first parameter rejected, or
    /// [`StudyError::Sim`] for a simulator configuration the simulator rejects.
    pub fn check(self) -> Result<StudyParams, StudyError> {
        if self.runs == 0 {
            return Err(invalid("runs", self.runs, "at least one run"));
        }
        if self.test == 0 {
            return Err(invalid("test", self.test, "at least one held-out trial"));
        }
        let checkpoints = self.checkpoints.unwrap_or_else(|| default_checkpoints(self.train));
        let show = || format!("{checkpoints:?}");
        if checkpoints.is_empty() {
            return Err(invalid("checkpoints", show(), "at least one checkpoint"));
        }
        if checkpoints.windows(2).any(|w| w[0] >= w[1]) {
            return Err(invalid("checkpoints", show(), "strictly increasing"));
        }
        if checkpoints.iter().any(|&c| c > self.train) {
            return Err(invalid("checkpoints", show(), "at most the number of training insertions"));
        }
        if self.arms.is_empty() {
            return Err(invalid("arms", "[]", "at least one arm"));
        }
        if self.arms.iter().enumerate().any(|(i, a)| self.arms[..i].contains(a)) {
            let names: Vec<&str> = self.arms.iter().map(|a| a.name()).collect();
            return Err(invalid("arms", names.join(","), "each arm once"));
        }
        let mut sim = self.sim;
        self.task.apply(&mut sim)?;
        if self.bootstrap_resamples == 0 {
            return Err(invalid("bootstrap-resamples", 0, "at least one resample"));
        }
        sim.check().map_err(blindfold_sim::SimError::from)?;
        let spiral = if self.arms.contains(&ArmKind::Spiral) {
            Some(self.spiral.check().map_err(|e| match e {
                blindfold_nnc::spiral::SpiralError::InvalidParameter { name, value, reason } => {
                    StudyError::InvalidParameter { name, value: value.to_string(), reason }
                }
                _ => invalid("spiral", "?", "rejected"),
            })?)
        } else {
            None
        };
        let arms = self
            .arms
            .iter()
            .map(|&kind| match kind {
                ArmKind::Pkb => Arm { kind, learning: false, config: self.default_config, spiral: None },
                ArmKind::Paper => Arm { kind, learning: true, config: NncConfig::paper(), spiral: None },
                ArmKind::Default => Arm { kind, learning: true, config: self.default_config, spiral: None },
                ArmKind::Spiral => Arm { kind, learning: false, config: self.default_config, spiral },
            })
            .collect();
        Ok(StudyParams {
            runs: self.runs,
            train: self.train,
            test: self.test,
            checkpoints,
            arms,
            seed: self.seed,
            task: self.task,
            sim,
            bootstrap_resamples: self.bootstrap_resamples,
        })
    }
}

impl StudyParams {
    /// Independent learning runs.
    pub fn runs(&self) -> usize {
        self.runs
    }
    /// Training insertions per run.
    pub fn train(&self) -> usize {
        self.train
    }
    /// Held-out test trials.
    pub fn test(&self) -> usize {
        self.test
    }
    /// Checkpoints, strictly increasing, each at most [`StudyParams::train`].
    pub fn checkpoints(&self) -> &[usize] {
        &self.checkpoints
    }
    /// The arms, in report order.
    pub fn arms(&self) -> &[Arm] {
        &self.arms
    }
    /// The study seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }
    /// The task distribution.
    pub fn task(&self) -> &TaskSpec {
        &self.task
    }
    /// The simulator configuration.
    pub fn sim(&self) -> &SimConfig {
        &self.sim
    }
    /// Bootstrap resamples per interval.
    pub fn bootstrap_resamples(&self) -> usize {
        self.bootstrap_resamples
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> StudySpec {
        StudySpec { runs: 2, train: 10, test: 3, ..StudySpec::default() }
    }

    #[test]
    fn default_checkpoints_are_dense_early_and_end_at_train() {
        assert_eq!(default_checkpoints(0), vec![0]);
        assert_eq!(default_checkpoints(3), vec![0, 3]);
        assert_eq!(default_checkpoints(10), vec![0, 5, 10]);
        assert_eq!(default_checkpoints(35), vec![0, 5, 10, 20, 30, 35]);
    }

    #[test]
    fn rejects_zero_runs() {
        assert!(matches!(
            StudySpec { runs: 0, ..spec() }.check(),
            Err(StudyError::InvalidParameter { name: "runs", .. })
        ));
    }

    #[test]
    fn rejects_an_empty_test_set() {
        assert!(matches!(
            StudySpec { test: 0, ..spec() }.check(),
            Err(StudyError::InvalidParameter { name: "test", .. })
        ));
    }

    #[test]
    fn rejects_checkpoints_past_training() {
        let s = StudySpec { checkpoints: Some(vec![0, 11]), ..spec() };
        assert!(matches!(s.check(), Err(StudyError::InvalidParameter { name: "checkpoints", .. })));
    }

    #[test]
    fn rejects_unsorted_checkpoints() {
        let s = StudySpec { checkpoints: Some(vec![5, 5]), ..spec() };
        assert!(matches!(s.check(), Err(StudyError::InvalidParameter { name: "checkpoints", .. })));
    }

    #[test]
    fn rejects_a_repeated_arm() {
        let s = StudySpec { arms: vec![ArmKind::Pkb, ArmKind::Pkb], ..spec() };
        assert!(matches!(s.check(), Err(StudyError::InvalidParameter { name: "arms", .. })));
    }

    #[test]
    fn rejects_an_offset_out_of_range() {
        let s = StudySpec { task: TaskSpec { max_offset_mm: -1.0, ..TaskSpec::default() }, ..spec() };
        assert!(matches!(s.check(), Err(StudyError::InvalidParameter { name: "max-offset-mm", .. })));
    }

    fn rejects_task(task: TaskSpec, name: &str) {
        match (StudySpec { task, ..spec() }).check() {
            Err(StudyError::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{name}: {other:?}"),
        }
    }

    #[test]
    fn rejects_no_geometry() {
        rejects_task(TaskSpec { geometries: vec![], ..TaskSpec::default() }, "geometries");
    }

    #[test]
    fn rejects_a_repeated_geometry() {
        let g = vec![Geometry::Square, Geometry::Square];
        rejects_task(TaskSpec { geometries: g, ..TaskSpec::default() }, "geometries");
    }

    #[test]
    fn rejects_a_negative_position_noise() {
        rejects_task(TaskSpec { position_noise_mm: Some(-0.1), ..TaskSpec::default() }, "position-noise-mm");
    }

    #[test]
    fn rejects_a_nan_sensor_noise() {
        rejects_task(TaskSpec { sensor_noise_n: Some(f64::NAN), ..TaskSpec::default() }, "sensor-noise-n");
    }

    #[test]
    fn rejects_a_huge_sensor_bias() {
        rejects_task(TaskSpec { sensor_bias_nm: Some(5.0), ..TaskSpec::default() }, "sensor-bias-nm");
    }

    #[test]
    fn rejects_a_reversed_friction_range() {
        rejects_task(TaskSpec { friction: Some([0.4, 0.2]), ..TaskSpec::default() }, "friction");
    }

    #[test]
    fn rejects_a_zero_clearance() {
        rejects_task(TaskSpec { clearance_mm: Some(0.0), ..TaskSpec::default() }, "clearance-mm");
    }

    #[test]
    fn rejects_a_bad_spiral_only_when_the_spiral_runs() {
        let bad = SpiralSpec { pitch_mm: -1.0, ..SpiralSpec::default() };
        assert!(StudySpec { spiral: bad, ..spec() }.check().is_ok());
        let s = StudySpec { spiral: bad, arms: vec![ArmKind::Spiral], ..spec() };
        assert!(matches!(s.check(), Err(StudyError::InvalidParameter { name: "pitch_mm", .. })));
    }

    #[test]
    fn the_task_knobs_reach_the_simulator_in_si() {
        let task = TaskSpec {
            position_noise_mm: Some(0.05),
            sensor_noise_n: Some(0.1),
            sensor_bias_n: Some(0.5),
            clearance_mm: Some(0.2),
            ..TaskSpec::default()
        };
        let p = StudySpec { task, ..spec() }.check().unwrap();
        assert!((p.sim().robot.position_noise_std_m - 5e-5).abs() < 1e-15);
        assert_eq!((p.sim().sensor.noise_std_n, p.sim().sensor.bias_std_n), (0.1, 0.5));
        assert!((p.sim().parts.clearance_m - 2e-4).abs() < 1e-15);
        // Unset knobs keep the simulator's values.
        assert_eq!(p.sim().sensor.noise_std_nm, SimConfig::default().sensor.noise_std_nm);
    }

    #[test]
    fn a_study_file_rejects_unknown_keys() {
        assert!(StudyFile::parse("[task]\nmax_offset_mm = 2.0\n").is_ok());
        assert!(StudyFile::parse("[task]\nmax_offset = 2.0\n").is_err());
        assert!(StudyFile::parse("[spiral]\npitch = 2.0\n").is_err());
        assert!(StudyFile::parse("[tasks]\n").is_err());
    }

    #[test]
    fn arms_carry_their_profiles() {
        let p = spec().check().unwrap();
        let kinds: Vec<(ArmKind, bool)> = p.arms().iter().map(|a| (a.kind, a.learning)).collect();
        assert_eq!(kinds, vec![(ArmKind::Pkb, false), (ArmKind::Paper, true), (ArmKind::Default, true)]);
        assert_eq!(p.arms()[1].config, NncConfig::paper());
        assert_eq!(p.arms()[2].config, NncConfig::default());
    }
}
