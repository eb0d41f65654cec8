//! The table of `blindfold artmap bench`, without the binary: circle-in-the-square at N = 1k, 10k, 100k.
//!
//! `cargo run --release -p fuzzy-artmap --example bench_circle`

fn main() -> Result<(), fuzzy_artmap::ArtmapError> {
    println!(
        "{:>8} {:>9} {:>10} {:>10} {:>12} {:>14}",
        "N", "accuracy", "categories", "fit ms", "predict ms", "ns/cat/input"
    );
    for (n, repeats) in [(1_000, 20), (10_000, 10), (100_000, 3)] {
        let r = fuzzy_artmap::benchmark::circle_bench(n, repeats)?;
        println!(
            "{:>8} {:>8.2}% {:>10} {:>10.3} {:>12.3} {:>14.3}",
            r.n,
            100.0 * r.accuracy,
            r.categories,
            r.fit_ms,
            r.predict_ms,
            r.ns_per_category_input
        );
    }
    Ok(())
}
