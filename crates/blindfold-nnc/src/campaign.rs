//! Campaigns: a protocol of insertions run on a [`Workcell`], with the knowledge reset to the PKB
//! where the protocol says and the record and the EKB saved as the insertions finish.
//!
//! Protocols:
//! - [`Protocol::table1`]: the paper's Table 1 ([`blindfold_core::paper::TABLE1`]): 22 insertions
//!   with its geometries, offsets, learning flags and PKB resets.
//! - [`Protocol::random`]: `n` insertions with seeded random geometries and offsets uniform in the
//!   disc of radius 2.5 mm (the paper's largest offset per axis), learning on, starting from the
//!   PKB and continuing with the EKB throughout (one knowledge base across geometries, beyond
//!   the paper).

use crate::config::NncConfig;
use crate::controller::{Controller, ControllerError, InsertionMeta};
use crate::ekb::{Ekb, EkbError};
use crate::knowledge::{Knowledge, KnowledgeError, Pkb};
use blindfold_core::paper::{KnowledgeStart, TABLE1};
use blindfold_core::record::{CAMPAIGN_SCHEMA_VERSION, CampaignRecord, InsertionRecord, RunInfo};
use blindfold_core::{Geometry, TrialSetup, Workcell};
use std::path::PathBuf;

/// One planned insertion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannedInsertion {
    /// 1-based index.
    pub index: usize,
    /// Parts.
    pub geometry: Geometry,
    /// Start offset (dx, dy), mm.
    pub offset_mm: [f64; 2],
    /// Start orientation offset about z, degrees.
    pub offset_deg: f64,
    /// Learning on.
    pub learning: bool,
    /// Knowledge it starts from.
    pub start: KnowledgeStart,
}

/// A named list of planned insertions.
#[derive(Debug, Clone, PartialEq)]
pub struct Protocol {
    /// Name recorded in the campaign (`table1`, `random`).
    pub name: String,
    /// The insertions.
    pub insertions: Vec<PlannedInsertion>,
}

/// SplitMix64: a tiny, stable, seedable generator (its output never changes with a dependency
/// update, so seeded campaigns stay reproducible).
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// Seeded.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }
    /// Next 64 bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The seed of insertion `index` of a campaign seeded with `seed`.
pub fn trial_seed(seed: u64, index: usize) -> u64 {
    SplitMix64::new(seed ^ (index as u64).wrapping_mul(0xA24B_AED4_963E_E407)).next_u64()
}

impl Protocol {
    /// The paper's Table 1.
    pub fn table1() -> Self {
        Protocol {
            name: "table1".into(),
            insertions: TABLE1
                .iter()
                .map(|r| PlannedInsertion {
                    index: r.index,
                    geometry: r.geometry,
                    offset_mm: r.offset_mm,
                    offset_deg: r.offset_deg,
                    learning: r.learning,
                    start: r.start,
                })
                .collect(),
        }
    }

    /// `n` seeded random insertions (see the module docs) with offsets up to 2.5 mm and no
    /// orientation error.
    pub fn random(n: usize, seed: u64) -> Self {
        Self::random_with(n, seed, &RandomSpec::default())
    }

    /// `n` seeded random insertions drawn from `spec`. With `max_rz_deg = 0` the draws (and so the
    /// trials) are those of [`Protocol::random`]; the orientation error is drawn after them, for
    /// the square and radiused-square pegs only (a circular peg has no Rz error to correct).
    pub fn random_with(n: usize, seed: u64, spec: &RandomSpec) -> Self {
        let mut rng = SplitMix64::new(seed);
        let mut rz_rng = SplitMix64::new(seed ^ 0x5EED_0F52);
        let insertions = (1..=n)
            .map(|index| {
                let geometry = Geometry::ALL[(rng.next_u64() % Geometry::ALL.len() as u64) as usize];
                let r = spec.max_offset_mm * rng.next_f64().sqrt();
                let a = std::f64::consts::TAU * rng.next_f64();
                let round = |v: f64| (v * 100.0).round() / 100.0;
                let u = rz_rng.next_f64();
                let offset_deg = if spec.max_rz_deg > 0.0 && geometry != Geometry::Circular {
                    round(spec.max_rz_deg * (2.0 * u - 1.0))
                } else {
                    0.0
                };
                PlannedInsertion {
                    index,
                    geometry,
                    offset_mm: [round(r * a.cos()), round(r * a.sin())],
                    offset_deg,
                    learning: true,
                    start: if index == 1 { KnowledgeStart::Pkb } else { KnowledgeStart::Continue },
                }
            })
            .collect();
        Protocol { name: "random".into(), insertions }
    }
}

