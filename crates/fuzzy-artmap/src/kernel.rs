//! The hot loop: `|I ∧ w_j|` and the choice `T_j` (eq. 2) for every committed category at once.
//!
//! Weights are read from the column-major mirror (`cols[k * stride + j]` = component `k` of category `j`, one
//! flat allocation), so one chunk of [`LANES`] categories is `2M` contiguous loads and the min/add/mul run as SIMD
//! lanes across categories. The mirror is padded to a multiple of [`LANES`] with dummy categories (`w = 0`,
//! denominator 1, so `T = 0`) that come after every real one and so can never win (ties go to the lowest index):
//! there is no scalar tail. The complement-coded input `I = (a, 1 - a)` (eq. 16) is never materialised: component `k < M` is
//! `a[k]`, component `M + k` is `1 - a[k]`.
//!
//! Every path (chunked, scalar tail, AVX2 or baseline SSE2) sums the `2M` terms of one category in the same order
//! `k = 0, 1, ..., 2M - 1` with IEEE min, add and divide, so all of them give bit-identical `T_j`; the dispatch only
//! changes the speed. No fused multiply-add is used (it would change the rounding).

// Indexed lane loops are the clearest way to write (and for LLVM to vectorise) fixed-width lane arithmetic.
#![allow(clippy::needless_range_loop)]

/// Categories per chunk: 8 f64 = two AVX registers or four SSE2 registers, enough independent lanes to hide the
/// latency of the adds.
pub(crate) const LANES: usize = 8;

#[inline(always)]
fn min(x: f64, w: f64) -> f64 {
    // `if x < w` (not `f64::min`) compiles to a bare `minpd`; inputs are never NaN here (validated).
    if x < w { x } else { w }
}

/// `|I ∧ w_j|` for the [`LANES`] categories starting at `j0`, summed over `k = 0, 1, ..., 2M - 1` in order.
#[inline(always)]
fn chunk_sums(cols: &[f64], stride: usize, a: &[f64], j0: usize) -> [f64; LANES] {
    let m = a.len();
    let mut s = [0.0f64; LANES];
    for (k, &x) in a.iter().enumerate() {
        let w: &[f64; LANES] = cols[k * stride + j0..][..LANES].try_into().expect("chunk in range");
        for l in 0..LANES {
            s[l] += min(x, w[l]);
        }
    }
    for (k, &ak) in a.iter().enumerate() {
        let x = 1.0 - ak;
        let w: &[f64; LANES] = cols[(m + k) * stride + j0..][..LANES].try_into().expect("chunk in range");
        for l in 0..LANES {
            s[l] += min(x, w[l]);
        }
    }
    s
}

/// Lowest approximate choice a category can have and still beat (or tie) an exact `T = best`.
///
/// The approximation `t' = s * fl(1 / d)` has two roundings, the exact `T = fl(s / d)` one, so
/// `|t' - T| <= 3.01 u T` (u = 2^-53) for normal numbers; the margin `1e-14` relative is > 20 times that, and
/// `1e-300` absolute covers subnormal quotients. Any `j` with `T_j >= best` has `t'_j >= lower_bound(best)`.
#[inline(always)]
fn lower_bound(best: f64) -> f64 {
    best * (1.0 - 1e-14) - 1e-300
}

