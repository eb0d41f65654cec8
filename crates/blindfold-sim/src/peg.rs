//! The peg: its cross-section, its surface samples, its exact signed distance, its mass.
//!
//! The peg frame has its origin at the tip (the centre of the bottom face) and z along the peg's
//! axis, up. The peg is the prism `0 <= z <= L` over the 2-D cross-section.

use crate::config::{PartsConfig, SamplingConfig};
use crate::shape::{Circle, RoundedRect, Section, Shape2d, boundary_loop};
use blindfold_core::Geometry;

/// Where on the peg a sample point lies (for the contact-state classification and the docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PegSite {
    /// On the bottom rim (the edge between bottom face and side wall).
    Rim,
    /// On the flat bottom face.
    Face,
    /// On the side wall, above the rim.
    Wall,
}

/// The peg's geometry and its surface samples.
#[derive(Debug)]
pub struct Peg {
    shape: Section,
    /// Sample points in the peg frame, m.
    pub points: Vec<[f64; 3]>,
    /// Where each sample lies.
    pub sites: Vec<PegSite>,
    /// Runs of samples at one height above the tip: `(first, end, height_m)`, for the broad
    /// phase (rim, each wall ring, bottom face).
    pub levels: Vec<(usize, usize, f64)>,
    /// Length, m.
    pub length_m: f64,
    /// Cross-section area, m^2.
    pub area_m2: f64,
    /// The cross-section's bounding radius, m: cached, since `distance` needs it for every edge
    /// sample of every evaluation and a rectangle's is a `hypot`.
    bound_r: f64,
}

/// The cross-section of `geometry` grown by `grow_m` (0 for the peg, half the clearance for the
/// hole). Growing a convex shape by `g` is its distance field minus `g`; done on the parameters so
/// the distance stays a closed form.
pub fn cross_section(geometry: Geometry, parts: &PartsConfig, grow_m: f64) -> Section {
    let half = 0.5 * parts.peg_size_m + grow_m;
    match geometry {
        Geometry::Circular => Section::Circle(Circle { radius_m: half }),
        Geometry::Square => Section::RoundedRect(RoundedRect { half_m: [half; 2], corner_radii_m: [grow_m; 4] }),
        // The one rounded corner is the (+x, +y) one.
        Geometry::RadiusedSquare => Section::RoundedRect(RoundedRect {
            half_m: [half; 2],
            corner_radii_m: [parts.corner_radius_m + grow_m, grow_m, grow_m, grow_m],
        }),
        // `Geometry` is non-exhaustive; a future cross-section needs a case here.
        _ => Section::Circle(Circle { radius_m: half }),
    }
}

impl Peg {
    /// The peg of `geometry` with the sampling density of `sampling`.
    pub fn new(geometry: Geometry, parts: &PartsConfig, sampling: &SamplingConfig) -> Self {
        let shape = cross_section(geometry, parts, 0.0);
        let side = parts.peg_size_m;
        let area_m2 = match geometry {
            Geometry::Circular => std::f64::consts::PI * 0.25 * side * side,
            Geometry::RadiusedSquare => {
                side * side - (1.0 - std::f64::consts::FRAC_PI_4) * parts.corner_radius_m * parts.corner_radius_m
            }
            _ => side * side,
        };
        let mut points = Vec::new();
        let mut sites = Vec::new();
        let mut levels = Vec::new();
        for p in boundary_loop(&shape, 0.0, sampling.rim_points) {
            points.push([p[0], p[1], 0.0]);
            sites.push(PegSite::Rim);
        }
        levels.push((0, points.len(), 0.0));
        let ring = boundary_loop(&shape, 0.0, sampling.wall_points_per_ring);
        for k in 1..=sampling.wall_rings {
            let z = parts.peg_length_m * k as f64 / sampling.wall_rings as f64;
            let first = points.len();
            for p in &ring {
                points.push([p[0], p[1], z]);
                sites.push(PegSite::Wall);
            }
            levels.push((first, points.len(), z));
        }
        // A centred grid on the bottom face, kept half a spacing inside the rim (the rim has its
        // own, denser samples).
        let first_face = points.len();
        let h = sampling.face_spacing_m;
        let n = (shape.bounding_radius() / h).ceil() as i64;
        for i in -n..=n {
            for j in -n..=n {
                let p = [i as f64 * h, j as f64 * h];
                if shape.distance(p).0 < -0.5 * h {
                    points.push([p[0], p[1], 0.0]);
                    sites.push(PegSite::Face);
                }
            }
        }
        levels.push((first_face, points.len(), 0.0));
        let bound_r = shape.bounding_radius();
        Peg { shape, points, sites, levels, length_m: parts.peg_length_m, area_m2, bound_r }
    }

