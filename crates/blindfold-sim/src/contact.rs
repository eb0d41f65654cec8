//! Penalty contact with Coulomb friction and stick/slip memory.
//!
//! Two kinds of sample find the contacts:
//! - points on the peg's surface (rim, bottom face, side wall) tested against the block's exact
//!   distance field ([`crate::hole`]): the peg's rim on the chamfer or wall, its face on the top;
//! - points on the centre line of the hole's rounded chamfer/wall edge, a tube of the edge radius,
//!   tested against the peg's exact distance field: the edge pressing on the peg's side, the
//!   second point of Whitney's two-point contact, is found exactly instead of falling between two
//!   rings of peg samples. (Near the peg's rim both kinds of sample see the same edge-on-rim
//!   contact, which then is about twice as stiff; forces stay continuous.)
//!
//! A penetrating sample pushes with `k * depth` along the outward normal. Friction is an elastic
//! spring to an anchor (the material point the sample stuck to), capped at `mu * N` by a return
//! mapping: inside the cone the sample sticks, on the cone it slides and the anchor is dragged
//! along. Anchors persist from one converged sub-step to the next; that memory is what makes
//! friction path-dependent, as it is for real parts. A new contact anchors where the sample was at
//! the previous converged pose, so friction resists the motion made since then, and only that.
//!
//! The cap is `mu` times the sample's normal force at the current pose (the exact law). For the
//! solver's fallback it can instead be held at the previous sub-step's value: then every force
//! here is the gradient of an energy (`k d^2 / 2` for the normal spring, a Huber function of the
//! tangential stretch for friction), and each equilibrium an energy minimum that a line search
//! reaches robustly (see [`crate::equilibrium`]).

use crate::hole::{Feature, Hole};
use crate::peg::Peg;
use crate::shape::boundary_loop;
use nalgebra::{Matrix3, Matrix6, UnitQuaternion, Vector3};

/// Pose of the peg (tip position, orientation) in the hole frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BodyPose {
    pub t: Vector3<f64>,
    pub q: UnitQuaternion<f64>,
}

impl BodyPose {
    pub fn rotation(&self) -> Matrix3<f64> {
        *self.q.to_rotation_matrix().matrix()
    }
}

/// Which part of the block a contact touches (an edge counts as the face it bounds).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Class {
    TopFace,
    Chamfer,
    Wall,
    Bottom,
}

impl From<Feature> for Class {
    fn from(f: Feature) -> Self {
        match f {
            Feature::TopFace => Class::TopFace,
            Feature::Chamfer => Class::Chamfer,
            Feature::Wall => Class::Wall,
            Feature::Bottom => Class::Bottom,
        }
    }
}

/// One active contact at a pose.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sample {
    /// Application point, hole frame.
    pub point: Vector3<f64>,
    /// Unit normal of the load on the peg.
    pub normal: Vector3<f64>,
    /// Normal force, N.
    pub f_n: f64,
    /// Tangential (friction) force on the peg, N.
    pub f_t: Vector3<f64>,
    /// Inside the friction cone.
    pub stick: bool,
    /// Magnitude of the elastic trial friction force, N (above the cap when sliding).
    pub trial_n: f64,
    /// Friction cap used, N.
    pub cap_n: f64,
    /// Energy stored in the sample (normal spring plus friction), J.
    pub energy_j: f64,
    pub class: Class,
    /// Edge sample (true) or peg sample (false), and its index.
    pub edge: bool,
    pub index: usize,
}

impl Sample {
    pub fn force(&self) -> Vector3<f64> {
        self.normal * self.f_n + self.f_t
    }
}

/// Friction anchors, one per sample: peg samples anchor to a point fixed in the hole frame, edge
/// samples to a point fixed in the peg frame.
#[derive(Debug, Clone)]
pub(crate) struct Memory {
    pub peg: Vec<Option<Vector3<f64>>>,
    pub edge: Vec<Option<Vector3<f64>>>,
    /// Friction cap per sample, N.
    pub peg_cap: Vec<f64>,
    pub edge_cap: Vec<f64>,
}

