//! The PKB file and the knowledge built from it: what is written reads back, a PKB scaled for another sensor is
//! refused, and what a learned pair carries (its step fraction, its depth) stays with its category.

use blindfold_core::record::Provenance;
use blindfold_core::{Geometry, PrimitiveMotion};
use blindfold_nnc::knowledge::KnowledgeError;
use blindfold_nnc::{Knowledge, NncConfig, Pkb};

mod common;
use common::pkb_knowledge;

fn sensor(force_n: f64, torque_nm: f64) -> NncConfig {
    NncConfig::from_toml_str(&format!("[sensor]\nforce_range_n = {force_n:e}\ntorque_range_nm = {torque_nm:e}\n"))
        .unwrap()
}

#[test]
fn a_written_pkb_reads_back_as_the_same_pkb() {
    let pkb = Pkb::shipped().unwrap();
    let text = pkb.to_json();
    assert!(text.ends_with("}\n") && text.lines().count() > 12, "pretty JSON, one line at the end");
    assert_eq!(Pkb::from_json(&text, "written").unwrap(), pkb);
}

#[test]
fn a_pkb_scaled_for_another_sensor_is_refused_naming_both_ranges() {
    let pkb = Pkb::shipped().unwrap();
    let (f, t) = (pkb.force_range_n, pkb.torque_range_nm);
    assert!(pkb.check_scaling(sensor(f, t).sensor(), "shipped").is_ok());
    // Within the tolerance (relative 1e-6): the same sensor written with fewer digits.
    assert!(pkb.check_scaling(sensor(f * (1.0 + 5e-7), t * (1.0 - 5e-7)).sensor(), "shipped").is_ok());
    for (cf, ct) in [(f * (1.0 + 3e-6), t), (f, t * (1.0 + 3e-6)), (f * 1.5, t * 1.5)] {
        match pkb.check_scaling(sensor(cf, ct).sensor(), "my.json") {
            Err(KnowledgeError::ScalingMismatch { origin, pkb_force_n, pkb_torque_nm, force_n, torque_nm }) => {
                assert_eq!(origin, "my.json");
                assert_eq!((pkb_force_n, pkb_torque_nm), (f, t));
                assert!((force_n - cf).abs() <= 1e-12 * cf && (torque_nm - ct).abs() <= 1e-12 * ct);
            }
            other => panic!("({cf}, {ct}): expected a scaling mismatch, got {other:?}"),
        }
    }
}

#[test]
fn a_learned_pair_keeps_its_step_fraction_and_depth_with_its_category_through_retraining() {
    let cfg = NncConfig::default();
    let mut k = pkb_knowledge(&cfg);
    let provenance = Provenance::Learned { insertion: 3, geometry: Geometry::Square, step: 9 };
    let p = [0.62, 0.41, 0.55, 0.5, 0.47, 0.5];
    let t = k.learn_sized(p, PrimitiveMotion::YMinus, 0.25, Some(7), provenance).unwrap();
    let c = t.category.expect("learned");
    assert!(t.new_category && !k.is_pkb_category(c), "a category of its own: {t:?}");
    for k in [k.clone(), k.retrained(cfg.network()).unwrap()] {
        assert_eq!((k.step_fraction(c), k.depth_steps(c)), (0.25, Some(7)));
        // The PKB's categories carry neither.
        assert_eq!((k.step_fraction(0), k.depth_steps(0)), (1.0, None));
    }
}

#[test]
fn knowledge_written_before_the_pkb_count_was_recorded_counts_twelve_pkb_categories() {
    let cfg = NncConfig::default();
    let k = pkb_knowledge(&cfg);
    let mut v = serde_json::to_value(&k).unwrap();
    assert!(v.as_object_mut().unwrap().remove("pkb_categories").is_some());
    let old: Knowledge = serde_json::from_value(v).unwrap();
    assert!(old.is_pkb_category(11) && !old.is_pkb_category(12));
}

/// Knowledge with one learned category of its own (X+ relieving a push of +fx); returns it and the category.
fn with_learned() -> (Knowledge, usize) {
    let cfg = NncConfig::default();
    let mut k = pkb_knowledge(&cfg);
    let provenance = Provenance::Learned { insertion: 1, geometry: Geometry::Circular, step: 4 };
    let t = k.learn([0.7, 0.5, 0.6, 0.5, 0.5, 0.5], PrimitiveMotion::XPlus, provenance).unwrap();
    assert!(t.new_category);
    (k, t.category.unwrap())
}

#[test]
fn recalls_are_counted_per_category_and_only_for_categories_that_exist() {
    let (mut k, c) = with_learned();
    for helped in [true, false, false, true, false] {
        k.record_recall(c, helped);
    }
    let s = k.recall_stats(c);
    assert_eq!((s.helped, s.misled), (2, 3));
    let other = k.recall_stats(0);
    assert_eq!((other.helped, other.misled), (0, 0), "another category's count is its own");
    k.record_recall(k.categories() + 5, true);
    let beyond = k.recall_stats(k.categories() + 5);
    assert_eq!((beyond.helped, beyond.misled), (0, 0), "no such category: nothing recorded");
}

