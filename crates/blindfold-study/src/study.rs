//! The study itself: training runs, checkpoints, held-out evaluation, summaries.
//!
//! # Seeds
//! Run `r` draws its training trials with [`Protocol::random_with`] seeded with
//! [`run_seed`]`(seed, r)`; the test set is drawn the same way with [`test_seed`]`(seed)`. The
//! two derivations use different streams of [`trial_seed`], and each trial's own seed (its
//! simulator noise) is [`trial_seed`] of its sequence's seed and its index. [`run_study`] checks
//! that no test trial has the seed of any training trial before it runs anything.
//!
//! # Determinism
//! Every insertion runs on a fresh simulator from a seed fixed before the study starts, and every
//! result is collected in the order of its inputs, so the record is the same whatever the number
//! of threads; only [`Timing`] changes.

use crate::errors::StudyError;
use crate::params::{Arm, ArmKind, StudyParams};
use crate::stats::{Describe, Interval, Z95, wilson_rate};
use blindfold_core::record::Outcome;
use blindfold_core::{Geometry, TrialSetup, Workcell};
use blindfold_nnc::campaign::{SplitMix64, trial_seed};
use blindfold_nnc::policy::{self, Policy};
use blindfold_nnc::{Controller, InsertionMeta, Knowledge, Pkb, Protocol, SpiralSearch};
use blindfold_sim::SimConfig;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

/// Schema version of [`StudyRecord`] JSON files. Bump it when a field changes meaning or is
/// removed; adding a field keeps it.
pub const STUDY_SCHEMA_VERSION: u32 = 1;

/// Stream tags XORed into the study seed so that training, test and bootstrap draws never share a
/// SplitMix64 stream.
const TRAIN_STREAM: u64 = 0x7472_6169_6e00_0000;
const TEST_STREAM: u64 = 0x7465_7374_0000_0000;
const BOOTSTRAP_STREAM: u64 = 0x626f_6f74_0000_0000;
/// Parts (and their orientation error) when the task restricts the geometries, and friction.
const GEOMETRY_STREAM: u64 = 0x6765_6f6d_0000_0000;
const FRICTION_STREAM: u64 = 0x6672_6963_0000_0000;

/// The seed of run `run`'s (0-based) training sequence.
pub fn run_seed(study_seed: u64, run: usize) -> u64 {
    trial_seed(study_seed ^ TRAIN_STREAM, run + 1)
}

/// The seed of the held-out test sequence.
pub fn test_seed(study_seed: u64) -> u64 {
    trial_seed(study_seed ^ TEST_STREAM, 0)
}

/// One trial: where the peg starts and the seed of the simulator's noise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Trial {
    /// 1-based index in its sequence.
    pub index: usize,
    /// Parts.
    pub geometry: Geometry,
    /// Start offset (dx, dy), mm.
    pub offset_mm: [f64; 2],
    /// Start orientation offset about z, degrees.
    pub offset_deg: f64,
    /// The trial's seed.
    pub seed: u64,
    /// Coulomb friction of the trial (the task's range, or the simulator's fixed value).
    pub friction: f64,
}

impl Trial {
    /// Whether two trials start alike (same parts, offset and orientation), whatever their seeds.
    pub fn same_start(&self, other: &Trial) -> bool {
        self.geometry == other.geometry && self.offset_mm == other.offset_mm && self.offset_deg == other.offset_deg
    }
}

