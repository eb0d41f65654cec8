//! The paper's start offsets must be recoverable by a force-guided controller (issue 3): a
//! deliberately simple one, not the Fuzzy ARTMAP controller, drives the simulator through every
//! offset of Table 1. Each step it reads the wrench and makes the primitive motion that relieves
//! the largest lateral component (the motion *along* it: fx > 0 -> X+), or Z- when the lateral
//! load is small, or Z+ when the axial load is large.

use blindfold_core::paper::TABLE1;
use blindfold_core::{
    CellError, ContactState, ForceSensor, PoseIncrement, PrimitiveMotion, Robot, StepSizes, TrialSetup, Workcell,
};
use blindfold_sim::replay::{recorded, recorded_steps, replay};
use blindfold_sim::{SimCell, SimConfig};

#[test]
fn table1_offsets_are_recoverable_by_a_force_guided_controller() {
    let steps = StepSizes::new(0.5e-3, 0.5f64.to_radians()).unwrap();
    let mut cell = SimCell::new(SimConfig::default()).unwrap();
    let mut seen = Vec::new();
    for row in TABLE1.iter() {
        let key = (row.geometry, row.offset_mm.map(f64::to_bits));
        if seen.contains(&key) {
            continue;
        }
        seen.push(key);
        cell.begin_trial(&TrialSetup {
            geometry: row.geometry,
            dx_m: row.offset_mm[0] * 1e-3,
            dy_m: row.offset_mm[1] * 1e-3,
            drz_rad: row.offset_deg.to_radians(),
            seed: row.index as u64,
        })
        .unwrap();
        let (mut motions, mut alignments) = (0, 0);
        while cell.ground_truth().unwrap().state != ContactState::Inserted && motions < 300 {
            let m = match cell.read_wrench() {
                Err(CellError::Saturated { .. }) => PrimitiveMotion::ZPlus,
                Err(e) => panic!("{e}"),
                Ok(w) if w.fz_n > 40.0 => PrimitiveMotion::ZPlus,
                // Little axial resistance: keep inserting, even against a wall.
                Ok(w) if w.fz_n < 3.0 => PrimitiveMotion::ZMinus,
                Ok(w) if w.fx_n.abs().max(w.fy_n.abs()) > 1.0 => {
                    if w.fx_n.abs() > w.fy_n.abs() {
                        if w.fx_n > 0.0 { PrimitiveMotion::XPlus } else { PrimitiveMotion::XMinus }
                    } else if w.fy_n > 0.0 {
                        PrimitiveMotion::YPlus
                    } else {
                        PrimitiveMotion::YMinus
                    }
                }
                Ok(_) => PrimitiveMotion::ZMinus,
            };
            alignments += usize::from(m.is_alignment());
            cell.move_relative(&m.increment(&steps)).unwrap();
            motions += 1;
        }
        let truth = cell.ground_truth().unwrap();
        println!(
            "{} offset {:?} mm: {:?} at {:.2} mm after {motions} motions ({alignments} alignment; paper: {} / {}), peak contact force {:.1} N",
            row.geometry,
            row.offset_mm,
            truth.state,
            truth.depth_m * 1e3,
            row.total_motions,
            row.alignment_motions,
            truth.peak_contact_force_n
        );
        assert_eq!(truth.state, ContactState::Inserted, "{} {:?}", row.geometry, row.offset_mm);
    }
    let stats = cell.solver_stats();
    println!("solver: {stats:?}");
    // Every sub-step of a campaign reaches equilibrium to well below the sensor noise (0.03 N);
    // the few that stop short of the 1e-4 N tolerance stall at the stick/slip kink of one sample.
    assert!(stats.worst_residual_n < 3e-3, "{stats:?}");
    // The cost counters agree with each other: every Newton iteration makes at least one
    // contact evaluation (its line search's first trial), and each solve one more at its start.
    assert!(stats.substeps > 0 && stats.iterations > 0, "{stats:?}");
    assert!(stats.evaluations >= stats.iterations + stats.substeps, "{stats:?}");
}