/// The task distribution of [`Protocol::random_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RandomSpec {
    /// Offsets uniform in the disc of this radius, mm (default 2.5: the paper's largest offset
    /// per axis).
    pub max_offset_mm: f64,
    /// Orientation errors uniform in `[-D, D]` degrees for the square and radiused-square pegs
    /// (default 0).
    pub max_rz_deg: f64,
}

impl Default for RandomSpec {
    fn default() -> Self {
        RandomSpec { max_offset_mm: 2.5, max_rz_deg: 0.0 }
    }
}

/// Campaign options.
#[derive(Debug, Clone, Default)]
pub struct CampaignOptions {
    /// Seed of the run (each trial's seed derives from it, [`trial_seed`]).
    pub seed: u64,
    /// Persist the EKB here as the insertions finish ([`run_campaign`] says when); loaded at start
    /// when it exists (and refused when it was built with other network or scaling parameters than
    /// `cfg`'s).
    pub ekb: Option<PathBuf>,
    /// How the campaign is run (tool, command line, configurations): copied into the record and
    /// into every EKB saved. With [`RunInfo::deterministic`] the insertions are recorded without
    /// their timings, in the records saved along the way too.
    pub run: Option<RunInfo>,
    /// Persist the campaign record here as the insertions finish (atomically, with the insertions finished
    /// so far; [`run_campaign`] says when), so that a cell failure keeps every finished insertion and a kill
    /// all but the last few.
    pub record: Option<PathBuf>,
    /// Continue the killed campaign that `record` and `ekb` hold instead of starting a new one (both needed).
    pub resume: bool,
}

impl CampaignOptions {
    /// A campaign with `seed`, nothing persisted.
    pub fn new(seed: u64) -> Self {
        CampaignOptions { seed, ..CampaignOptions::default() }
    }
}

/// Why `campaign --resume` cannot continue from its files.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ResumeError {
    /// Resuming needs both the record and the EKB of the killed campaign.
    #[error("resuming a campaign needs its record file and its EKB file")]
    MissingFiles,
    /// The record file could not be read or parsed.
    #[error("campaign record {path}: {reason}")]
    Record {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The record is of another campaign (protocol, seed, or an insertion that is not the plan's).
    #[error("campaign record {path} is not of this campaign: {reason}")]
    OtherCampaign {
        /// The file.
        path: PathBuf,
        /// What differs.
        reason: String,
    },
    /// The EKB does not hold the knowledge of the record's last insertion (nor of the one before, where a kill
    /// between the two saves leaves it).
    #[error(
        "the EKB has {ekb} insertions completed, but the record's campaign started at {start} and finished {done}: \
         they are not the files of one campaign"
    )]
    Mismatch {
        /// `insertions_completed` of the EKB.
        ekb: usize,
        /// `ekb_insertions_at_start` of the record.
        start: usize,
        /// Insertions in the record.
        done: usize,
    },
}