/// `n` trials of the task from `seed`: offsets (and, with all three parts, parts and orientation
/// errors) as the campaign's random protocol draws them, so the default task is that protocol;
/// restricted parts and the friction come from streams of their own, so adding a knob never
/// moves the other draws.
fn draw(seed: u64, n: usize, params: &StudyParams) -> Vec<Trial> {
    let task = params.task();
    let mut parts = SplitMix64::new(seed ^ GEOMETRY_STREAM);
    let mut friction = SplitMix64::new(seed ^ FRICTION_STREAM);
    Protocol::random_with(n, seed, &task.random_spec())
        .insertions
        .iter()
        .map(|p| {
            let (geometry, offset_deg) = if task.all_geometries() {
                (p.geometry, p.offset_deg)
            } else {
                let g = task.geometries[(parts.next_u64() % task.geometries.len() as u64) as usize];
                let u = parts.next_f64();
                let rz = if task.max_rz_deg > 0.0 && g != Geometry::Circular {
                    (task.max_rz_deg * (2.0 * u - 1.0) * 100.0).round() / 100.0
                } else {
                    0.0
                };
                (g, rz)
            };
            let friction = match task.friction {
                Some([lo, hi]) => lo + (hi - lo) * friction.next_f64(),
                None => params.sim().contact.friction,
            };
            Trial {
                index: p.index,
                geometry,
                offset_mm: p.offset_mm,
                offset_deg,
                seed: trial_seed(seed, p.index),
                friction,
            }
        })
        .collect()
}

/// Run `run`'s training trials (0-based run).
pub fn training_trials(params: &StudyParams, run: usize) -> Vec<Trial> {
    draw(run_seed(params.seed(), run), params.train(), params)
}

/// The held-out test trials.
pub fn test_trials(params: &StudyParams) -> Vec<Trial> {
    draw(test_seed(params.seed()), params.test(), params)
}

/// Fails when a test trial has the seed of a training trial (then it would be the same trial:
/// the seed fixes the simulator's noise, and a training trial's start derives from the same
/// stream). Returns how many test trials merely *start* like some training trial (a coincidence
/// of the 0.01 mm offset grid, or every trial at `max_offset_mm = 0`), which the record reports.
pub fn check_held_out(test: &[Trial], training: &[Vec<Trial>]) -> Result<usize, StudyError> {
    let mut coincident = 0;
    for t in test {
        let mut starts_alike = false;
        for (run, seq) in training.iter().enumerate() {
            for u in seq {
                if u.seed == t.seed {
                    return Err(StudyError::HeldOutOverlap { test_index: t.index, run, train_index: u.index });
                }
                starts_alike |= u.same_start(t);
            }
        }
        coincident += usize::from(starts_alike);
    }
    Ok(coincident)
}

/// How an insertion ended, without the details ([`Outcome`]'s kinds).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum OutcomeKind {
    /// [`Outcome::Inserted`].
    Inserted,
    /// [`Outcome::ErrorZone`].
    ErrorZone,
    /// [`Outcome::StepBudgetExhausted`].
    StepBudgetExhausted,
    /// [`Outcome::CellFault`].
    CellFault,
    /// [`Outcome::LimitCycle`].
    LimitCycle,
    /// [`Outcome::SearchExhausted`] (the spiral baseline).
    SearchExhausted,
    /// An outcome added to [`Outcome`] after this crate was written.
    Other,
}

impl OutcomeKind {
    /// Every kind, in report order.
    pub const ALL: [OutcomeKind; 7] = [
        OutcomeKind::Inserted,
        OutcomeKind::ErrorZone,
        OutcomeKind::StepBudgetExhausted,
        OutcomeKind::CellFault,
        OutcomeKind::LimitCycle,
        OutcomeKind::SearchExhausted,
        OutcomeKind::Other,
    ];

    /// The kind of `outcome`.
    pub fn of(outcome: &Outcome) -> Self {
        match outcome {
            Outcome::Inserted => OutcomeKind::Inserted,
            Outcome::ErrorZone { .. } => OutcomeKind::ErrorZone,
            Outcome::StepBudgetExhausted { .. } => OutcomeKind::StepBudgetExhausted,
            Outcome::CellFault(_) => OutcomeKind::CellFault,
            Outcome::LimitCycle { .. } => OutcomeKind::LimitCycle,
            Outcome::SearchExhausted { .. } => OutcomeKind::SearchExhausted,
            _ => OutcomeKind::Other,
        }
    }

