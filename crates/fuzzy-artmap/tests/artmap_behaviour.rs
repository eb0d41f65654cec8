//! Fuzzy ARTMAP and simplified ARTMAP behaviour: match tracking, overflow, conflicting labels, errors.

use fuzzy_artmap::{
    ArtmapError, Epochs, FuzzyArtParams, FuzzyArtmap, FuzzyArtmapParams, LabelOutcome, MatchTracking, OverflowPolicy,
    SearchRule, SimplifiedArtmap, SimplifiedArtmapParams, TrainOutcome,
};

fn controller_params(mt: MatchTracking, overflow: OverflowPolicy) -> FuzzyArtmapParams {
    FuzzyArtmapParams {
        art_a: FuzzyArtParams { alpha: 0.001, beta: 1.0, rho: 0.2, search: SearchRule::Paper },
        art_b: FuzzyArtParams { alpha: 0.001, beta: 1.0, rho: 0.9, search: SearchRule::Paper },
        rho_ab: 0.7,
        match_tracking: mt,
        overflow,
    }
}

fn simplified(mt: MatchTracking, overflow: OverflowPolicy) -> SimplifiedArtmap {
    let p = SimplifiedArtmapParams { match_tracking: mt, overflow, ..Default::default() };
    SimplifiedArtmap::new(p.check().unwrap(), 2).unwrap()
}

#[test]
fn predicting_before_training_is_an_error_not_a_sentinel() {
    let net =
        FuzzyArtmap::new(controller_params(MatchTracking::default(), OverflowPolicy::Skip).check().unwrap(), 3, 2)
            .unwrap();
    assert_eq!(net.predict(&[0.1, 0.2, 0.3]), Err(ArtmapError::Untrained));
    assert_eq!(net.map_field(0), None);
    let s = simplified(MatchTracking::default(), OverflowPolicy::Skip);
    assert_eq!(s.predict(&[0.1, 0.2]), Err(ArtmapError::Untrained));
}

#[test]
fn bad_inputs_are_rejected_and_nothing_is_learned() {
    let mut net =
        FuzzyArtmap::new(controller_params(MatchTracking::default(), OverflowPolicy::Skip).check().unwrap(), 2, 1)
            .unwrap();
    assert_eq!(
        net.train_one(&[0.1], &[0.5]),
        Err(ArtmapError::DimensionMismatch { input: "a", expected: 2, found: 1 })
    );
    assert_eq!(
        net.train_one(&[0.1, 0.2], &[0.5, 0.1]),
        Err(ArtmapError::DimensionMismatch { input: "b", expected: 1, found: 2 })
    );
    assert!(matches!(
        net.train_one(&[0.1, f64::NAN], &[0.5]),
        Err(ArtmapError::NonFinite { input: "a", index: 1, .. })
    ));
    assert_eq!(net.train_one(&[0.1, 0.2], &[1.5]), Err(ArtmapError::OutOfRange { input: "b", index: 0, value: 1.5 }));
    assert_eq!(
        net.train_one(&[-1e-9, 0.2], &[0.5]),
        Err(ArtmapError::OutOfRange { input: "a", index: 0, value: -1e-9 })
    );
    assert!(net.art_a().is_empty() && net.art_b().is_empty());
    // A batch with one bad row learns nothing at all.
    let xs = [[0.1, 0.2], [0.3, 2.0]];
    let ys = [[0.0], [1.0]];
    assert!(matches!(net.train_batch(&xs, &ys, Epochs::Fixed(1)), Err(ArtmapError::OutOfRange { index: 1, .. })));
    assert!(net.art_a().is_empty());
    assert_eq!(
        net.train_batch(&xs[..1], &ys, Epochs::Fixed(1)),
        Err(ArtmapError::BatchLengthMismatch { inputs: 1, targets: 2 })
    );
    assert!(matches!(
        FuzzyArtmap::new(controller_params(MatchTracking::default(), OverflowPolicy::Skip).check().unwrap(), 2, 0),
        Err(ArtmapError::ZeroDimension { input: "b" })
    ));
}