#[test]
fn a_learned_category_is_pruned_once_it_misled_often_enough_and_more_than_it_helped() {
    let (mut k, c) = with_learned();
    assert!(!k.is_pkb_category(c) && k.is_pkb_category(0));
    let min_failures = 3;
    k.record_recall(c, true);
    k.record_recall(c, true);
    k.record_recall(c, false);
    k.record_recall(c, false);
    assert!(!k.is_pruned(c, min_failures), "misled 2 < min_failures");
    k.record_recall(c, false);
    assert!(k.is_pruned(c, min_failures), "misled 3 of 5");
    k.record_recall(c, true);
    assert!(!k.is_pruned(c, min_failures), "misled 3, helped 3: not more often than it helped");
    // A PKB category is never pruned, however it did.
    for _ in 0..10 {
        k.record_recall(0, false);
    }
    assert!(!k.is_pruned(0, min_failures));
}

#[test]
fn the_load_sign_check_leaves_the_insertion_axis_and_unknown_categories_alone() {
    let (k, c) = with_learned();
    // The category's box lies on the +fx side: a -fx reading disagrees along X, a +fx one agrees.
    let input = |fx: f64, fz: f64| [fx, 0.5, fz, 0.5, 0.5, 0.5];
    assert!(k.load_sign_agrees_input(c, PrimitiveMotion::XPlus, &input(0.7, 0.6)));
    assert!(!k.load_sign_agrees_input(c, PrimitiveMotion::XPlus, &input(0.3, 0.6)));
    // Its box is on the +fz side too, yet a motion along Z is never checked: eq. 1 never learns one.
    assert!(k.load_sign_agrees_input(c, PrimitiveMotion::ZMinus, &input(0.7, 0.3)));
    // Zero load along the axis is neither side: no evidence for a category on one side, either side.
    assert!(!k.load_sign_agrees_input(c, PrimitiveMotion::XPlus, &input(0.5, 0.6)));
    let mut k = k;
    let provenance = Provenance::Learned { insertion: 1, geometry: Geometry::Circular, step: 5 };
    let t = k.learn([0.3, 0.5, 0.6, 0.5, 0.5, 0.5], PrimitiveMotion::XMinus, provenance).unwrap();
    assert!(t.new_category);
    let minus = t.category.unwrap();
    assert!(k.load_sign_agrees_input(minus, PrimitiveMotion::XMinus, &input(0.2, 0.6)));
    assert!(!k.load_sign_agrees_input(minus, PrimitiveMotion::XMinus, &input(0.5, 0.6)));
    assert!(!k.load_sign_agrees_input(minus, PrimitiveMotion::XMinus, &input(0.7, 0.6)));
    // No such category: nothing to disagree with.
    assert!(k.load_sign_agrees_input(k.categories() + 1, PrimitiveMotion::XPlus, &input(0.3, 0.6)));
}

#[test]
fn knowledge_reports_its_pairs_categories_and_input_encoding() {
    let pkb = Pkb::shipped().unwrap();
    let direction = NncConfig::from_toml_str("[network]\ninput = \"direction\"\n").unwrap();
    for cfg in [NncConfig::default(), direction] {
        let mut k = Knowledge::from_pkb(&pkb, cfg.network()).unwrap();
        assert_eq!(k.input(), cfg.network().input);
        assert_eq!(k.pkb(), &pkb.records()[..]);
        assert_eq!(k.categories(), 12);
        let provenance = Provenance::Learned { insertion: 1, geometry: Geometry::Circular, step: 2 };
        let t = k.learn([0.71, 0.33, 0.62, 0.5, 0.44, 0.5], PrimitiveMotion::YMinus, provenance).unwrap();
        assert!(t.new_category);
        assert_eq!((k.categories(), k.learned().len(), k.pkb().len()), (13, 1, 12));
    }
    let direction = NncConfig::from_toml_str("[network]\ninput = \"direction\"\n").unwrap();
    assert_ne!(direction.network().input, NncConfig::default().network().input);
}

#[test]
fn a_box_that_touches_zero_load_on_the_motions_axis_agrees_with_every_reading() {
    let cfg = NncConfig::default();
    let mut k = pkb_knowledge(&cfg);
    let provenance = Provenance::Learned { insertion: 1, geometry: Geometry::Circular, step: 4 };
    // fx exactly 0.5 (no load along X) when X- was learned, and the same for fy with Y+.
    for (pattern, motion, axis) in [
        ([0.5, 0.31, 0.64, 0.5, 0.5, 0.5], PrimitiveMotion::XMinus, 0),
        ([0.29, 0.5, 0.66, 0.5, 0.5, 0.5], PrimitiveMotion::YPlus, 1),
    ] {
        let t = k.learn(pattern, motion, provenance.clone()).unwrap();
        assert!(t.new_category, "a box of its own: the point pattern");
        let c = t.category.unwrap();
        for x in [0.2, 0.5, 0.8] {
            let mut input = pattern;
            input[axis] = x;
            assert!(k.load_sign_agrees_input(c, motion, &input), "{motion} at {x}");
        }
    }
}
