//! The simulator against closed-form oracles: exact symmetries and Whitney's quasi-static
//! analysis of compliantly supported parts (Whitney 1982; `/work/shared/notes/contact-model.md`).
//! Each test prints its measured value beside the formula (`cargo test -- --nocapture`).

use blindfold_core::{
    CellError, ContactState, ForceSensor, Geometry, PoseIncrement, PrimitiveMotion, Robot, StepSizes, TrialSetup,
    Workcell, Wrench,
};
use blindfold_sim::{Pose, SensorConfig, SimCell, SimConfig};

fn quiet() -> SimConfig {
    SimConfig {
        sensor: SensorConfig { noise_std_n: 0.0, noise_std_nm: 0.0, ..SensorConfig::default() },
        ..SimConfig::default()
    }
}

fn cell(config: SimConfig, geometry: Geometry, dx_mm: f64, dy_mm: f64) -> SimCell {
    let mut c = SimCell::new(config).unwrap();
    c.begin_trial(&TrialSetup { geometry, dx_m: dx_mm * 1e-3, dy_m: dy_mm * 1e-3, drz_rad: 0.0, seed: 1 }).unwrap();
    c
}

fn down(c: &mut SimCell, mm: f64) {
    c.move_relative(&PoseIncrement { dz_m: -mm * 1e-3, ..PoseIncrement::ZERO }).unwrap();
}

fn steps() -> StepSizes {
    StepSizes::new(0.5e-3, 0.5f64.to_radians()).unwrap()
}

fn rel(measured: f64, expected: f64) -> f64 {
    ((measured - expected) / expected).abs()
}

#[test]
fn free_space_gives_zero_contact_wrench() {
    let mut c = cell(quiet(), Geometry::Circular, -2.0, 1.0);
    let w = c.read_wrench().unwrap();
    assert_eq!(w, Wrench::ZERO, "tared in free space");
    c.move_relative(&PoseIncrement { dx_m: 1e-3, drx_rad: 0.01, ..PoseIncrement::ZERO }).unwrap();
    let w = c.read_wrench().unwrap();
    assert_eq!(c.contact_summary().points, 0);
    // Only the weights' moment changes with the tilt: 0.01 rad of a 0.85 N load ~ 1e-3 N m.
    assert!(w.force_magnitude_n() < 1e-9 && w.moment_nm().iter().all(|m| m.abs() < 2e-3), "{w:?}");
    assert_eq!(c.ground_truth().unwrap().state, ContactState::Free);
}

#[test]
fn untared_sensor_reads_the_weights() {
    let mut config = quiet();
    config.sensor.tare = false;
    let mut c = cell(config, Geometry::Circular, 0.0, 0.0);
    let w = c.read_wrench().unwrap();
    // Aluminium peg 25 mm x 32 mm (42.4 g) and the 0.3 kg gripper, pulling down: fz < 0.
    let expected = -(2700.0 * std::f64::consts::PI * 0.0125f64.powi(2) * 0.032 + 0.3) * 9.80665;
    println!("untared fz = {:.5} N, weights = {expected:.5} N", w.fz_n);
    assert!(rel(w.fz_n, expected) < 1e-9);
}

#[test]
fn centred_aligned_peg_reaches_full_depth_with_no_lateral_force() {
    for g in Geometry::ALL {
        let mut c = cell(quiet(), g, 0.0, 0.0);
        for _ in 0..c.steps_to_target(0.5e-3) {
            c.move_relative(&PrimitiveMotion::ZMinus.increment(&steps())).unwrap();
            let w = c.read_wrench().unwrap();
            assert!(w.fx_n.abs() < 1e-9 && w.fy_n.abs() < 1e-9, "{g}: {w:?}");
        }
        let truth = c.ground_truth().unwrap();
        println!("{g}: depth after 50 steps {:.4} mm (target 24)", truth.depth_m * 1e3);
        assert_eq!(truth.state, ContactState::Inserted, "{g}");
        assert!(truth.peak_contact_force_n < 1e-9);
    }
}

