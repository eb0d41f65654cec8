//! Regression tests: bad probe and sweep arguments are errors, never a panic, a hang or a NaN
//! wrench.

use blindfold_sim::{MAX_SWEEP_POINTS, Pose, SimCell, SimConfig, SimError};

fn cell() -> SimCell {
    SimCell::new(SimConfig::default()).unwrap()
}

#[test]
fn sweep_with_a_huge_grid_is_rejected_before_allocating() {
    let mut c = cell();
    // 2 m in steps of 1 um: 4e12 points (used to abort on a failed allocation).
    let err = c.sweep(2e-3, 1.0, 1e-6, 0.0, 0).unwrap_err();
    assert!(matches!(err, SimError::InvalidPose(_)), "{err}");
    assert!(err.to_string().contains(&MAX_SWEEP_POINTS.to_string()), "{err}");
    // range / step near f64::MAX (used to panic on an integer overflow).
    assert!(c.sweep(2e-3, 1e300, 1e-300, 0.0, 0).is_err());
}

#[test]
fn sweep_of_a_single_point_still_works() {
    let points = cell().sweep(2e-3, 0.0, 1e-3, 0.0, 0).unwrap();
    assert_eq!(points.len(), 1);
}

#[test]
fn probe_deeper_than_the_peg_is_rejected() {
    let mut c = cell();
    let peg_length_m = c.config().parts.peg_length_m;
    // 1 km down: used to loop for 1e7 approach steps.
    let err = c.probe(&Pose { z_m: -1e3, ..Pose::default() }).unwrap_err();
    assert!(err.to_string().contains("peg's length"), "{err}");
    assert!(c.probe(&Pose { z_m: -1.01 * peg_length_m, ..Pose::default() }).is_err());
    // At the peg's length it is still a valid (inserted) probe.
    let r = c.probe(&Pose { z_m: -peg_length_m, ..Pose::default() }).unwrap();
    assert!(r.depth_m > 0.9 * peg_length_m, "{r:?}");
}

#[test]
fn probe_never_returns_a_non_finite_wrench() {
    let mut c = cell();
    // A rotation vector of 1e298 rad used to give NaN moments in an `Ok` result.
    for rx in [1e298] {
        match c.probe(&Pose { rx_rad: rx, ..Pose::default() }) {
            Ok(r) => assert!(r.wrench.components().iter().all(|v| v.is_finite()), "rx {rx}: {r:?}"),
            Err(e) => assert!(!e.to_string().is_empty()),
        }
    }
}

#[test]
fn sweep_noise_is_independent_per_point_and_reproducible() {
    // Every probe used seed 0, so a noisy sweep added the same six samples to every grid point.
    let mut c = cell(); // default configuration: 0.03 N force noise
    let above = -5e-3; // 5 mm above the block: free space, the reading is pure noise
    let a = c.sweep(above, 1e-3, 1e-3, 0.0, 7).unwrap();
    assert_eq!(a.len(), 9);
    let fx: Vec<f64> = a.iter().map(|p| p.probe.wrench.fx_n).collect();
    assert!(fx.iter().all(|v| *v != 0.0), "{fx:?}");
    for i in 0..fx.len() {
        for j in 0..i {
            assert_ne!(fx[i], fx[j], "points {i} and {j} got the same noise: {fx:?}");
        }
    }
    // Same seed, same grid; another seed, another grid.
    let again: Vec<f64> = c.sweep(above, 1e-3, 1e-3, 0.0, 7).unwrap().iter().map(|p| p.probe.wrench.fx_n).collect();
    assert_eq!(again, fx);
    let other: Vec<f64> = c.sweep(above, 1e-3, 1e-3, 0.0, 8).unwrap().iter().map(|p| p.probe.wrench.fx_n).collect();
    assert_ne!(other, fx);
    // probe is probe_seeded with seed 0.
    let pose = Pose { z_m: 5e-3, ..Pose::default() };
    assert_eq!(c.probe(&pose).unwrap(), c.probe_seeded(&pose, 0).unwrap());
    assert_ne!(c.probe_seeded(&pose, 1).unwrap().wrench, c.probe_seeded(&pose, 0).unwrap().wrench);
}

#[test]
fn out_of_reach_offsets_and_depths_are_reported_in_millimetres() {
    use blindfold_core::{Geometry, TrialSetup, Workcell as _};
    let mut c = cell();
    let far = TrialSetup::from_mm_deg(Geometry::Circular, [50.0, 0.0], 0.0, 1);
    let err = c.begin_trial(&far).unwrap_err().to_string();
    // Used to be "offset (0.05, 0) m is farther than 0.0165 m": the user gave millimetres.
    assert!(err.contains("offset (50 mm, 0 mm) is farther than"), "{err}");
    assert!(err.contains(" mm from the hole"), "{err}");
    assert!(!err.contains("0.05"), "{err}");
    let err = c.probe(&Pose { z_m: -1.0, ..Pose::default() }).unwrap_err().to_string();
    assert!(err.contains("tip depth 1000 mm is more than the peg's length"), "{err}");
    let err = c.sweep(2e-3, 1.0, 1e-6, 0.0, 0).unwrap_err().to_string();
    assert!(err.contains("range 1000 mm in steps of 0.001 mm"), "{err}");
}