    /// The cross-section.
    pub fn shape(&self) -> &dyn Shape2d {
        &self.shape
    }

    /// Radius of a circle about the axis that contains the cross-section, m.
    #[inline]
    pub fn bounding_radius(&self) -> f64 {
        self.bound_r
    }

    /// Exact signed distance from `q` (peg frame) to the peg prism and its unit gradient (peg
    /// frame), or `None` when it is certainly farther than `cutoff_m`.
    ///
    /// Outside, the distance is exact (to a face, an edge of the rim or the top): it changes
    /// continuously as a point moves around the peg's rim, which the solver needs.
    #[inline]
    pub fn distance(&self, q: [f64; 3], cutoff_m: f64) -> Option<(f64, [f64; 3])> {
        let r = self.bound_r + cutoff_m;
        if q[2] <= -cutoff_m || q[2] >= self.length_m + cutoff_m || q[0] * q[0] + q[1] * q[1] >= r * r {
            return None;
        }
        let (d2, g) = self.shape.distance([q[0], q[1]]);
        let (vz, sz) = if q[2] < 0.0 {
            (-q[2], -1.0)
        } else if q[2] > self.length_m {
            (q[2] - self.length_m, 1.0)
        } else {
            (0.0, 0.0)
        };
        let out = if d2 > 0.0 && vz > 0.0 {
            let d = (d2 * d2 + vz * vz).sqrt();
            (d, [d2 * g[0] / d, d2 * g[1] / d, sz * vz / d])
        } else if d2 > 0.0 {
            (d2, [g[0], g[1], 0.0])
        } else if vz > 0.0 {
            (vz, [0.0, 0.0, sz])
        } else {
            // Inside: the nearest of side, bottom and top.
            let (bottom, top) = (-q[2], q[2] - self.length_m);
            if d2 >= bottom && d2 >= top {
                (d2, [g[0], g[1], 0.0])
            } else if bottom >= top {
                (bottom, [0.0, 0.0, -1.0])
            } else {
                (top, [0.0, 0.0, 1.0])
            }
        };
        if out.0 < cutoff_m { Some(out) } else { None }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_sampling_counts() {
        let peg = Peg::new(Geometry::Circular, &PartsConfig::default(), &SamplingConfig::default());
        let rim = peg.sites.iter().filter(|s| **s == PegSite::Rim).count();
        let wall = peg.sites.iter().filter(|s| **s == PegSite::Wall).count();
        assert_eq!(rim, 96);
        assert_eq!(wall, 8 * 48);
        assert!(peg.points.len() > rim + wall);
        assert!((peg.area_m2 - 4.9087e-4).abs() < 1e-7);
    }

    #[test]
    fn distance_is_exact_outside_and_round_the_rim() {
        let peg = Peg::new(Geometry::Square, &PartsConfig::default(), &SamplingConfig::default());
        let (d, n) = peg.distance([0.0126, 0.0, 0.01], 1.0).unwrap();
        assert!((d - 1e-4).abs() < 1e-12 && n == [1.0, 0.0, 0.0]);
        // Below the rim edge, diagonally: distance to the edge.
        let (d, n) = peg.distance([0.0126, 0.0, -1e-4], 1.0).unwrap();
        assert!((d - 1e-4 * 2f64.sqrt()).abs() < 1e-12, "{d}");
        assert!((n[0] - n[2].abs()).abs() < 1e-12 && n[2] < 0.0);
        assert!(peg.distance([0.02, 0.0, 0.01], 1e-3).is_none());
        let (d, _) = peg.distance([0.0, 0.0, 0.01], 1.0).unwrap();
        assert!((d + 0.01).abs() < 1e-12, "inside, nearest the bottom face: {d}");
    }
}
