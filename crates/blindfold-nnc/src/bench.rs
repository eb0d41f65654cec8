//! Latency of one controller decision at a given knowledge-base size, as percentiles from a
//! histogram of per-decision times (criterion reports means; the controller's budget is a tail
//! latency). Used by `benches/decision.rs` and `blindfold campaign --bench`.
//!
//! A decision is what the controller does between two motions: scale the reading, predict,
//! classify the step (selection module), and learn when the step is in the learning zone.

use crate::campaign::SplitMix64;
use crate::config::NncConfig;
use crate::controller::Controller;
use crate::knowledge::{Knowledge, KnowledgeError, Pkb};
use crate::selection::{self, Verdict};
use blindfold_core::record::Provenance;
use blindfold_core::{Geometry, Wrench};
use std::time::{Duration, Instant};

/// Percentiles of per-decision times.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatencyReport {
    /// ARTa categories at the start.
    pub categories: usize,
    /// Decisions timed.
    pub decisions: usize,
    /// Of which learned a pattern.
    pub learned: usize,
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
            "{:>7} categories: p50 {:>8.2} us  p99 {:>8.2} us  max {:>8.2} us  ({} decisions, {} learned)",
            self.categories,
            self.p50.as_secs_f64() * 1e6,
            self.p99.as_secs_f64() * 1e6,
            self.max.as_secs_f64() * 1e6,
            self.decisions,
            self.learned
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

/// Times `decisions` decisions on knowledge of `categories` categories. About one decision in
/// ten is in the learning zone and learns (F_after drawn below 0.1 F_before).
pub fn decision_latency(categories: usize, decisions: usize, seed: u64) -> Result<LatencyReport, KnowledgeError> {
    let cfg = NncConfig::default();
    let mut kb = synthetic_knowledge(categories, seed, &cfg)?;
    let controller = Controller::new(cfg);
    let sel = *cfg.selection();
    let ranges = controller.scaling().ranges();
    let mut rng = SplitMix64::new(seed ^ 0x5eed);
    let mut times = Vec::with_capacity(decisions);
    let mut learned = 0;
    for step in 0..decisions {
        let w = random_wrench(&mut rng, ranges);
        let f_before = controller.scaling().force(&w);
        let f_after = if rng.next_f64() < 0.1 { 0.05 * f_before } else { 0.5 * f_before };
        let t0 = Instant::now();
        let pattern = controller.scaling().pattern(&w).expect("in range");
        let d = controller.decide(&kb, &pattern)?;
        let verdict = selection::classify(&sel, f_before, f_after, d.motion, true);
        if verdict == Verdict::Learn {
            let p = Provenance::Learned { insertion: 0, geometry: Geometry::Circular, step };
            kb.learn(pattern, d.motion, p)?;
            learned += 1;
        }
        times.push(t0.elapsed());
    }
    times.sort_unstable();
    let pct = |q: f64| times[((times.len() as f64 * q).ceil() as usize).clamp(1, times.len()) - 1];
    Ok(LatencyReport {
        categories,
        decisions,
        learned,
        p50: pct(0.50),
        p99: pct(0.99),
        max: *times.last().unwrap_or(&Duration::ZERO),
    })
}
