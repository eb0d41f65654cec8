//! What the default (exploring) policy recalls of a learned category, decision by decision: only in contact,
//! only near the depth that earned it, only on the side of zero load it was earned on, never once it misled
//! often enough; and how it sizes a step, and what it offers for learning.

use blindfold_core::record::Provenance;
use blindfold_core::{Axis, Geometry, PrimitiveMotion, Sign, Wrench};
use blindfold_nnc::config::{LearnRule, RawConfig};
use blindfold_nnc::policy::{Action, Observation, Policy, StepContext, Transition};
use blindfold_nnc::selection::Verdict;
use blindfold_nnc::{ExploringNnc, Knowledge, NncConfig, PaperNnc, Pkb};

mod common;
use common::{edited, meta, pkb_knowledge};

fn default_with(edit: impl FnOnce(&mut RawConfig)) -> NncConfig {
    edited(NncConfig::default(), edit)
}

/// A contact pattern with no load along Y (so the sign check of a Y motion agrees with any reading).
const PATTERN: [f64; 6] = [0.64, 0.5, 0.62, 0.47, 0.55, 0.5];
/// The learned motion: not what the PKB answers for `PATTERN` (checked).
const LEARNED: PrimitiveMotion = PrimitiveMotion::YMinus;

/// The PKB plus one learned pair (`pattern`, `motion`) earned at net descent `depth`.
fn knowledge(cfg: &NncConfig, pattern: [f64; 6], motion: PrimitiveMotion, depth: i64) -> (Knowledge, usize) {
    let mut k = pkb_knowledge(cfg);
    let provenance = Provenance::Learned { insertion: 1, geometry: Geometry::Circular, step: 3 };
    let t = k.learn_sized(pattern, motion, 1.0, Some(depth), provenance).unwrap();
    assert!(t.new_category);
    (k, t.category.unwrap())
}

fn observation(pattern: [f64; 6], force_n: f64) -> Observation {
    Observation { wrench: Wrench::ZERO, force_n, pattern }
}

/// The policy's first decision on `obs` at net descent `net_descent`.
fn decide(cfg: &NncConfig, kb: &mut Knowledge, obs: &Observation, net_descent: i64) -> Action {
    let mut p = ExploringNnc::new(*cfg, kb);
    p.begin(&meta());
    p.decide(obs, &StepContext { step: 0, commanded: [0.0; 6], net_descent }).unwrap()
}

/// In contact (well above the free-space threshold).
const CONTACT_N: f64 = 20.0;

#[test]
fn the_pkb_answers_the_pattern_otherwise() {
    let cfg = NncConfig::default();
    let mut pkb_only = pkb_knowledge(&cfg);
    let a = decide(&cfg, &mut pkb_only, &observation(PATTERN, CONTACT_N), 10);
    assert_ne!(a.motion, LEARNED, "the test's premise: the learned motion is new knowledge");
    let (mut kb, c) = knowledge(&cfg, PATTERN, LEARNED, 10);
    let a = decide(&cfg, &mut kb, &observation(PATTERN, CONTACT_N), 10);
    assert_eq!((a.motion, a.category, a.rank), (LEARNED, Some(c), 0));
}

#[test]
fn a_learned_category_is_recalled_only_within_its_depth_window() {
    let cfg = NncConfig::default();
    let w = cfg.policy().recall_depth_window as i64;
    assert!(w > 0);
    let (mut kb, c) = knowledge(&cfg, PATTERN, LEARNED, 10);
    for (depth, recalled) in [(10, true), (10 + w, true), (10 - w, true), (11 + w, false), (9 - w, false), (-10, false)]
    {
        let a = decide(&cfg, &mut kb, &observation(PATTERN, CONTACT_N), depth);
        assert_eq!(a.category == Some(c), recalled, "net descent {depth}: {a:?}");
    }
    // A window of 0 recalls it at any depth.
    let anywhere = default_with(|r| r.policy.recall_depth_window = Some(0));
    let (mut kb, c) = knowledge(&anywhere, PATTERN, LEARNED, 10);
    assert_eq!(decide(&anywhere, &mut kb, &observation(PATTERN, CONTACT_N), 200).category, Some(c));
}

