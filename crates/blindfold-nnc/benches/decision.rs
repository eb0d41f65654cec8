//! One controller decision (scale, predict, select, and learn when the step is in the learning
//! zone) at knowledge-base sizes of 12, 1,000 and 100,000 ARTa categories.
//!
//! Criterion reports means; the controller's budget is a tail latency, so this bench also prints
//! p50/p99 from a histogram of per-decision times ([`blindfold_nnc::bench::decision_latency`]).

use blindfold_nnc::bench::{decision_latency, random_wrench, synthetic_knowledge};
use blindfold_nnc::campaign::SplitMix64;
use blindfold_nnc::selection;
use blindfold_nnc::{Controller, NncConfig};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn decision(c: &mut Criterion) {
    let cfg = NncConfig::default();
    let controller = Controller::new(cfg);
    let mut group = c.benchmark_group("decision");
    for n in [12usize, 1_000, 100_000] {
        let kb = synthetic_knowledge(n, 1, &cfg).expect("synthetic knowledge");
        let mut rng = SplitMix64::new(2);
        let wrenches: Vec<_> = (0..1024).map(|_| random_wrench(&mut rng, controller.scaling().ranges())).collect();
        let mut i = 0;
        // Recall decisions (no learning): the common case.
        group.bench_with_input(BenchmarkId::new("recall", n), &n, |b, _| {
            b.iter(|| {
                let w = &wrenches[i % wrenches.len()];
                i += 1;
                let p = controller.scaling().pattern(w).unwrap();
                let d = controller.decide(&kb, &p).unwrap();
                black_box(selection::classify(cfg.selection(), 10.0, 5.0, d.motion, true))
            })
        });
    }
    group.finish();
    for (n, decisions) in [(12usize, 20_000usize), (1_000, 20_000), (100_000, 2_000)] {
        let r = decision_latency(n, decisions, 3).expect("latency");
        println!("decision latency (recall + 10% learning) {r}");
    }
}

criterion_group!(benches, decision);
criterion_main!(benches);
