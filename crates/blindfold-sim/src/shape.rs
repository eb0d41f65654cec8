//! Two-dimensional cross-sections of the peg (and, offset by half the clearance, of its hole).
//!
//! A cross-section is anything that implements [`Shape2d`]: an exact signed distance with its
//! gradient. The simulator needs nothing else: the hole's 3-D signed distance is built from the
//! 2-D one (see [`crate::hole`]) and the peg's surface samples are found on the zero level set
//! ([`boundary_loop`]). Adding a cross-section is one small type; [`RoundedPolygon`] shows one.
//!
//! Every shape here is convex. Convexity is what makes the hole's distance field exact: outside a
//! convex set, the distance to its offset by `o` is the distance to the set minus `o`, so the
//! chamfer (a linear offset in depth) stays an exact distance. A non-convex shape would still run
//! but its chamfer distances would only be bounds.

use std::fmt::Debug;

/// A convex 2-D cross-section with an exact signed distance field (negative inside), in metres.
pub trait Shape2d: Debug + Send + Sync {
    /// Signed distance from `p` to the boundary (negative inside) and its unit gradient (the
    /// outward normal of the nearest boundary point). Outside the shape both must be exact;
    /// inside, the distance may be a lower bound but must be negative.
    fn distance(&self, p: [f64; 2]) -> (f64, [f64; 2]);

    /// Radius of a circle about the origin that contains the shape, m.
    fn bounding_radius(&self) -> f64;

    /// A cheap conservative test: `true` only if `p` is inside, at least `margin_m` from the
    /// boundary (`false` means "don't know"). The broad phase uses it to skip the distance for
    /// samples deep inside the hole. The default always answers "don't know".
    #[inline]
    fn surely_inside(&self, p: [f64; 2], margin_m: f64) -> bool {
        let _ = (p, margin_m);
        false
    }
}

/// A circle of radius `radius_m` centred at the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    /// Radius, m.
    pub radius_m: f64,
}

impl Shape2d for Circle {
    #[inline]
    fn distance(&self, p: [f64; 2]) -> (f64, [f64; 2]) {
        let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
        // At the exact centre any direction is a valid gradient; pick +x deterministically.
        let g = if r > 0.0 { [p[0] / r, p[1] / r] } else { [1.0, 0.0] };
        (r - self.radius_m, g)
    }

    fn bounding_radius(&self) -> f64 {
        self.radius_m
    }

    #[inline]
    fn surely_inside(&self, p: [f64; 2], margin_m: f64) -> bool {
        let r = self.radius_m - margin_m;
        r > 0.0 && p[0] * p[0] + p[1] * p[1] < r * r
    }
}

/// An axis-aligned rectangle centred at the origin with an independent corner radius per quadrant.
///
/// `corner_radii_m` is in quadrant order `[(+x,+y), (-x,+y), (-x,-y), (+x,-y)]`; each radius must be
/// at most the smaller half side. The square peg has all radii 0; the paper's radiused-square has
/// one corner (the `(+x,+y)` one here) rounded to half the side, 12.5 mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoundedRect {
    /// Half sides `[x, y]`, m.
    pub half_m: [f64; 2],
    /// Corner radii in quadrant order, m.
    pub corner_radii_m: [f64; 4],
}

impl Shape2d for RoundedRect {
    #[inline]
    fn distance(&self, p: [f64; 2]) -> (f64, [f64; 2]) {
        // Inigo Quilez's exact rounded box, with the radius picked by quadrant.
        let quadrant = match (p[0] >= 0.0, p[1] >= 0.0) {
            (true, true) => 0,
            (false, true) => 1,
            (false, false) => 2,
            (true, false) => 3,
        };
        let r = self.corner_radii_m[quadrant];
        let (sx, sy) = (if p[0] >= 0.0 { 1.0 } else { -1.0 }, if p[1] >= 0.0 { 1.0 } else { -1.0 });
        let qx = p[0].abs() - self.half_m[0] + r;
        let qy = p[1].abs() - self.half_m[1] + r;
        if qx > 0.0 && qy > 0.0 {
            // Nearest boundary point is on the corner arc (or the sharp corner when r = 0).
            let l = (qx * qx + qy * qy).sqrt();
            return (l - r, [sx * qx / l, sy * qy / l]);
        }
        if qx > qy { (qx - r, [sx, 0.0]) } else { (qy - r, [0.0, sy]) }
    }