#[test]
fn a_learned_category_is_never_recalled_in_free_space() {
    let cfg = NncConfig::default();
    let threshold = cfg.selection().free_space_threshold_n;
    let (mut kb, c) = knowledge(&cfg, PATTERN, LEARNED, 10);
    // The same pattern, the force below the free-space threshold: the PKB's answer. At the threshold: contact.
    let free = decide(&cfg, &mut kb, &observation(PATTERN, threshold * 0.99), 10);
    assert_ne!(free.category, Some(c), "{free:?}");
    assert!(free.category.is_some_and(|j| kb.is_pkb_category(j)), "{free:?}");
    assert_eq!(decide(&cfg, &mut kb, &observation(PATTERN, threshold), 10).category, Some(c));
}

#[test]
fn a_learned_category_is_recalled_only_on_the_side_of_zero_load_it_was_earned_on() {
    // X- learned against a push of +fx; read back with the push on the other side.
    let learned_at = [0.515, 0.5, 0.62, 0.5, 0.5, 0.5];
    let mirrored = [0.495, 0.5, 0.62, 0.5, 0.5, 0.5];
    for check in [true, false] {
        let cfg = default_with(|r| r.policy.recall_sign_check = Some(check));
        let (mut kb, c) = knowledge(&cfg, learned_at, PrimitiveMotion::XMinus, 10);
        assert_eq!(decide(&cfg, &mut kb, &observation(learned_at, CONTACT_N), 10).category, Some(c));
        let a = decide(&cfg, &mut kb, &observation(mirrored, CONTACT_N), 10);
        assert_eq!(a.category == Some(c), !check, "recall_sign_check = {check}: {a:?}");
    }
}

#[test]
fn a_learned_category_that_misled_often_enough_is_no_longer_recalled() {
    for prune in [true, false] {
        let cfg = default_with(|r| r.policy.prune_misleading = Some(prune));
        let min = cfg.policy().prune_min_failures;
        let (mut kb, c) = knowledge(&cfg, PATTERN, LEARNED, 10);
        for _ in 0..min {
            kb.record_recall(c, false);
        }
        assert!(kb.is_pruned(c, min));
        let a = decide(&cfg, &mut kb, &observation(PATTERN, CONTACT_N), 10);
        assert_eq!(a.category == Some(c), !prune, "prune_misleading = {prune}: {a:?}");
    }
}

/// The step fractions the policy decides for `motions` made one after another from the approach pose (each
/// learned from as made, no load change).
fn fractions(cfg: &NncConfig, motions: &[PrimitiveMotion]) -> Vec<f64> {
    let mut kb = pkb_knowledge(cfg);
    let mut p = ExploringNnc::new(*cfg, &mut kb);
    p.begin(&meta());
    let obs = observation(PATTERN, CONTACT_N);
    let mut ctx = StepContext { step: 0, commanded: [0.0; 6], net_descent: 0 };
    let mut out = Vec::new();
    for (i, &m) in motions.iter().enumerate() {
        // The motion made is the script's, at the fraction the policy would make it.
        let f = p.step_fraction(m);
        let action = Action { motion: m, step_fraction: f, category: None, rank: 1, refined: f < 1.0, free: None };
        p.learn(&Transition { before: &obs, action: &action, after: &obs, context: &ctx }).unwrap();
        for (c, d) in ctx.commanded.iter_mut().zip(action.increment(cfg.steps()).components()) {
            *c += d;
        }
        ctx.step = i + 1;
        out.push(f);
    }
    out
}