#[test]
fn a_motion_that_changes_nothing_costs_one_contact_evaluation() {
    // In contact, an increment of zero is one sub-step that starts at its own equilibrium: Newton
    // finds it converged at the first evaluation. A real motion there takes iterations, each with
    // at least one evaluation of its own.
    let steps = StepSizes::new(0.5e-3, 0.5f64.to_radians()).unwrap();
    let mut cell = SimCell::new(SimConfig::default()).unwrap();
    cell.begin_trial(&TrialSetup {
        geometry: blindfold_core::Geometry::Circular,
        dx_m: -0.8e-3,
        dy_m: -0.4e-3,
        drz_rad: 0.0,
        seed: 1,
    })
    .unwrap();
    while cell.read_wrench().unwrap().fz_n < 1.0 {
        cell.move_relative(&PrimitiveMotion::ZMinus.increment(&steps)).unwrap();
    }
    let before = cell.solver_stats();
    cell.move_relative(&PoseIncrement::from_components([0.0; 6])).unwrap();
    let still = cell.solver_stats();
    assert_eq!(
        (
            still.substeps - before.substeps,
            still.iterations - before.iterations,
            still.evaluations - before.evaluations
        ),
        (1, 0, 1),
        "{before:?} -> {still:?}"
    );
    cell.move_relative(&PrimitiveMotion::ZMinus.increment(&steps)).unwrap();
    let moved = cell.solver_stats();
    let (iterations, evaluations) = (moved.iterations - still.iterations, moved.evaluations - still.evaluations);
    assert!(iterations > 0 && evaluations > iterations, "{still:?} -> {moved:?}");
}

#[test]
fn a_cycle_of_motions_in_contact_costs_about_one_evaluation_per_sub_step_once_it_repeats() {
    // X+/X- in contact, as a controller's 2-cycle does: the first reversals have no prediction
    // and take Newton iterations; once the cycle repeats, each sub-step starts from the same pose
    // as last time round and starts where it ended then, so it converges at (or one step after)
    // its first evaluation.
    let steps = StepSizes::new(0.5e-3, 0.5f64.to_radians()).unwrap();
    for (geometry, dx_m, dy_m) in
        [(blindfold_core::Geometry::Circular, -0.8e-3, -0.4e-3), (blindfold_core::Geometry::Square, 0.5e-3, 0.3e-3)]
    {
        let mut cell = SimCell::new(SimConfig::default()).unwrap();
        cell.begin_trial(&TrialSetup { geometry, dx_m, dy_m, drz_rad: 0.0, seed: 1 }).unwrap();
        while cell.read_wrench().unwrap().fz_n < 1.0 {
            cell.move_relative(&PrimitiveMotion::ZMinus.increment(&steps)).unwrap();
        }
        let mut cost = Vec::new();
        for m in [PrimitiveMotion::XPlus, PrimitiveMotion::XMinus].iter().cycle().take(12) {
            let before = cell.solver_stats();
            cell.move_relative(&m.increment(&steps)).unwrap();
            let after = cell.solver_stats();
            cost.push((after.substeps - before.substeps, after.evaluations - before.evaluations));
        }
        assert!(cost[0].1 > 4 * cost[0].0, "{geometry:?}: the first motion has nothing to start from: {cost:?}");
        for &(substeps, evaluations) in &cost[4..] {
            assert!(substeps > 0 && evaluations <= 2 * substeps, "{geometry:?}: {cost:?}");
        }
    }
}

#[test]
fn newton_does_not_crawl_where_its_step_runs_into_a_surface() {
    // The replay's worst recorded failure (a circular peg cycling in the bore for 300 motions):
    // its sub-steps keep pushing the peg's side against the wall, where a Newton step from a two-
    // or three-point contact touches tens of samples the tangent did not know. With the full
    // step's contacts as the next tangent's lookahead Newton alternated between that step, cut
    // ten times, and a step of nanometres (42 contact evaluations per motion here); with the
    // contacts of the shallowest rejected line-search trial, the ones the peg meets next, 22.
    let seq = recorded().into_iter().find(|s| s.label == "random9-29").expect("recorded");
    let mut cell = SimCell::new(SimConfig::default()).unwrap();
    replay(&mut cell, &seq, &recorded_steps(), |_| {}).unwrap();
    let stats = cell.solver_stats();
    let per_motion = stats.evaluations as f64 / seq.motions.len() as f64;
    assert!(per_motion < 30.0, "{per_motion:.1} evaluations per motion: {stats:?}");
    assert_eq!(stats.unconverged, 0, "{stats:?}");
}
