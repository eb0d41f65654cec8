//! Prints how many surface samples each sampling density gives (the bench's scales).
use blindfold_core::Geometry;
use blindfold_sim::peg::Peg;
use blindfold_sim::{PartsConfig, SamplingConfig};

fn main() {
    for scale in [0.5, 1.0, 2.0, 4.0] {
        let d = SamplingConfig::default();
        let s = SamplingConfig {
            rim_points: (d.rim_points as f64 * scale) as usize,
            wall_rings: ((d.wall_rings as f64 * scale) as usize).max(1),
            wall_points_per_ring: (d.wall_points_per_ring as f64 * scale) as usize,
            face_spacing_m: d.face_spacing_m / scale,
            edge_points: (d.edge_points as f64 * scale) as usize,
        };
        for g in Geometry::ALL {
            let peg = Peg::new(g, &PartsConfig::default(), &s);
            println!("scale {scale}: {g}: {} peg samples + {} edge samples", peg.points.len(), s.edge_points);
        }
    }
}
