//! One controller step on the simulator: a primitive motion, the quasi-static equilibrium and a
//! sensor read, at the default sampling density and at coarser and finer ones.
//!
//! The step is measured where it is most expensive and most common in a campaign: the peg in
//! the hole in one-point contact, sliding down the wall, after a chamfer crossing from the
//! paper's (-0.8, -0.4) mm offset.

use blindfold_core::{ForceSensor, Geometry, PoseIncrement, PrimitiveMotion, Robot, StepSizes, TrialSetup, Workcell};
use blindfold_sim::{SamplingConfig, SimCell, SimConfig};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn cell(sampling: SamplingConfig) -> SimCell {
    let mut c = SimCell::new(SimConfig { sampling, ..SimConfig::default() }).unwrap();
    c.begin_trial(&TrialSetup { geometry: Geometry::Circular, dx_m: -0.8e-3, dy_m: -0.4e-3, drz_rad: 0.0, seed: 1 })
        .unwrap();
    c
}

fn bench(c: &mut Criterion) {
    let steps = StepSizes::new(0.5e-3, 0.5f64.to_radians()).unwrap();
    let mut group = c.benchmark_group("step");
    for (name, scale) in [("coarse-0.5x", 0.5), ("default", 1.0), ("fine-2x", 2.0), ("fine-4x", 4.0)] {
        let d = SamplingConfig::default();
        let sampling = SamplingConfig {
            rim_points: (d.rim_points as f64 * scale) as usize,
            wall_rings: ((d.wall_rings as f64 * scale) as usize).max(1),
            wall_points_per_ring: (d.wall_points_per_ring as f64 * scale) as usize,
            face_spacing_m: d.face_spacing_m / scale,
            edge_points: (d.edge_points as f64 * scale) as usize,
        };
        let mut sim = cell(sampling);
        for _ in 0..14 {
            sim.move_relative(&PrimitiveMotion::ZMinus.increment(&steps)).unwrap();
        }
        // In one-point contact about 6 mm deep: alternate down and up so the peg stays there.
        let mut down = true;
        group.bench_function(BenchmarkId::new("in-contact", name), |b| {
            b.iter(|| {
                let m = if down { PrimitiveMotion::ZMinus } else { PrimitiveMotion::ZPlus };
                down = !down;
                sim.move_relative(&m.increment(&steps)).unwrap();
                black_box(sim.read_wrench().ok())
            })
        });
    }
    let mut sim = cell(SamplingConfig::default());
    sim.move_relative(&PoseIncrement { dz_m: 2e-3, ..PoseIncrement::ZERO }).unwrap();
    let mut sign = 1.0;
    group.bench_function("free-space", |b| {
        b.iter(|| {
            sign = -sign;
            sim.move_relative(&PoseIncrement { dx_m: sign * 0.5e-3, ..PoseIncrement::ZERO }).unwrap();
            black_box(sim.read_wrench().ok())
        })
    });
    group.finish();

    // A whole insertion, as a campaign runs it: a new trial and 50 Z- steps with a read each.
    let mut sim = cell(SamplingConfig::default());
    c.bench_function("trial/straight-down-50-steps", |b| {
        b.iter(|| {
            sim.begin_trial(&TrialSetup {
                geometry: Geometry::Circular,
                dx_m: -0.8e-3,
                dy_m: -0.4e-3,
                drz_rad: 0.0,
                seed: 1,
            })
            .unwrap();
            for _ in 0..50 {
                sim.move_relative(&PrimitiveMotion::ZMinus.increment(&steps)).unwrap();
                black_box(sim.read_wrench().ok());
            }
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