#[test]
fn offset_below_the_radial_clearance_gives_no_wall_contact() {
    // Radial clearance 0.05 mm: 0.035 mm in x and y is 0.0495 mm radially.
    let mut c = cell(quiet(), Geometry::Circular, 0.035, -0.035);
    for _ in 0..50 {
        c.move_relative(&PrimitiveMotion::ZMinus.increment(&steps())).unwrap();
    }
    assert_eq!(c.ground_truth().unwrap().peak_contact_force_n, 0.0);
    // Just above the clearance it touches.
    let mut c = cell(quiet(), Geometry::Circular, 0.06, 0.0);
    for _ in 0..50 {
        c.move_relative(&PrimitiveMotion::ZMinus.increment(&steps())).unwrap();
    }
    assert!(c.ground_truth().unwrap().peak_contact_force_n > 0.1);
}

#[test]
fn mirrored_offsets_give_mirrored_wrenches() {
    let mut worst: f64 = 0.0;
    for g in [Geometry::Circular, Geometry::Square] {
        let mut c = cell(quiet(), g, 0.0, 0.0);
        for (x, y, z, ry) in [(-1.5, 0.7, -3.0, 0.0), (-2.5, -2.5, -2.0, 0.0), (-0.3, 0.2, -6.0, 0.01)] {
            let a =
                c.probe(&Pose { x_m: x * 1e-3, y_m: y * 1e-3, z_m: z * 1e-3, ry_rad: ry, ..Pose::default() }).unwrap();
            let b = c
                .probe(&Pose { x_m: -x * 1e-3, y_m: y * 1e-3, z_m: z * 1e-3, ry_rad: -ry, ..Pose::default() })
                .unwrap();
            let (wa, wb) = (a.wrench, b.wrench);
            // Mirror x -> -x: forces (fx, fy, fz) -> (-fx, fy, fz); moments (mx, -my, -mz).
            let mirrored = [-wa.fx_n, wa.fy_n, wa.fz_n, wa.mx_nm, -wa.my_nm, -wa.mz_nm];
            // Equal up to the solver's convergence tolerance (1e-4 N, 1e-6 N m).
            for (i, (m, v)) in mirrored.iter().zip(wb.components()).enumerate() {
                let tol = if i < 3 { 1e-3 } else { 1e-4 };
                assert!((m - v).abs() < tol, "{g} at ({x}, {y}, {z}): {wa:?} vs {wb:?}");
                worst = worst.max((m - v).abs() / wa.force_magnitude_n());
            }
            assert_eq!(a.state, b.state);
            assert!(wa.force_magnitude_n() > 0.1, "{g} at ({x}, {y}, {z}) must touch: {wa:?}");
        }
    }
    println!("mirrored wrenches: largest difference {worst:.1e} of |F|");
}

/// Whitney's chamfer-crossing ratio with alpha measured from the hole axis:
/// a sliding contact on a face whose normal is (cos a, sin a) in (lateral, axial) carries
/// N (cos a - mu sin a) laterally and N (sin a + mu cos a) axially, so
/// F_ax / F_lat = (sin a + mu cos a) / (cos a - mu sin a) = (tan a + mu) / (1 - mu tan a).
#[test]
fn chamfer_crossing_matches_whitneys_force_ratio() {
    for mu in [0.0, 0.1, 0.2, 0.3, 0.5] {
        let mut config = quiet();
        config.contact.friction = mu;
        let alpha = config.parts.chamfer_angle_rad;
        let expected = (alpha.tan() + mu) / (1.0 - mu * alpha.tan());
        // The square peg's straight edge on a planar chamfer face: every contact normal is the
        // same, so the formula applies exactly.
        let mut c = cell(config, Geometry::Square, -2.0, 0.0);
        let mut worst: f64 = 0.0;
        let mut measured = 0;
        for _ in 0..40 {
            down(&mut c, 0.1);
            let s = c.contact_summary();
            if s.points > 0 && s.chamfer == s.points && s.sliding == s.points && s.force_n[0].abs() > 1.0 {
                let ratio = s.force_n[2] / s.force_n[0].abs();
                worst = worst.max(rel(ratio, expected));
                measured += 1;
            }
        }
        println!(
            "chamfer mu = {mu}: F_ax/F_lat expected {expected:.4}, worst relative error {worst:.2e} over {measured} sliding steps"
        );
        assert!(measured >= 3, "mu = {mu}: the peg must slide on the chamfer");
        assert!(worst < 1e-3, "mu = {mu}");
    }
}