#[test]
fn a_reversed_lateral_step_is_halved_a_repeated_one_is_not_and_z_never_is() {
    use PrimitiveMotion::{XMinus, XPlus, ZMinus, ZPlus};
    let cfg = NncConfig::default();
    assert!(cfg.policy().refine_steps);
    assert_eq!(fractions(&cfg, &[XPlus, XMinus, XPlus, XPlus]), [1.0, 0.5, 0.25, 0.25]);
    assert_eq!(fractions(&cfg, &[XPlus, XPlus, XPlus]), [1.0, 1.0, 1.0]);
    assert_eq!(fractions(&cfg, &[ZMinus, ZPlus, ZMinus]), [1.0, 1.0, 1.0]);
    let whole = default_with(|r| r.policy.refine_steps = Some(false));
    assert_eq!(fractions(&whole, &[XPlus, XMinus, XPlus]), [1.0, 1.0, 1.0]);
}

#[test]
fn under_learn_corrections_a_first_choice_is_not_offered_but_a_ranked_alternative_is() {
    let cfg = NncConfig::default();
    let mut kb = pkb_knowledge(&cfg);
    let mut p = ExploringNnc::new(cfg, &mut kb);
    p.begin(&meta());
    let before = observation(PATTERN, CONTACT_N);
    let after = observation([0.5; 6], CONTACT_N * 0.05);
    let ctx = StepContext { step: 0, commanded: [0.0; 6], net_descent: 4 };
    let first = Action { motion: LEARNED, step_fraction: 1.0, category: Some(0), rank: 0, refined: false, free: None };
    let l = p.learn(&Transition { before: &before, action: &first, after: &after, context: &ctx }).unwrap();
    assert_eq!((l.verdict, l.pair.is_some()), (Verdict::NotACorrection, false));
    let other = Action { rank: 2, ..first };
    let l = p.learn(&Transition { before: &before, action: &other, after: &after, context: &ctx }).unwrap();
    assert_eq!(l.verdict, Verdict::Learn);
    let pair = l.pair.expect("learned");
    assert_eq!((pair.motion, pair.depth_steps), (LEARNED, Some(4)));
    // Whatever else the verdict is stays what it is (here: free space before the motion).
    let free = observation(PATTERN, cfg.selection().free_space_threshold_n * 0.5);
    let l = p.learn(&Transition { before: &free, action: &first, after: &after, context: &ctx }).unwrap();
    assert_eq!(l.verdict, Verdict::FreeSpace);
}

#[test]
fn the_policies_name_themselves_in_records() {
    let cfg = NncConfig::default();
    let mut kb = pkb_knowledge(&cfg);
    assert_eq!(ExploringNnc::new(cfg, &mut kb).name(), "exploring");
    assert_eq!(PaperNnc::new(NncConfig::paper(), &mut kb).name(), "paper");
}

/// A policy that has been told of the motions `made` from the approach pose, each `times` times (a learn call
/// with no change of load, so nothing is learned).
fn visited<'k>(
    cfg: &NncConfig,
    kb: &'k mut Knowledge,
    made: &[(PrimitiveMotion, usize)],
) -> ExploringNnc<&'k mut Knowledge> {
    let mut p = ExploringNnc::new(*cfg, kb);
    p.begin(&meta());
    let obs = observation(PATTERN, CONTACT_N);
    let ctx = StepContext { step: 0, commanded: [0.0; 6], net_descent: 0 };
    for &(m, times) in made {
        for _ in 0..times {
            let a = Action { motion: m, step_fraction: 1.0, category: None, rank: 0, refined: false, free: None };
            p.learn(&Transition { before: &obs, action: &a, after: &obs, context: &ctx }).unwrap();
        }
    }
    p
}