#[test]
fn full_artmap_learns_a_two_class_map_and_reports_outcomes() {
    let mut net =
        FuzzyArtmap::new(controller_params(MatchTracking::default(), OverflowPolicy::Skip).check().unwrap(), 2, 1)
            .unwrap();
    let o = net.train_one(&[0.25, 0.25], &[0.0]).unwrap();
    assert_eq!(
        o,
        TrainOutcome::Learned {
            art_a_category: 0,
            art_a_new: true,
            art_b_category: 0,
            art_b_new: true,
            match_tracking_resets: 0
        }
    );
    // Close to category 0 but another class: category 0 is chosen first, mismatches, match tracking.
    let o = net.train_one(&[0.5, 0.25], &[1.0]).unwrap();
    assert_eq!(o.art_a_category(), Some(1));
    assert!(o.art_a_new() && o.art_b_new());
    assert_eq!(o.match_tracking_resets(), 1);
    // Same class as category 0: it grows (fast learning: w = I ∧ w).
    let o = net.train_one(&[0.125, 0.25], &[0.0]).unwrap();
    assert_eq!(o.art_a_category(), Some(0));
    assert!(!o.art_a_new() && !o.art_b_new());
    assert_eq!(net.art_a().weights(0), &[0.125, 0.25, 0.75, 0.75]);
    assert_eq!(net.art_a().counts(0), 2);
    assert_eq!(net.map_field(0), Some(0));
    assert_eq!(net.map_field(1), Some(1));
    let p = net.predict(&[0.5, 0.3]).unwrap();
    assert_eq!((p.art_a_category, p.art_b_category), (1, 1));
    assert_eq!(p.prototype, vec![1.0]);
    assert_eq!(net.predict_category(&[0.5, 0.3]).unwrap().choice, p.choice);
}

/// MT+: an input identical to a point category with another label drives rho_a to 1 + epsilon: F2 shuts down,
/// nothing is learned and no duplicate category appears; the first label stays.
#[test]
fn mt_plus_identical_inputs_with_different_labels_overflow_and_learn_nothing() {
    let mut n = simplified(MatchTracking::Plus { epsilon: 0.001 }, OverflowPolicy::Skip);
    n.train_one(&[0.3, 0.7], 0).unwrap();
    let before = n.clone();
    match n.train_one(&[0.3, 0.7], 1).unwrap() {
        LabelOutcome::Overflow { rho_a, match_tracking_resets } => {
            assert_eq!(match_tracking_resets, 1);
            assert!(rho_a > 1.0);
        }
        other => panic!("expected overflow, got {other:?}"),
    }
    assert_eq!(n, before, "nothing learned");
    assert_eq!(n.predict(&[0.3, 0.7]).unwrap().label, 0);
    let mut e = simplified(MatchTracking::Plus { epsilon: 0.001 }, OverflowPolicy::Error);
    e.train_one(&[0.3, 0.7], 0).unwrap();
    let before = e.clone();
    assert!(matches!(e.train_one(&[0.3, 0.7], 1), Err(ArtmapError::MatchTrackingOverflow { resets: 1, .. })));
    assert_eq!(e, before);
}

/// The full ARTMAP overflow is transactional: ARTb does not keep a category for the rejected target either.
#[test]
fn full_artmap_overflow_leaves_artb_untouched() {
    let mut net =
        FuzzyArtmap::new(controller_params(MatchTracking::default(), OverflowPolicy::Skip).check().unwrap(), 2, 1)
            .unwrap();
    net.train_one(&[0.3, 0.7], &[0.0]).unwrap();
    let before = net.clone();
    let o = net.train_one(&[0.3, 0.7], &[1.0]).unwrap();
    assert!(o.overflowed());
    assert_eq!(o.art_a_category(), None);
    assert_eq!(net, before);
    assert_eq!(net.art_b().len(), 1);
}

/// MT0 and MT-: the uncommitted node still passes (rho_a <= 1), so a same-weight category with the new label is
/// committed; test mode keeps the older one (ties to the lowest index).
#[test]
fn mt_zero_and_minus_commit_a_second_category_for_a_conflicting_identical_input() {
    for mt in [MatchTracking::Zero, MatchTracking::Minus { epsilon: -0.001 }] {
        let mut n = simplified(mt, OverflowPolicy::Skip);
        n.train_one(&[0.3, 0.7], 0).unwrap();
        let o = n.train_one(&[0.3, 0.7], 1).unwrap();
        assert_eq!(o, LabelOutcome::Learned { category: 1, newly_committed: true, match_tracking_resets: 1 });
        assert_eq!(n.art_a().weights(0), n.art_a().weights(1));
        assert_eq!(n.predict(&[0.3, 0.7]).unwrap().label, 0);
        // Presented again, each label resonates with its own category: nothing new is committed.
        let o = n.train_one(&[0.3, 0.7], 1).unwrap();
        assert_eq!(o.category(), Some(1));
        assert_eq!(n.len(), 2);
    }
}

