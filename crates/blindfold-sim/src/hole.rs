//! The female block and its chamfered hole as an exact signed distance field.
//!
//! In the hole frame (origin at the hole centre on the top face, z up) the block is the slab
//! `-T <= z <= 0` minus the hole; the hole's cross-section at height z is the 2-D shape `S` grown
//! by `o(z) = max(0, b + z tan(alpha))`: the chamfer of width `b` and angle `alpha` from the axis
//! runs from the top face down to depth `h = b / tan(alpha)`, the straight wall below it.
//!
//! Write `s` for the exact 2-D distance of a point's (x, y) to `S` (exact outside a convex `S`).
//! In the (s, z) half-plane the material is the intersection of four half-planes: `z <= 0` (top
//! face), `s >= 0` (wall), `s >= b + z tan(alpha)` (chamfer), `z >= -T` (bottom face). It is
//! convex, so the penetration depth of a point inside it is the smallest of the four half-plane
//! distances, exactly; the contact normal is that half-plane's, mapped back to 3-D along the 2-D
//! gradient of `s`. This is exact at micrometres and costs one 2-D distance per point.

use crate::shape::{Section, Shape2d};

/// Which face of the block a penetrating point is nearest to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Feature {
    /// The flat top face around the chamfer.
    TopFace,
    /// The conical/chamfered face.
    Chamfer,
    /// The straight hole wall below the chamfer.
    Wall,
    /// The block's bottom face (only reached by a peg pushed through the block).
    Bottom,
}

/// A point's penetration into the block.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Penetration {
    /// Depth, m (> 0).
    pub depth_m: f64,
    /// Unit normal pointing out of the material: the direction the block pushes the point.
    pub normal: [f64; 3],
    /// The nearest face.
    pub feature: Feature,
}

/// The block with its chamfered hole (see the [module docs](self)).
#[derive(Debug)]
pub struct Hole {
    /// Hole cross-section (the peg's grown by half the clearance).
    shape: Section,
    chamfer_width_m: f64,
    tan_alpha: f64,
    cos_alpha: f64,
    sin_alpha: f64,
    thickness_m: f64,
    edge_radius_m: f64,
    /// Vertices of the material eroded by the edge radius, (s, z): top face/chamfer, chamfer/wall.
    a: [f64; 2],
    b: [f64; 2],
}

/// Nearest point to `p` on the segment `a`-`b` (2-D).
#[inline]
fn nearest_on_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    let e = [b[0] - a[0], b[1] - a[1]];
    let len2 = e[0] * e[0] + e[1] * e[1];
    if len2 <= 0.0 {
        return a;
    }
    let t = (((p[0] - a[0]) * e[0] + (p[1] - a[1]) * e[1]) / len2).clamp(0.0, 1.0);
    [a[0] + t * e[0], a[1] + t * e[1]]
}

impl Hole {
    /// A block of thickness `thickness_m` with a hole of cross-section `shape`, chamfered by
    /// `chamfer_width_m` at `chamfer_angle_rad` from the axis, its two convex edges rounded to
    /// `edge_radius_m` (> 0, at most the chamfer width when there is a chamfer).
    pub fn new(
        shape: Section,
        chamfer_width_m: f64,
        chamfer_angle_rad: f64,
        thickness_m: f64,
        edge_radius_m: f64,
    ) -> Self {
        let (tan_alpha, cos_alpha, sin_alpha) =
            (chamfer_angle_rad.tan(), chamfer_angle_rad.cos(), chamfer_angle_rad.sin());
        let r = edge_radius_m;
        let (a, b) = if chamfer_width_m > 0.0 {
            // Eroded top face z = -r meets the eroded chamfer s = b + z tan(alpha) + r / cos(alpha);
            // the eroded chamfer meets the eroded wall s = r.
            let a = [chamfer_width_m - r * tan_alpha + r / cos_alpha, -r];
            let b = [r, (r - chamfer_width_m - r / cos_alpha) / tan_alpha];
            (a, b)
        } else {
            ([r, -r], [r, -r])
        };
        Hole { shape, chamfer_width_m, tan_alpha, cos_alpha, sin_alpha, thickness_m, edge_radius_m: r, a, b }
    }

    /// Depth of the chamfer below the top face, m.
    pub fn chamfer_depth_m(&self) -> f64 {
        if self.chamfer_width_m > 0.0 { self.chamfer_width_m / self.tan_alpha } else { 0.0 }
    }

    /// Chamfer width across the top face, m.
    pub fn chamfer_width_m(&self) -> f64 {
        self.chamfer_width_m
    }

    /// Radius of the rounded convex edges, m.
    pub fn edge_radius_m(&self) -> f64 {
        self.edge_radius_m
    }

    /// The centre line of the rounded edge between chamfer and wall, as `(s, z)`: the level of the
    /// 2-D distance and the height.
    pub fn wall_edge_centre(&self) -> [f64; 2] {
        self.b
    }