    /// The kind's name, as in the campaign records (`error-zone`, ...).
    pub fn name(self) -> &'static str {
        match self {
            OutcomeKind::Inserted => "inserted",
            OutcomeKind::ErrorZone => "error-zone",
            OutcomeKind::StepBudgetExhausted => "step-budget-exhausted",
            OutcomeKind::CellFault => "cell-fault",
            OutcomeKind::LimitCycle => "limit-cycle",
            OutcomeKind::SearchExhausted => "search-exhausted",
            OutcomeKind::Other => "other",
        }
    }
}

/// What one insertion of a study gave.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrialResult {
    /// The trial's index in its sequence (1-based).
    pub trial: usize,
    /// How it ended.
    pub outcome: OutcomeKind,
    /// Motions other than Z-.
    pub alignment_motions: usize,
    /// All motions.
    pub total_motions: usize,
    /// Length of the commanded path, m.
    pub path_length_m: f64,
    /// Pairs learned (0 on test trials: learning is off there).
    pub learned: usize,
    /// Wall time of the insertion, cell construction included (not serialised: it changes
    /// from run to run).
    #[serde(skip)]
    pub wall: Duration,
}

impl TrialResult {
    /// Whether the end condition was reached.
    pub fn inserted(&self) -> bool {
        self.outcome == OutcomeKind::Inserted
    }
}

/// The policy `arm` runs, over `knowledge` (which the spiral does not use).
pub fn arm_policy<'k>(arm: &Arm, knowledge: &'k mut Knowledge) -> Box<dyn Policy + 'k> {
    match arm.spiral {
        Some(spiral) => Box::new(SpiralSearch::new(spiral, &arm.config)),
        None => policy::for_config(&arm.config, knowledge),
    }
}

/// Runs `trial` on a fresh simulator (with the trial's friction) with `controller` and `policy`,
/// learning if `learning`.
pub fn run_trial(
    sim: &SimConfig,
    controller: &Controller,
    policy: &mut dyn Policy,
    trial: &Trial,
    learning: bool,
    phase: &'static str,
) -> Result<TrialResult, StudyError> {
    let started = Instant::now();
    let mut sim = sim.clone();
    sim.contact.friction = trial.friction;
    let cfg = controller.config();
    let mut cell = blindfold_cell::open_sim(sim, &cfg.sensor_spec(), cfg.safety())?;
    let setup = TrialSetup::from_mm_deg(trial.geometry, trial.offset_mm, trial.offset_deg, trial.seed);
    cell.begin_trial(&setup).map_err(|source| StudyError::Setup {
        phase,
        index: trial.index,
        seed: trial.seed,
        source,
    })?;
    let meta = InsertionMeta { index: trial.index, geometry: trial.geometry, learning, seed: trial.seed };
    let run = controller.insert_with(&mut cell, policy, &meta)?;
    Ok(TrialResult {
        trial: trial.index,
        outcome: OutcomeKind::of(&run.outcome),
        alignment_motions: run.alignment_motions,
        total_motions: run.total_motions,
        path_length_m: run.path_length_m,
        learned: run.learned.len(),
        wall: started.elapsed(),
    })
}

/// The held-out evaluation of one checkpoint of one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckpointEval {
    /// Training insertions done before it.
    pub after: usize,
    /// Learned pairs in the frozen knowledge.
    pub learned_pairs: usize,
    /// ARTa categories of the frozen knowledge.
    pub categories: usize,
    /// The test trials, in test-set order.
    pub test: Vec<TrialResult>,
}

/// One arm's learning run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunRecord {
    /// The arm.
    pub arm: ArmKind,
    /// The run (0-based).
    pub run: usize,
    /// The run's training seed ([`run_seed`]).
    pub seed: u64,
    /// The training insertions, in order (up to the last checkpoint).
    pub training: Vec<TrialResult>,
    /// The evaluations, one per checkpoint.
    pub checkpoints: Vec<CheckpointEval>,
}

