//! Latency of one controller decision at a given knowledge-base size, as percentiles from a
//! histogram of per-decision times (criterion reports means; the controller's budget is a tail
//! latency). Used by `benches/decision.rs` and `blindfold campaign --bench`.
//!
//! A decision is what the controller does between two motions: scale the reading, decide (the
//! policy: predict, or rank and explore), classify the step (selection module), and learn when
//! the step is in the learning zone.

use crate::campaign::SplitMix64;
use crate::config::NncConfig;
use crate::controller::Controller;
use crate::controller::InsertionMeta;
use crate::knowledge::{Knowledge, KnowledgeError, Pkb};
use crate::policy::{Observation, PolicyError, StepContext, Transition};
use blindfold_core::{Geometry, Wrench};
use std::time::{Duration, Instant};

/// Percentiles of per-decision times.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatencyReport {
    /// ARTa categories at the start.
    pub categories: usize,
    /// Decisions made.
    pub decisions: usize,
    /// Of which learned a pattern.
    pub learned: usize,
    /// Of which the policy's reflexes answered without the network (the exploring policy's
    /// sliding and twisting: a few comparisons on the reading). They are not in the percentiles,
    /// which are the network's decisions: the ones whose cost grows with the knowledge.
    pub reflexes: usize,
    /// Median.
    pub p50: Duration,
    /// 99th percentile.
    pub p99: Duration,
    /// Slowest.
    pub max: Duration,
}

impl std::fmt::Display for LatencyReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{:>7} categories: p50 {:>8.2} us  p99 {:>8.2} us  max {:>8.2} us  ({} decisions, {} learned, {} by reflexes not in the percentiles)",
            self.categories,
            self.p50.as_secs_f64() * 1e6,
            self.p99.as_secs_f64() * 1e6,
            self.max.as_secs_f64() * 1e6,
            self.decisions,
            self.learned,
            self.reflexes
        )
    }
}

/// A contact-like random wrench: every component within ±25% of its range.
pub fn random_wrench(rng: &mut SplitMix64, ranges: [f64; 6]) -> Wrench {
    Wrench::from_components(std::array::from_fn(|i| (rng.next_f64() - 0.5) * 0.5 * ranges[i]))
}

/// Knowledge with the shipped PKB plus `categories - 12` synthetic point categories (random
/// contact-like patterns, each mapped to a random primitive motion), built directly in the
/// network's serialised form: training 100,000 categories one by one is quadratic.
pub fn synthetic_knowledge(categories: usize, seed: u64, cfg: &NncConfig) -> Result<Knowledge, KnowledgeError> {
    let pkb = Pkb::shipped()?;
    let base = Knowledge::from_pkb(&pkb, cfg.network())?;
    if categories <= base.categories() {
        return Ok(base);
    }
    let mut v = serde_json::to_value(&base).expect("knowledge serialises");
    let mut rng = SplitMix64::new(seed);
    let net = &mut v["net"];
    let b_categories = net["art_b"]["categories"].as_array().map_or(12, |a| a.len()) as u64;
    let extra = categories - base.categories();
    let cats = net["art_a"]["categories"].as_array_mut().expect("art_a categories");
    for _ in 0..extra {
        let a: Vec<f64> = (0..6).map(|_| 0.375 + 0.25 * rng.next_f64()).collect();
        let w: Vec<f64> = a.iter().copied().chain(a.iter().map(|x| 1.0 - x)).collect();
        cats.push(serde_json::json!({ "w": w, "count": 1 }));
    }
    let map = net["map_field"].as_array_mut().expect("map field");
    for _ in 0..extra {
        map.push(serde_json::json!(rng.next_u64() % b_categories));
    }
    serde_json::from_value(v).map_err(|e| KnowledgeError::InvalidPkb {
        origin: "<synthetic>".into(),
        reason: format!("synthetic network does not load: {e}"),
    })
}

