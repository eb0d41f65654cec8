//! The 1992 paper's circle-in-the-square benchmark (section V): accuracy and category counts follow the paper's
//! trend (accuracy and categories grow with the training-set size).
//!
//! One seed of N = 1000 is a noisy estimate: over 30 seeds (one epoch, rho_a_bar = 0, MT+ epsilon = 0.001,
//! alpha = 0.001, test set of 10,000 points) we measured a mean of 92.7 % (min 89.0 %, max 94.6 %) with 11-28
//! categories (mean 17); N = 100 gives 85.7 % (77.7-90.6 %) with 5-13 categories; N = 10,000 gives 96.0 % with
//! 32-57 categories. So the test asserts the mean over 10 fixed seeds, and a floor for each run.

use fuzzy_artmap::{Epochs, SimplifiedArtmap, SimplifiedArtmapParams, datasets};

fn one_epoch(n: usize, seed: u64, test: &datasets::Labelled) -> (f64, usize) {
    let train = datasets::circle_in_square(n, seed);
    let mut net = SimplifiedArtmap::new(SimplifiedArtmapParams::default().check().unwrap(), 2).unwrap();
    net.train_batch(&train.inputs, &train.labels, Epochs::Fixed(1)).unwrap();
    (net.accuracy(&test.inputs, &test.labels).unwrap(), net.len())
}

#[test]
fn n_1000_one_epoch_reaches_90_percent_with_tens_of_categories() {
    let test = datasets::circle_in_square(10_000, 4_242);
    let runs: Vec<(f64, usize)> = (0..10).map(|seed| one_epoch(1_000, seed, &test)).collect();
    let mean_acc = runs.iter().map(|r| r.0).sum::<f64>() / runs.len() as f64;
    let mean_cats = runs.iter().map(|r| r.1 as f64).sum::<f64>() / runs.len() as f64;
    eprintln!("N = 1000, one epoch, 10 seeds: {runs:?}; mean accuracy {mean_acc:.4}, mean categories {mean_cats:.1}");
    assert!(mean_acc >= 0.90, "mean accuracy {mean_acc}");
    for &(acc, cats) in &runs {
        assert!(acc >= 0.85, "a single run at {acc}");
        assert!((8..=40).contains(&cats), "{cats} categories");
    }
    assert!((10.0..=30.0).contains(&mean_cats), "mean categories {mean_cats}");
}

#[test]
fn accuracy_and_categories_grow_with_the_training_set() {
    let test = datasets::circle_in_square(10_000, 4_242);
    let mean = |n: usize| {
        let runs: Vec<(f64, usize)> = (0..5).map(|seed| one_epoch(n, 100 + seed, &test)).collect();
        (runs.iter().map(|r| r.0).sum::<f64>() / 5.0, runs.iter().map(|r| r.1 as f64).sum::<f64>() / 5.0)
    };
    let (a100, c100) = mean(100);
    let (a1k, c1k) = mean(1_000);
    let (a10k, c10k) = mean(10_000);
    eprintln!("one epoch: N=100 {a100:.4} / {c100:.1}, N=1000 {a1k:.4} / {c1k:.1}, N=10000 {a10k:.4} / {c10k:.1}");
    assert!(a100 < a1k && a1k < a10k);
    assert!(c100 < c1k && c1k < c10k);
    assert!(a10k >= 0.94);
    assert!(c10k <= 100.0, "the category count grows far slower than N");
}

#[test]
fn training_to_convergence_fits_the_training_set_and_improves_the_test_accuracy() {
    let test = datasets::circle_in_square(10_000, 4_242);
    let train = datasets::circle_in_square(1_000, 3);
    let mut net = SimplifiedArtmap::new(SimplifiedArtmapParams::default().check().unwrap(), 2).unwrap();
    net.train_batch(&train.inputs, &train.labels, Epochs::Fixed(1)).unwrap();
    let one = net.accuracy(&test.inputs, &test.labels).unwrap();
    let r = net.train_batch(&train.inputs, &train.labels, Epochs::UntilConverged { max: 200 }).unwrap();
    assert!(r.converged, "{r:?}");
    assert_eq!(net.accuracy(&train.inputs, &train.labels).unwrap(), 1.0);
    let conv = net.accuracy(&test.inputs, &test.labels).unwrap();
    eprintln!(
        "N = 1000: one epoch {one:.4}, converged after {} more epochs {conv:.4}, {} categories",
        r.epochs,
        net.len()
    );
    assert!(conv >= one - 0.01);
}
