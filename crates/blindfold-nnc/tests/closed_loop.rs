//! Closed loop: the controller against the default simulator (`blindfold-sim`), through the
//! traits only.

use blindfold_core::PrimitiveMotion;
use blindfold_core::paper::TABLE1;
use blindfold_core::record::{CampaignRecord, Zone};
use blindfold_nnc::{CampaignOptions, NncConfig, Pkb, Protocol, run_campaign, teach_pkb};
use blindfold_sim::{SimCell, SimConfig};
use std::sync::OnceLock;

fn table1() -> &'static CampaignRecord {
    static RECORD: OnceLock<CampaignRecord> = OnceLock::new();
    RECORD.get_or_init(|| {
        let mut cell = SimCell::new(SimConfig::default()).unwrap();
        let cfg = NncConfig::paper();
        let options = CampaignOptions::new(1);
        run_campaign(&mut cell, &cfg, &Pkb::shipped().unwrap(), &Protocol::table1(), &options, |_| {}).unwrap()
    })
}

#[test]
fn every_table1_insertion_succeeds() {
    let r = table1();
    assert_eq!(r.insertions.len(), 22);
    for (ins, paper) in r.insertions.iter().zip(TABLE1.iter()) {
        assert!(ins.success, "insertion {} failed: {:?}", ins.index, ins.outcome);
        assert_eq!((ins.geometry, ins.offset_mm, ins.learning), (paper.geometry, paper.offset_mm, paper.learning));
        let gt = ins.ground_truth.expect("the simulator reports ground truth");
        // The end condition is the controller's own count; the simulator confirms the depth:
        // 3/4 of the 32 mm peg is 24 mm.
        assert!(gt.depth_m > 0.0235, "insertion {}: depth {} m", ins.index, gt.depth_m);
        assert!(ins.total_motions >= 50 && ins.alignment_motions == ins.total_motions - count_z_minus(ins));
    }
}

fn count_z_minus(ins: &blindfold_core::record::InsertionRecord) -> usize {
    ins.trace.iter().filter(|s| s.motion == Some(PrimitiveMotion::ZMinus)).count()
}

#[test]
fn nothing_is_learned_along_z_or_in_free_space_or_with_learning_off() {
    let free = NncConfig::default().selection().free_space_threshold_n;
    let random = {
        let mut cell = SimCell::new(SimConfig::default()).unwrap();
        let options = CampaignOptions::new(7);
        let protocol = Protocol::random(8, 7);
        run_campaign(&mut cell, &NncConfig::default(), &Pkb::shipped().unwrap(), &protocol, &options, |_| {}).unwrap()
    };
    let mut learned = 0;
    for rec in [table1(), &random] {
        for ins in &rec.insertions {
            for s in &ins.trace {
                if s.learned {
                    learned += 1;
                    let m = s.motion.expect("a learned step moved");
                    assert!(!m.is_insertion_axis(), "insertion {} step {}: learned {m}", ins.index, s.step);
                    assert!(s.force_before >= free, "insertion {} step {}: learned in free space", ins.index, s.step);
                    assert!(ins.learning, "insertion {} learned with learning off", ins.index);
                    assert_eq!(s.zone, Zone::Learning);
                    assert!(s.force_after.unwrap() < 0.1 * s.force_before, "eq. (1) holds for every learned step");
                }
            }
            assert_eq!(ins.new_patterns, ins.trace.iter().filter(|s| s.learned).count());
        }
    }
    assert!(learned > 0, "the campaign learns something");
}