impl Memory {
    pub fn clear(&mut self) {
        self.peg.iter_mut().for_each(|a| *a = None);
        self.edge.iter_mut().for_each(|a| *a = None);
        self.peg_cap.iter_mut().for_each(|c| *c = 0.0);
        self.edge_cap.iter_mut().for_each(|c| *c = 0.0);
    }
}

/// Contact wrench about the peg tip (its tangent stiffness is [`ContactModel::stiffness`] of the
/// contacts the evaluation found).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Evaluation {
    pub force: Vector3<f64>,
    pub moment: Vector3<f64>,
    pub energy_j: f64,
}

/// What the tangent stiffness needs of one active contact, kept by [`ContactModel::evaluate`] so
/// the stiffness is assembled only for the evaluations that need it (an accepted line-search
/// trial, a rejected full step's lookahead), without evaluating the contacts again.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Active {
    lever: Vector3<f64>,
    normal: Vector3<f64>,
    f_t: Vector3<f64>,
    trial_n: f64,
    cap_n: f64,
    stick: bool,
}

/// Samples per chunk of the broad phase: a chunk test costs about as much as one sample's.
const CHUNK: usize = 8;
/// Inward shifts (multiples of the half clearance) of the offset discs tried per chunk.
const SHIFTS: [f64; 4] = [0.0, 1.0, 4.0, 16.0];

/// A run of consecutive peg samples of one level, with offsets that keep all of them clear.
///
/// Every sample `q` of a level at height `h` sits at `p_xy = q_xy + d0 + e` with `d0` the level
/// centre's offset from the hole axis and `|e| <= |R - I| |q|`. For each disc `(o, rho)` here,
/// every `q_xy + o + B(rho)` is surely inside the hole's cross-section (so in free space at any
/// height: the chamfer only widens it), hence if `|d0 - o| + |R - I| reach < rho` no sample of
/// the chunk can touch and the chunk is skipped without looking at its samples. In one-point
/// contact that is every chunk but those facing the wall that is touched.
#[derive(Debug, Clone)]
struct Chunk {
    first: usize,
    end: usize,
    /// Largest `|q_xy|` of its samples, m.
    reach_m: f64,
    /// Offset discs `(centre x, centre y, radius)` that keep every sample clear, m; radius
    /// already less a 1 nm margin so the per-sample test would surely agree.
    safe: Vec<[f64; 3]>,
}

/// The chunks of `peg`'s levels (see [`Chunk`]); per level the range of its chunks.
fn chunks(peg: &Peg, hole: &Hole, grow_m: f64) -> (Vec<Chunk>, Vec<(usize, usize)>) {
    let mut out = Vec::new();
    let mut ranges = Vec::new();
    for &(first, end, _) in &peg.levels {
        let start = out.len();
        let mut a = first;
        while a < end {
            let b = (a + CHUNK).min(end);
            let pts: Vec<[f64; 2]> = peg.points[a..b].iter().map(|q| [q[0], q[1]]).collect();
            let reach_m = pts.iter().map(|q| (q[0] * q[0] + q[1] * q[1]).sqrt()).fold(0.0, f64::max);
            // The chunk's outward direction: the mean of the cross-section's normals at its samples.
            let mut n = [0.0, 0.0];
            for q in &pts {
                let (_, g) = peg.shape().distance(*q);
                n = [n[0] + g[0], n[1] + g[1]];
            }
            let len = (n[0] * n[0] + n[1] * n[1]).sqrt();
            let n = if len > 0.0 { [n[0] / len, n[1] / len] } else { [1.0, 0.0] };
            let mut safe = Vec::new();
            for shift in SHIFTS {
                let o = [-shift * grow_m * n[0], -shift * grow_m * n[1]];
                let clear = |rho: f64| pts.iter().all(|q| hole.surely_clear_by([q[0] + o[0], q[1] + o[1]], rho));
                if !clear(0.0) {
                    continue;
                }
                // The largest radius that keeps every sample clear, by bisection (set-up only).
                let (mut lo, mut hi) = (0.0, 2.0 * peg.bounding_radius());
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if clear(mid) { lo = mid } else { hi = mid }
                }
                let rho = lo - 1e-9;
                if rho > 0.0 {
                    safe.push([o[0], o[1], rho]);
                }
            }
            out.push(Chunk { first: a, end: b, reach_m, safe });
            a = b;
        }
        ranges.push((start, out.len()));
    }
    (out, ranges)
}

