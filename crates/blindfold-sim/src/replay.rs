//! Replaying recorded campaigns: the simulator's real workload, for benchmarks and regression
//! tests.
//!
//! A micro-benchmark of one benign state says little about what a campaign costs: campaigns spend
//! their time in whatever states the controller drives the peg into (the chamfer, one- and
//! two-point contact, jams that a failed insertion pushes on for hundreds of motions). So the
//! workload is the motion sequences of recorded campaigns, replayed open-loop through the
//! simulator's `Workcell`/`Robot`/`ForceSensor` API exactly as the controller called it: a new
//! trial, the tare read and the first read, then per motion one `move_relative` and one
//! `read_wrench`. Open-loop replay keeps the workload fixed whatever the controller crate does
//! next; with the simulator it was recorded on, every replayed insertion ends in the contact
//! state its campaign recorded (checked for all 52 when the file was made).
//!
//! [`recorded`] is the embedded set (`benches/data/replay.txt`): Table 1 and a seeded random
//! protocol, all three geometries, successes and failures. [`bench()`] times it and reports
//! motions per second and the cost per contact state; `blindfold sim bench` prints that report.
//!
//! # File format
//! Text, one insertion per line, `#` starts a comment line:
//! `label geometry dx_mm dy_mm drz_deg trial_seed outcome motion...`, motions by the paper's
//! names (`Z-`, `Rx+`...), `M/k` for `M` at `1/k` of the primitive step (the default
//! controller's bisected steps: `X+/2`, `Y-/8`), `M*n` for `n` repetitions of `M` (`X+/2*3`).
//!
//! Two sets are embedded: [`recorded`], the first landing's controller (the benchmark:
//! its limit cycles and failures), and [`recorded_default`], today's default controller
//! (`benches/data/replay-default.txt`, written by the `blindfold-nnc` example `replay_record`
//! from campaign records): what users run.

use crate::{SimCell, SimConfig, SimError, SolverStats};
use blindfold_core::{
    CellError, ContactState, ForceSensor, Geometry, PoseIncrement, PrimitiveMotion, Robot, StepSizes, TrialSetup,
    Workcell, Wrench,
};
use std::time::{Duration, Instant};

/// The recorded campaigns, as text (see the [module docs](self) for the format).
pub const RECORDED: &str = include_str!("../benches/data/replay.txt");

/// Campaigns of today's default controller, as text (see the [module docs](self)).
pub const RECORDED_DEFAULT: &str = include_str!("../benches/data/replay-default.txt");

/// One recorded motion: a primitive at `1 / divisor` of the primitive step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecordedMotion {
    /// The primitive.
    pub motion: PrimitiveMotion,
    /// The step is the primitive step over this (1 for a whole step).
    pub divisor: u32,
}

impl RecordedMotion {
    /// The increment to command, SI: the primitive's, scaled as the controller scales a
    /// fraction of it (`PoseIncrement::scaled`).
    pub fn increment(&self, steps: &StepSizes) -> PoseIncrement {
        let inc = self.motion.increment(steps);
        if self.divisor == 1 { inc } else { inc.scaled(1.0 / f64::from(self.divisor)) }
    }
}

impl std::fmt::Display for RecordedMotion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.divisor {
            1 => write!(f, "{}", self.motion.name()),
            k => write!(f, "{}/{k}", self.motion.name()),
        }
    }
}

/// The step sizes the campaigns were recorded with: 0.5 mm and 0.5 degree (the controller's
/// defaults).
pub fn recorded_steps() -> StepSizes {
    StepSizes::new(0.5e-3, 0.5f64.to_radians()).expect("valid step sizes")
}

/// One recorded insertion: its trial and the motions the controller commanded.
#[derive(Debug, Clone, PartialEq)]
pub struct Sequence {
    /// Where it comes from, e.g. `table1-3`.
    pub label: String,
    /// The trial: geometry, offset and seed, as the campaign set it up.
    pub setup: TrialSetup,
    /// The campaign's outcome (`inserted`, `step-budget-exhausted`...), as recorded.
    pub outcome: String,
    /// The commanded motions, in order.
    pub motions: Vec<RecordedMotion>,
}

/// A line of a replay file that does not parse.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("replay line {line}: {reason}")]
#[non_exhaustive]
pub struct ReplayParseError {
    /// 1-based line number.
    pub line: usize,
    /// What is wrong with it.
    pub reason: String,
}

