//! The 1992 paper's circle-in-the-square benchmark: test accuracy and ARTa category count against training-set
//! size, after one epoch and after training to convergence (simplified ARTMAP, rho_a_bar = 0, MT+).
//!
//! `cargo run --release -p fuzzy-artmap --example circle_in_square [search: paper|exhaustive]`

use fuzzy_artmap::{Epochs, FuzzyArtParams, SearchRule, SimplifiedArtmap, SimplifiedArtmapParams, datasets};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let search = match std::env::args().nth(1).as_deref() {
        Some("exhaustive") => SearchRule::Exhaustive,
        _ => SearchRule::Paper,
    };
    let test = datasets::circle_in_square(10_000, 4_242);
    let params = SimplifiedArtmapParams {
        art_a: FuzzyArtParams { search, ..FuzzyArtParams::default() },
        ..SimplifiedArtmapParams::default()
    }
    .check()?;
    println!("search rule {search:?}; test set 10000 points");
    println!("{:>7} | {:>9} {:>5} | {:>9} {:>5} {:>6}", "N", "1 epoch", "cats", "converged", "cats", "epochs");
    for n in [100, 1_000, 10_000, 100_000] {
        let train = datasets::circle_in_square(n, 1992 + n as u64);
        let mut one = SimplifiedArtmap::new(params, 2)?;
        one.train_batch(&train.inputs, &train.labels, Epochs::Fixed(1))?;
        let mut conv = SimplifiedArtmap::new(params, 2)?;
        let r = conv.train_batch(&train.inputs, &train.labels, Epochs::UntilConverged { max: 100 })?;
        println!(
            "{n:>7} | {:>8.2}% {:>5} | {:>8.2}% {:>5} {:>6}{}",
            100.0 * one.accuracy(&test.inputs, &test.labels)?,
            one.len(),
            100.0 * conv.accuracy(&test.inputs, &test.labels)?,
            conv.len(),
            r.epochs,
            if r.converged { "" } else { " (not converged)" }
        );
    }
    Ok(())
}
