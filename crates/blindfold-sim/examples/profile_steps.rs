//! Runs many in-contact steps (for profiling): `cargo run --release --example profile_steps`.
use blindfold_core::{ForceSensor, Geometry, PrimitiveMotion, Robot, StepSizes, TrialSetup, Workcell};
use blindfold_sim::{SimCell, SimConfig};

fn main() {
    let steps = StepSizes::new(0.5e-3, 0.5f64.to_radians()).unwrap();
    let mut sim = SimCell::new(SimConfig::default()).unwrap();
    sim.begin_trial(&TrialSetup { geometry: Geometry::Circular, dx_m: -0.8e-3, dy_m: -0.4e-3, drz_rad: 0.0, seed: 1 })
        .unwrap();
    for _ in 0..14 {
        sim.move_relative(&PrimitiveMotion::ZMinus.increment(&steps)).unwrap();
    }
    let s0 = sim.solver_stats();
    let n = 4000;
    let t = std::time::Instant::now();
    for i in 0..n {
        let m = if i % 2 == 0 { PrimitiveMotion::ZMinus } else { PrimitiveMotion::ZPlus };
        sim.move_relative(&m.increment(&steps)).unwrap();
        let _ = sim.read_wrench();
    }
    let dt = t.elapsed().as_secs_f64();
    let s = sim.solver_stats();
    println!(
        "{:.1} us/step; per step: {:.2} substeps, {:.2} iterations, {:.3} bisections; contacts {}",
        dt / n as f64 * 1e6,
        (s.substeps - s0.substeps) as f64 / n as f64,
        (s.iterations - s0.iterations) as f64 / n as f64,
        (s.bisections - s0.bisections) as f64 / n as f64,
        sim.contact_summary().points
    );
}