    fn bounding_radius(&self) -> f64 {
        self.half_m[0].hypot(self.half_m[1])
    }

    #[inline]
    fn surely_inside(&self, p: [f64; 2], margin_m: f64) -> bool {
        // The exact distance of `distance`, compared without its square root.
        let quadrant = match (p[0] >= 0.0, p[1] >= 0.0) {
            (true, true) => 0,
            (false, true) => 1,
            (false, false) => 2,
            (true, false) => 3,
        };
        let r = self.corner_radii_m[quadrant];
        let qx = p[0].abs() - self.half_m[0] + r;
        let qy = p[1].abs() - self.half_m[1] + r;
        if qx > 0.0 && qy > 0.0 {
            let inner = r - margin_m;
            inner > 0.0 && qx * qx + qy * qy < inner * inner
        } else {
            qx.max(qy) - r < -margin_m
        }
    }
}

/// A convex polygon (counter-clockwise vertices) grown by a uniform radius: the Minkowski sum of
/// the polygon and a disc, so every corner is an arc of `radius_m` and the distance is exact.
#[derive(Debug, Clone, PartialEq)]
pub struct RoundedPolygon {
    vertices_m: Vec<[f64; 2]>,
    radius_m: f64,
}

impl RoundedPolygon {
    /// A rounded polygon from counter-clockwise `vertices_m` of a convex polygon that contains the
    /// origin, grown by `radius_m >= 0`. Returns `None` if there are fewer than 3 vertices, a value
    /// is not finite, the radius is negative, or the polygon is not strictly convex and
    /// counter-clockwise.
    pub fn new(vertices_m: Vec<[f64; 2]>, radius_m: f64) -> Option<Self> {
        let n = vertices_m.len();
        if n < 3 || !(radius_m.is_finite() && radius_m >= 0.0) {
            return None;
        }
        if vertices_m.iter().flatten().any(|v| !v.is_finite()) {
            return None;
        }
        for i in 0..n {
            let (a, b, c) = (vertices_m[i], vertices_m[(i + 1) % n], vertices_m[(i + 2) % n]);
            let cross = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]);
            // The origin must be strictly on the inner (left) side of every edge.
            let origin_side = (b[0] - a[0]) * (0.0 - a[1]) - (b[1] - a[1]) * (0.0 - a[0]);
            if cross <= 0.0 || origin_side <= 0.0 {
                return None;
            }
        }
        Some(RoundedPolygon { vertices_m, radius_m })
    }
}

impl Shape2d for RoundedPolygon {
    fn distance(&self, p: [f64; 2]) -> (f64, [f64; 2]) {
        // Exact distance to a convex polygon: outside, the nearest point on the nearest edge;
        // inside, the largest (least negative) edge-line distance.
        let n = self.vertices_m.len();
        let mut best_outside = f64::INFINITY;
        let mut best_outside_g = [1.0, 0.0];
        let mut max_line = f64::NEG_INFINITY;
        let mut max_line_g = [1.0, 0.0];
        let mut inside = true;
        for i in 0..n {
            let a = self.vertices_m[i];
            let b = self.vertices_m[(i + 1) % n];
            let e = [b[0] - a[0], b[1] - a[1]];
            let len = e[0].hypot(e[1]);
            let normal = [e[1] / len, -e[0] / len]; // outward for counter-clockwise vertices
            let w = [p[0] - a[0], p[1] - a[1]];
            let line = w[0] * normal[0] + w[1] * normal[1];
            if line > 0.0 {
                inside = false;
            }
            if line > max_line {
                max_line = line;
                max_line_g = normal;
            }
            let t = ((w[0] * e[0] + w[1] * e[1]) / (len * len)).clamp(0.0, 1.0);
            let d = [w[0] - t * e[0], w[1] - t * e[1]];
            let dist = (d[0] * d[0] + d[1] * d[1]).sqrt();
            if dist < best_outside {
                best_outside = dist;
                best_outside_g = if dist > 0.0 { [d[0] / dist, d[1] / dist] } else { normal };
            }
        }
        if inside { (max_line - self.radius_m, max_line_g) } else { (best_outside - self.radius_m, best_outside_g) }
    }