/// A run of consecutive hole-edge samples, with tip offsets that keep all of them clear of the
/// peg: the edges' counterpart of [`Chunk`].
///
/// An edge point `e` is at `q = R^T (e - t)` in the peg frame, so `q_xy = e_xy - t_xy + err` with
/// `|err| <= |R - I| |e - t|`. The peg's 2-D distance is exact outside and 1-Lipschitz, and the
/// prism is at least as far as its cross-section, so for a disc `(o, rho)` with
/// `s_peg(e_xy - o) >= tube + rho` for every edge of the chunk, `|t_xy - o| + |err| < rho` means no
/// edge of the chunk reaches the peg.
#[derive(Debug, Clone)]
struct EdgeChunk {
    first: usize,
    end: usize,
    /// Centre and radius of a sphere holding the chunk's edge points, hole frame, m.
    centre: Vector3<f64>,
    radius_m: f64,
    /// Tip offset discs `(centre x, centre y, radius)`, m, radius less a 1 nm margin.
    safe: Vec<[f64; 3]>,
}

fn edge_chunks(edges: &[Vector3<f64>], peg: &Peg, tube_m: f64, grow_m: f64) -> Vec<EdgeChunk> {
    let mut out = Vec::new();
    let mut a = 0;
    while a < edges.len() {
        let b = (a + CHUNK).min(edges.len());
        let pts = &edges[a..b];
        let centre = pts.iter().fold(Vector3::zeros(), |acc, e| acc + e) / pts.len() as f64;
        let radius_m = pts.iter().map(|e| (e - centre).norm()).fold(0.0, f64::max) + 1e-9;
        let len = (centre.x * centre.x + centre.y * centre.y).sqrt();
        let n = if len > 0.0 { [centre.x / len, centre.y / len] } else { [1.0, 0.0] };
        let mut safe = Vec::new();
        for shift in SHIFTS {
            let o = [-shift * grow_m * n[0], -shift * grow_m * n[1]];
            let clearance =
                pts.iter().map(|e| peg.shape().distance([e.x - o[0], e.y - o[1]]).0).fold(f64::INFINITY, f64::min);
            let rho = clearance - tube_m - 1e-9;
            if rho > 0.0 {
                safe.push([o[0], o[1], rho]);
            }
        }
        out.push(EdgeChunk { first: a, end: b, centre, radius_m, safe });
        a = b;
    }
    out
}

/// An upper bound of the spectral norm of `M`, the horizontal (x, y) block of `R - I`: how far
/// `R` can move a horizontal vector within the horizontal plane, per unit length. It is second
/// order in a tilt (1 - cos) and first order only in a turn about the vertical, so the broad
/// phases stay tight on a tilted peg, where `|R - I|` (first order in the tilt) would open every
/// chunk near the wall. A hair above the exact value so rounding cannot make it optimistic.
#[inline]
fn horizontal_turn(r: &Matrix3<f64>) -> f64 {
    let (a, b, c, d) = (r[(0, 0)] - 1.0, r[(0, 1)], r[(1, 0)], r[(1, 1)] - 1.0);
    let f2 = a * a + b * b + c * c + d * d;
    let det = a * d - b * c;
    let s2 = 0.5 * (f2 + (f2 * f2 - 4.0 * det * det).max(0.0).sqrt());
    s2.sqrt() * (1.0 + 1e-9) + 1e-15
}