/// MT variants differ: after a mismatch with match `m`, MT- accepts another category with the same match `m`, MT+
/// does not.
#[test]
fn mt_minus_accepts_an_equal_match_that_mt_plus_rejects() {
    // Category 0 = point (0.5, 0.5) label 0; category 1 = point (0.5, 0.75) label 1 (rho = 0.95 keeps them
    // apart: match of (0.5, 0.75) to category 0 is 1 - 0.25 / 2 = 0.875).
    let build = |mt| {
        let p = SimplifiedArtmapParams {
            art_a: FuzzyArtParams { alpha: 0.001, beta: 1.0, rho: 0.9, search: SearchRule::Paper },
            match_tracking: mt,
            overflow: OverflowPolicy::Skip,
        };
        let mut n = SimplifiedArtmap::new(p.check().unwrap(), 2).unwrap();
        n.train_one(&[0.5, 0.5], 0).unwrap();
        n.train_one(&[0.5, 0.75], 1).unwrap();
        assert_eq!(n.len(), 2);
        n
    };
    // (0.5, 0.625) has match 0.9375 with both; T ties -> category 0 first (label 0): mismatch for label 1.
    let mut plus = build(MatchTracking::Plus { epsilon: 0.001 });
    let mut minus = build(MatchTracking::Minus { epsilon: -0.001 });
    let op = plus.train_one(&[0.5, 0.625], 1).unwrap();
    let om = minus.train_one(&[0.5, 0.625], 1).unwrap();
    assert_eq!(om, LabelOutcome::Learned { category: 1, newly_committed: false, match_tracking_resets: 1 });
    assert_eq!(op, LabelOutcome::Learned { category: 2, newly_committed: true, match_tracking_resets: 1 });
}

#[test]
fn vigilance_is_restored_for_every_input() {
    // After a match-tracking episode raised rho_a, the next input starts again from rho_a_bar = 0 and can join a
    // far-away category of its class.
    let mut n = simplified(MatchTracking::default(), OverflowPolicy::Skip);
    n.train_one(&[0.25, 0.25], 0).unwrap();
    n.train_one(&[0.375, 0.25], 1).unwrap(); // mismatch on 0, rho_a raised, new category 1
    let o = n.train_one(&[0.25, 0.5], 0).unwrap(); // match with category 0 = 0.875 only
    assert_eq!(o, LabelOutcome::Learned { category: 0, newly_committed: false, match_tracking_resets: 0 });
}

#[test]
fn rho_ab_zero_disables_the_map_field_reset_and_clears_the_prediction() {
    let mut p = controller_params(MatchTracking::default(), OverflowPolicy::Skip);
    p.rho_ab = 0.0;
    p.art_a.rho = 0.0;
    let mut net = FuzzyArtmap::new(p.check().unwrap(), 1, 1).unwrap();
    net.train_one(&[0.25], &[0.0]).unwrap();
    let o = net.train_one(&[0.375], &[1.0]).unwrap();
    assert_eq!(o.art_a_category(), Some(0));
    assert_eq!(o.match_tracking_resets(), 0);
    assert_eq!(net.map_field(0), None);
    assert_eq!(net.predict(&[0.3]), Err(ArtmapError::NoPrediction { art_a_category: 0 }));
}

#[test]
fn batch_training_converges_on_consistent_data() {
    let xs: Vec<[f64; 2]> = (0..40).map(|i| [(i % 8) as f64 / 8.0, (i / 8) as f64 / 5.0]).collect();
    let ys: Vec<i64> = xs.iter().map(|x| i64::from(x[0] + x[1] > 0.9)).collect();
    let mut n = simplified(MatchTracking::default(), OverflowPolicy::Skip);
    let r = n.train_batch(&xs, &ys, Epochs::UntilConverged { max: 50 }).unwrap();
    assert!(r.converged, "{r:?}");
    assert!(r.epochs >= 2);
    assert_eq!(n.accuracy(&xs, &ys).unwrap(), 1.0);
    // Fixed epochs run exactly that many.
    let mut m = simplified(MatchTracking::default(), OverflowPolicy::Skip);
    assert_eq!(m.train_batch(&xs, &ys, Epochs::Fixed(3)).unwrap().epochs, 3);
}

#[test]
fn inconsistent_data_never_converges_under_mt_plus_and_never_duplicates() {
    let xs = [[0.5, 0.5], [0.5, 0.5], [0.1, 0.9]];
    let ys = [0, 1, 0];
    let mut n = simplified(MatchTracking::default(), OverflowPolicy::Skip);
    let r = n.train_batch(&xs, &ys, Epochs::UntilConverged { max: 5 }).unwrap();
    assert!(!r.converged);
    assert_eq!(r.epochs, 5);
    // Epoch 1: (0.5, 0.5) -> 1 overflows against the point category of label 0. Then (0.1, 0.9) grows that
    // category into a box, so in epoch 2 the label-1 pair gets its own point category (match |w_0| / M = 0.6), and
    // from epoch 3 on it is the label-0 pair that overflows against that point category, every epoch.
    assert_eq!(r.overflows, 4);
    assert_eq!(r.last_epoch_overflows, 1);
    assert_eq!(n.len(), 2);
    assert_eq!(n.predict(&[0.5, 0.5]).unwrap().label, 1);
    let mut e = simplified(MatchTracking::default(), OverflowPolicy::Error);
    assert!(matches!(
        e.train_batch(&xs, &ys, Epochs::UntilConverged { max: 5 }),
        Err(ArtmapError::MatchTrackingOverflow { .. })
    ));
}