    /// The hole's cross-section.
    pub fn shape(&self) -> &dyn Shape2d {
        &self.shape
    }

    /// Whether a point at `(x, y)` (hole frame, m) is surely inside the hole's cross-section, so
    /// at any height in free space: the first test of [`Hole::penetration`], which the contact
    /// loop makes inline for the many samples deep in the hole before paying for the call.
    #[inline(always)]
    pub fn surely_clear(&self, x: f64, y: f64) -> bool {
        self.shape.surely_inside([x, y], 0.0)
    }

    /// Whether a point at `(x, y, z)` (hole frame, m, `z < 0`) is surely in the hole's free space
    /// at its height, so [`Hole::penetration`] would return `None`: inside the cross-section
    /// widened by the chamfer there (by more than a picometre, so rounding cannot make it
    /// optimistic), or, below the chamfer, inside the cross-section itself (the test of
    /// [`Hole::surely_clear`]). The contact loop makes it inline before paying for the call:
    /// it rejects the samples deep in the hole and those in the chamfer's mouth.
    #[inline(always)]
    pub fn surely_clear_at(&self, x: f64, y: f64, z: f64) -> bool {
        let widening = self.chamfer_width_m + z * self.tan_alpha;
        let margin = if self.chamfer_width_m > 0.0 && widening > 0.0 { 1e-12 - widening } else { 0.0 };
        self.shape.surely_inside([x, y], margin)
    }

    /// Whether `(x, y)` is surely inside the hole's cross-section at least `margin_m` from its
    /// wall (the broad phase's set-up).
    pub fn surely_clear_by(&self, p: [f64; 2], margin_m: f64) -> bool {
        self.shape.surely_inside(p, margin_m)
    }