/// The geometry and contact law of one peg/hole pair.
#[derive(Debug)]
pub(crate) struct ContactModel {
    pub hole: Hole,
    pub peg: Peg,
    /// The broad phase's chunks of peg samples, and per level of `peg.levels` its chunk range.
    chunks: Vec<Chunk>,
    level_chunks: Vec<(usize, usize)>,
    edge_chunks: Vec<EdgeChunk>,
    edges: Vec<Vector3<f64>>,
    edge_class: Vec<Class>,
    k: f64,
    kt: f64,
    mu: f64,
    bound_r: f64,
    /// How much the hole's cross-section is grown from the peg's: half the clearance, m.
    grow_m: f64,
}

#[inline]
pub(crate) fn skew(r: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -r.z, r.y, r.z, 0.0, -r.x, -r.y, r.x, 0.0)
}

/// Adds `G^T K G` for a point stiffness `kp` at lever `r`, `G = [I, -[r]x]`.
#[inline]
pub(crate) fn add_point_stiffness(out: &mut Matrix6<f64>, kp: &Matrix3<f64>, r: &Vector3<f64>) {
    let s = skew(r);
    let ks = kp * s;
    let top_right = -ks;
    let bottom_left = s * kp;
    let bottom_right = -(s * ks);
    for i in 0..3 {
        for j in 0..3 {
            out[(i, j)] += kp[(i, j)];
            out[(i, j + 3)] += top_right[(i, j)];
            out[(i + 3, j)] += bottom_left[(i, j)];
            out[(i + 3, j + 3)] += bottom_right[(i, j)];
        }
    }
}

impl ContactModel {
    pub fn new(hole: Hole, peg: Peg, grow_m: f64, edge_points: usize, k: f64, tangential_ratio: f64, mu: f64) -> Self {
        let [level, z] = hole.wall_edge_centre();
        let edges: Vec<Vector3<f64>> =
            boundary_loop(hole.shape(), level, edge_points).into_iter().map(|p| Vector3::new(p[0], p[1], z)).collect();
        let edge_class = vec![if hole.chamfer_width_m() > 0.0 { Class::Wall } else { Class::TopFace }; edges.len()];
        let bound_r = peg.bounding_radius();
        let (chunks, level_chunks) = chunks(&peg, &hole, grow_m);
        let edge_chunks = edge_chunks(&edges, &peg, hole.edge_radius_m(), grow_m);
        ContactModel {
            hole,
            peg,
            chunks,
            level_chunks,
            edge_chunks,
            edges,
            edge_class,
            k,
            kt: k * tangential_ratio,
            mu,
            bound_r,
            grow_m,
        }
    }

    pub fn memory(&self) -> Memory {
        let (np, ne) = (self.peg.points.len(), self.edges.len());
        Memory { peg: vec![None; np], edge: vec![None; ne], peg_cap: vec![0.0; np], edge_cap: vec![0.0; ne] }
    }

    /// Friction law: the tangential force for a tangential spring stretch `u_t`, capped at
    /// `mu * f_n`; returns the force and whether the sample sticks.
    #[inline]
    fn friction(&self, u_t: Vector3<f64>, cap: f64) -> (Vector3<f64>, bool, f64, f64) {
        let trial = u_t * -self.kt;
        let norm = trial.norm();
        if norm <= cap {
            (trial, true, norm, 0.5 * norm * norm / self.kt)
        } else {
            // Huber energy: quadratic inside the cone, linear on it (C1 at the cone).
            let f = if norm > 0.0 { trial * (cap / norm) } else { trial };
            (f, false, norm, cap * norm / self.kt - 0.5 * cap * cap / self.kt)
        }
    }