/// One-point contact on the hole wall, sliding down: F_x / F_z = 1 / mu, and the moment about the
/// tip M = mu r N (Whitney). Whitney's one-point contact is the peg's rim on the wall, so the
/// robot holds the peg tilted by 0.3 degrees away from that wall (its upper part clear of the
/// opposite edge until about 19 mm deep) and pushes it 0.3 mm into the wall.
#[test]
fn one_point_contact_slides_at_one_over_mu() {
    for mu in [0.1, 0.2, 0.3] {
        let mut config = quiet();
        config.contact.friction = mu;
        let mut c = cell(config, Geometry::Square, 0.3, 0.0);
        c.move_relative(&PoseIncrement { dry_rad: -0.3f64.to_radians(), ..PoseIncrement::ZERO }).unwrap();
        let (mut worst_f, mut worst_m, mut measured) = (0.0f64, 0.0f64, 0);
        for _ in 0..60 {
            down(&mut c, 0.25);
            let s = c.contact_summary();
            let truth = c.ground_truth().unwrap();
            let depth = truth.depth_m;
            if truth.state == ContactState::OnePoint && s.sliding == s.points && depth > 5e-3 && depth < 15e-3 {
                let n = s.force_n[0].abs();
                worst_f = worst_f.max(rel(n / s.force_n[2], 1.0 / mu));
                // Moment about the tip from friction at the rim, r = half the side.
                worst_m = worst_m.max(rel(s.moment_tip_nm[1].abs(), mu * 0.0125 * n));
                measured += 1;
            }
        }
        println!(
            "one-point mu = {mu}: F_x/F_z expected {:.4}, worst rel. error {worst_f:.2e}; M = mu r N worst rel. error {worst_m:.2e}; {measured} steps",
            1.0 / mu
        );
        assert!(measured >= 5, "mu = {mu}");
        // The rim sits r sin(0.3 deg) = 65 micrometres above the tip, so the normal force has a
        // small lever of its own that the small-angle formula for M leaves out.
        assert!(worst_f < 1e-3 && worst_m < 0.06, "mu = {mu}");
    }
}

#[test]
fn square_peg_with_rz_error_feels_a_restoring_moment() {
    let mut c = cell(quiet(), Geometry::Square, 0.0, 0.0);
    for rz_deg in [1.0f64, -1.0, 2.0, -2.0] {
        let r = c.probe(&Pose { z_m: -4.5e-3, rz_rad: rz_deg.to_radians(), ..Pose::default() }).unwrap();
        let actual = c.actual_pose_in_hole().rz_rad.to_degrees();
        println!(
            "square rz = {rz_deg:+} deg: mz = {:+.4} N m, peg turned back to {actual:+.3} deg, state {:?}",
            r.wrench.mz_nm, r.state
        );
        assert!(r.wrench.mz_nm * rz_deg < 0.0, "restoring: {r:?}");
        assert!(actual.abs() < rz_deg.abs());
        // Quasi-static: the sensed moment is the holder's spring, k_rz (commanded - actual).
        let spring = 40.0 * (rz_deg - actual).to_radians();
        assert!(rel(-r.wrench.mz_nm, spring) < 0.02, "{} vs {spring}", r.wrench.mz_nm);
    }
}