/// Times `decisions` decisions of the default controller on knowledge of `categories`
/// categories ([`decision_latency_with`]).
pub fn decision_latency(categories: usize, decisions: usize, seed: u64) -> Result<LatencyReport, KnowledgeError> {
    decision_latency_with(&NncConfig::default(), categories, decisions, seed)
}

/// Times `decisions` decisions of the policy `cfg` names (`policy.kind`) on knowledge of
/// `categories` categories: scale the reading, [`crate::Policy::decide`], then [`crate::Policy::learn`] on the
/// outcome (the selection module, and training when it says so). About one decision in ten is
/// followed by F_after below 0.1 F_before; the commanded pose follows the actions, so the
/// exploring policy's memory of visited poses grows as in an insertion. The percentiles are
/// those of the network's decisions: a random reading is often one the exploring policy's
/// reflexes answer (a wall to slide along, a twist to turn with) without asking the network,
/// and timing those would report the cheap path (counted in [`LatencyReport::reflexes`]).
pub fn decision_latency_with(
    cfg: &NncConfig,
    categories: usize,
    decisions: usize,
    seed: u64,
) -> Result<LatencyReport, KnowledgeError> {
    let mut kb = synthetic_knowledge(categories, seed, cfg)?;
    let controller = Controller::new(*cfg);
    let scaling = *controller.scaling();
    let ranges = scaling.ranges();
    let mut policy = crate::policy::for_config(cfg, &mut kb);
    let meta = InsertionMeta { index: 1, geometry: Geometry::Circular, learning: true, seed };
    policy.begin(&meta);
    let mut rng = SplitMix64::new(seed ^ 0x5eed);
    let mut times = Vec::with_capacity(decisions);
    let mut learned = 0;
    let mut reflexes = 0;
    let mut ctx = StepContext { step: 0, commanded: [0.0; 6], net_descent: 0 };
    let observe = |w: Wrench| -> Result<Observation, KnowledgeError> {
        let pattern = scaling
            .pattern(&w)
            .map_err(|e| KnowledgeError::InvalidPkb { origin: "<bench>".into(), reason: e.to_string() })?;
        Ok(Observation { wrench: w, force_n: scaling.force(&w), pattern })
    };
    for step in 0..decisions {
        let w = random_wrench(&mut rng, ranges);
        let shrink = if rng.next_f64() < 0.1 { 0.05 } else { 0.5 };
        let after = observe(Wrench::from_components(w.components().map(|c| c * shrink)))?;
        ctx.step = step;
        let t0 = Instant::now();
        let before = observe(w)?;
        let action = policy.decide(&before, &ctx).map_err(policy_error)?;
        let l = policy.learn(&Transition { before: &before, action: &action, after: &after, context: &ctx });
        let l = l.map_err(policy_error)?;
        let elapsed = t0.elapsed();
        // A reflex is the one decision that names no category at rank 0 (the lift after a
        // ranking that left only Z- names none either, at the ranking's length).
        if action.category.is_none() && action.rank == 0 && action.free.is_none() {
            reflexes += 1;
        } else {
            times.push(elapsed);
        }
        learned += usize::from(l.pair.is_some());
        for (c, d) in ctx.commanded.iter_mut().zip(action.increment(cfg.steps()).components()) {
            *c += d;
        }
    }
    times.sort_unstable();
    let pct = |q: f64| {
        if times.is_empty() {
            return Duration::ZERO;
        }
        times[((times.len() as f64 * q).ceil() as usize).clamp(1, times.len()) - 1]
    };
    Ok(LatencyReport {
        categories,
        decisions,
        learned,
        reflexes,
        p50: pct(0.50),
        p99: pct(0.99),
        max: *times.last().unwrap_or(&Duration::ZERO),
    })
}

fn policy_error(e: PolicyError) -> KnowledgeError {
    match e {
        PolicyError::Knowledge(k) => k,
        PolicyError::SearchExhausted { .. } => unreachable!("the benched NNC policies never search"),
    }
}