    /// Calls `visit` for every active contact at `pose`; `prev` is the last converged pose (where
    /// new contacts anchor).
    #[inline]
    /// With `implicit`, each sample's friction cap is `mu` times its normal force at this pose
    /// (the exact Coulomb law); without, the caps stored in `memory` (the previous sub-step's).
    pub fn for_each(
        &self,
        pose: &BodyPose,
        prev: &BodyPose,
        memory: &Memory,
        implicit: bool,
        mut visit: impl FnMut(&Sample),
    ) {
        let r = pose.rotation();
        let t = pose.t;
        // Broad phase: every peg point is at least this high (tilts below 90 degrees).
        let lowest = t.z - self.bound_r * (r[(2, 0)] * r[(2, 0)] + r[(2, 1)] * r[(2, 1)]).sqrt();
        if lowest >= 0.0 {
            return;
        }
        let r_prev = prev.rotation();
        // Per level (rim, ring, face): skip it whole if it is above the block, or if it lies
        // inside the hole clear of the wall: every sample q of a level at height h sits at
        // p_xy = c_xy + q_xy + M q_xy with c the level's centre and M the horizontal block of
        // R - I (q_xy is horizontal: the height is in c), and the peg's 2-D distance is
        // 1-Lipschitz, so s_peg(p) <= |c_xy| + |M| r_bound; the hole is the peg grown by the
        // half clearance, so below that no sample can touch.
        let tilt = (r[(2, 0)] * r[(2, 0)] + r[(2, 1)] * r[(2, 1)]).sqrt();
        let turn = horizontal_turn(&r);
        for (&(_, _, h), &(c0, c1)) in self.peg.levels.iter().zip(&self.level_chunks) {
            let centre = t + r.column(2) * h;
            if centre.z - self.bound_r * tilt >= 0.0 {
                continue;
            }
            if (centre.x * centre.x + centre.y * centre.y).sqrt() + turn * self.bound_r < self.grow_m {
                continue;
            }
            for chunk in &self.chunks[c0..c1] {
                let e = turn * chunk.reach_m;
                let clear = chunk.safe.iter().any(|&[ox, oy, rho]| {
                    let (dx, dy, m) = (centre.x - ox, centre.y - oy, rho - e);
                    m > 0.0 && dx * dx + dy * dy < m * m
                });
                if clear {
                    continue;
                }
                for i in chunk.first..chunk.end {
                    let q = &self.peg.points[i];
                    let qv = Vector3::new(q[0], q[1], q[2]);
                    let z = t.z + r[(2, 0)] * q[0] + r[(2, 1)] * q[1] + r[(2, 2)] * q[2];
                    if z >= 0.0 {
                        continue;
                    }
                    let p = t + r * qv;
                    // Nine samples in ten are here, inside the hole clear of the wall or, in the
                    // chamfer's mouth, clear of the chamfer.
                    if self.hole.surely_clear_at(p.x, p.y, p.z) {
                        continue;
                    }
                    let Some(pen) = self.hole.penetration([p.x, p.y, p.z]) else { continue };
                    let n = Vector3::new(pen.normal[0], pen.normal[1], pen.normal[2]);
                    let f_n = self.k * pen.depth_m;
                    let anchor = memory.peg[i].unwrap_or_else(|| prev.t + r_prev * qv);
                    let u = p - anchor;
                    let u_t = u - n * n.dot(&u);
                    let cap_n = if implicit { self.mu * f_n } else { memory.peg_cap[i] };
                    let (f_t, stick, trial_n, e_t) = self.friction(u_t, cap_n);
                    let energy_j = 0.5 * f_n * pen.depth_m + e_t;
                    let class = pen.feature.into();
                    visit(&Sample {
                        point: p,
                        normal: n,
                        f_n,
                        f_t,
                        stick,
                        trial_n,
                        cap_n,
                        energy_j,
                        class,
                        edge: false,
                        index: i,
                    });
                }
            }
        }
        let rt = r.transpose();
        let radius = self.hole.edge_radius_m();
        // The edge ring lies at one height: nothing to do while the whole peg is above its tube.
        if lowest > self.hole.wall_edge_centre()[1] + radius {
            return;
        }
        // An edge point e sits in the peg frame at q_xy = (e - t)_xy + M^T (e - t)_xy + a dz, with
        // a = (r20, r21) and dz = e_z - t_z the same for the whole ring: the peg's axis at the
        // ring's height is at t_xy - a dz, exactly; only M^T (e - t)_xy is bounded.
        let dz = self.hole.wall_edge_centre()[1] - t.z;
        let (ax, ay) = (t.x - r[(2, 0)] * dz, t.y - r[(2, 1)] * dz);
        for chunk in &self.edge_chunks {
            let (cx, cy) = (chunk.centre.x - t.x, chunk.centre.y - t.y);
            let err = turn * ((cx * cx + cy * cy).sqrt() + chunk.radius_m);
            let clear = chunk.safe.iter().any(|&[ox, oy, rho]| {
                let (dx, dy, m) = (ax - ox, ay - oy, rho - err);
                m > 0.0 && dx * dx + dy * dy < m * m
            });
            if clear {
                continue;
            }
            for j in chunk.first..chunk.end {
                let e = &self.edges[j];
                let qv = rt * (e - t);
                let Some((dist, n_peg)) = self.peg.distance([qv.x, qv.y, qv.z], radius) else { continue };
                // The edge's tube pushes the peg away from its centre line, against the peg's
                // outward normal.
                let n = -(r * Vector3::new(n_peg[0], n_peg[1], n_peg[2]));
                let f_n = self.k * (radius - dist);
                let anchor_q = memory.edge[j].unwrap_or_else(|| r_prev.transpose() * (e - prev.t));
                let u = (t + r * anchor_q) - e;
                let u_t = u - n * n.dot(&u);
                let cap_n = if implicit { self.mu * f_n } else { memory.edge_cap[j] };
                let (f_t, stick, trial_n, e_t) = self.friction(u_t, cap_n);
                let energy_j = 0.5 * f_n * (radius - dist) + e_t;
                let class = self.edge_class[j];
                visit(&Sample {
                    // The tube's centre line: the lever the energy's derivative uses (the surface point
                    // lies along n from it, so the normal force's moment is the same).
                    point: *e,
                    normal: n,
                    f_n,
                    f_t,
                    stick,
                    trial_n,
                    cap_n,
                    energy_j,
                    class,
                    edge: true,
                    index: j,
                });
            }
        }
    }