    /// The penetration of point `p` (hole frame, m) into the block, or `None` in free space.
    ///
    /// The block's two convex edges (top face/chamfer, chamfer/wall) are rounded to the edge
    /// radius `r`, as on a deburred part: the material is the convex (s, z) region eroded by `r`
    /// and dilated by `r` again. Inside the eroded region the depth is `r` plus the smallest
    /// half-plane margin; outside it, `r` minus the distance to it. So the depth and the normal
    /// change continuously as a point slides over an edge, which the Newton solver needs.
    #[inline]
    pub fn penetration(&self, p: [f64; 3]) -> Option<Penetration> {
        let z = p[2];
        if z >= 0.0 || z <= -self.thickness_m {
            return None;
        }
        if self.shape.surely_inside([p[0], p[1]], 0.0) {
            return None;
        }
        let (s, g) = self.shape.distance([p[0], p[1]]);
        if s <= 0.0 {
            return None;
        }
        let d_chamfer = if self.chamfer_width_m > 0.0 {
            (s - self.chamfer_width_m - z * self.tan_alpha) * self.cos_alpha
        } else {
            f64::INFINITY
        };
        if d_chamfer <= 0.0 {
            return None;
        }
        let r = self.edge_radius_m;
        let margins = [-z - r, s - r, d_chamfer - r, z + self.thickness_m - r];
        let (depth, ns, nz, feature) = if margins.iter().all(|m| *m >= 0.0) {
            // Deeper than the edge radius: the nearest half-plane.
            let mut k = 0;
            for i in 1..4 {
                if margins[i] < margins[k] {
                    k = i;
                }
            }
            let (ns, nz, f) = match k {
                0 => (0.0, 1.0, Feature::TopFace),
                1 => (-1.0, 0.0, Feature::Wall),
                2 => (-self.cos_alpha, self.sin_alpha, Feature::Chamfer),
                _ => (0.0, -1.0, Feature::Bottom),
            };
            (r + margins[k], ns, nz, f)
        } else {
            // Within the edge radius of the boundary: distance to the eroded region's boundary
            // (top ray, chamfer segment, wall segment, bottom ray).
            let q = [s, z];
            let bottom = -self.thickness_m + r;
            let far = s.max(self.a[0]) + 1.0;
            let mut best = (f64::INFINITY, [0.0, 0.0], Feature::TopFace);
            let consider = |best: &mut (f64, [f64; 2], Feature), c: [f64; 2], f: Feature| {
                let d = [q[0] - c[0], q[1] - c[1]];
                let dist = (d[0] * d[0] + d[1] * d[1]).sqrt();
                if dist < best.0 {
                    *best = (dist, d, f);
                }
            };
            consider(&mut best, nearest_on_segment(q, self.a, [far, -r]), Feature::TopFace);
            consider(&mut best, nearest_on_segment(q, self.a, self.b), Feature::Chamfer);
            // The wall segment lies at s = r and the bottom ray at z = bottom, exactly, so their
            // distances are at least |s - r| and |z - bottom|: skipped when that cannot beat the
            // nearest so far (a hair of slack for the rounding of the square root), as a
            // comparison they would lose.
            if (s - r).abs() * (1.0 - 1e-12) < best.0 {
                consider(&mut best, nearest_on_segment(q, self.b, [r, bottom]), Feature::Wall);
            }
            if (z - bottom).abs() * (1.0 - 1e-12) < best.0 {
                consider(&mut best, nearest_on_segment(q, [r, bottom], [far, bottom]), Feature::Bottom);
            }
            let (dist, d, f) = best;
            if dist >= r {
                return None;
            }
            if dist > 1e-15 {
                (r - dist, d[0] / dist, d[1] / dist, f)
            } else {
                // On the eroded boundary itself: that face's normal.
                let (ns, nz) = match f {
                    Feature::TopFace => (0.0, 1.0),
                    Feature::Wall => (-1.0, 0.0),
                    Feature::Chamfer => (-self.cos_alpha, self.sin_alpha),
                    Feature::Bottom => (0.0, -1.0),
                };
                (r, ns, nz, f)
            }
        };
        Some(Penetration { depth_m: depth, normal: [ns * g[0], ns * g[1], nz], feature })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::Circle;

    fn hole() -> Hole {
        Hole::new(Section::Circle(Circle { radius_m: 0.01255 }), 0.004, 45f64.to_radians(), 0.05, 1e-4)
    }

    #[test]
    fn free_space_above_and_inside() {
        let h = hole();
        assert!(h.penetration([0.0, 0.0, 0.001]).is_none());
        assert!(h.penetration([0.0, 0.0, -0.01]).is_none());
        assert!(h.penetration([0.0125, 0.0, -0.01]).is_none(), "inside the 0.05 mm gap");
        assert!(h.penetration([0.015, 0.0, -0.001]).is_none(), "in the chamfer's mouth");
    }

    #[test]
    fn wall_penetration_is_radial() {
        let p = hole().penetration([0.0126, 0.0, -0.01]).unwrap();
        assert_eq!(p.feature, Feature::Wall);
        assert!((p.depth_m - 5e-5).abs() < 1e-12);
        assert!((p.normal[0] + 1.0).abs() < 1e-12);
    }

    #[test]
    fn chamfer_penetration_is_distance_to_the_cone() {
        // On the 45-degree chamfer at mid-depth, 0.1 mm into the material along its normal.
        let h = hole();
        let (r0, z0) = (0.01255 + 0.002, -0.002);
        let n = [-(0.5f64).sqrt(), (0.5f64).sqrt()];
        let p = h.penetration([r0 - 1e-4 * n[0], 0.0, z0 - 1e-4 * n[1]]).unwrap();
        assert_eq!(p.feature, Feature::Chamfer);
        assert!((p.depth_m - 1e-4).abs() < 1e-12, "{p:?}");
        assert!((p.normal[0] - n[0]).abs() < 1e-12 && (p.normal[2] - n[1]).abs() < 1e-12);
    }

    #[test]
    fn depth_is_continuous_over_the_rounded_edge() {
        // Slide a point 5 micrometres deep over the chamfer/wall edge: depth and normal vary
        // smoothly (no jump larger than the step allows).
        let h = hole();
        let mut last: Option<Penetration> = None;
        for i in 0..=400 {
            let z = -0.0035 - 1e-6 * i as f64;
            // Follow the surface loosely: inside the material near the edge.
            let s = if z > -0.004 { 0.01255 + 0.004 + z + 5e-6 * 2f64.sqrt() } else { 0.01255 + 5e-6 };
            let p = h.penetration([s, 0.0, z]).unwrap();
            if let Some(l) = last {
                let dn = (0..3).map(|k| (p.normal[k] - l.normal[k]).abs()).fold(0.0, f64::max);
                assert!(dn < 0.05, "normal jumps by {dn} at z = {z}");
            }
            last = Some(p);
        }
    }

    #[test]
    fn surely_clear_at_never_hides_a_penetration() {
        let round = hole();
        let square = Hole::new(
            Section::RoundedRect(crate::shape::RoundedRect {
                half_m: [0.01255; 2],
                corner_radii_m: [0.01255, 5e-5, 5e-5, 5e-5],
            }),
            0.004,
            45f64.to_radians(),
            0.05,
            1e-4,
        );
        let mut clear = 0;
        for h in [&round, &square] {
            for i in -60..=60 {
                for k in 1..=60 {
                    let (x, y, z) = (i as f64 * 2.9e-4, i as f64 * 1.3e-4, -(k as f64) * 1.1e-4);
                    if h.surely_clear_at(x, y, z) {
                        clear += 1;
                        assert!(h.penetration([x, y, z]).is_none(), "{x} {y} {z}");
                    }
                }
            }
        }
        assert!(clear > 1000, "{clear}");
    }

    #[test]
    fn top_face_far_from_the_hole() {
        let p = hole().penetration([0.03, 0.0, -1e-5]).unwrap();
        assert_eq!(p.feature, Feature::TopFace);
        assert!((p.depth_m - 1e-5).abs() < 1e-15);
    }
}