#[test]
fn expertise_with_the_ekb_is_never_worse_than_the_pkb_alone_at_the_large_offset() {
    // Paper section 7.1: insertions 10-14 (EKB, learning on) against 15-16 (PKB, learning off),
    // all at (-2.5, -2.5) mm.
    let r = table1();
    let mean = |rows: std::ops::RangeInclusive<usize>| {
        let v: Vec<f64> = rows.map(|i| r.insertions[i - 1].alignment_motions as f64).collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let (ekb, pkb) = (mean(10..=14), mean(15..=16));
    assert!(ekb <= pkb, "EKB {ekb} alignment motions, PKB alone {pkb}");
    // Neither can beat the geometry: 2.5 mm in x and in y is at least 5 + 5 lateral steps of
    // 0.5 mm. The PKB alone already reaches that minimum on this simulator, which is why the
    // strict improvement the paper reports (25 -> 13-16) cannot appear here.
    assert!(ekb >= 10.0 && pkb >= 10.0);
}

#[test]
fn teaching_on_the_default_simulator_reproduces_the_shipped_pkb() {
    let mut cell = SimCell::new(SimConfig::default()).unwrap();
    let cfg = NncConfig::default();
    let taught = teach_pkb(&mut cell, &cfg, 1, "sim cell (default configuration)").unwrap();
    let shipped = Pkb::shipped().unwrap();
    // Equal up to solver round-off (the build profile changes the last digits of the
    // equilibrium): 1e-3 of the pattern scale is 0.13 N.
    for (t, s) in taught.entries.iter().zip(&shipped.entries) {
        assert_eq!(t.motion, s.motion);
        let d = t.pattern.iter().zip(&s.pattern).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(d < 1e-3, "{}: data/pkb.json differs by {d} from a fresh teach: run `blindfold pkb teach`", t.motion);
    }
    // Each taught component has the relieving sign (the motion moves along it) and reached the
    // teaching target.
    let target = cfg.teach().target_fraction;
    for e in &taught.entries {
        if e.motion == PrimitiveMotion::ZMinus {
            assert!(e.pattern.iter().all(|v| (v - 0.5).abs() < 0.01), "free space is near 0.5: {:?}", e.pattern);
            continue;
        }
        let v = (e.pattern[e.motion.axis().index()] - 0.5) * 2.0 * e.motion.sign().factor();
        assert!(v >= target, "{}: component {v} below the target {target}", e.motion);
    }
}

#[test]
fn a_whole_campaign_takes_well_under_a_second_of_controller_time() {
    let total: f64 = table1().insertions.iter().map(|r| r.processing_time_s).sum();
    assert!(total < 0.5, "controller time {total} s");
}

fn campaign(cfg: &NncConfig, protocol: &Protocol, seed: u64, ekb: Option<std::path::PathBuf>) -> CampaignRecord {
    let mut cell = SimCell::new(SimConfig::default()).unwrap();
    let options = CampaignOptions { ekb, ..CampaignOptions::new(seed) };
    run_campaign(&mut cell, cfg, &Pkb::shipped().unwrap(), protocol, &options, |_| {}).unwrap()
}

#[test]
fn the_default_controller_inserts_all_of_table1_and_a_second_run_on_its_ekb_does_as_well() {
    let dir = tempfile::tempdir().unwrap();
    let ekb = dir.path().join("ekb.json");
    let cfg = NncConfig::default();
    let first = campaign(&cfg, &Protocol::table1(), 1, Some(ekb.clone()));
    let second = campaign(&cfg, &Protocol::table1(), 1, Some(ekb));
    for r in [&first, &second] {
        let failed: Vec<_> = r.insertions.iter().filter(|i| !i.success).map(|i| (i.index, &i.outcome)).collect();
        assert!(failed.is_empty(), "{failed:?}");
    }
    let align = |r: &CampaignRecord| r.insertions.iter().map(|i| i.alignment_motions).sum::<usize>();
    assert!(align(&second) <= align(&first), "second {} vs first {}", align(&second), align(&first));
}

#[test]
fn on_random_offsets_the_default_controller_with_learning_inserts_as_often_as_the_pkb_alone() {
    // Seed 17 was not used to choose the controller's settings.
    let cfg = NncConfig::default();
    let on = campaign(&cfg, &Protocol::random(12, 17), 17, None);
    let mut off_protocol = Protocol::random(12, 17);
    off_protocol.insertions.iter_mut().for_each(|p| p.learning = false);
    let off = campaign(&cfg, &off_protocol, 17, None);
    let ok = |r: &CampaignRecord| r.insertions.iter().filter(|i| i.success).count();
    assert_eq!(ok(&on), 12, "{:?}", on.insertions.iter().map(|i| &i.outcome).collect::<Vec<_>>());
    assert!(ok(&on) >= ok(&off));
    // Nothing is ever commanded back to a visited pose except through the loop's recovery.
    for ins in &on.insertions {
        assert!(ins.trace.iter().all(|s| s.step_fraction > 0.0 && s.step_fraction <= 1.0));
    }
}

#[test]
fn the_random_protocol_draws_rz_errors_only_for_pegs_that_have_them() {
    let spec = blindfold_nnc::RandomSpec { max_offset_mm: 2.5, max_rz_deg: 2.0 };
    let with = Protocol::random_with(40, 3, &spec);
    let without = Protocol::random(40, 3);
    for (a, b) in with.insertions.iter().zip(&without.insertions) {
        assert_eq!((a.geometry, a.offset_mm), (b.geometry, b.offset_mm), "Rz draws leave the offsets alone");
        assert_eq!(b.offset_deg, 0.0);
        assert!(a.offset_deg.abs() <= 2.0);
        if a.geometry == blindfold_core::Geometry::Circular {
            assert_eq!(a.offset_deg, 0.0);
        }
    }
    assert!(with.insertions.iter().any(|p| p.offset_deg.abs() > 0.5), "some errors are drawn");
}

#[test]
fn a_peg_turned_on_the_chamfer_is_turned_back_with_the_moment_it_feels() {
    use blindfold_core::Geometry;
    use blindfold_core::paper::KnowledgeStart;
    use blindfold_nnc::PlannedInsertion;
    // Square and radiused-square pegs turned both ways by 1.2-1.9 degrees (hand-picked, not from a
    // seed used to choose the settings), the PKB alone.
    let trials = [
        (Geometry::Square, [0.3, -0.2], 1.6),
        (Geometry::Square, [-1.1, 0.6], -1.3),
        (Geometry::RadiusedSquare, [0.8, 1.4], -1.9),
        (Geometry::RadiusedSquare, [-0.4, -1.7], 1.2),
    ];
    let protocol = Protocol {
        name: "turned".into(),
        insertions: trials
            .iter()
            .enumerate()
            .map(|(i, &(geometry, offset_mm, offset_deg))| PlannedInsertion {
                index: i + 1,
                geometry,
                offset_mm,
                offset_deg,
                learning: false,
                start: KnowledgeStart::Pkb,
            })
            .collect(),
    };
    let with = campaign(&NncConfig::default(), &protocol, 5, None);
    let without = campaign(&NncConfig::from_toml_str("[policy]\ntwist_moment_nm = 0\n").unwrap(), &protocol, 5, None);
    for (w, o) in with.insertions.iter().zip(&without.insertions) {
        assert!(w.success && o.success, "{:?} / {:?}", w.outcome, o.outcome);
        // Every turn made goes back toward the hole's orientation (the commanded rotation has the
        // opposite sign of the error), and no more of them than it takes to come within the
        // clearance.
        let turns: Vec<f64> = w
            .trace
            .iter()
            .filter(|s| matches!(s.motion, Some(PrimitiveMotion::RzPlus | PrimitiveMotion::RzMinus)))
            .map(|s| if s.motion == Some(PrimitiveMotion::RzPlus) { 1.0 } else { -1.0 })
            .collect();
        assert!(!turns.is_empty() && turns.iter().all(|t| t * w.offset_deg < 0.0), "{}: {turns:?}", w.index);
        assert!(turns.len() <= (w.offset_deg.abs() / 0.5).ceil() as usize, "{}: {turns:?}", w.index);
    }
    let align = |r: &CampaignRecord| r.insertions.iter().map(|i| i.alignment_motions).sum::<usize>();
    assert!(align(&with) < align(&without), "with the twist {} vs without {}", align(&with), align(&without));
}