#[test]
fn same_seed_same_run_and_noise_differs_by_seed() {
    let run = |seed: u64| {
        let mut config = SimConfig::default();
        config.robot.position_noise_std_m = 2e-5;
        config.robot.rotation_noise_std_rad = 1e-4;
        config.sensor.bias_std_n = 0.05;
        let mut c = SimCell::new(config).unwrap();
        c.begin_trial(&TrialSetup {
            geometry: Geometry::RadiusedSquare,
            dx_m: 2.44e-3,
            dy_m: 0.19e-3,
            drz_rad: 0.0,
            seed,
        })
        .unwrap();
        let mut out = Vec::new();
        for m in [PrimitiveMotion::ZMinus; 12].into_iter().chain([PrimitiveMotion::XMinus, PrimitiveMotion::YMinus]) {
            c.move_relative(&m.increment(&steps())).unwrap();
            out.push(c.read_wrench().map(|w| w.components()).unwrap_or([f64::NAN; 6]));
        }
        (out, c.actual_pose())
    };
    let (a, pa) = run(7);
    let (b, pb) = run(7);
    assert_eq!(format!("{a:?}{pa:?}"), format!("{b:?}{pb:?}"));
    let (c, _) = run(8);
    assert_ne!(format!("{a:?}"), format!("{c:?}"));
}

#[test]
fn a_trial_runs_the_same_in_a_fresh_cell_and_after_another_trial() {
    // The cell carries state from one motion to the next (friction anchors, the solver's last
    // sub-step for its starting guess); a new trial must start from none of it.
    let trial = |seed| TrialSetup { geometry: Geometry::Square, dx_m: -0.8e-3, dy_m: -0.4e-3, drz_rad: 0.0, seed };
    let motions = [PrimitiveMotion::ZMinus; 10].into_iter().chain([PrimitiveMotion::XPlus, PrimitiveMotion::XPlus]);
    let run = |c: &mut SimCell| {
        c.begin_trial(&trial(3)).unwrap();
        let mut out = Vec::new();
        for m in motions.clone() {
            c.move_relative(&m.increment(&steps())).unwrap();
            out.push(c.read_wrench().map(|w| w.components()).unwrap_or([f64::NAN; 6]));
        }
        format!("{out:?}{:?}", c.actual_pose())
    };
    let fresh = run(&mut SimCell::new(SimConfig::default()).unwrap());
    let mut used = SimCell::new(SimConfig::default()).unwrap();
    used.begin_trial(&trial(9)).unwrap();
    for _ in 0..9 {
        used.move_relative(&PrimitiveMotion::ZMinus.increment(&steps())).unwrap();
    }
    used.move_relative(&PrimitiveMotion::XPlus.increment(&steps())).unwrap();
    assert_eq!(run(&mut used), fresh);
}

#[test]
fn saturation_is_an_error_never_a_clipped_value() {
    // 5 mm off: the rim lands on the flat top face beyond the 4 mm chamfer. Pushing on down
    // loads fz past 66.7 N within a few 0.5 mm steps (40 kN/m axially).
    let mut c = cell(quiet(), Geometry::Circular, -5.0, 0.0);
    let mut saw = None;
    for _ in 0..10 {
        down(&mut c, 0.5);
        if let Err(e) = c.read_wrench() {
            saw = Some(e);
            break;
        }
    }
    match saw {
        Some(CellError::Saturated { component, value, range }) => {
            assert_eq!(component, "fz");
            assert_eq!(value, range);
            assert!((range - 66.723).abs() < 1e-3);
        }
        other => panic!("expected saturation, got {other:?}"),
    }
}