#[test]
fn a_visited_pose_sends_the_policy_to_the_next_ranked_motion_and_all_visited_to_the_least_visited() {
    use PrimitiveMotion as M;
    let cfg = default_with(|r| r.policy.refine_steps = Some(false));
    let obs = observation(PATTERN, CONTACT_N);
    let ctx = StepContext { step: 0, commanded: [0.0; 6], net_descent: 0 };
    let mut kb = pkb_knowledge(&cfg);
    let first = visited(&cfg, &mut kb, &[]).decide(&obs, &ctx).unwrap();
    assert_eq!(first.rank, 0);
    // Its pose visited: the next-ranked motion that leads somewhere new (never Z- in contact).
    let second = visited(&cfg, &mut kb, &[(first.motion, 1)]).decide(&obs, &ctx).unwrap();
    assert!(second.rank > 0 && second.motion != first.motion && second.motion != M::ZMinus, "{second:?}");
    // Every neighbour visited: the least visited, the first in rank order among equals.
    let all: Vec<(M, usize)> = M::ALL.iter().map(|&m| (m, if m == first.motion { 1 } else { 2 })).collect();
    let least = visited(&cfg, &mut kb, &all).decide(&obs, &ctx).unwrap();
    assert_eq!((least.motion, least.rank), (first.motion, 0));
    let all: Vec<(M, usize)> = M::ALL.iter().map(|&m| (m, if m == first.motion { 3 } else { 2 })).collect();
    let next = visited(&cfg, &mut kb, &all).decide(&obs, &ctx).unwrap();
    assert_eq!((next.motion, next.rank), (second.motion, second.rank), "the first of the least visited");
}

#[test]
fn in_contact_the_policy_never_explores_into_the_load_with_z_minus() {
    // Over many contact readings, with each first choice's pose visited: no alternative is Z-.
    let cfg = default_with(|r| r.policy.refine_steps = Some(false));
    let mut kb = pkb_knowledge(&cfg);
    let ctx = StepContext { step: 0, commanded: [0.0; 6], net_descent: 0 };
    let mut state = 0x1234_5678_u64;
    let mut next = || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let (mut alternatives, mut z_minus_free) = (0, 0);
    for i in 0..300 {
        let pattern: [f64; 6] = std::array::from_fn(|_| 0.35 + 0.3 * next());
        let contact = i % 2 == 0;
        let force = if contact { CONTACT_N } else { cfg.selection().free_space_threshold_n * 0.5 };
        let obs = observation(pattern, force);
        let first = visited(&cfg, &mut kb, &[]).decide(&obs, &ctx).unwrap();
        let a = visited(&cfg, &mut kb, &[(first.motion, 1)]).decide(&obs, &ctx).unwrap();
        if a.rank > 0 {
            alternatives += 1;
            assert!(!(contact && a.motion == PrimitiveMotion::ZMinus), "{pattern:?}: {a:?}");
            z_minus_free += usize::from(!contact && a.motion == PrimitiveMotion::ZMinus);
        }
    }
    assert!(alternatives > 100, "{alternatives}");
    assert!(z_minus_free > 0, "in free space Z- is an alternative like any other");
}

#[test]
fn a_step_is_marked_refined_only_when_the_bisection_made_it_smaller_than_recalled() {
    use PrimitiveMotion::{XMinus, XPlus};
    // X+ then X-: the next X motion is bisected; with a category that recalls a quarter step, that
    // size wins. Without `recall_step_fraction` (the default) a learned category recalls a whole
    // step, so the bisection's quarter step is always a refinement.
    assert!(!NncConfig::default().policy().recall_step_fraction);
    for (recall, recalled) in [true, false].into_iter().flat_map(|r| [(r, 1.0), (r, 0.5), (r, 0.25)]) {
        let cfg = default_with(|r| r.policy.recall_step_fraction = Some(recall));
        let mut kb = pkb_knowledge(&cfg);
        let provenance = Provenance::Learned { insertion: 1, geometry: Geometry::Circular, step: 3 };
        let c = kb.learn_sized(PATTERN, XPlus, recalled, Some(0), provenance).unwrap().category.unwrap();
        let mut p = ExploringNnc::new(cfg, &mut kb);
        p.begin(&meta());
        let obs = observation(PATTERN, CONTACT_N);
        let mut ctx = StepContext { step: 0, commanded: [0.0; 6], net_descent: 0 };
        for m in [XPlus, XMinus] {
            let f = p.step_fraction(m);
            let a = Action { motion: m, step_fraction: f, category: None, rank: 1, refined: false, free: None };
            p.learn(&Transition { before: &obs, action: &a, after: &obs, context: &ctx }).unwrap();
            for (c, d) in ctx.commanded.iter_mut().zip(a.increment(cfg.steps()).components()) {
                *c += d;
            }
        }
        assert_eq!(p.step_fraction(XPlus), 0.25);
        let a = p.decide(&obs, &ctx).unwrap();
        assert_eq!(a.category, Some(c), "{a:?}");
        let refined = !recall || recalled > 0.25;
        assert_eq!((a.step_fraction, a.refined), (0.25, refined), "recall {recall}, recalled {recalled}");
    }
}

