//! Criterion benches of the hot paths: on-line training, prediction (one point at a time and batched), and the
//! choice kernel at 100k categories.
//!
//! `CARGO_TARGET_DIR=... cargo bench -p fuzzy-artmap`

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use fuzzy_artmap::{
    Choice, Epochs, FuzzyArt, FuzzyArtParams, FuzzyArtmap, FuzzyArtmapParams, MatchTracking, OverflowPolicy,
    SearchRule, SimplifiedArtmap, SimplifiedArtmapParams, datasets,
};
use std::hint::black_box;

fn train(c: &mut Criterion) {
    let mut g = c.benchmark_group("train_one_epoch_circle");
    let params = SimplifiedArtmapParams::default().check().unwrap();
    for n in [1_000usize, 10_000] {
        let d = datasets::circle_in_square(n, 1992 + n as u64);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::from_parameter(n), &d, |b, d| {
            b.iter(|| {
                let mut net = SimplifiedArtmap::new(params, 2).unwrap();
                net.train_batch(&d.inputs, &d.labels, Epochs::Fixed(1)).unwrap();
                black_box(net.len())
            })
        });
    }
    g.finish();

    // The controller's configuration: full Fuzzy ARTMAP, 6-D wrench in, 1-of-12 motion code out.
    let params = FuzzyArtmapParams {
        art_a: FuzzyArtParams { alpha: 0.001, beta: 1.0, rho: 0.2, search: SearchRule::Paper },
        art_b: FuzzyArtParams { alpha: 0.001, beta: 1.0, rho: 0.9, search: SearchRule::Paper },
        rho_ab: 0.7,
        match_tracking: MatchTracking::Plus { epsilon: 0.001 },
        overflow: OverflowPolicy::Skip,
    }
    .check()
    .unwrap();
    let pairs: Vec<([f64; 6], [f64; 12])> = datasets::circle_in_square(3_000, 5)
        .inputs
        .chunks(3)
        .map(|p| {
            let a = [p[0][0], p[0][1], p[1][0], p[1][1], p[2][0], p[2][1]];
            let mut b = [0.0; 12];
            b[((a[0] + a[3]) * 5.99) as usize] = 1.0;
            (a, b)
        })
        .collect();
    c.bench_function("full_artmap_train_one_6d_1000_pairs", |bch| {
        bch.iter(|| {
            let mut net = FuzzyArtmap::new(params, 6, 12).unwrap();
            for (a, b) in &pairs {
                black_box(net.train_one(a, b).unwrap());
            }
            net.art_a().len()
        })
    });
}

fn predict(c: &mut Criterion) {
    let params = SimplifiedArtmapParams::default().check().unwrap();
    let test = datasets::circle_in_square(10_000, 4_242);
    let mut g = c.benchmark_group("predict_10k_points");
    g.throughput(Throughput::Elements(test.inputs.len() as u64));
    for n in [1_000usize, 10_000, 100_000] {
        let d = datasets::circle_in_square(n, 1992 + n as u64);
        let mut net = SimplifiedArtmap::new(params, 2).unwrap();
        net.train_batch(&d.inputs, &d.labels, Epochs::Fixed(1)).unwrap();
        let id = format!("trained_on_{n}_{}_categories", net.len());
        g.bench_function(format!("{id}_one_by_one"), |b| {
            b.iter(|| {
                let mut right = 0usize;
                for (x, &y) in test.inputs.iter().zip(&test.labels) {
                    right += usize::from(net.predict(black_box(x)).unwrap().label == y);
                }
                right
            })
        });
        let mut out = vec![0i64; test.labels.len()];
        g.bench_function(format!("{id}_batch"), |b| {
            b.iter(|| {
                net.predict_batch(black_box(test.inputs.as_flattened()), &mut out).unwrap();
                out.iter().zip(&test.labels).filter(|(p, y)| p == y).count()
            })
        });
    }
    g.finish();
}

/// A module with `n` point categories on a grid, built through the persistence format (training 100k distinct
/// categories one by one would take O(n^2)).
fn synthetic(n: usize) -> FuzzyArt {
    let side = (n as f64).sqrt().ceil() as usize;
    let cats: Vec<String> = (0..n)
        .map(|j| {
            let (x, y) = ((j % side) as f64 / side as f64, (j / side) as f64 / side as f64);
            format!("{{\"w\":[{x},{y},{},{}],\"count\":1}}", 1.0 - x, 1.0 - y)
        })
        .collect();
    let json = format!(
        "{{\"format\":\"fuzzy-artmap\",\"schema_version\":1,\"kind\":\"fuzzy_art\",\"model\":{{\"params\":\
         {{\"alpha\":0.001,\"beta\":1.0,\"rho\":0.0,\"search\":\"paper\"}},\"dim\":2,\"categories\":[{}]}}}}",
        cats.join(",")
    );
    FuzzyArt::from_json_str(&json).unwrap()
}

fn choice_kernel(c: &mut Criterion) {
    let mut g = c.benchmark_group("choose_one_input");
    for n in [1_000usize, 100_000] {
        let art = synthetic(n);
        let probes = datasets::circle_in_square(64, 3).inputs;
        // Throughput in categories: criterion's elements/s inverted is the cost per category and input.
        g.throughput(Throughput::Elements((n * probes.len()) as u64));
        g.bench_function(BenchmarkId::new("categories", n), |b| {
            b.iter(|| probes.iter().map(|x| art.choose(black_box(x)).unwrap().category).sum::<usize>())
        });
        let mut out = vec![Choice { category: 0, choice: 0.0 }; probes.len()];
        g.bench_function(BenchmarkId::new("categories_batch", n), |b| {
            b.iter(|| {
                art.choose_batch(black_box(probes.as_flattened()), &mut out).unwrap();
                out.iter().map(|c| c.category).sum::<usize>()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, train, predict, choice_kernel);
criterion_main!(benches);
