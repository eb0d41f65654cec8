//! Whitney's wedging condition, watched: the robot holds a circular peg tilted by theta and
//! pushes straight down. Two-point contact begins about `c D / theta` below the wall's top edge;
//! Whitney predicts wedging when that depth is below `mu D`, i.e. theta > c / mu.
//! `cargo run --release -p blindfold-sim --example wedge`

use blindfold_core::{ContactState, Geometry, PoseIncrement, Robot, TrialSetup, Workcell};
use blindfold_sim::{SensorConfig, SimCell, SimConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let config = SimConfig {
        sensor: SensorConfig { noise_std_n: 0.0, noise_std_nm: 0.0, ..Default::default() },
        ..Default::default()
    };
    let d = config.parts.peg_size_m + config.parts.clearance_m;
    let c = config.parts.clearance_m / d;
    let mu = config.contact.friction;
    println!("c = {c:.5}, mu = {mu}, c/mu = {:.3} deg", (c / mu).to_degrees());
    for theta_deg in [0.2, 0.4, 0.6, 1.0, 1.5, 2.0, 3.0] {
        let mut cell = SimCell::new(config.clone())?;
        cell.begin_trial(&TrialSetup { geometry: Geometry::Circular, dx_m: 0.0, dy_m: 0.0, drz_rad: 0.0, seed: 0 })?;
        cell.move_relative(&PoseIncrement { dry_rad: f64::to_radians(theta_deg), dz_m: 1e-3, ..PoseIncrement::ZERO })?;
        // Push down until two-point contact, then 0.5 mm more.
        let mut first_two_point = None;
        for _ in 0..600 {
            cell.move_relative(&PoseIncrement { dz_m: -0.05e-3, ..PoseIncrement::ZERO })?;
            let t = cell.ground_truth().unwrap();
            if matches!(t.state, ContactState::TwoPoint | ContactState::Jammed) {
                let p = cell.actual_pose_in_hole();
                first_two_point = Some((t.depth_m * 1e3 - 4.0, p.ry_rad.to_degrees()));
                break;
            }
        }
        let Some((l_mm, tilt_deg)) = first_two_point else {
            println!("theta {theta_deg:4.1} deg: no two-point contact");
            continue;
        };
        cell.move_relative(&PoseIncrement { dz_m: -0.5e-3, ..PoseIncrement::ZERO })?;
        let before = cell.contact_summary();
        let before_state = cell.ground_truth().unwrap().state;
        // Release: command the pose the peg actually has, so the holder pushes no more.
        let (a, c0) = (cell.actual_pose().components(), cell.commanded_pose().components());
        let inc: [f64; 6] = std::array::from_fn(|i| a[i] - c0[i]);
        cell.move_relative(&PoseIncrement::from_components(inc))?;
        let after = cell.contact_summary();
        let t = cell.ground_truth().unwrap();
        println!(
            "theta {theta_deg:4.1} deg: two-point at l = {l_mm:5.2} mm (c D / theta = {:5.2}), l/D = {:.3}, tilt {tilt_deg:.3} deg; wall N {:6.2} N ({:?}, sliding {}/{}) -> released {:6.2} N, {:?}, net F {:?}",
            d * c / theta_deg.to_radians() * 1e3,
            l_mm / (d * 1e3),
            before.normal_by_face_n[2],
            before_state,
            before.sliding,
            before.points,
            after.normal_by_face_n[2],
            t.state,
            after.force_n
        );
    }
    Ok(())
}