/// Errors that stop a campaign.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CampaignError {
    /// The controller failed.
    #[error(transparent)]
    Controller(#[from] ControllerError),
    /// The knowledge could not be built.
    #[error(transparent)]
    Knowledge(#[from] KnowledgeError),
    /// The EKB could not be loaded or saved.
    #[error(transparent)]
    Ekb(#[from] EkbError),
    /// The cell could not set up a trial.
    #[error("insertion {index}: setting up the trial")]
    Setup {
        /// Insertion.
        index: usize,
        /// The cell's error.
        source: blindfold_core::CellError,
    },
    /// The EKB's insertion counter cannot count one more insertion (a crafted file near `usize::MAX`).
    #[error("the EKB's insertions_completed ({0}) cannot be incremented")]
    CounterOverflow(usize),
    /// The record could not be written.
    #[error("writing the campaign record {path}")]
    WriteRecord {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The campaign cannot be resumed from its files.
    #[error(transparent)]
    Resume(#[from] ResumeError),
}

/// The record of a killed campaign and where to go on from.
struct Resumed {
    record: CampaignRecord,
    /// `None` when no EKB was saved yet (the campaign starts from the PKB).
    knowledge: Option<Knowledge>,
    completed: usize,
}

/// Reads the record and the EKB of a killed campaign and checks that they belong together and to `protocol`.
///
/// Saves go record first, then EKB, at the same checkpoints ([`Checkpoints`]). A kill between the two leaves
/// a record ahead of the EKB by the insertions finished since the checkpoint before: those are dropped from
/// the record and run again from the EKB, which gives the same insertions (each trial's seed and the
/// knowledge it starts from are the same). An EKB ahead of the record, or behind it by more than it holds,
/// belongs to another campaign.
fn resume_from(cfg: &NncConfig, protocol: &Protocol, options: &CampaignOptions) -> Result<Resumed, CampaignError> {
    let (Some(record_path), Some(ekb_path)) = (&options.record, &options.ekb) else {
        return Err(ResumeError::MissingFiles.into());
    };
    let record_err = |reason: String| ResumeError::Record { path: record_path.clone(), reason };
    let text = std::fs::read_to_string(record_path).map_err(|e| record_err(e.to_string()))?;
    let mut record: CampaignRecord = serde_json::from_str(&text).map_err(|e| record_err(e.to_string()))?;
    let other = |reason: String| ResumeError::OtherCampaign { path: record_path.clone(), reason };
    if record.schema_version != CAMPAIGN_SCHEMA_VERSION {
        return Err(record_err(format!("schema version {}", record.schema_version)).into());
    }
    if record.protocol != protocol.name || record.seed != options.seed {
        return Err(other(format!(
            "it is protocol `{}` seed {}, this is `{}` seed {}",
            record.protocol, record.seed, protocol.name, options.seed
        ))
        .into());
    }
    if record.insertions.len() > protocol.insertions.len() {
        return Err(other(format!(
            "it has {} insertions, the protocol {}",
            record.insertions.len(),
            protocol.insertions.len()
        ))
        .into());
    }
    for (r, plan) in record.insertions.iter().zip(&protocol.insertions) {
        if (r.index, r.geometry, r.offset_mm, r.offset_deg, r.learning)
            != (plan.index, plan.geometry, plan.offset_mm, plan.offset_deg, plan.learning)
        {
            return Err(other(format!("its insertion {} is not the protocol's", r.index)).into());
        }
    }
    if let Some(reason) = other_run(record.run.as_ref(), options.run.as_ref()) {
        return Err(other(reason).into());
    }
    let Some(start) = record.ekb_insertions_at_start else {
        return Err(other("it was not written with an EKB file".into()).into());
    };
    // No EKB file yet: the campaign started without one and was killed before its first EKB save.
    let (ekb_done, knowledge) = match Ekb::load_for(ekb_path, cfg)? {
        Some(e) => (e.insertions_completed, Some(e.knowledge)),
        None => (0, None),
    };
    let done = record.insertions.len();
    let mismatch = ResumeError::Mismatch { ekb: ekb_done, start, done };
    let behind = start.checked_add(done).and_then(|d| d.checked_sub(ekb_done));
    match behind {
        Some(n) if n <= done => {
            let dropped: usize = record.insertions.drain(done - n..).map(|i| i.new_patterns).sum();
            let keep = record.learned.len().saturating_sub(dropped);
            record.learned.truncate(keep);
        }
        _ => return Err(mismatch.into()),
    }
    Ok(Resumed { record, knowledge, completed: ekb_done })
}

/// Why a campaign recorded as run with `recorded` cannot be continued as `now` (`None`: it can): the
/// controller configuration, the cell, the PKB and `--deterministic` must be those it started with, or the
/// record would describe a campaign that was not run. The tool, its command line and the start time may
/// differ (they are the killed run's in the record).
fn other_run(recorded: Option<&RunInfo>, now: Option<&RunInfo>) -> Option<String> {
    let (Some(r), Some(n)) = (recorded, now) else {
        return match (recorded, now) {
            (None, Some(_)) => Some("it does not say how it was run".into()),
            _ => None,
        };
    };
    if !same_json(&r.controller, &n.controller) {
        Some("it was run with another controller configuration".into())
    } else if !same_json(&r.cell, &n.cell) {
        Some("it was run on another cell or cell configuration".into())
    } else if r.pkb != n.pkb {
        Some(format!("it was run with the PKB {:?}, this with {:?}", r.pkb, n.pkb))
    } else if r.deterministic != n.deterministic {
        Some("it was run with another --deterministic setting".into())
    } else {
        None
    }
}

/// JSON equality with numbers compared to a relative 1e-9 (a configuration read back from a record is the
/// same decimal numbers parsed twice).
fn same_json(a: &serde_json::Value, b: &serde_json::Value) -> bool {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => match (x.as_f64(), y.as_f64()) {
            (Some(x), Some(y)) => x == y || (x - y).abs() <= 1e-9 * x.abs().max(y.abs()),
            _ => x == y,
        },
        (Value::Array(x), Value::Array(y)) => x.len() == y.len() && x.iter().zip(y).all(|(x, y)| same_json(x, y)),
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| same_json(v, w)))
        }
        _ => a == b,
    }
}