    /// Contact wrench about the tip and energy at `pose` (see [`ContactModel::for_each`] for
    /// `implicit`; the energy is only meaningful without it); the active contacts go to `actives`
    /// (cleared first; a buffer the caller reuses, so the hot path does not allocate), for
    /// [`ContactModel::stiffness`].
    pub fn evaluate(
        &self,
        pose: &BodyPose,
        prev: &BodyPose,
        memory: &Memory,
        implicit: bool,
        actives: &mut Vec<Active>,
    ) -> Evaluation {
        let mut ev = Evaluation { force: Vector3::zeros(), moment: Vector3::zeros(), energy_j: 0.0 };
        actives.clear();
        self.for_each(pose, prev, memory, implicit, |s| {
            let f = s.force();
            let lever = s.point - pose.t;
            ev.force += f;
            ev.moment += lever.cross(&f);
            ev.energy_j += s.energy_j;
            actives.push(Active {
                lever,
                normal: s.normal,
                f_t: s.f_t,
                trial_n: s.trial_n,
                cap_n: s.cap_n,
                stick: s.stick,
            });
        });
        ev
    }

    /// The contacts' tangent stiffness, d(-wrench)/d(twist) with twist = (dt, dphi) about the
    /// tip, from the `actives` of an evaluation with the same `implicit`.
    pub fn stiffness(&self, actives: &[Active], implicit: bool) -> Matrix6<f64> {
        let kt = self.kt;
        let k = self.k;
        let mu_k = self.mu * k;
        let mut out = Matrix6::zeros();
        for s in actives {
            let n = s.normal;
            let nn = n * n.transpose();
            // Tangent K_p = -df/dp (the depth falls as the point moves along n): the normal
            // spring, plus the tangential spring when sticking, or, when sliding at the cap, the
            // turning of the slip direction, (cap / |u_t|) (P - w w^T) with P = I - n n^T; with an
            // implicit cap also its growth with the normal force, mu k w n^T (not symmetric).
            let kp = if s.stick {
                nn * (k - kt) + Matrix3::identity() * kt
            } else if s.trial_n > 0.0 && s.cap_n > 0.0 {
                let w = s.f_t / s.cap_n;
                let p = Matrix3::identity() - nn;
                let turning = (p - w * w.transpose()) * (s.cap_n * kt / s.trial_n);
                if implicit { nn * k + turning + w * n.transpose() * mu_k } else { nn * k + turning }
            } else {
                nn * k
            };
            add_point_stiffness(&mut out, &kp, &s.lever);
        }
        out
    }