/// One arm's learning run: train in order, and at each checkpoint freeze a clone of the knowledge
/// and run every test trial on its own copy of it with learning off (in parallel).
fn run_arm(
    params: &StudyParams,
    arm: &Arm,
    run: usize,
    train: &[Trial],
    test: &[Trial],
    pkb: &Pkb,
    progress: &(dyn Fn() + Sync),
) -> Result<RunRecord, StudyError> {
    let controller = Controller::new(arm.config);
    let mut knowledge = Knowledge::from_pkb(pkb, arm.config.network())?;
    let mut training = Vec::with_capacity(train.len());
    let mut checkpoints = Vec::with_capacity(params.checkpoints().len());
    for &after in params.checkpoints() {
        for trial in &train[training.len()..after] {
            let mut policy = arm_policy(arm, &mut knowledge);
            training.push(run_trial(params.sim(), &controller, policy.as_mut(), trial, arm.learning, "training")?);
            progress();
        }
        let frozen = knowledge.clone();
        let results = test
            .par_iter()
            .map(|trial| {
                let mut copy = frozen.clone();
                let mut policy = arm_policy(arm, &mut copy);
                let r = run_trial(params.sim(), &controller, policy.as_mut(), trial, false, "test");
                progress();
                r
            })
            .collect::<Result<Vec<_>, _>>()?;
        // The spiral has no knowledge: its size is zero, not the PKB it never reads.
        let categories = if arm.spiral.is_some() { 0 } else { frozen.categories() };
        checkpoints.push(CheckpointEval { after, learned_pairs: frozen.learned().len(), categories, test: results });
    }
    Ok(RunRecord { arm: arm.kind, run, seed: run_seed(params.seed(), run), training, checkpoints })
}

/// Counts of test outcomes by kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct OutcomeCounts {
    /// Inserted.
    pub inserted: usize,
    /// Stopped in the error zone.
    pub error_zone: usize,
    /// Ran out of steps.
    pub step_budget_exhausted: usize,
    /// The cell failed.
    pub cell_fault: usize,
    /// Stopped in a limit cycle.
    pub limit_cycle: usize,
    /// A search gave up at its radius.
    pub search_exhausted: usize,
    /// Any other outcome.
    pub other: usize,
}

impl OutcomeCounts {
    fn add(&mut self, kind: OutcomeKind) {
        *match kind {
            OutcomeKind::Inserted => &mut self.inserted,
            OutcomeKind::ErrorZone => &mut self.error_zone,
            OutcomeKind::StepBudgetExhausted => &mut self.step_budget_exhausted,
            OutcomeKind::CellFault => &mut self.cell_fault,
            OutcomeKind::LimitCycle => &mut self.limit_cycle,
            OutcomeKind::SearchExhausted => &mut self.search_exhausted,
            OutcomeKind::Other => &mut self.other,
        } += 1;
    }

    /// The count of `kind`.
    pub fn get(&self, kind: OutcomeKind) -> usize {
        match kind {
            OutcomeKind::Inserted => self.inserted,
            OutcomeKind::ErrorZone => self.error_zone,
            OutcomeKind::StepBudgetExhausted => self.step_budget_exhausted,
            OutcomeKind::CellFault => self.cell_fault,
            OutcomeKind::LimitCycle => self.limit_cycle,
            OutcomeKind::SearchExhausted => self.search_exhausted,
            OutcomeKind::Other => self.other,
        }
    }
}