/// Parses a replay file (see the [module docs](self)).
pub fn parse(text: &str) -> Result<Vec<Sequence>, ReplayParseError> {
    let mut out = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let err = |reason: String| ReplayParseError { line: i + 1, reason };
        let mut fields = line.split_whitespace();
        let mut next = |what: &str| fields.next().ok_or_else(|| err(format!("missing {what}")));
        let label = next("label")?.to_string();
        let geometry: Geometry = next("geometry")?.parse().map_err(|e| err(format!("{e}")))?;
        let mut number = |what: &str| -> Result<f64, ReplayParseError> {
            let s = next(what)?;
            match s.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(err(format!("{what} `{s}` is not a finite number"))),
            }
        };
        let (dx, dy, drz) = (number("dx_mm")?, number("dy_mm")?, number("drz_deg")?);
        let seed_text = next("trial_seed")?;
        let seed = seed_text.parse::<u64>().map_err(|e| err(format!("trial_seed `{seed_text}`: {e}")))?;
        let outcome = next("outcome")?.to_string();
        let mut motions = Vec::new();
        for token in fields {
            let (name, count) = match token.split_once('*') {
                Some((n, c)) => (n, c.parse::<usize>().map_err(|e| err(format!("repeat count in `{token}`: {e}")))?),
                None => (token, 1),
            };
            let (name, divisor) = match name.split_once('/') {
                Some((n, k)) => match k.parse::<u32>() {
                    Ok(k) if k >= 1 => (n, k),
                    _ => return Err(err(format!("step divisor in `{token}` must be a whole number >= 1"))),
                },
                None => (name, 1),
            };
            let motion: PrimitiveMotion = name.parse().map_err(|e| err(format!("{e}")))?;
            motions.extend(std::iter::repeat_n(RecordedMotion { motion, divisor }, count));
        }
        let setup = TrialSetup::from_mm_deg(geometry, [dx, dy], drz, seed);
        out.push(Sequence { label, setup, outcome, motions });
    }
    Ok(out)
}

/// The embedded recorded campaigns of the first landing's controller, parsed.
pub fn recorded() -> Vec<Sequence> {
    parse(RECORDED).expect("the embedded replay file parses")
}

/// The embedded recorded campaigns of today's default controller, parsed.
pub fn recorded_default() -> Vec<Sequence> {
    parse(RECORDED_DEFAULT).expect("the embedded replay file parses")
}

/// One replayed motion, as [`replay`] reports it.
#[derive(Debug)]
pub struct ReplayStep {
    /// Index of the motion in its sequence.
    pub index: usize,
    /// The motion.
    pub motion: RecordedMotion,
    /// The reading after it (saturation is an error, as the sensor reports it).
    pub reading: Result<Wrench, CellError>,
    /// The contact state after it (ground truth).
    pub state: ContactState,
    /// Wall-clock time of the motion and the read.
    pub elapsed: Duration,
}

/// Replays `seq` on `cell` as the controller ran it: a new trial, two reads (the tare and the
/// first pattern), then per motion a `move_relative` and a `read_wrench`, timed together.
/// `visit` sees every motion; the ground-truth query is outside the timed part.
pub fn replay<C: Robot + ForceSensor + Workcell>(
    cell: &mut C,
    seq: &Sequence,
    steps: &StepSizes,
    mut visit: impl FnMut(&ReplayStep),
) -> Result<(), CellError> {
    cell.begin_trial(&seq.setup)?;
    // The controller's tare read and first read: they draw sensor noise, so they are part of the
    // sequence even where their values are not used.
    let _ = cell.read_wrench();
    let _ = cell.read_wrench();
    for (index, &motion) in seq.motions.iter().enumerate() {
        let t0 = Instant::now();
        cell.move_relative(&motion.increment(steps))?;
        let reading = cell.read_wrench();
        let elapsed = t0.elapsed();
        let state = cell.ground_truth().map(|g| g.state).unwrap_or(ContactState::Free);
        visit(&ReplayStep { index, motion, reading, state, elapsed });
    }
    Ok(())
}

