//! The simulator on its real workload: the motions of recorded campaigns (Table 1 and a seeded
//! random protocol, all three geometries, successes and failures; `blindfold_sim::replay`)
//! replayed through the cell as the controller called it. Beside `step.rs`, which times one
//! benign state; `blindfold sim bench` prints motions per second and the cost per contact state.
//! `default` is the set recorded from today's default controller (`replay::recorded_default`).

use blindfold_sim::replay::{Sequence, recorded, recorded_default, recorded_steps, replay};
use blindfold_sim::{SimCell, SimConfig};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;

fn run(cell: &mut SimCell, set: &[Sequence]) {
    let steps = recorded_steps();
    for seq in set {
        replay(cell, seq, &steps, |s| {
            black_box(&s.reading);
        })
        .unwrap();
    }
}

fn bench(c: &mut Criterion) {
    let all = recorded();
    let mut group = c.benchmark_group("replay");
    group.sample_size(10);
    // The whole set, and one insertion of each kind: a Table 1 success per geometry and the
    // failed 300-motion circular insertion of the random protocol.
    let mut cases: Vec<(String, Vec<Sequence>)> =
        vec![("all".to_string(), all.clone()), ("default".to_string(), recorded_default())];
    for label in ["table1-1", "table1-17", "table1-20", "random9-29"] {
        cases.push((label.to_string(), all.iter().filter(|s| s.label == label).cloned().collect()));
    }
    for (name, set) in cases {
        let motions: usize = set.iter().map(|s| s.motions.len()).sum();
        let mut cell = SimCell::new(SimConfig::default()).unwrap();
        group.throughput(Throughput::Elements(motions as u64));
        group.bench_function(BenchmarkId::new("motions", name), |b| b.iter(|| run(&mut cell, &set)));
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