#[test]
fn three_z_minus_steps_or_a_recovery_restart_the_bisection() {
    use PrimitiveMotion::{XMinus, XPlus, ZMinus};
    let cfg = NncConfig::default();
    assert_eq!(cfg.policy().refine_reset_z_steps, 3);
    assert_eq!(fractions(&cfg, &[XPlus, XMinus, ZMinus, ZMinus, XPlus]), [1.0, 0.5, 1.0, 1.0, 0.25]);
    assert_eq!(fractions(&cfg, &[XPlus, XMinus, ZMinus, ZMinus, ZMinus, XPlus]), [1.0, 0.5, 1.0, 1.0, 1.0, 1.0]);
    // Z- steps must be consecutive.
    assert_eq!(
        fractions(&cfg, &[XPlus, XMinus, ZMinus, ZMinus, XMinus, ZMinus, XPlus]),
        [1.0, 0.5, 1.0, 1.0, 0.5, 1.0, 0.25]
    );
    // A recovery (lift and retry) restarts at whole steps.
    let mut kb = pkb_knowledge(&cfg);
    let mut p = visited(&cfg, &mut kb, &[(XPlus, 1), (XMinus, 1)]);
    assert_eq!(p.step_fraction(XPlus), 0.5);
    p.recovered();
    assert_eq!(p.step_fraction(XPlus), 1.0);
}

#[test]
fn a_recall_counts_as_helped_or_misled_only_in_contact_and_only_for_alignment_motions() {
    let cfg = NncConfig::default();
    let threshold = cfg.selection().free_space_threshold_n;
    let (mut kb, c) = knowledge(&cfg, PATTERN, LEARNED, 0);
    {
        let mut p = ExploringNnc::new(cfg, &mut kb);
        p.begin(&meta());
        let ctx = StepContext { step: 0, commanded: [0.0; 6], net_descent: 0 };
        let at = |f: f64| observation(PATTERN, f);
        let a = |m: PrimitiveMotion| Action {
            motion: m,
            step_fraction: 1.0,
            category: Some(c),
            rank: 0,
            refined: false,
            free: None,
        };
        let mut learn = |before: f64, after: f64, m: PrimitiveMotion| {
            p.learn(&Transition { before: &at(before), action: &a(m), after: &at(after), context: &ctx }).unwrap();
        };
        learn(CONTACT_N, CONTACT_N * 0.9, LEARNED); // helped
        learn(CONTACT_N, CONTACT_N, LEARNED); // misled: F did not fall
        learn(CONTACT_N, CONTACT_N * 1.1, LEARNED); // misled
        learn(threshold, threshold * 0.9, LEARNED); // at the threshold: contact, helped
        learn(threshold * 0.9, threshold * 0.5, LEARNED); // free space: not counted
        learn(CONTACT_N, CONTACT_N * 0.5, PrimitiveMotion::ZMinus); // not an alignment motion: not counted
    }
    let s = kb.recall_stats(c);
    assert_eq!((s.helped, s.misled), (2, 2));
}