    fn bounding_radius(&self) -> f64 {
        self.vertices_m.iter().map(|v| v[0].hypot(v[1])).fold(0.0, f64::max) + self.radius_m
    }
}

/// The cross-sections the simulator builds, dispatched by `match` so the hot path inlines the
/// built-in distances; any other [`Shape2d`] goes in `Other`.
#[derive(Debug)]
pub enum Section {
    /// A circle.
    Circle(Circle),
    /// A rectangle with rounded corners (square, radiused-square).
    RoundedRect(RoundedRect),
    /// Any other convex shape.
    Other(Box<dyn Shape2d>),
}

impl Shape2d for Section {
    #[inline]
    fn distance(&self, p: [f64; 2]) -> (f64, [f64; 2]) {
        match self {
            Section::Circle(c) => c.distance(p),
            Section::RoundedRect(r) => r.distance(p),
            Section::Other(s) => s.distance(p),
        }
    }

    fn bounding_radius(&self) -> f64 {
        match self {
            Section::Circle(c) => c.bounding_radius(),
            Section::RoundedRect(r) => r.bounding_radius(),
            Section::Other(s) => s.bounding_radius(),
        }
    }

    #[inline]
    fn surely_inside(&self, p: [f64; 2], margin_m: f64) -> bool {
        match self {
            Section::Circle(c) => c.surely_inside(p, margin_m),
            Section::RoundedRect(r) => r.surely_inside(p, margin_m),
            Section::Other(s) => s.surely_inside(p, margin_m),
        }
    }
}