/// One arm at one checkpoint, over every run's test trials (runs x test trials).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The arm.
    pub arm: ArmKind,
    /// Training insertions done.
    pub checkpoint: usize,
    /// Test insertions (runs x test trials).
    pub trials: usize,
    /// Of which inserted.
    pub inserted: usize,
    /// `inserted / trials`.
    pub success_rate: f64,
    /// Wilson 95% interval of the success rate on an effective sample of the *distinct* held-out
    /// trials (the test-set size), not runs x test trials: every run meets the same test set, and
    /// an arm whose knowledge does not change (the PKB alone, or any arm at checkpoint 0) gives
    /// the same outcomes in every run, so counting each run again would narrow the interval by a
    /// factor of sqrt(runs) for nothing. The spread between runs is in `success_rate_per_run`.
    pub success_ci95: Option<Interval>,
    /// Success rate of each run's test set, in run order.
    pub success_rate_per_run: Vec<f64>,
    /// Alignment motions of the inserted trials of every run. The bootstrap resamples the
    /// held-out trials, each carrying every run's result of it
    /// ([`crate::stats::bootstrap_mean_clustered`]): the runs of one trial are not independent
    /// draws of the task, and an arm whose runs repeat the same outcomes would otherwise get an
    /// interval sqrt(runs) too narrow.
    pub alignment_motions: Describe,
    /// All motions of the inserted trials (bootstrap by held-out trial).
    pub total_motions: Describe,
    /// Commanded path length of the inserted trials, m (bootstrap by held-out trial).
    pub path_length_m: Describe,
    /// Outcomes by kind.
    pub outcomes: OutcomeCounts,
    /// Mean learned pairs in the frozen knowledge over runs.
    pub learned_pairs_mean: f64,
    /// Learned pairs of each run's frozen knowledge.
    pub learned_pairs_per_run: Vec<usize>,
    /// Mean ARTa categories of the frozen knowledge over runs (the knowledge's size; 0 for the
    /// spiral, which has none).
    pub categories_mean: f64,
}

/// Two arms on the same test trials at one checkpoint, paired by run and trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Paired {
    /// The arm subtracted.
    pub baseline: ArmKind,
    /// The arm compared.
    pub arm: ArmKind,
    /// Training insertions done.
    pub checkpoint: usize,
    /// Pairs where both inserted.
    pub both_inserted: usize,
    /// Pairs where only the baseline inserted.
    pub only_baseline_inserted: usize,
    /// Pairs where only the arm inserted.
    pub only_arm_inserted: usize,
    /// `arm - baseline` alignment motions over the pairs both inserted (negative: the arm needs
    /// fewer).
    pub alignment_difference: Describe,
    /// `arm - baseline` total motions over the pairs both inserted.
    pub total_difference: Describe,
}

/// Time spent; the only part of a record that changes with the machine and the thread count.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Timing {
    /// Wall time of the study, s.
    pub wall_s: f64,
    /// Insertions run (training and test).
    pub insertions: usize,
    /// Threads of the pool the study ran on.
    pub threads: usize,
    /// Sum of the insertions' own wall times, s (busy thread time).
    pub busy_s: f64,
    /// `insertions / wall_s`.
    pub insertions_per_s: f64,
    /// `insertions_per_s / threads`.
    pub insertions_per_s_per_thread: f64,
}

/// Everything a study gives: what was run, every insertion's result, the summaries.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StudyRecord {
    /// [`STUDY_SCHEMA_VERSION`].
    pub schema_version: u32,
    /// Version of the software that ran it.
    pub tool_version: String,
    /// The command line that ran it (empty when run from code).
    pub command_line: Vec<String>,
    /// The validated parameters, with each arm's full controller configuration and the
    /// simulator's.
    pub params: StudyParams,
    /// The held-out test set's seed ([`test_seed`]).
    pub test_seed: u64,
    /// The held-out test trials.
    pub test_trials: Vec<Trial>,
    /// Each run's training trials (the same for every arm).
    pub training_trials: Vec<Vec<Trial>>,
    /// Test trials that start like some training trial (different seeds, so different trials).
    pub test_starts_seen_in_training: usize,
    /// One record per arm and run, arm-major.
    pub runs: Vec<RunRecord>,
    /// One per arm and checkpoint, arm-major.
    pub summary: Vec<Summary>,
    /// Every pair of arms (earlier arm as baseline) at every checkpoint.
    pub paired: Vec<Paired>,
    /// Time spent.
    pub timing: Timing,
}