/// Runs a protocol on `cell`. `progress` is called after every insertion.
///
/// Knowledge: a PKB-start insertion resets to a network trained on `pkb`; a continue-start one
/// keeps the knowledge left by the previous insertion. When `options.ekb` names an existing file
/// a new campaign's first insertion starts from it instead; a file that does not verify, or was
/// built with other network or scaling parameters than `cfg`'s ([`Ekb::check_config`]), is an
/// error and is left untouched.
///
/// The record (`options.record`) and then the EKB (`options.ekb`) are saved atomically after an
/// insertion when four times as long as the last save took has passed since it (after every one
/// unless saves would take more than a fifth of the time, as in a long simulated campaign), after
/// the last, and before a failure is returned: a cell failure loses at most the insertion in
/// progress, a kill at most those since the last save. With
/// `options.resume` the campaign goes on from the insertion after the last one both files hold,
/// and ends with the record and the EKB an uninterrupted run would have written (timings apart):
/// it keeps the run information of the campaign it continues ([`CampaignRecord::run`], also
/// written into the EKB), and refuses to continue under another controller or cell configuration.
pub fn run_campaign<C: Workcell>(
    cell: &mut C,
    cfg: &NncConfig,
    pkb: &Pkb,
    protocol: &Protocol,
    options: &CampaignOptions,
    mut progress: impl FnMut(&InsertionRecord),
) -> Result<CampaignRecord, CampaignError> {
    let controller = Controller::new(*cfg);
    let fresh = || Knowledge::from_pkb(pkb, cfg.network());
    // A campaign killed before its first insertion finished wrote no record: resuming it is starting it.
    let started = options.record.as_deref().is_some_and(|p| p.exists());
    let (mut record, mut knowledge, mut completed, first) = if options.resume && (started || options.record.is_none()) {
        let r = resume_from(cfg, protocol, options)?;
        let first = r.record.insertions.len();
        (r.record, r.knowledge, r.completed, first)
    } else {
        let ekb = options.ekb.as_deref().map(|p| Ekb::load_for(p, cfg)).transpose()?.flatten();
        let completed = ekb.as_ref().map_or(0, |e| e.insertions_completed);
        let record = CampaignRecord {
            schema_version: CAMPAIGN_SCHEMA_VERSION,
            protocol: protocol.name.clone(),
            seed: options.seed,
            pkb: pkb.records(),
            learned: Vec::new(),
            insertions: Vec::with_capacity(protocol.insertions.len()),
            run: options.run.clone(),
            ekb_insertions_at_start: options.ekb.as_ref().map(|_| completed),
        };
        (record, ekb.map(|e| e.knowledge), completed, 0)
    };
    // The run as recorded (a resumed campaign's is that of the campaign it continues).
    let deterministic = record.run.as_ref().is_some_and(|r| r.deterministic);
    // Record first, then EKB: `resume_from` knows how to go on from a kill between the two.
    let save = |record: &CampaignRecord, kb: &Knowledge, completed: usize| -> Result<(), CampaignError> {
        if let Some(path) = &options.record {
            save_record(record, path)?;
        }
        if let Some(path) = &options.ekb {
            Ekb::new(completed, kb.clone(), cfg).with_run(record.run.clone()).save(path)?;
        }
        Ok(())
    };
    let mut checkpoints = Checkpoints::new();
    // The knowledge after the last finished insertion while the files do not hold it yet.
    let mut unsaved: Option<Knowledge> = None;
    for (i, plan) in protocol.insertions.iter().enumerate().skip(first) {
        let mut kb = match (knowledge.take(), plan.start, i) {
            // The first insertion starts from a loaded EKB (a resumed campaign's first insertion too: its
            // EKB is still the one the campaign started from).
            (Some(k), _, 0) => k,
            (Some(k), KnowledgeStart::Continue, _) => k,
            _ => fresh()?,
        };
        let setup = TrialSetup::from_mm_deg(
            plan.geometry,
            plan.offset_mm,
            plan.offset_deg,
            trial_seed(options.seed, plan.index),
        );
        let meta =
            InsertionMeta { index: plan.index, geometry: plan.geometry, learning: plan.learning, seed: setup.seed };
        let link_before = cell.link_stats();
        let outcome = cell
            .begin_trial(&setup)
            .map_err(|source| CampaignError::Setup { index: plan.index, source })
            .and_then(|()| Ok(controller.insert(cell, &mut kb, &meta)?));
        let run = match outcome {
            Ok(run) => run,
            Err(e) => {
                // A cell failure keeps every finished insertion: the files get what they do not hold yet
                // (a failure to write them is the error then).
                if let Some(k) = unsaved.take() {
                    save(&record, &k, completed)?;
                }
                return Err(e);
            }
        };
        record.learned.extend(run.learned.iter().cloned());
        let mut insertion = run.into_record(plan.offset_mm, plan.offset_deg, cell.ground_truth());
        insertion.link = cell.link_stats().map(|after| after.since(&link_before.unwrap_or_default()));
        if deterministic {
            // Also in the records saved along the way: no clock reading reaches a file.
            insertion.strip_timings();
        }
        completed = completed.checked_add(1).ok_or(CampaignError::CounterOverflow(completed))?;
        record.insertions.push(insertion);
        if i + 1 == protocol.insertions.len() || checkpoints.due() {
            let started = std::time::Instant::now();
            save(&record, &kb, completed)?;
            checkpoints.saved(started);
            unsaved = None;
        } else if options.record.is_some() || options.ekb.is_some() {
            unsaved = Some(kb.clone());
        }
        if let Some(last) = record.insertions.last() {
            progress(last);
        }
        knowledge = Some(kb);
    }
    Ok(record)
}

