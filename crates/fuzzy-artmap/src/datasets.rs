//! Seeded benchmark data.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Radius of the circle of area 1/2: `sqrt(1 / (2 pi))`.
pub const CIRCLE_RADIUS: f64 = 0.398_942_280_401_432_7;

/// A labelled data set: 2-D points in the unit square and their class (1 inside the circle, 0 outside).
#[derive(Debug, Clone, PartialEq)]
pub struct Labelled {
    /// The points.
    pub inputs: Vec<[f64; 2]>,
    /// Their labels.
    pub labels: Vec<i64>,
}

/// The circle-in-the-square benchmark (1992 paper, section V): `n` points uniform in `[0, 1)^2`, label 1 when the
/// point lies inside the circle of area 1/2 centred at (0.5, 0.5), else 0. The same seed always gives the same
/// points (ChaCha8).
pub fn circle_in_square(n: usize, seed: u64) -> Labelled {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let r2 = CIRCLE_RADIUS * CIRCLE_RADIUS;
    let mut inputs = Vec::with_capacity(n);
    let mut labels = Vec::with_capacity(n);
    for _ in 0..n {
        let p = [rng.random::<f64>(), rng.random::<f64>()];
        let (dx, dy) = (p[0] - 0.5, p[1] - 0.5);
        inputs.push(p);
        labels.push(i64::from(dx * dx + dy * dy < r2));
    }
    Labelled { inputs, labels }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radius_gives_area_one_half() {
        assert!((std::f64::consts::PI * CIRCLE_RADIUS * CIRCLE_RADIUS - 0.5).abs() < 1e-15);
    }

    #[test]
    fn seeded_and_balanced() {
        let d = circle_in_square(20_000, 7);
        assert_eq!(d, circle_in_square(20_000, 7));
        let inside = d.labels.iter().filter(|&&y| y == 1).count() as f64 / 20_000.0;
        assert!((inside - 0.5).abs() < 0.02, "{inside}");
    }
}