/// One pass over all categories: the exact `argmax_j T_j` (ties to the lowest index) and, when `STORE`,
/// `s_j = |I ∧ w_j|` and the approximate `t'_j = s_j * recip_j` into `s_out`, `t_out`.
///
/// Division is the slow operation here, so `T_j = s_j / denom_j` (eq. 2, computed exactly as written) is only
/// evaluated for the categories whose cheap `t'_j` could beat the best exact `T` so far ([`lower_bound`]); after
/// the first few chunks that is almost never. The result is bit-identical to dividing for every category.
#[inline(always)]
fn pass_impl<const STORE: bool>(
    cols: &[f64],
    stride: usize,
    denom: &[f64],
    recip: &[f64],
    a: &[f64],
    s_out: &mut [f64],
    t_out: &mut [f64],
) -> Option<(usize, f64)> {
    // Small dimensions (and 12: two wrenches, or a 12-way code) get a fully unrolled chunk with the column slices hoisted out of the loop. (No closures
    // here: a closure is not compiled with the caller's `target_feature` and would not be inlined.)
    match a.len() {
        1 => pass_fixed::<STORE, 1>(cols, stride, denom, recip, a, s_out, t_out),
        2 => pass_fixed::<STORE, 2>(cols, stride, denom, recip, a, s_out, t_out),
        3 => pass_fixed::<STORE, 3>(cols, stride, denom, recip, a, s_out, t_out),
        4 => pass_fixed::<STORE, 4>(cols, stride, denom, recip, a, s_out, t_out),
        5 => pass_fixed::<STORE, 5>(cols, stride, denom, recip, a, s_out, t_out),
        6 => pass_fixed::<STORE, 6>(cols, stride, denom, recip, a, s_out, t_out),
        7 => pass_fixed::<STORE, 7>(cols, stride, denom, recip, a, s_out, t_out),
        8 => pass_fixed::<STORE, 8>(cols, stride, denom, recip, a, s_out, t_out),
        12 => pass_fixed::<STORE, 12>(cols, stride, denom, recip, a, s_out, t_out),
        _ => pass_dyn::<STORE>(cols, stride, denom, recip, a, s_out, t_out),
    }
}

/// Running exact best of a pass, and the approximate threshold a category must reach to be looked at.
struct Best {
    j: usize,
    t: f64,
    theta: f64,
}

impl Best {
    #[inline(always)]
    fn new() -> Self {
        Best { j: usize::MAX, t: f64::NEG_INFINITY, theta: f64::NEG_INFINITY }
    }

    /// Takes one chunk's `s_j`: approximate choices, optional store, and the exact slow path when a lane could win.
    #[inline(always)]
    fn consume<const STORE: bool>(
        &mut self,
        j0: usize,
        s: [f64; LANES],
        denom: &[f64],
        recip: &[f64],
        s_out: &mut [f64],
        t_out: &mut [f64],
    ) {
        let r: &[f64; LANES] = recip[j0..][..LANES].try_into().expect("chunk in range");
        let mut t = [0.0f64; LANES];
        let mut hit = false;
        for l in 0..LANES {
            t[l] = s[l] * r[l];
            hit |= t[l] >= self.theta;
        }
        if STORE {
            s_out[j0..][..LANES].copy_from_slice(&s);
            t_out[j0..][..LANES].copy_from_slice(&t);
        }
        if hit {
            // Rare slow path: exact T for the whole chunk (vector divisions, no dependency chain), then the lanes in
            // index order, so that strict `>` keeps the lowest index of a tie.
            let d: &[f64; LANES] = denom[j0..][..LANES].try_into().expect("chunk in range");
            let mut exact = [0.0f64; LANES];
            for l in 0..LANES {
                exact[l] = s[l] / d[l];
            }
            for l in 0..LANES {
                if exact[l] > self.t {
                    (self.j, self.t) = (j0 + l, exact[l]);
                }
            }
            self.theta = lower_bound(self.t);
        }
    }
}

#[inline(always)]
fn pass_fixed<const STORE: bool, const M: usize>(
    cols: &[f64],
    stride: usize,
    denom: &[f64],
    recip: &[f64],
    a: &[f64],
    s_out: &mut [f64],
    t_out: &mut [f64],
) -> Option<(usize, f64)> {
    // `denom.len()` is the padded count, a multiple of LANES.
    let n = denom.len();
    if n == 0 {
        return None;
    }
    let a: &[f64; M] = a.try_into().expect("length matched");
    let mut on: [&[f64]; M] = [&[]; M];
    let mut off: [&[f64]; M] = [&[]; M];
    let mut ac = [0.0f64; M];
    for k in 0..M {
        on[k] = &cols[k * stride..][..n];
        off[k] = &cols[(M + k) * stride..][..n];
        ac[k] = 1.0 - a[k];
    }
    let mut best = Best::new();
    let mut j0 = 0;
    while j0 < n {
        let mut s = [0.0f64; LANES];
        for k in 0..M {
            let w: &[f64; LANES] = on[k][j0..][..LANES].try_into().expect("chunk in range");
            for l in 0..LANES {
                s[l] += min(a[k], w[l]);
            }
        }
        for k in 0..M {
            let w: &[f64; LANES] = off[k][j0..][..LANES].try_into().expect("chunk in range");
            for l in 0..LANES {
                s[l] += min(ac[k], w[l]);
            }
        }
        best.consume::<STORE>(j0, s, denom, recip, s_out, t_out);
        j0 += LANES;
    }
    Some((best.j, best.t))
}

