//! Pushes the peg straight down (Z- steps only) from a start offset and prints what the sensor
//! reads and what really happens. `cargo run -p blindfold-sim --example straight_down -- -0.8 -0.4`
//! (offset in mm; default centred).

use blindfold_core::{ForceSensor, Geometry, PrimitiveMotion, Robot, StepSizes, TrialSetup, Workcell};
use blindfold_sim::{SimCell, SimConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<f64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let (dx, dy) = (args.first().copied().unwrap_or(0.0), args.get(1).copied().unwrap_or(0.0));
    let mut cell = SimCell::new(SimConfig::default())?;
    cell.begin_trial(&TrialSetup {
        geometry: Geometry::Circular,
        dx_m: dx * 1e-3,
        dy_m: dy * 1e-3,
        drz_rad: 0.0,
        seed: 1,
    })?;
    let steps = StepSizes::new(0.5e-3, 0.5f64.to_radians())?;
    for i in 1..=50 {
        cell.move_relative(&PrimitiveMotion::ZMinus.increment(&steps))?;
        let truth = cell.ground_truth().expect("simulator");
        let pose = cell.actual_pose_in_hole();
        match cell.read_wrench() {
            Ok(w) => println!(
                "{i:2} depth {:6.3} mm  x {:6.3} y {:6.3} mm  {:10?}  f = ({:7.2} {:7.2} {:7.2}) N  m = ({:6.3} {:6.3} {:6.3}) N m",
                truth.depth_m * 1e3,
                pose.x_m * 1e3,
                pose.y_m * 1e3,
                truth.state,
                w.fx_n,
                w.fy_n,
                w.fz_n,
                w.mx_nm,
                w.my_nm,
                w.mz_nm
            ),
            Err(e) => println!("{i:2} depth {:6.3} mm  {:?}  {e}", truth.depth_m * 1e3, truth.state),
        }
    }
    println!("{:?}", cell.solver_stats());
    Ok(())
}