/// Per-motion cost of one contact state (the state after the motion).
#[derive(Debug, Clone, PartialEq)]
pub struct StateCost {
    /// The state.
    pub state: ContactState,
    /// Motions that ended in it, per pass.
    pub motions: usize,
    /// Median cost of one motion (with its read), microseconds.
    pub p50_us: f64,
    /// 90th percentile, microseconds.
    pub p90_us: f64,
    /// Share of the replay's total time.
    pub share: f64,
}

/// Cost of one whole insertion (trial set-up included).
#[derive(Debug, Clone, PartialEq)]
pub struct InsertionCost {
    /// The sequence's label.
    pub label: String,
    /// Its recorded outcome.
    pub outcome: String,
    /// Motions in it.
    pub motions: usize,
    /// Median over the passes of its wall-clock time, ms.
    pub p50_ms: f64,
}

/// What [`bench()`] measured.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchReport {
    /// Motions per pass.
    pub motions: usize,
    /// Passes over the whole set.
    pub passes: usize,
    /// Median over the passes of motions per second (the whole set's motions over the time of
    /// its motions and reads).
    pub motions_per_s: f64,
    /// The same counting trial set-ups too: what a campaign pays.
    pub motions_per_s_with_setup: f64,
    /// Median cost of one motion over the whole mix, microseconds.
    pub p50_us: f64,
    /// 90th percentile, microseconds.
    pub p90_us: f64,
    /// 99th percentile, microseconds.
    pub p99_us: f64,
    /// Per contact state, most expensive first.
    pub per_state: Vec<StateCost>,
    /// Per insertion, in file order.
    pub per_insertion: Vec<InsertionCost>,
    /// The equilibrium solver's counters over one pass: where the time goes.
    pub solver: SolverStats,
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[i]
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    percentile(&v, 0.5)
}