#[inline(always)]
fn pass_dyn<const STORE: bool>(
    cols: &[f64],
    stride: usize,
    denom: &[f64],
    recip: &[f64],
    a: &[f64],
    s_out: &mut [f64],
    t_out: &mut [f64],
) -> Option<(usize, f64)> {
    let n = denom.len();
    if n == 0 {
        return None;
    }
    let mut best = Best::new();
    let mut j0 = 0;
    while j0 < n {
        let s = chunk_sums(cols, stride, a, j0);
        best.consume::<STORE>(j0, s, denom, recip, s_out, t_out);
        j0 += LANES;
    }
    Some((best.j, best.t))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn scores_avx2(
    cols: &[f64],
    stride: usize,
    denom: &[f64],
    recip: &[f64],
    a: &[f64],
    s_out: &mut [f64],
    t_out: &mut [f64],
) -> Option<(usize, f64)> {
    pass_impl::<true>(cols, stride, denom, recip, a, s_out, t_out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn best_avx2(cols: &[f64], stride: usize, denom: &[f64], recip: &[f64], a: &[f64]) -> Option<(usize, f64)> {
    pass_impl::<false>(cols, stride, denom, recip, a, &mut [], &mut [])
}

/// Writes `s_j = |I ∧ w_j|` and the approximate choice `t'_j = s_j * recip_j` for all (padded) `j`, and returns
/// the exact `argmax_j T_j`, `T_j = s_j / denom_j` (eq. 2), ties to the lowest index (`None` without categories).
/// `denom[j] = alpha + |w_j|`, `recip[j] = 1 / denom[j]`, both padded to a multiple of [`LANES`]; `s_out` and
/// `t_out` have at least `denom.len()` elements.
pub(crate) fn scores(
    cols: &[f64],
    stride: usize,
    denom: &[f64],
    recip: &[f64],
    a: &[f64],
    s_out: &mut [f64],
    t_out: &mut [f64],
) -> Option<(usize, f64)> {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        return unsafe { scores_avx2(cols, stride, denom, recip, a, s_out, t_out) };
    }
    pass_impl::<true>(cols, stride, denom, recip, a, s_out, t_out)
}

/// `argmax_j T_j` with ties to the lowest index, and its exact `T_J`; `None` without categories.
pub(crate) fn best(cols: &[f64], stride: usize, denom: &[f64], recip: &[f64], a: &[f64]) -> Option<(usize, f64)> {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        return unsafe { best_avx2(cols, stride, denom, recip, a) };
    }
    pass_impl::<false>(cols, stride, denom, recip, a, &mut [], &mut [])
}

/// Test oracle: the exact `argmax T_j` among live categories after resets, from the stored `s_j` and approximate `t'_j` (a
/// reset category has a negative `t'_j`); `None` when every category is reset.
#[cfg(test)]
pub(crate) fn next_best(s: &[f64], t: &[f64], denom: &[f64]) -> Option<(usize, f64)> {
    let max = t.iter().fold(-1.0f64, |m, &x| if x > m { x } else { m });
    if max < 0.0 {
        return None;
    }
    let theta = lower_bound(max);
    let (mut best_j, mut best_t) = (usize::MAX, f64::NEG_INFINITY);
    for j in 0..t.len() {
        if t[j] >= theta {
            let exact = s[j] / denom[j];
            if exact > best_t {
                (best_j, best_t) = (j, exact);
            }
        }
    }
    Some((best_j, best_t))
}

/// `best` without dispatch, for the test that all paths agree.
#[cfg(test)]
pub(crate) fn best_baseline(
    cols: &[f64],
    stride: usize,
    denom: &[f64],
    recip: &[f64],
    a: &[f64],
) -> Option<(usize, f64)> {
    pass_impl::<false>(cols, stride, denom, recip, a, &mut [], &mut [])
}