/// What a report needs of a study record, read back from its JSON ([`parse_study_results`]) or taken
/// from a record in memory ([`StudyResults::of`]): the setup in a few numbers, the summaries and
/// the paired comparisons. Per-trial results and configurations stay in the record.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct StudyResults {
    /// [`STUDY_SCHEMA_VERSION`].
    pub schema_version: u32,
    /// Version of the software that ran it.
    #[serde(default)]
    pub tool_version: String,
    /// The command line that ran it.
    #[serde(default)]
    pub command_line: Vec<String>,
    /// The setup.
    pub params: ResultsParams,
    /// One per arm and checkpoint, arm-major.
    pub summary: Vec<Summary>,
    /// Every pair of arms at every checkpoint.
    #[serde(default)]
    pub paired: Vec<Paired>,
}

/// The setup of a study, as [`StudyResults`] reads it.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct ResultsParams {
    /// Independent learning runs.
    pub runs: usize,
    /// Training insertions per run.
    pub train: usize,
    /// Held-out test trials.
    pub test: usize,
    /// The study's seed.
    pub seed: u64,
    /// The arms, in the study's order.
    pub arms: Vec<ResultsArm>,
    /// The task distribution.
    pub task: ResultsTask,
}

/// One arm, as [`StudyResults`] reads it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub struct ResultsArm {
    /// Which arm.
    pub kind: ArmKind,
}

/// The task, as [`StudyResults`] reads it.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct ResultsTask {
    /// Offsets up to this radius, mm.
    pub max_offset_mm: f64,
    /// Orientation errors up to this, degrees.
    #[serde(default)]
    pub max_rz_deg: f64,
}

impl StudyResults {
    /// The results of a record in memory (through its JSON form, so both paths read the same).
    pub fn of(record: &StudyRecord) -> Result<Self, StudyError> {
        let value = serde_json::to_value(record)
            .map_err(|e| StudyError::Record { origin: "<record>".into(), reason: e.to_string() })?;
        serde_json::from_value(value)
            .map_err(|e| StudyError::Record { origin: "<record>".into(), reason: e.to_string() })
    }

    /// The arms in the study's order.
    pub fn arms(&self) -> Vec<ArmKind> {
        self.params.arms.iter().map(|a| a.kind).collect()
    }
}

/// Whether `json` looks like a study record (it has a `summary` and `test_trials`), to tell it
/// from a campaign record without parsing all of it twice.
pub fn is_study_record(value: &serde_json::Value) -> bool {
    value.get("summary").is_some() && value.get("test_trials").is_some()
}

/// Reads [`StudyResults`] from a study record's JSON (`blindfold study --json`). `origin` names
/// the text in errors (a path). The schema version is checked before the shape.
///
/// # Errors
/// [`StudyError::Record`]: not JSON, another schema version, or a missing or malformed member.
pub fn parse_study_results(json: &str, origin: &str) -> Result<StudyResults, StudyError> {
    let err = |reason: String| StudyError::Record { origin: origin.to_string(), reason };
    let value: serde_json::Value = serde_json::from_str(json).map_err(|e| err(format!("not valid JSON: {e}")))?;
    match value.get("schema_version").and_then(serde_json::Value::as_u64) {
        Some(v) if v == u64::from(STUDY_SCHEMA_VERSION) => {}
        Some(v) => {
            return Err(err(format!("schema_version {v} is not supported (this build reads {STUDY_SCHEMA_VERSION})")));
        }
        None => return Err(err("no schema_version: not a study record".into())),
    }
    if !is_study_record(&value) {
        return Err(err("no summary or test_trials: not a study record".into()));
    }
    let results: StudyResults = serde_json::from_value(value).map_err(|e| err(e.to_string()))?;
    let arms = results.arms();
    if let Some(s) = results.summary.iter().find(|s| !arms.contains(&s.arm)) {
        return Err(err(format!("a summary row names arm {}, which the study does not have", s.arm.name())));
    }
    Ok(results)
}