/// `n` points on the level set `distance = level_m` of a convex `shape` containing the origin,
/// equally spaced in arc length, starting on the +x axis and running counter-clockwise.
///
/// Equal arc-length spacing gives every part of the boundary the same sampling density (a flat
/// side is not starved the way equal-angle rays would starve it), and starting on the +x axis
/// keeps the samples of a shape symmetric about x or y symmetric too, so mirrored poses give
/// mirrored wrenches. Setup-time only: it bisects along dense rays, then resamples.
pub fn boundary_loop(shape: &dyn Shape2d, level_m: f64, n: usize) -> Vec<[f64; 2]> {
    const RAYS: usize = 4096;
    let r_max = 2.0 * (shape.bounding_radius() + level_m.abs()) + 1e-9;
    let dense: Vec<[f64; 2]> = (0..RAYS)
        .map(|k| {
            let theta = std::f64::consts::TAU * k as f64 / RAYS as f64;
            let (c, s) = (theta.cos(), theta.sin());
            let (mut lo, mut hi) = (0.0, r_max);
            for _ in 0..80 {
                let mid = 0.5 * (lo + hi);
                if shape.distance([mid * c, mid * s]).0 < level_m {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let r = 0.5 * (lo + hi);
            [r * c, r * s]
        })
        .collect();
    let mut cumulative = Vec::with_capacity(RAYS + 1);
    cumulative.push(0.0);
    for k in 0..RAYS {
        let (a, b) = (dense[k], dense[(k + 1) % RAYS]);
        let last = *cumulative.last().unwrap_or(&0.0);
        cumulative.push(last + (b[0] - a[0]).hypot(b[1] - a[1]));
    }
    let total = cumulative[RAYS];
    let mut out = Vec::with_capacity(n);
    let mut seg = 0;
    for i in 0..n {
        let target = total * i as f64 / n as f64;
        while seg + 1 < RAYS && cumulative[seg + 1] < target {
            seg += 1;
        }
        let (a, b) = (dense[seg], dense[(seg + 1) % RAYS]);
        let len = cumulative[seg + 1] - cumulative[seg];
        let t = if len > 0.0 { (target - cumulative[seg]) / len } else { 0.0 };
        out.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn numeric_gradient(s: &dyn Shape2d, p: [f64; 2]) -> [f64; 2] {
        let h = 1e-7;
        let dx = (s.distance([p[0] + h, p[1]]).0 - s.distance([p[0] - h, p[1]]).0) / (2.0 * h);
        let dy = (s.distance([p[0], p[1] + h]).0 - s.distance([p[0], p[1] - h]).0) / (2.0 * h);
        [dx, dy]
    }

    #[test]
    fn circle_distance_is_exact() {
        let c = Circle { radius_m: 0.0125 };
        let (d, g) = c.distance([0.02, 0.0]);
        assert!((d - 0.0075).abs() < 1e-15);
        assert_eq!(g, [1.0, 0.0]);
    }

    #[test]
    fn sharp_square_corner_distance_is_euclidean() {
        let s = RoundedRect { half_m: [0.0125; 2], corner_radii_m: [0.0; 4] };
        let (d, g) = s.distance([0.0135, 0.0135]);
        assert!((d - 0.001 * 2f64.sqrt()).abs() < 1e-12, "{d}");
        assert!((g[0] - g[1]).abs() < 1e-12);
    }

    #[test]
    fn radiused_corner_is_a_quarter_circle() {
        let s = RoundedRect { half_m: [0.0125; 2], corner_radii_m: [0.0125, 0.0, 0.0, 0.0] };
        // In the rounded quadrant the shape is the disc of radius 12.5 mm about the origin.
        let p = [0.01, 0.01];
        let (d, _) = s.distance(p);
        assert!((d - (p[0].hypot(p[1]) - 0.0125)).abs() < 1e-12);
        // The opposite corner is sharp.
        assert!((s.distance([-0.0125, -0.0125]).0).abs() < 1e-15);
    }

    #[test]
    fn gradients_match_finite_differences_outside() {
        let shapes: Vec<Box<dyn Shape2d>> = vec![
            Box::new(Circle { radius_m: 0.0125 }),
            Box::new(RoundedRect { half_m: [0.0125; 2], corner_radii_m: [0.0125, 0.0, 0.001, 0.0] }),
            Box::new(RoundedPolygon::new(vec![[0.01, 0.0], [0.0, 0.01], [-0.01, 0.0], [0.0, -0.01]], 0.002).unwrap()),
        ];
        for s in &shapes {
            for p in [[0.02, 0.003], [-0.015, 0.014], [0.001, -0.019], [0.0141, 0.0139]] {
                let (_, g) = s.distance(p);
                let n = numeric_gradient(s.as_ref(), p);
                assert!((g[0] - n[0]).abs() < 1e-6 && (g[1] - n[1]).abs() < 1e-6, "{s:?} {p:?} {g:?} {n:?}");
            }
        }
    }

    #[test]
    fn rounded_polygon_square_matches_rounded_rect() {
        let h = 0.01;
        let poly = RoundedPolygon::new(vec![[h, -h], [h, h], [-h, h], [-h, -h]], 0.002).unwrap();
        let rect = RoundedRect { half_m: [h + 0.002; 2], corner_radii_m: [0.002; 4] };
        for p in [[0.02, 0.003], [0.0131, 0.0127], [-0.003, 0.001], [0.0, -0.02]] {
            assert!((poly.distance(p).0 - rect.distance(p).0).abs() < 1e-12, "{p:?}");
        }
    }

    #[test]
    fn surely_inside_is_conservative() {
        let shapes: Vec<Box<dyn Shape2d>> = vec![
            Box::new(Circle { radius_m: 0.0125 }),
            Box::new(RoundedRect { half_m: [0.0125; 2], corner_radii_m: [0.0125, 0.0, 0.001, 0.0] }),
        ];
        for s in &shapes {
            for i in -30..=30 {
                for j in -30..=30 {
                    let p = [i as f64 * 5e-4, j as f64 * 5e-4];
                    if s.surely_inside(p, 1e-4) {
                        assert!(s.distance(p).0 < -1e-4 + 1e-15, "{s:?} {p:?}");
                    }
                }
            }
            assert!(s.surely_inside([0.0, 0.0], 1e-4));
        }
    }

    #[test]
    fn rejects_clockwise_polygon() {
        assert!(RoundedPolygon::new(vec![[0.0, 0.01], [0.01, 0.0], [0.0, -0.01], [-0.01, 0.0]], 0.0).is_none());
    }

    #[test]
    fn boundary_loop_lies_on_the_level_set() {
        let s = RoundedRect { half_m: [0.0125; 2], corner_radii_m: [0.0125, 0.0, 0.0, 0.0] };
        let pts = boundary_loop(&s, 5e-5, 64);
        assert_eq!(pts.len(), 64);
        for p in &pts {
            // Chords between 4096 rays sag by a few nanometres.
            assert!((s.distance(*p).0 - 5e-5).abs() < 1e-8, "{p:?}");
        }
        assert!(pts[0][1].abs() < 1e-12 && pts[0][0] > 0.0);
    }
}