#[test]
fn a_refined_first_choice_is_learned_only_under_the_corrections_rule() {
    // `rank` 0: the network's own motion, at the half step the bisection made it at.
    let learn_half_step = |cfg: NncConfig, rank: usize| {
        let mut kb = pkb_knowledge(&cfg);
        let mut p = ExploringNnc::new(cfg, &mut kb);
        p.begin(&meta());
        let (before, after) = (observation(PATTERN, CONTACT_N), observation([0.5; 6], CONTACT_N * 0.05));
        let ctx = StepContext { step: 0, commanded: [0.0; 6], net_descent: 0 };
        let action = Action { motion: LEARNED, step_fraction: 0.5, category: Some(0), rank, refined: true, free: None };
        p.learn(&Transition { before: &before, action: &action, after: &after, context: &ctx }).unwrap()
    };
    let rule = |rule| default_with(|r| r.policy.learn = Some(rule));
    // "corrections": the size the bisection found is knowledge, kept with the pair.
    let l = learn_half_step(rule(LearnRule::Corrections), 0);
    assert_eq!(l.verdict, Verdict::Learn);
    assert_eq!(l.pair.unwrap().step_fraction, 0.5);
    // The default, "alternatives": the network's own motion at a smaller size is not a correction.
    assert_eq!(NncConfig::default().policy().learn, LearnRule::Alternatives);
    let l = learn_half_step(NncConfig::default(), 0);
    assert_eq!((l.verdict, l.pair), (Verdict::NotACorrection, None));
    // A ranked alternative is learned under both, at the size it was made.
    for r in [LearnRule::Alternatives, LearnRule::Corrections] {
        let l = learn_half_step(rule(r), 2);
        assert_eq!(l.verdict, Verdict::Learn, "{r:?}");
        assert_eq!(l.pair.unwrap().step_fraction, 0.5, "{r:?}");
    }
}

#[test]
fn a_reading_exactly_at_the_free_space_threshold_is_contact() {
    let cfg = NncConfig::default();
    let sel = cfg.selection();
    let t = sel.free_space_threshold_n;
    let v = blindfold_nnc::selection::classify(sel, t, t * 0.05, LEARNED, true);
    assert_eq!(v, Verdict::Learn);
    let v = blindfold_nnc::selection::classify(sel, t * 0.999, t * 0.05, LEARNED, true);
    assert_eq!(v, Verdict::FreeSpace);
}

#[test]
fn in_contact_z_minus_is_still_made_when_it_is_the_networks_own_first_choice() {
    let cfg = NncConfig::default();
    let mut kb = pkb_knowledge(&cfg);
    let z_minus = Pkb::shipped().unwrap().entries.iter().find(|e| e.motion == PrimitiveMotion::ZMinus).unwrap().pattern;
    let obs = observation(z_minus, CONTACT_N);
    let a = decide(&cfg, &mut kb, &obs, 0);
    assert_eq!((a.motion, a.rank), (PrimitiveMotion::ZMinus, 0), "{a:?}");
}

#[test]
fn with_a_confirmation_ratio_a_recall_helps_only_when_f_falls_below_that_fraction() {
    let cfg = default_with(|r| r.policy.prune_confirm_ratio = Some(0.5));
    let (mut kb, c) = knowledge(&cfg, PATTERN, LEARNED, 0);
    {
        let mut p = ExploringNnc::new(cfg, &mut kb);
        p.begin(&meta());
        let ctx = StepContext { step: 0, commanded: [0.0; 6], net_descent: 0 };
        let action =
            Action { motion: LEARNED, step_fraction: 1.0, category: Some(c), rank: 0, refined: false, free: None };
        for after in [CONTACT_N * 0.9, CONTACT_N * 0.5, CONTACT_N * 0.49] {
            let t = Transition {
                before: &observation(PATTERN, CONTACT_N),
                action: &action,
                after: &observation(PATTERN, after),
                context: &ctx,
            };
            p.learn(&t).unwrap();
        }
    }
    // 0.9 F and 0.5 F are not below half of F: misled; 0.49 F is.
    let s = kb.recall_stats(c);
    assert_eq!((s.helped, s.misled), (1, 2));
}