/// Runs a study on the rayon pool it is called in (wrap it in `ThreadPool::install` to choose
/// the threads). `progress` is called after every insertion, from any thread.
///
/// ```no_run
/// use blindfold_study::{StudySpec, run_study};
/// let params = StudySpec { runs: 2, train: 10, test: 10, ..StudySpec::default() }.check()?;
/// let record = run_study(&params, &blindfold_nnc::Pkb::shipped()?, &|| ())?;
/// println!("{}", blindfold_study::table(&record));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// [`StudyError::HeldOutOverlap`] before anything runs; a simulator, setup or controller error of
/// any insertion (cell failures during an insertion are outcomes, not errors).
pub fn run_study(params: &StudyParams, pkb: &Pkb, progress: &(dyn Fn() + Sync)) -> Result<StudyRecord, StudyError> {
    let started = Instant::now();
    let training: Vec<Vec<Trial>> = (0..params.runs()).map(|r| training_trials(params, r)).collect();
    let test = test_trials(params);
    let coincident = check_held_out(&test, &training)?;
    let jobs: Vec<(&Arm, usize)> =
        params.arms().iter().flat_map(|arm| (0..params.runs()).map(move |r| (arm, r))).collect();
    let runs = jobs
        .par_iter()
        .map(|&(arm, r)| run_arm(params, arm, r, &training[r], &test, pkb, progress))
        .collect::<Result<Vec<_>, _>>()?;
    let wall = started.elapsed().as_secs_f64();
    let results = || runs.iter().flat_map(|r| r.training.iter().chain(r.checkpoints.iter().flat_map(|c| &c.test)));
    let insertions = results().count();
    let busy_s = results().map(|t| t.wall.as_secs_f64()).sum();
    let threads = rayon::current_num_threads();
    let per_s = insertions as f64 / wall.max(1e-9);
    Ok(StudyRecord {
        schema_version: STUDY_SCHEMA_VERSION,
        tool_version: env!("CARGO_PKG_VERSION").to_string(),
        command_line: Vec::new(),
        params: params.clone(),
        test_seed: test_seed(params.seed()),
        test_trials: test,
        training_trials: training,
        test_starts_seen_in_training: coincident,
        summary: summarise(params, &runs),
        paired: compare(params, &runs),
        runs,
        timing: Timing {
            wall_s: wall,
            insertions,
            threads,
            busy_s,
            insertions_per_s: per_s,
            insertions_per_s_per_thread: per_s / threads as f64,
        },
    })
}

/// The bootstrap seed of statistic `k` (0: alignment motions, 1: total motions, 2 and 3: their
/// paired differences, 4: path length). It does not depend on the arm or the checkpoint (common random numbers):
/// two arms with the same sample get the same interval, so a difference between their intervals
/// is a difference between their trials, never between their resampling draws.
fn bootstrap_seed(study_seed: u64, k: usize) -> u64 {
    trial_seed(study_seed ^ BOOTSTRAP_STREAM, k + 1)
}

/// The records of one arm, in run order.
fn arm_runs(runs: &[RunRecord], arm: ArmKind) -> impl Iterator<Item = &RunRecord> {
    runs.iter().filter(move |r| r.arm == arm)
}

