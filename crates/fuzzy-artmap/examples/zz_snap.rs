use fuzzy_artmap::*;
fn main() {
    let out = std::env::args().nth(1).unwrap();
    let mut s = String::new();
    for (n, search, beta, rho) in [
        (100_000usize, SearchRule::Paper, 1.0, 0.0),
        (20_000, SearchRule::Exhaustive, 0.5, 0.3),
        (20_000, SearchRule::Paper, 0.7, 0.6),
    ] {
        let train = datasets::circle_in_square(n, 5);
        let p =
            SimplifiedArtmapParams { art_a: FuzzyArtParams { alpha: 0.001, beta, rho, search }, ..Default::default() }
                .check()
                .unwrap();
        let mut net = SimplifiedArtmap::new(p, 2).unwrap();
        let t0 = std::time::Instant::now();
        let r = net.train_batch(&train.inputs, &train.labels, Epochs::Fixed(2)).unwrap();
        eprintln!("n={n} {:?} cats={} {:?} {:?}", t0.elapsed(), net.len(), r.match_tracking_resets, r);
        s.push_str(&net.to_json_string());
        let test = datasets::circle_in_square(10_000, 9);
        for x in &test.inputs {
            let p = net.predict(x).unwrap();
            s.push_str(&format!("{} {} {:e}\n", p.category, p.label, p.choice));
        }
    }
    std::fs::write(out, s).unwrap();
}
