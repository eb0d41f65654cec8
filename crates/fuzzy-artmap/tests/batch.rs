//! Batch prediction (`predict_batch`, `choose_batch`, `predict_category_batch`) against one call per point: the
//! same decisions bit for bit, on random models (arbitrary weights, duplicate categories, exact ties), and the same
//! errors.

use fuzzy_artmap::{
    ArtmapError, Choice, Epochs, FuzzyArt, FuzzyArtParams, FuzzyArtmap, FuzzyArtmapParams, MatchTracking,
    OverflowPolicy, PredictedCategory, SearchRule, SimplifiedArtmap, SimplifiedArtmapParams, datasets,
};
use proptest::prelude::*;

/// A simplified ARTMAP with exactly these categories (complement-coded boxes) and labels, built through the
/// persistence format.
fn model(dim: usize, alpha: f64, weights: &[Vec<f64>], labels: &[i64]) -> SimplifiedArtmap {
    let p = SimplifiedArtmapParams { art_a: FuzzyArtParams { alpha, ..Default::default() }, ..Default::default() };
    let net = SimplifiedArtmap::new(p.check().unwrap(), dim).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&net.to_json_string()).unwrap();
    let cats: Vec<serde_json::Value> = weights.iter().map(|w| serde_json::json!({ "w": w, "count": 1 })).collect();
    v["model"]["art_a"]["categories"] = serde_json::Value::Array(cats);
    v["model"]["labels"] = serde_json::json!(labels);
    SimplifiedArtmap::from_json_str(&v.to_string()).unwrap()
}

/// Values in [0, 1], often on a coarse grid (exact ties) or at the edges.
fn unit() -> impl Strategy<Value = f64> {
    prop_oneof![6 => 0.0..=1.0f64, 2 => (0..=8u8).prop_map(|i| f64::from(i) / 8.0), 1 => Just(0.0), 1 => Just(1.0)]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn predict_batch_equals_predict_per_point(
        dim in prop_oneof![1..=9usize, Just(12), Just(13)],
        raw in prop::collection::vec(prop::collection::vec(unit(), 26), 1..70),
        dups in prop::collection::vec(any::<prop::sample::Index>(), 0..6),
        probes in prop::collection::vec(prop::collection::vec(unit(), 13), 0..60),
        corner_probes in prop::collection::vec(any::<prop::sample::Index>(), 0..8),
        alpha in prop_oneof![Just(0.001), 1e-6..3.0f64],
    ) {
        // Box k spans [min(r_k, r_M+k), max(..)]: w = (lower corner, 1 - upper corner), as training leaves it.
        let mut weights: Vec<Vec<f64>> = raw
            .iter()
            .map(|r| {
                let lo: Vec<f64> = (0..dim).map(|k| r[k].min(r[13 + k])).collect();
                let hi: Vec<f64> = (0..dim).map(|k| r[k].max(r[13 + k])).collect();
                lo.into_iter().chain(hi.into_iter().map(|h| 1.0 - h)).collect()
            })
            .collect();
        for d in &dups {
            let w = weights[d.index(weights.len())].clone();
            weights.push(w);
        }
        let labels: Vec<i64> = (0..weights.len() as i64).map(|j| j * 7 % 5 - 2).collect();
        let net = model(dim, alpha, &weights, &labels);
        let mut rows: Vec<Vec<f64>> = probes.iter().map(|x| x[..dim].to_vec()).collect();
        // Inputs at a category's lower corner (inside or on its box, ties with duplicates).
        for c in &corner_probes {
            rows.push(net.art_a().lower_corner(c.index(net.len())).to_vec());
        }
        let flat: Vec<f64> = rows.concat();
        let mut out = vec![i64::MIN; rows.len()];
        net.predict_batch(&flat, &mut out).unwrap();
        let mut choices = vec![Choice { category: usize::MAX, choice: f64::NAN }; rows.len()];
        net.art_a().choose_batch(&flat, &mut choices).unwrap();
        for (i, x) in rows.iter().enumerate() {
            let p = net.predict(x).unwrap();
            prop_assert_eq!(out[i], p.label, "row {} {:?}", i, x);
            prop_assert_eq!(choices[i].category, p.category);
            prop_assert_eq!(choices[i].choice.to_bits(), p.choice.to_bits());
        }
    }

    #[test]
    fn predict_category_batch_equals_predict_category(
        xs in prop::collection::vec(prop::collection::vec(unit(), 3), 1..80),
        probes in prop::collection::vec(prop::collection::vec(unit(), 3), 0..50),
        rho_a in 0.0..=1.0f64,
    ) {
        let p = FuzzyArtmapParams {
            art_a: FuzzyArtParams { alpha: 0.001, beta: 1.0, rho: rho_a, search: SearchRule::Paper },
            art_b: FuzzyArtParams { alpha: 0.001, beta: 1.0, rho: 0.9, search: SearchRule::Paper },
            rho_ab: 0.7,
            match_tracking: MatchTracking::Plus { epsilon: 0.001 },
            overflow: OverflowPolicy::Skip,
        };
        let mut net = FuzzyArtmap::new(p.check().unwrap(), 3, 1).unwrap();
        for x in &xs {
            net.train_one(x, &[f64::from(u8::from(x[0] + x[1] > 1.0))]).unwrap();
        }
        let flat: Vec<f64> = probes.concat();
        let mut out = vec![PredictedCategory { art_a_category: 0, art_b_category: 0, choice: 0.0 }; probes.len()];
        net.predict_category_batch(&flat, &mut out).unwrap();
        for (o, x) in out.iter().zip(&probes) {
            let want = net.predict_category(x).unwrap();
            prop_assert_eq!((o.art_a_category, o.art_b_category, o.choice.to_bits()),
                (want.art_a_category, want.art_b_category, want.choice.to_bits()));
        }
    }
}