fn summarise(params: &StudyParams, runs: &[RunRecord]) -> Vec<Summary> {
    let b = params.bootstrap_resamples();
    let mut out = Vec::new();
    for arm in params.arms() {
        for (ci, &checkpoint) in params.checkpoints().iter().enumerate() {
            let evals: Vec<&CheckpointEval> = arm_runs(runs, arm.kind).map(|r| &r.checkpoints[ci]).collect();
            let tests: Vec<&TrialResult> = evals.iter().flat_map(|e| &e.test).collect();
            let mut outcomes = OutcomeCounts::default();
            tests.iter().for_each(|t| outcomes.add(t.outcome));
            // Per held-out trial, every run's value where it inserted.
            let by_trial = |f: fn(&TrialResult) -> f64| -> Vec<Vec<f64>> {
                (0..params.test())
                    .map(|j| evals.iter().map(|e| &e.test[j]).filter(|t| t.inserted()).map(f).collect())
                    .collect()
            };
            let align = by_trial(|t| t.alignment_motions as f64);
            let total = by_trial(|t| t.total_motions as f64);
            let path = by_trial(|t| t.path_length_m);
            let learned: Vec<usize> = evals.iter().map(|e| e.learned_pairs).collect();
            out.push(Summary {
                arm: arm.kind,
                checkpoint,
                trials: tests.len(),
                inserted: outcomes.inserted,
                success_rate: outcomes.inserted as f64 / tests.len() as f64,
                success_ci95: wilson_rate(outcomes.inserted as f64 / tests.len() as f64, params.test() as f64, Z95),
                success_rate_per_run: evals
                    .iter()
                    .map(|e| e.test.iter().filter(|t| t.inserted()).count() as f64 / e.test.len() as f64)
                    .collect(),
                alignment_motions: Describe::of_clusters(&align, b, bootstrap_seed(params.seed(), 0)),
                total_motions: Describe::of_clusters(&total, b, bootstrap_seed(params.seed(), 1)),
                path_length_m: Describe::of_clusters(&path, b, bootstrap_seed(params.seed(), 4)),
                outcomes,
                learned_pairs_mean: learned.iter().sum::<usize>() as f64 / learned.len() as f64,
                learned_pairs_per_run: learned,
                categories_mean: evals.iter().map(|e| e.categories as f64).sum::<f64>() / evals.len() as f64,
            });
        }
    }
    out
}

fn compare(params: &StudyParams, runs: &[RunRecord]) -> Vec<Paired> {
    let arms = params.arms();
    let b = params.bootstrap_resamples();
    let mut out = Vec::new();
    for (i, base) in arms.iter().enumerate() {
        for arm in &arms[i + 1..] {
            for (ci, &checkpoint) in params.checkpoints().iter().enumerate() {
                let (mut both, mut only_base, mut only_arm) = (0, 0, 0);
                // Per held-out trial (the bootstrap's clusters), every run's difference.
                let mut d_align = vec![Vec::new(); params.test()];
                let mut d_total = vec![Vec::new(); params.test()];
                for (rb, ra) in arm_runs(runs, base.kind).zip(arm_runs(runs, arm.kind)) {
                    let pairs = rb.checkpoints[ci].test.iter().zip(&ra.checkpoints[ci].test);
                    for (j, (tb, ta)) in pairs.enumerate() {
                        match (tb.inserted(), ta.inserted()) {
                            (true, true) => {
                                both += 1;
                                d_align[j].push(ta.alignment_motions as f64 - tb.alignment_motions as f64);
                                d_total[j].push(ta.total_motions as f64 - tb.total_motions as f64);
                            }
                            (true, false) => only_base += 1,
                            (false, true) => only_arm += 1,
                            (false, false) => {}
                        }
                    }
                }
                out.push(Paired {
                    baseline: base.kind,
                    arm: arm.kind,
                    checkpoint,
                    both_inserted: both,
                    only_baseline_inserted: only_base,
                    only_arm_inserted: only_arm,
                    alignment_difference: Describe::of_clusters(&d_align, b, bootstrap_seed(params.seed(), 2)),
                    total_difference: Describe::of_clusters(&d_total, b, bootstrap_seed(params.seed(), 3)),
                });
            }
        }
    }
    out
}
