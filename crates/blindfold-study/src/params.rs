//! What a study runs: [`StudySpec`] as given, validated by [`StudySpec::check`] into
//! [`StudyParams`], the only form [`crate::run_study`] accepts.

use crate::errors::StudyError;
use blindfold_nnc::{NncConfig, RandomSpec};
use blindfold_sim::SimConfig;
use serde::Serialize;

/// One arm of a study: a controller and whether it learns during training.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ArmKind {
    /// The PKB alone: the default controller with learning off throughout (the baseline that
    /// tells what the learning buys).
    Pkb,
    /// The paper's NNC ([`NncConfig::paper`]), learning on during training.
    Paper,
    /// The default controller (the study's `default_config`), learning on during training.
    Default,
}

impl ArmKind {
    /// Every arm, in the order a study reports them by default.
    pub const ALL: [ArmKind; 3] = [ArmKind::Pkb, ArmKind::Paper, ArmKind::Default];

    /// The arm's name (`pkb`, `paper`, `default`).
    pub fn name(self) -> &'static str {
        match self {
            ArmKind::Pkb => "pkb",
            ArmKind::Paper => "paper",
            ArmKind::Default => "default",
        }
    }
}

impl std::str::FromStr for ArmKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        ArmKind::ALL
            .into_iter()
            .find(|a| a.name() == s)
            .ok_or_else(|| format!("unknown arm `{s}` (expected one of: pkb, paper, default)"))
    }
}

/// An arm with its full controller configuration, as recorded in the study.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Arm {
    /// Which arm.
    pub kind: ArmKind,
    /// Whether training insertions learn (test insertions never do).
    pub learning: bool,
    /// The controller.
    pub config: NncConfig,
}

/// The task distribution: what [`blindfold_nnc::Protocol::random_with`] draws, plus the robot's
/// positioning noise (which lives in the simulator's configuration).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TaskSpec {
    /// Offsets uniform in the disc of this radius, mm.
    pub max_offset_mm: f64,
    /// Orientation errors uniform in `[-D, D]` degrees (square and radiused-square pegs).
    pub max_rz_deg: f64,
}

impl Default for TaskSpec {
    fn default() -> Self {
        let r = RandomSpec::default();
        TaskSpec { max_offset_mm: r.max_offset_mm, max_rz_deg: r.max_rz_deg }
    }
}

impl TaskSpec {
    /// As the campaign module's type.
    pub fn random_spec(&self) -> RandomSpec {
        RandomSpec { max_offset_mm: self.max_offset_mm, max_rz_deg: self.max_rz_deg }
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
    /// The simulator every trial runs on (a fresh cell per trial).
    pub sim: SimConfig,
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
            arms: ArmKind::ALL.to_vec(),
            seed: 1,
            task: TaskSpec::default(),
            default_config: NncConfig::default(),
            sim: SimConfig::default(),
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
        let t = self.task;
        if !(t.max_offset_mm.is_finite() && (0.0..=10.0).contains(&t.max_offset_mm)) {
            return Err(invalid("max-offset-mm", t.max_offset_mm, "in [0, 10] mm"));
        }
        if !(t.max_rz_deg.is_finite() && (0.0..=10.0).contains(&t.max_rz_deg)) {
            return Err(invalid("max-rz-deg", t.max_rz_deg, "in [0, 10] degrees"));
        }
        if self.bootstrap_resamples == 0 {
            return Err(invalid("bootstrap-resamples", 0, "at least one resample"));
        }
        self.sim.check().map_err(blindfold_sim::SimError::from)?;
        let arms = self
            .arms
            .iter()
            .map(|&kind| match kind {
                ArmKind::Pkb => Arm { kind, learning: false, config: self.default_config },
                ArmKind::Paper => Arm { kind, learning: true, config: NncConfig::paper() },
                ArmKind::Default => Arm { kind, learning: true, config: self.default_config },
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
            sim: self.sim,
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
        let s = StudySpec { task: TaskSpec { max_offset_mm: -1.0, max_rz_deg: 0.0 }, ..spec() };
        assert!(matches!(s.check(), Err(StudyError::InvalidParameter { name: "max-offset-mm", .. })));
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