#[test]
fn a_confirmation_ratio_outside_zero_to_one_is_rejected() {
    for bad in [0.0, -0.1, 1.01, f64::NAN, f64::INFINITY] {
        let mut raw = NncConfig::default().to_raw();
        raw.policy.prune_confirm_ratio = Some(bad);
        let e = NncConfig::from_raw(raw).expect_err("out of range");
        assert!(e.to_string().contains("prune_confirm_ratio"), "{bad}: {e}");
    }
    for good in [1e-3, 0.1, 1.0] {
        let mut raw = NncConfig::default().to_raw();
        raw.policy.prune_confirm_ratio = Some(good);
        assert_eq!(NncConfig::from_raw(raw).unwrap().policy().prune_confirm_ratio, good);
    }
}

#[test]
fn an_explored_rotation_turns_with_the_moment_felt_in_the_last_contact() {
    use PrimitiveMotion as M;
    let off = default_with(|r| {
        r.policy.refine_steps = Some(false);
        r.policy.turn_with_moment_nm = Some(0.0);
    });
    let on = default_with(|r| {
        r.policy.refine_steps = Some(false);
        r.policy.turn_with_moment_nm = Some(0.03);
    });
    let ctx = StepContext { step: 0, commanded: [0.0; 6], net_descent: 0 };
    // After a lift: free space, the first choice (Z-) back to a visited pose, so the next-ranked motion.
    let free = observation([0.5; 6], off.selection().free_space_threshold_n * 0.5);
    let mut kb = pkb_knowledge(&off);
    let blind = visited(&off, &mut kb, &[(M::ZMinus, 1)]).decide(&free, &ctx).unwrap();
    let axis = blind.motion.axis();
    assert!(!axis.is_linear() && blind.rank > 0, "the setting explores a rotation after a lift: {blind:?}");
    let sign = if blind.motion.sign() == Sign::Plus { 1.0 } else { -1.0 };
    // A contact reading whose moment about that axis is `m` N m, then the free-space one.
    let after_contact = |cfg: &NncConfig, kb: &mut Knowledge, m: f64, recover: bool| {
        let mut w = Wrench::ZERO;
        match axis {
            Axis::Rx => w.mx_nm = m,
            Axis::Ry => w.my_nm = m,
            _ => w.mz_nm = m,
        }
        let contact = Observation { wrench: w, force_n: CONTACT_N, pattern: PATTERN };
        let mut p = visited(cfg, kb, &[(M::ZMinus, 1)]);
        p.decide(&contact, &ctx).unwrap();
        if recover {
            p.recovered();
        }
        p.decide(&free, &ctx).unwrap().motion
    };
    // Against the ranking's sign, at or above the threshold: the other way.
    assert_eq!(after_contact(&on, &mut kb, -sign * 0.05, false), blind.motion.opposite());
    assert_eq!(after_contact(&on, &mut kb, -sign * 0.03, false), blind.motion.opposite());
    // With it, below the threshold, after a recovery (nothing felt since), or switched off: the ranking's sign.
    assert_eq!(after_contact(&on, &mut kb, sign * 0.05, false), blind.motion);
    assert_eq!(after_contact(&on, &mut kb, -sign * 0.02, false), blind.motion);
    assert_eq!(after_contact(&on, &mut kb, -sign * 0.05, true), blind.motion);
    assert_eq!(after_contact(&off, &mut kb, -sign * 0.05, false), blind.motion);
    // Off, the felt moment plays no part at all, whatever its sign.
    assert_eq!(after_contact(&off, &mut kb, sign * 0.05, false), blind.motion);
}

#[test]
fn a_negative_or_non_finite_moment_threshold_is_rejected() {
    for bad in [-0.01, f64::NAN, f64::INFINITY] {
        let mut raw = NncConfig::default().to_raw();
        raw.policy.turn_with_moment_nm = Some(bad);
        let e = NncConfig::from_raw(raw).expect_err("invalid");
        assert!(e.to_string().contains("turn_with_moment_nm"), "{bad}: {e}");
    }
    assert_eq!(NncConfig::default().policy().turn_with_moment_nm, 0.03);
    assert_eq!(NncConfig::paper().policy().turn_with_moment_nm, 0.0);
}