fn trained() -> SimplifiedArtmap {
    let d = datasets::circle_in_square(500, 11);
    let mut net = SimplifiedArtmap::new(SimplifiedArtmapParams::default().check().unwrap(), 2).unwrap();
    net.train_batch(&d.inputs, &d.labels, Epochs::Fixed(1)).unwrap();
    net
}

#[test]
fn the_circle_benchmark_test_set_predicts_identically() {
    let net = trained();
    let test = datasets::circle_in_square(3_001, 4_242);
    let mut out = vec![0i64; test.inputs.len()];
    net.predict_batch(test.inputs.as_flattened(), &mut out).unwrap();
    for (x, &y) in test.inputs.iter().zip(&out) {
        assert_eq!(net.predict(x).unwrap().label, y);
    }
}

#[test]
fn batch_errors_are_those_of_the_per_point_loop() {
    let net = trained();
    let mut out = [7i64; 4];
    // Shape.
    assert_eq!(
        net.predict_batch(&[0.5; 7], &mut out),
        Err(ArtmapError::BatchShapeMismatch { input: "a", rows: 4, dim: 2, found: 7 })
    );
    assert_eq!(out, [7; 4], "nothing written on a shape error");
    // An empty batch is fine, even for an untrained network.
    let untrained = SimplifiedArtmap::new(SimplifiedArtmapParams::default().check().unwrap(), 2).unwrap();
    assert_eq!(untrained.predict_batch(&[], &mut []), Ok(()));
    assert_eq!(untrained.predict_batch(&[0.5, 0.5], &mut out[..1]), Err(ArtmapError::Untrained));
    // A bad first row beats Untrained, as with one call per point.
    assert!(matches!(
        untrained.predict_batch(&[f64::NAN, 0.5], &mut out[..1]),
        Err(ArtmapError::NonFinite { index: 0, .. })
    ));
    // NaN, infinity, out of range: the first bad value's index in the whole slice; the rows before it predicted.
    for (bad, is_nan) in
        [(f64::NAN, true), (f64::INFINITY, true), (1.5, false), (-0.25, false), (-f64::MIN_POSITIVE, false)]
    {
        let mut x = vec![0.25, 0.75, 0.5, 0.5, 0.125, 0.875, 0.5, 0.5];
        x[5] = bad;
        x[6] = f64::NAN; // a later bad value is not the one reported
        let mut out = [7i64; 4];
        let e = net.predict_batch(&x, &mut out).unwrap_err();
        match e {
            ArtmapError::NonFinite { input: "a", index: 5, value } if is_nan => assert!(!value.is_finite()),
            ArtmapError::OutOfRange { input: "a", index: 5, value } if !is_nan => assert_eq!(value, bad),
            e => panic!("{bad}: {e:?}"),
        }
        assert_eq!(out[..2], [net.predict(&x[..2]).unwrap().label, net.predict(&x[2..4]).unwrap().label]);
        assert_eq!(out[2..], [7, 7], "rows from the bad one on are untouched");
    }
    // Edges 0, 1 and -0.0 are valid.
    let mut out = [7i64; 3];
    net.predict_batch(&[0.0, 1.0, -0.0, 0.0, 1.0, 1.0], &mut out).unwrap();
    assert_eq!(out[1], net.predict(&[-0.0, 0.0]).unwrap().label);
    // FuzzyArt: the same checks.
    let art: &FuzzyArt = net.art_a();
    let mut choices = [Choice { category: 0, choice: 0.0 }; 2];
    assert!(matches!(art.choose_batch(&[0.5; 3], &mut choices), Err(ArtmapError::BatchShapeMismatch { .. })));
    assert!(matches!(
        art.choose_batch(&[0.5, 0.5, 0.5, 2.0], &mut choices),
        Err(ArtmapError::OutOfRange { index: 3, .. })
    ));
    assert_eq!(choices[0], art.choose(&[0.5, 0.5]).unwrap());
}

#[test]
fn predict_category_batch_reports_a_cleared_prediction_before_a_later_bad_row() {
    let p = FuzzyArtmapParams {
        art_a: FuzzyArtParams { alpha: 0.001, beta: 1.0, rho: 0.0, search: SearchRule::Paper },
        art_b: FuzzyArtParams { alpha: 0.001, beta: 1.0, rho: 0.9, search: SearchRule::Paper },
        rho_ab: 0.0,
        match_tracking: MatchTracking::default(),
        overflow: OverflowPolicy::Skip,
    };
    let mut net = FuzzyArtmap::new(p.check().unwrap(), 1, 1).unwrap();
    net.train_one(&[0.25], &[0.0]).unwrap();
    net.train_one(&[0.375], &[1.0]).unwrap(); // clears category 0's prediction (rho_ab = 0)
    assert_eq!(net.map_field(0), None);
    let mut out = [PredictedCategory { art_a_category: 9, art_b_category: 9, choice: 0.0 }; 3];
    assert_eq!(
        net.predict_category_batch(&[0.3, 0.4, f64::NAN], &mut out),
        Err(ArtmapError::NoPrediction { art_a_category: 0 })
    );
    assert!(matches!(
        net.predict_category_batch(&[f64::NAN, 0.3, 0.4], &mut out),
        Err(ArtmapError::NonFinite { index: 0, .. })
    ));
    let untrained = FuzzyArtmap::new(p.check().unwrap(), 1, 1).unwrap();
    assert_eq!(untrained.predict_category_batch(&[0.3], &mut out[..1]), Err(ArtmapError::Untrained));
}
