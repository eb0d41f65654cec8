//! The circle-in-the-square speed and accuracy benchmark behind `blindfold artmap bench`.

use crate::datasets::circle_in_square;
use crate::{ArtmapError, Epochs, SimplifiedArtmap, SimplifiedArtmapParams};
use serde::Serialize;
use std::hint::black_box;
use std::time::Instant;

/// Size of the test set, and of the timed prediction batch.
pub const TEST_POINTS: usize = 10_000;

/// Seeds: training sets use `TRAIN_SEED + n`, the test set `TEST_SEED`.
pub const TRAIN_SEED: u64 = 1992;
/// Seed of the test set.
pub const TEST_SEED: u64 = 4_242;

/// One row of the benchmark.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BenchRow {
    /// Training-set size.
    pub n: usize,
    /// Test accuracy on [`TEST_POINTS`] fresh points (fraction in [0, 1]).
    pub accuracy: f64,
    /// ARTa categories after training.
    pub categories: usize,
    /// Wall time of one training epoch, milliseconds (best of the repetitions).
    pub fit_ms: f64,
    /// Wall time to predict the [`TEST_POINTS`] test points with [`SimplifiedArtmap::predict_batch`] and count the
    /// right ones, milliseconds (best of the repetitions).
    pub predict_ms: f64,
    /// `predict_ms` per input and per category, nanoseconds.
    pub ns_per_category_input: f64,
    /// The same with one [`SimplifiedArtmap::predict`] call per point, milliseconds (best of the repetitions).
    pub predict_one_by_one_ms: f64,
}

/// Trains a simplified ARTMAP (default parameters: `rho_a_bar = 0`, `alpha = 0.001`, `beta = 1`, MT+ with
/// `epsilon = 0.001`, paper search rule) for one epoch on `n` circle-in-the-square points and times training and
/// prediction. Training is repeated `repeats` times on fresh networks (identical results, the best time is kept);
/// prediction of the test set likewise, as one batch and one point at a time.
pub fn circle_bench(n: usize, repeats: usize) -> Result<BenchRow, ArtmapError> {
    let train = circle_in_square(n, TRAIN_SEED + n as u64);
    let test = circle_in_square(TEST_POINTS, TEST_SEED);
    let params = SimplifiedArtmapParams::default().check()?;
    let mut fit_s = f64::INFINITY;
    let mut net = SimplifiedArtmap::new(params, 2)?;
    for _ in 0..repeats.max(1) {
        let mut fresh = SimplifiedArtmap::new(params, 2)?;
        let t0 = Instant::now();
        fresh.train_batch(&train.inputs, &train.labels, Epochs::Fixed(1))?;
        fit_s = fit_s.min(t0.elapsed().as_secs_f64());
        net = fresh;
    }
    let inputs = test.inputs.as_flattened();
    let mut predicted = vec![0i64; test.labels.len()];
    let mut predict_s = f64::INFINITY;
    let mut right = 0usize;
    for _ in 0..repeats.max(1) {
        let t0 = Instant::now();
        net.predict_batch(black_box(inputs), &mut predicted)?;
        right = predicted.iter().zip(&test.labels).filter(|(p, y)| p == y).count();
        predict_s = predict_s.min(t0.elapsed().as_secs_f64());
    }
    let mut one_by_one_s = f64::INFINITY;
    for _ in 0..repeats.max(1) {
        let mut right_one = 0usize;
        let t0 = Instant::now();
        for (x, &y) in test.inputs.iter().zip(&test.labels) {
            let p = net.predict(black_box(x))?;
            right_one += usize::from(p.label == y);
        }
        one_by_one_s = one_by_one_s.min(t0.elapsed().as_secs_f64());
        black_box(right_one);
    }
    // The batch is bit-identical to one call per point (the tests prove it; this keeps the bench honest).
    for (x, &p) in test.inputs.iter().zip(&predicted) {
        assert_eq!(net.predict(x)?.label, p, "predict_batch and predict disagree at {x:?}");
    }
    let categories = net.len();
    Ok(BenchRow {
        n,
        accuracy: right as f64 / TEST_POINTS as f64,
        categories,
        fit_ms: fit_s * 1e3,
        predict_ms: predict_s * 1e3,
        ns_per_category_input: predict_s * 1e9 / (TEST_POINTS as f64 * categories as f64),
        predict_one_by_one_ms: one_by_one_s * 1e3,
    })
}