/// Whitney's wedging condition. A peg held tilted by theta and pushed down meets two-point
/// contact about `l = c D / theta` below the wall's top edge (c = clearance ratio); if `l < mu D`
/// (theta > c / mu) the two contact forces can point at each other inside their friction cones,
/// so the peg stays wedged when the robot stops pushing. Released, a wedged peg keeps its contact
/// forces; a peg that was only jammed springs free.
#[test]
fn tilted_peg_wedges_past_the_predicted_angle() {
    let config = quiet();
    let d = config.parts.peg_size_m + config.parts.clearance_m;
    let c = config.parts.clearance_m / d;
    let mu = config.contact.friction;
    let chamfer_depth = config.parts.chamfer_width_m / config.parts.chamfer_angle_rad.tan();
    println!("wedging predicted above c / mu = {:.3} deg", (c / mu).to_degrees());
    for theta_deg in [0.4f64, 0.6, 1.0, 1.5, 2.0] {
        let mut cell = cell(config.clone(), Geometry::Circular, 0.0, 0.0);
        cell.move_relative(&PoseIncrement { dry_rad: theta_deg.to_radians(), dz_m: 1e-3, ..PoseIncrement::ZERO })
            .unwrap();
        let mut l = None;
        for _ in 0..600 {
            down(&mut cell, 0.05);
            if matches!(cell.ground_truth().unwrap().state, ContactState::TwoPoint | ContactState::Jammed) {
                l = Some(cell.ground_truth().unwrap().depth_m - chamfer_depth);
                break;
            }
        }
        let l = l.expect("two-point contact");
        let predicted_l = c * d / theta_deg.to_radians();
        down(&mut cell, 0.5);
        let pushed = cell.contact_summary().normal_by_face_n[2];
        // Release: command the pose the peg actually has, so the holder no longer pushes.
        let (a, m) = (cell.actual_pose().components(), cell.commanded_pose().components());
        cell.move_relative(&PoseIncrement::from_components(std::array::from_fn(|i| a[i] - m[i]))).unwrap();
        let released = cell.contact_summary().normal_by_face_n[2];
        let wedged = released > 0.5 * pushed;
        println!(
            "theta {theta_deg} deg: two-point at l = {:.3} mm (c D / theta = {:.3} mm, rel. error {:.1e}), l/D = {:.3} vs mu = {mu}: wall force {pushed:.2} N pushed, {released:.2} N released -> {}",
            l * 1e3,
            predicted_l * 1e3,
            rel(l, predicted_l),
            l / d,
            if wedged { "wedged" } else { "free" }
        );
        assert!(rel(l, predicted_l) < 0.05, "two-point depth");
        assert_eq!(wedged, l / d < mu, "theta = {theta_deg} deg");
        if wedged {
            assert_eq!(cell.ground_truth().unwrap().state, ContactState::Jammed);
        }
    }
}

/// Quasi-static free space: the peg hangs in the holder, sagging by its weight over the axial
/// stiffness.
#[test]
fn free_peg_sags_by_its_weight_over_the_holder_stiffness() {
    let mut c = cell(quiet(), Geometry::Square, 0.0, 0.0);
    down(&mut c, 0.5);
    let weight = 2700.0 * 0.025 * 0.025 * 0.032 * 9.80665;
    let sag = c.commanded_pose().z_m - c.actual_pose().z_m;
    println!("sag {:.4} um, weight / k_z = {:.4} um", sag * 1e6, weight / 4e4 * 1e6);
    assert!(rel(sag, weight / 4e4) < 1e-6);
}

/// The trial's orientation offset turns the hole, not the peg: a square peg lowered into a hole
/// turned by -1 degree stands +1 degree off it and feels the restoring moment mz < 0.
#[test]
fn trial_orientation_offset_turns_the_hole() {
    let mut c = SimCell::new(quiet()).unwrap();
    c.begin_trial(&TrialSetup {
        geometry: Geometry::Square,
        dx_m: 0.0,
        dy_m: 0.0,
        drz_rad: 1f64.to_radians(),
        seed: 1,
    })
    .unwrap();
    assert!((c.actual_pose_in_hole().rz_rad - 1f64.to_radians()).abs() < 1e-12);
    assert!(c.actual_pose().rz_rad.abs() < 1e-12, "the robot believes it is aligned");
    for _ in 0..11 {
        c.move_relative(&PrimitiveMotion::ZMinus.increment(&steps())).unwrap();
    }
    let w = c.read_wrench().unwrap();
    println!("square in a hole turned by -1 deg: mz = {:+.4} N m", w.mz_nm);
    assert!(w.mz_nm < -0.01, "{w:?}");
}