/// Replays `sequences` `passes` times on one cell built from `config` (a warm-up pass first,
/// not counted) and reports the costs. One thread: the figures are per core.
pub fn bench(config: &SimConfig, sequences: &[Sequence], passes: usize) -> Result<BenchReport, SimError> {
    let steps = recorded_steps();
    let mut cell = SimCell::new(config.clone())?;
    let passes = passes.max(1);
    let mut by_state: Vec<(ContactState, Vec<f64>)> = Vec::new();
    let mut all = Vec::new();
    let mut per_pass = Vec::new();
    let mut per_pass_setup = Vec::new();
    let mut per_insertion: Vec<Vec<f64>> = vec![Vec::new(); sequences.len()];
    let mut motions = 0;
    let mut solver = SolverStats::default();
    for pass in 0..=passes {
        let counted = pass > 0;
        let before = cell.solver_stats();
        let (mut motion_s, mut total_s) = (0.0, 0.0);
        motions = 0;
        for (k, seq) in sequences.iter().enumerate() {
            let t0 = Instant::now();
            replay(&mut cell, seq, &steps, |s| {
                let us = s.elapsed.as_secs_f64() * 1e6;
                motion_s += us * 1e-6;
                motions += 1;
                if counted {
                    all.push(us);
                    match by_state.iter_mut().find(|(st, _)| *st == s.state) {
                        Some((_, v)) => v.push(us),
                        None => by_state.push((s.state, vec![us])),
                    }
                }
            })?;
            let dt = t0.elapsed().as_secs_f64();
            total_s += dt;
            if counted {
                per_insertion[k].push(dt * 1e3);
            }
        }
        if pass == 1 {
            let after = cell.solver_stats();
            solver = SolverStats {
                substeps: after.substeps - before.substeps,
                iterations: after.iterations - before.iterations,
                evaluations: after.evaluations - before.evaluations,
                bisections: after.bisections - before.bisections,
                fixed_point: after.fixed_point - before.fixed_point,
                unconverged: after.unconverged - before.unconverged,
                worst_residual_n: after.worst_residual_n,
            };
        }
        if counted {
            per_pass.push(motions as f64 / motion_s);
            per_pass_setup.push(motions as f64 / total_s);
        }
    }
    all.sort_by(f64::total_cmp);
    let total_us: f64 = all.iter().sum();
    let mut per_state: Vec<StateCost> = by_state
        .into_iter()
        .map(|(state, mut v)| {
            v.sort_by(f64::total_cmp);
            StateCost {
                state,
                motions: v.len() / passes,
                p50_us: percentile(&v, 0.5),
                p90_us: percentile(&v, 0.9),
                share: v.iter().sum::<f64>() / total_us,
            }
        })
        .collect();
    per_state.sort_by(|a, b| b.p50_us.total_cmp(&a.p50_us));
    let per_insertion = sequences
        .iter()
        .zip(per_insertion)
        .map(|(s, t)| InsertionCost {
            label: s.label.clone(),
            outcome: s.outcome.clone(),
            motions: s.motions.len(),
            p50_ms: median(t),
        })
        .collect();
    Ok(BenchReport {
        motions,
        passes,
        motions_per_s: median(per_pass),
        motions_per_s_with_setup: median(per_pass_setup),
        p50_us: percentile(&all, 0.5),
        p90_us: percentile(&all, 0.9),
        p99_us: percentile(&all, 0.99),
        per_state,
        per_insertion,
        solver,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fractions_of_a_step_parse_print_and_scale() {
        let s = parse("x square 0 0 0 1 inserted X+/2*2 Y-/8 Rz+\n").unwrap();
        let m = &s[0].motions;
        assert_eq!(m.len(), 4);
        assert_eq!(m.iter().map(|r| r.to_string()).collect::<Vec<_>>(), ["X+/2", "X+/2", "Y-/8", "Rz+"]);
        let steps = recorded_steps();
        assert_eq!(m[0].increment(&steps), PrimitiveMotion::XPlus.increment(&steps).scaled(0.5));
        assert_eq!(m[2].increment(&steps), PrimitiveMotion::YMinus.increment(&steps).scaled(0.125));
        assert_eq!(m[3].increment(&steps), PrimitiveMotion::RzPlus.increment(&steps));
    }

    fn has_every_geometry(set: &[Sequence]) -> bool {
        Geometry::ALL.iter().all(|&g| set.iter().any(|s| s.setup.geometry == g))
    }

    #[test]
    fn the_embedded_file_parses_with_every_geometry_and_failures() {
        let set = recorded();
        assert_eq!(set.len(), 52);
        assert!(has_every_geometry(&set));
        assert!(set.iter().any(|s| s.outcome != "inserted" && s.motions.len() == 300));
        assert_eq!(set[0].motions.len(), 55);
    }

    #[test]
    fn the_default_controllers_file_parses_with_every_geometry_turns_and_bisected_steps() {
        let set = recorded_default();
        assert_eq!(set.len(), 82);
        assert!(has_every_geometry(&set));
        assert!(set.iter().all(|s| s.outcome == "inserted"), "the default controller inserted every one");
        let all = || set.iter().flat_map(|s| s.motions.iter());
        for k in [1, 2, 4, 8] {
            assert!(all().any(|m| m.divisor == k), "a step of 1/{k}");
        }
        assert!(all().any(|m| m.motion == PrimitiveMotion::RzPlus || m.motion == PrimitiveMotion::RzMinus));
        assert!(set.iter().any(|s| s.setup.drz_rad != 0.0), "turned pegs");
    }

    #[test]
    fn repeat_counts_expand() {
        let s = parse("# c\nx circular 1 -2 0.5 7 inserted Z-*3 Rx+\n").unwrap();
        let w = |motion| RecordedMotion { motion, divisor: 1 };
        assert_eq!(
            s[0].motions,
            [
                w(PrimitiveMotion::ZMinus),
                w(PrimitiveMotion::ZMinus),
                w(PrimitiveMotion::ZMinus),
                w(PrimitiveMotion::RxPlus)
            ]
        );
        assert_eq!(s[0].setup.seed, 7);
        assert!((s[0].setup.dy_m + 2e-3).abs() < 1e-15);
    }

    #[test]
    fn bad_lines_are_rejected_with_their_number() {
        for bad in [
            "x hexagonal 0 0 0 1 ok Z-",
            "x circular 0 nan 0 1 ok",
            "x circular 0 0 0 -1 ok",
            "x circular 0 0 0 1 ok Q+",
            "x circular 0 0 0 1 ok Z-*x",
            "x circular 0 0 0 1 ok X+/0",
            "x circular 0 0 0 1 ok X+/-2",
            "x circular 0 0 0 1 ok X+/half",
            "x circular 0",
        ] {
            let e = parse(&format!("# header\n{bad}\n")).unwrap_err();
            assert_eq!(e.line, 2, "{bad}: {e}");
        }
    }
}