    /// Fills `out` with the friction state of `memory` but with each sample's friction cap set to
    /// `mu` times its normal force at `pose` (0 for a sample not in contact there): the caps the
    /// exact law would use at `pose`, held fixed for an energy solve
    /// ([`crate::equilibrium::solve_with_caps_fixed_point`]).
    pub fn caps_at(&self, pose: &BodyPose, prev: &BodyPose, memory: &Memory, out: &mut Memory) {
        out.peg.clone_from(&memory.peg);
        out.edge.clone_from(&memory.edge);
        out.peg_cap.clear();
        out.peg_cap.resize(memory.peg_cap.len(), 0.0);
        out.edge_cap.clear();
        out.edge_cap.resize(memory.edge_cap.len(), 0.0);
        let mu = self.mu;
        self.for_each(pose, prev, memory, true, |s| {
            if s.edge {
                out.edge_cap[s.index] = mu * s.f_n;
            } else {
                out.peg_cap[s.index] = mu * s.f_n;
            }
        });
    }

    /// Writes into `next` the friction state of the converged `pose` (sliding anchors are dragged,
    /// lost contacts forget theirs) and calls `visit` for each contact. `next` is a second buffer
    /// the caller swaps in, so the hot path does not allocate.
    pub fn commit(
        &self,
        pose: &BodyPose,
        prev: &BodyPose,
        memory: &Memory,
        next: &mut Memory,
        mut visit: impl FnMut(&Sample),
    ) {
        next.clear();
        let mu = self.mu;
        let r = pose.rotation();
        let r_prev = prev.rotation();
        self.for_each(pose, prev, memory, true, |s| {
            if s.edge {
                let e = self.edges[s.index];
                let anchor_q = if s.stick {
                    memory.edge[s.index].unwrap_or_else(|| r_prev.transpose() * (e - prev.t))
                } else {
                    // f_t = -kt * (w - e)_t  =>  the anchored peg point sits at w = e - f_t / kt.
                    r.transpose() * (e - s.f_t / self.kt - pose.t)
                };
                next.edge[s.index] = Some(anchor_q);
                next.edge_cap[s.index] = mu * s.f_n;
            } else {
                let q = self.peg.points[s.index];
                let anchor = if s.stick {
                    memory.peg[s.index].unwrap_or_else(|| prev.t + r_prev * Vector3::new(q[0], q[1], q[2]))
                } else {
                    // f_t = -kt * (p - a)_t  =>  a = p + f_t / kt.
                    s.point + s.f_t / self.kt
                };
                next.peg[s.index] = Some(anchor);
                next.peg_cap[s.index] = mu * s.f_n;
            }
            visit(s);
        });
    }
}