/// How many times as long as a save took must pass before the next one: the saves take at most a fifth of
/// a campaign's time.
const SAVE_INTERVAL_FACTOR: u32 = 4;

/// When a campaign saves its record and EKB ([`run_campaign`]): after an insertion when at least
/// [`SAVE_INTERVAL_FACTOR`] times as long as the last save took has passed since it ended, after the last
/// insertion, and before a failure is returned.
///
/// Why not after every insertion: each save rewrites the whole record, which grows with the insertions (a
/// 55-motion insertion is about 67 kB of pretty JSON), so saving after each one made a simulated campaign
/// quadratic: 300 random insertions took 8.9 s with `--json` and 1.2 s without. On a real cell an insertion
/// takes seconds and a save milliseconds, so this still saves after every insertion; in the simulator a kill
/// loses at most the insertions of the last few tenths of a second, which `--resume` runs again.
#[derive(Debug)]
struct Checkpoints {
    /// When the last save ended (the campaign's start before the first).
    last_end: std::time::Instant,
    last_cost: std::time::Duration,
}

impl Checkpoints {
    fn new() -> Self {
        Checkpoints { last_end: std::time::Instant::now(), last_cost: std::time::Duration::ZERO }
    }

    fn due(&self) -> bool {
        save_due(self.last_end.elapsed(), self.last_cost)
    }

    /// A save that began at `started` has just ended.
    fn saved(&mut self, started: std::time::Instant) {
        self.last_end = std::time::Instant::now();
        self.last_cost = self.last_end - started;
    }
}

/// Whether a save is due `since_last` after the last one ended, which took `last_cost`.
fn save_due(since_last: std::time::Duration, last_cost: std::time::Duration) -> bool {
    since_last >= last_cost.saturating_mul(SAVE_INTERVAL_FACTOR)
}

/// Writes `record` as pretty JSON, atomically and durably (what `campaign --json` writes).
pub fn save_record(record: &CampaignRecord, path: &std::path::Path) -> Result<(), CampaignError> {
    let write = |source| CampaignError::WriteRecord { path: path.to_path_buf(), source };
    let text = serde_json::to_string_pretty(record).map_err(|e| write(std::io::Error::other(e)))? + "\n";
    blindfold_durable::remove_stale_temporaries(path).map_err(write)?;
    blindfold_durable::write_atomic(path, text.as_bytes()).map_err(write)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_save_is_due_once_four_times_the_last_save_has_passed() {
        use std::time::Duration;
        let ms = Duration::from_millis;
        assert!(save_due(ms(0), ms(0)), "the first insertion is saved at once");
        assert!(!save_due(ms(3), ms(1)));
        assert!(save_due(ms(4), ms(1)));
        // A real cell: seconds per insertion, milliseconds per save: after every insertion.
        assert!(save_due(Duration::from_secs(5), ms(20)));
        // A long simulated campaign: a 60 ms save, 3 ms insertions: about every 80th.
        assert!(!save_due(ms(3 * 79), ms(60)) && save_due(ms(3 * 80), ms(60)));
    }
}
