//! The full Fuzzy ARTMAP's reporting contract: what `train_one`, `train_batch` and the batch prediction say about
//! what they did (the outcome, the counters, the map field, the overflow policy), each checked against the network
//! it describes.

use fuzzy_artmap::{
    ArtmapError, Epochs, FuzzyArtParams, FuzzyArtmap, FuzzyArtmapParams, MatchTracking, OverflowPolicy,
    PredictedCategory, SearchRule,
};

fn params(rho_a: f64, rho_b: f64, rho_ab: f64, mt: MatchTracking, overflow: OverflowPolicy) -> FuzzyArtmapParams {
    FuzzyArtmapParams {
        art_a: FuzzyArtParams { alpha: 0.001, beta: 1.0, rho: rho_a, search: SearchRule::Paper },
        art_b: FuzzyArtParams { alpha: 0.001, beta: 1.0, rho: rho_b, search: SearchRule::Paper },
        rho_ab,
        match_tracking: mt,
        overflow,
    }
}

fn net(p: FuzzyArtmapParams, dim_a: usize) -> FuzzyArtmap {
    FuzzyArtmap::new(p.check().unwrap(), dim_a, 1).unwrap()
}

#[test]
fn a_learned_outcome_is_not_an_overflow() {
    let mut n = net(params(0.8, 0.9, 0.7, MatchTracking::default(), OverflowPolicy::Skip), 2);
    let o = n.train_one(&[0.3, 0.7], &[0.0]).unwrap();
    assert!(!o.overflowed() && o.art_a_new() && o.art_b_new(), "{o:?}");
    let o = n.train_one(&[0.3, 0.7], &[0.0]).unwrap();
    assert!(!o.overflowed() && !o.art_a_new() && !o.art_b_new(), "{o:?}");
}

#[test]
fn the_configured_match_tracking_is_the_one_in_use() {
    for mt in [MatchTracking::Minus { epsilon: -0.01 }, MatchTracking::Zero, MatchTracking::Plus { epsilon: 0.05 }] {
        assert_eq!(net(params(0.5, 0.9, 0.7, mt, OverflowPolicy::Skip), 1).match_tracking(), mt);
    }
}

#[test]
fn the_map_fields_are_one_per_arta_category_as_map_field_reads_them() {
    let mut n = net(params(0.9, 0.9, 0.7, MatchTracking::default(), OverflowPolicy::Skip), 1);
    for (a, b) in [(0.1, 0.0), (0.5, 1.0), (0.9, 0.0)] {
        n.train_one(&[a], &[b]).unwrap();
    }
    let fields = n.map_fields();
    assert_eq!(fields.len(), n.art_a().len());
    assert_eq!(fields.len(), 3);
    for (j, f) in fields.iter().enumerate() {
        assert_eq!(*f, n.map_field(j));
    }
    assert_eq!(fields, &[Some(0), Some(1), Some(0)]);
}

#[test]
fn under_the_error_policy_an_overflow_is_an_error_and_changes_nothing() {
    let mut n = net(params(0.8, 0.9, 0.7, MatchTracking::Plus { epsilon: 0.001 }, OverflowPolicy::Error), 2);
    n.train_one(&[0.3, 0.7], &[0.0]).unwrap();
    let before = n.clone();
    assert!(matches!(n.train_one(&[0.3, 0.7], &[1.0]), Err(ArtmapError::MatchTrackingOverflow { resets: 1, .. })));
    assert_eq!(n, before);
    // In a batch: the pairs before the conflict stay learned, the error is the result.
    let mut b = net(params(0.8, 0.9, 0.7, MatchTracking::Plus { epsilon: 0.001 }, OverflowPolicy::Error), 2);
    let xs = [[0.3, 0.7], [0.9, 0.1], [0.3, 0.7], [0.5, 0.5]];
    let ys = [[0.0], [1.0], [1.0], [0.0]];
    assert!(matches!(b.train_batch(&xs, &ys, Epochs::Fixed(3)), Err(ArtmapError::MatchTrackingOverflow { .. })));
    assert_eq!(b.art_a().len(), 2, "the two pairs before the conflict, nothing after it");
}

#[test]
fn a_batch_counts_the_categories_of_both_modules() {
    let mut n = net(params(0.9, 0.9, 0.7, MatchTracking::default(), OverflowPolicy::Skip), 1);
    let xs = [[0.1], [0.5], [0.9], [0.1]];
    let ys = [[0.0], [1.0], [0.0], [0.0]];
    let r = n.train_batch(&xs, &ys, Epochs::Fixed(2)).unwrap();
    assert_eq!((n.art_a().len(), n.art_b().len()), (3, 2));
    assert_eq!(r.categories_committed, 5);
}

#[test]
fn a_change_in_artb_alone_keeps_training_going() {
    // ARTb with rho_b = 0 takes a near target into the category of the first; the same ARTa input each time
    // leaves ARTa's weights as they are.
    let mut n = net(params(0.9, 0.0, 0.7, MatchTracking::default(), OverflowPolicy::Skip), 1);
    n.train_batch(&[[0.4]], &[[0.45]], Epochs::Fixed(1)).unwrap();
    let before_a = n.art_a().weights(0).to_vec();
    // The first epoch widens ARTb's category to [0.45, 0.55] and changes nothing else: not quiet. The second is.
    let r = n.train_batch(&[[0.4]], &[[0.55]], Epochs::UntilConverged { max: 10 }).unwrap();
    assert_eq!(n.art_a().weights(0), &before_a[..]);
    assert_eq!((n.art_a().len(), n.art_b().len()), (1, 1));
    assert_eq!((r.epochs, r.converged, r.categories_committed), (2, true, 0));
}

#[test]
fn batch_prediction_stops_at_the_first_row_without_a_prediction() {
    // rho_ab = 0: category 0 learns two targets and loses its prediction; category 1 predicts target 0.
    let mut n = net(params(0.8, 0.9, 0.0, MatchTracking::default(), OverflowPolicy::Skip), 1);
    n.train_one(&[0.25], &[0.0]).unwrap();
    n.train_one(&[0.3], &[1.0]).unwrap();
    n.train_one(&[0.9], &[0.0]).unwrap();
    assert_eq!(n.map_fields(), &[None, Some(0)]);
    let unset = PredictedCategory { art_a_category: usize::MAX, art_b_category: usize::MAX, choice: -1.0 };
    let mut out = [unset; 3];
    let r = n.predict_category_batch(&[0.9, 0.27, 0.9], &mut out);
    assert_eq!(r, Err(ArtmapError::NoPrediction { art_a_category: 0 }));
    assert_eq!(out[0], n.predict_category(&[0.9]).unwrap());
    assert_eq!(out[1], unset);
    assert_eq!(out[2], unset, "nothing after the row without a prediction");
}

#[test]
fn a_cleared_map_field_stays_cleared_and_training_converges() {
    // rho_ab = 0: both targets resonate with ARTa category 0, whose prediction is cleared in the first epoch. The
    // second epoch changes nothing (a cleared field cleared again is no change) and training stops there.
    let mut n = net(params(0.8, 0.9, 0.0, MatchTracking::default(), OverflowPolicy::Skip), 1);
    let r = n.train_batch(&[[0.25], [0.3]], &[[0.0], [1.0]], Epochs::UntilConverged { max: 10 }).unwrap();
    assert_eq!(n.map_fields(), &[None]);
    assert_eq!((r.epochs, r.converged), (2, true));
}
