//! Property tests (proptest) of the invariants the 1992 paper's stability results rest on.

use fuzzy_artmap::{
    Epochs, FuzzyArt, FuzzyArtParams, FuzzyArtmap, FuzzyArtmapParams, MatchTracking, OverflowPolicy, SearchRule,
    SimplifiedArtmap, SimplifiedArtmapParams,
};
use proptest::prelude::*;

fn unit() -> impl Strategy<Value = f64> {
    // Mix of arbitrary values and the edges 0 and 1.
    prop_oneof![8 => 0.0..=1.0f64, 1 => Just(0.0), 1 => Just(1.0)]
}

fn points(dim: usize, max: usize) -> impl Strategy<Value = Vec<Vec<f64>>> {
    prop::collection::vec(prop::collection::vec(unit(), dim), 1..max)
}

fn art_params() -> impl Strategy<Value = FuzzyArtParams> {
    (
        prop_oneof![Just(0.001), 0.0001..2.0f64],
        prop_oneof![Just(1.0), 0.05..=1.0f64],
        0.0..=1.0f64,
        prop_oneof![Just(SearchRule::Paper), Just(SearchRule::Exhaustive)],
    )
        .prop_map(|(alpha, beta, rho, search)| FuzzyArtParams { alpha, beta, rho, search })
}

/// A consistent labelling: the label is a function of the point.
fn labels_of(xs: &[Vec<f64>], thresh: f64) -> Vec<i64> {
    xs.iter().map(|x| i64::from(x[0] + x[1] > thresh) + i64::from(x[0] > 0.7)).collect()
}