/// MT+ separates a point inside another class's hyperbox (the match is |w_J| / M < 1, so rho_a stays <= 1 and a
/// new point category is committed), but not two points of different classes closer than about M * epsilon in L1:
/// that overflows.
#[test]
fn mt_plus_resolution_is_about_m_times_epsilon() {
    let xs = [[0.25, 0.25], [0.5, 0.5], [0.375, 0.375]];
    let ys = [0, 0, 1];
    let mut plus = simplified(MatchTracking::Plus { epsilon: 0.001 }, OverflowPolicy::Skip);
    let r = plus.train_batch(&xs, &ys, Epochs::UntilConverged { max: 10 }).unwrap();
    assert!(r.converged, "{r:?}");
    assert_eq!((plus.len(), r.overflows), (2, 0));
    assert_eq!(plus.accuracy(&xs, &ys).unwrap(), 1.0);
    // |I ∧ w_0| / M = 0.99975 for a point 0.0005 away: rho_a = 1.00075 > 1 with epsilon = 0.001...
    let mut coarse = simplified(MatchTracking::Plus { epsilon: 0.001 }, OverflowPolicy::Skip);
    coarse.train_one(&[0.5, 0.5], 0).unwrap();
    assert!(coarse.train_one(&[0.5005, 0.5], 1).unwrap().overflowed());
    // ... but 0.99985 <= 1 with epsilon = 0.0001.
    let mut fine = simplified(MatchTracking::Plus { epsilon: 0.0001 }, OverflowPolicy::Skip);
    fine.train_one(&[0.5, 0.5], 0).unwrap();
    assert_eq!(fine.train_one(&[0.5005, 0.5], 1).unwrap().category(), Some(1));
}

/// Found by proptest: under MT- two overlapping boxes of different labels both contain sample 8. Its first choice
/// (category 3, label 1, larger |w|) mismatches, MT- lowers rho_a to just below that match, category 0 (label 0,
/// match 0.0002 lower) then passes and resonates without changing. Nothing ever changes again, yet test mode
/// (the first choice) mispredicts sample 8. MT+ (rho_a just above the match) commits a point category instead.
#[test]
fn mt_minus_can_settle_on_a_fixed_point_that_mispredicts_a_training_sample() {
    let xs = [
        [0.0, 0.0],
        [0.0, 0.0],
        [0.547628177635755, 0.4596988151534183],
        [0.0, 0.0],
        [0.0, 0.0],
        [0.8597746070539859, 0.5400871875597218],
        [0.0, 0.3954321661400562],
        [0.37752741321711186, 0.724321858406268],
        [0.3171385507485271, 0.05077022581329602],
        [0.1596586350829315, 0.29023695249904186],
        [1.0, 0.0],
        [0.6183862809571481, 0.038247232203095484],
        [0.0, 0.0],
    ];
    let ys: Vec<i64> =
        xs.iter().map(|x| i64::from(x[0] + x[1] > 0.43497177739385084) + i64::from(x[0] > 0.7)).collect();
    let mut minus = simplified(MatchTracking::Minus { epsilon: -0.001 }, OverflowPolicy::Skip);
    let r = minus.train_batch(&xs, &ys, Epochs::UntilConverged { max: 30 }).unwrap();
    assert!(!r.converged);
    let fixed = minus.clone();
    let o = minus.train_one(&xs[8], ys[8]).unwrap();
    assert_eq!(o, LabelOutcome::Learned { category: 0, newly_committed: false, match_tracking_resets: 1 });
    assert_eq!(minus.len(), fixed.len());
    assert_eq!(minus.art_a().all_weights(), fixed.art_a().all_weights(), "a fixed point: no weight changes");
    assert_ne!(minus.predict(&xs[8]).unwrap().label, ys[8]);
    let mut plus = simplified(MatchTracking::Plus { epsilon: 0.001 }, OverflowPolicy::Skip);
    let r = plus.train_batch(&xs, &ys, Epochs::UntilConverged { max: 30 }).unwrap();
    assert!(r.converged);
    assert_eq!(plus.accuracy(&xs, &ys).unwrap(), 1.0);
}