fn in_box(w: &[f64], x: &[f64]) -> bool {
    let m = x.len();
    (0..m).all(|k| w[k] <= x[k] && w[m + k] <= 1.0 - x[k])
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Fast learning (beta = 1): the resonating category learns exactly w_new = I ∧ w_old (eq. 11); every other
    /// category is untouched.
    #[test]
    fn fast_learning_is_the_fuzzy_and(xs in points(3, 40), rho in 0.0..=1.0f64, alpha in 0.0001..1.0f64) {
        let p = FuzzyArtParams { alpha, beta: 1.0, rho, search: SearchRule::Paper }.check().unwrap();
        let mut art = FuzzyArt::new(p, 3).unwrap();
        for x in &xs {
            let before = art.clone();
            let o = art.train_one(x).unwrap();
            let i: Vec<f64> = x.iter().copied().chain(x.iter().map(|v| 1.0 - v)).collect();
            if o.newly_committed {
                prop_assert_eq!(o.category, before.len());
                prop_assert_eq!(art.weights(o.category), &i[..]);
            } else {
                let want: Vec<f64> = i.iter().zip(before.weights(o.category)).map(|(a, w)| a.min(*w)).collect();
                prop_assert_eq!(art.weights(o.category), &want[..]);
            }
            for j in 0..before.len() {
                if j != o.category {
                    prop_assert_eq!(art.weights(j), before.weights(j));
                }
            }
        }
    }

    /// Weights never grow, with fast learning or slow recode, under either search rule.
    #[test]
    fn weights_never_grow(xs in points(2, 60), p in art_params()) {
        let mut art = FuzzyArt::new(p.check().unwrap(), 2).unwrap();
        for x in &xs {
            let before = art.clone();
            art.train_one(x).unwrap();
            for j in 0..before.len() {
                for (new, old) in art.weights(j).iter().zip(before.weights(j)) {
                    prop_assert!(new <= old, "category {} grew: {} > {}", j, new, old);
                }
            }
        }
    }

    /// Every category still passes the vigilance it was committed under: with fast learning its hyperbox holds
    /// every input it absorbed (match 1), so |w_j| / M >= rho (eq. 7), and its count is the number it absorbed.
    #[test]
    fn categories_keep_their_vigilance(xs in points(2, 60), rho in 0.0..=1.0f64, alpha in 0.0001..1.0f64,
                                       exhaustive in any::<bool>()) {
        let search = if exhaustive { SearchRule::Exhaustive } else { SearchRule::Paper };
        let p = FuzzyArtParams { alpha, beta: 1.0, rho, search }.check().unwrap();
        let mut art = FuzzyArt::new(p, 2).unwrap();
        let mut absorbed: Vec<Vec<Vec<f64>>> = Vec::new();
        for x in &xs {
            let o = art.train_one(x).unwrap();
            if o.newly_committed {
                absorbed.push(Vec::new());
            }
            absorbed[o.category].push(x.clone());
        }
        for (j, inputs) in absorbed.iter().enumerate() {
            prop_assert_eq!(art.counts(j), inputs.len() as u64);
            let w = art.weights(j);
            prop_assert!(art.norm(j) / 2.0 >= rho, "category {} too big: |w| = {}", j, art.norm(j));
            for x in inputs {
                prop_assert!(in_box(w, x));
            }
        }
    }

    /// ARTMAP: ARTa categories respect the baseline vigilance rho_a_bar, and each input lies in the box of the
    /// category that learned it, which maps to the input's ARTb category.
    #[test]
    fn artmap_categories_keep_baseline_vigilance(xs in points(2, 40), rho_a in 0.0..=1.0f64,
                                                 labels in prop::collection::vec(0..3u8, 40)) {
        let params = FuzzyArtmapParams {
            art_a: FuzzyArtParams { alpha: 0.001, beta: 1.0, rho: rho_a, search: SearchRule::Paper },
            art_b: FuzzyArtParams { alpha: 0.001, beta: 1.0, rho: 1.0, search: SearchRule::Paper },
            rho_ab: 0.7,
            match_tracking: MatchTracking::Plus { epsilon: 0.001 },
            overflow: OverflowPolicy::Skip,
        };
        let mut net = FuzzyArtmap::new(params.check().unwrap(), 2, 1).unwrap();
        for (x, &y) in xs.iter().zip(&labels) {
            let b = [f64::from(y) / 2.0];
            let o = net.train_one(x, &b).unwrap();
            if let Some(j) = o.art_a_category() {
                prop_assert!(in_box(net.art_a().weights(j), x));
                prop_assert_eq!(net.map_field(j), o.art_b_category());
                prop_assert_eq!(net.art_b().lower_corner(o.art_b_category().unwrap()), &b[..]);
            }
        }
        for j in 0..net.art_a().len() {
            prop_assert!(net.art_a().norm(j) / 2.0 >= rho_a);
        }
    }

    /// Trained to convergence on consistent data (a label is a function of the point), the network predicts
    /// every training sample correctly: with MT+ (epsilon > 0) a training fixed point in which some sample's first
    /// choice predicts the wrong label is impossible (the category that finally codes it would have a larger
    /// choice), so training ends in a quiet epoch. Runs in which two points of different classes are too close for
    /// MT+ to separate (overflow, see `mt_plus_resolution_is_about_m_times_epsilon`) are excluded. MT0 behaves the
    /// same except on exact ties. MT- does not: see the next property.
    #[test]
    fn convergence_on_consistent_data_fits_the_training_set(xs in points(2, 60), thresh in 0.2..1.8f64,
                                                           exhaustive in any::<bool>(), zero in any::<bool>()) {
        let search = if exhaustive { SearchRule::Exhaustive } else { SearchRule::Paper };
        let match_tracking = if zero { MatchTracking::Zero } else { MatchTracking::Plus { epsilon: 0.001 } };
        let ys = labels_of(&xs, thresh);
        let p = SimplifiedArtmapParams {
            art_a: FuzzyArtParams { alpha: 0.001, beta: 1.0, rho: 0.0, search },
            match_tracking,
            overflow: OverflowPolicy::Skip,
        };
        let mut net = SimplifiedArtmap::new(p.check().unwrap(), 2).unwrap();
        let r = net.train_batch(&xs, &ys, Epochs::UntilConverged { max: 100 }).unwrap();
        prop_assume!(r.overflows == 0);
        prop_assert!(r.converged, "{:?}", r);
        prop_assert_eq!(net.accuracy(&xs, &ys).unwrap(), 1.0);
    }

    /// MT- can settle on a fixed point that mispredicts a training sample (regression test
    /// `mt_minus_can_settle_on_a_fixed_point_that_mispredicts_a_training_sample`), so `converged` is never
    /// reported for it; whenever it is reported, the training set is fitted.
    #[test]
    fn mt_minus_converged_means_fitted(xs in points(2, 60), thresh in 0.2..1.8f64) {
        let ys = labels_of(&xs, thresh);
        let p = SimplifiedArtmapParams { match_tracking: MatchTracking::Minus { epsilon: -0.001 }, ..Default::default() };
        let mut net = SimplifiedArtmap::new(p.check().unwrap(), 2).unwrap();
        let r = net.train_batch(&xs, &ys, Epochs::UntilConverged { max: 50 }).unwrap();
        if r.converged {
            prop_assert_eq!(net.accuracy(&xs, &ys).unwrap(), 1.0);
        }
    }

    /// Stability: learning a new, well-separated class changes neither the old categories nor any prediction in
    /// the old region.
    #[test]
    fn a_new_separated_class_leaves_old_predictions_alone(
        old in prop::collection::vec((0.0..0.4f64, 0.0..0.4f64), 2..40),
        new in prop::collection::vec((0.7..=1.0f64, 0.7..=1.0f64), 1..20),
        probes in prop::collection::vec((0.0..0.4f64, 0.0..0.4f64), 20),
    ) {
        let old_x: Vec<[f64; 2]> = old.iter().map(|&(x, y)| [x, y]).collect();
        let old_y: Vec<i64> = old_x.iter().map(|p| i64::from(p[0] > p[1])).collect();
        let mut net = SimplifiedArtmap::new(SimplifiedArtmapParams::default().check().unwrap(), 2).unwrap();
        let r = net.train_batch(&old_x, &old_y, Epochs::UntilConverged { max: 100 }).unwrap();
        prop_assume!(r.converged);
        let before = net.clone();
        let probe_x: Vec<[f64; 2]> = probes.iter().map(|&(x, y)| [x, y]).collect();
        let new_x: Vec<[f64; 2]> = new.iter().map(|&(x, y)| [x, y]).collect();
        net.train_batch(&new_x, &vec![2; new_x.len()], Epochs::Fixed(1)).unwrap();
        for j in 0..before.len() {
            prop_assert_eq!(net.art_a().weights(j), before.art_a().weights(j));
        }
        for x in old_x.iter().chain(&probe_x) {
            prop_assert_eq!(net.predict(x).unwrap(), before.predict(x).unwrap());
        }
        for x in &new_x {
            prop_assert_eq!(net.predict(x).unwrap().label, 2);
        }
    }

    /// Save/load round trip: identical model, bit-identical predictions (including T_J).
    #[test]
    fn save_load_round_trip_predicts_bit_identically(xs in points(3, 50), probes in points(3, 30),
                                                     p in art_params(), labels in prop::collection::vec(0..4i64, 50)) {
        let mut net = SimplifiedArtmap::new(SimplifiedArtmapParams { art_a: p, ..Default::default() }.check().unwrap(), 3).unwrap();
        net.train_batch(&xs, &labels[..xs.len()], Epochs::Fixed(2)).unwrap();
        let loaded = SimplifiedArtmap::from_json_str(&net.to_json_string()).unwrap();
        prop_assert_eq!(&loaded, &net);
        for x in probes.iter().chain(&xs) {
            let (a, b) = (net.predict(x).unwrap(), loaded.predict(x).unwrap());
            prop_assert_eq!(a.category, b.category);
            prop_assert_eq!(a.label, b.label);
            prop_assert_eq!(a.choice.to_bits(), b.choice.to_bits());
        }
        // And the loaded model keeps training identically.
        let (mut n1, mut n2) = (net, loaded);
        for (x, y) in probes.iter().zip(0..) {
            prop_assert_eq!(n1.train_one(x, y % 3).unwrap(), n2.train_one(x, y % 3).unwrap());
        }
        prop_assert_eq!(n1, n2);
    }
}
