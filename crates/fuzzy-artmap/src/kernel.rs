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

// ---------------------------------------------------------------------------------------------------------------
// Batch kernel: many inputs at once, the inputs in SIMD lanes.
// ---------------------------------------------------------------------------------------------------------------

/// Inputs per block of the batch kernel: the inputs of a block sit in SIMD lanes and every category's `2M` weights
/// are loaded (broadcast) once per block instead of once per input.
pub(crate) const BLOCK: usize = 16;

/// The batch pass writes the category index into the low bits of the approximate choice (see [`best_block`]),
/// which limits it to `2^INDEX_BITS` categories; larger modules take the single-input kernel for every input.
const INDEX_BITS: u32 = 20;
const INDEX_MASK: u64 = (1 << INDEX_BITS) - 1;

/// Lowest packed approximate choice a category can have and still beat (or tie) the top one: [`lower_bound`] with
/// room for the index bits (they move a value by less than `2^(INDEX_BITS - 52) = 2.3e-10` relative).
#[inline(always)]
fn lower_bound_packed(top: f64) -> f64 {
    top * (1.0 - 1e-8) - 1e-300
}

/// What the batch kernel reads of a module: row-major weights of its `n >= 1` committed categories and the
/// mirror, denominators and reciprocals the single-input kernel reads (for the rare near ties).
pub(crate) struct Categories<'a> {
    /// Category `j` is `weights[j * 2M..(j + 1) * 2M]`; `n = weights.len() / 2M >= 1`.
    pub(crate) weights: &'a [f64],
    pub(crate) cols: &'a [f64],
    pub(crate) stride: usize,
    pub(crate) denom: &'a [f64],
    pub(crate) recip: &'a [f64],
}

/// `T_j = s_j / denom` of one input and one category, with `s_j` summed exactly as the kernel sums it (so the
/// value is bit-identical to the `T_J` that [`best`] returns).
pub(crate) fn choice_of(w: &[f64], a: &[f64], denom: f64) -> f64 {
    let m = a.len();
    let mut s = 0.0f64;
    for k in 0..m {
        s += min(a[k], w[k]);
    }
    for k in 0..m {
        s += min(1.0 - a[k], w[m + k]);
    }
    s / denom
}

/// `$path::block_fixed::<M>(c, rows)` for the unrolled dimensions `M` (1-8 and 12), else `$other`.
macro_rules! by_dimension {
    ($m:expr, $path:ident, $c:expr, $rows:expr, $other:expr) => {
        match $m {
            1 => $path::block_fixed::<1>($c, $rows),
            2 => $path::block_fixed::<2>($c, $rows),
            3 => $path::block_fixed::<3>($c, $rows),
            4 => $path::block_fixed::<4>($c, $rows),
            5 => $path::block_fixed::<5>($c, $rows),
            6 => $path::block_fixed::<6>($c, $rows),
            7 => $path::block_fixed::<7>($c, $rows),
            8 => $path::block_fixed::<8>($c, $rows),
            12 => $path::block_fixed::<12>($c, $rows),
            _ => $other,
        }
    };
}

/// Writes the exact winner ([`best`]) of every row of `rows` whose bit in `certain` is clear into `out`.
fn recompute(c: &Categories<'_>, m: usize, rows: &[f64], certain: u32, out: &mut [usize; BLOCK]) {
    for (p, a) in rows.chunks_exact(m).enumerate() {
        if certain & (1 << p) == 0 {
            out[p] = best(c.cols, c.stride, c.denom, c.recip, a).expect("at least one category").0;
        }
    }
}

/// The exact `argmax_j T_j` (ties to the lowest index) of each of the `rows.len() / m` inputs of `rows` (row-major,
/// `1..=BLOCK` rows of dimension `m`) into `out[..rows]`: the same category [`best`] gives for that input.
///
/// The inputs sit in lanes, and one branch-free, division-free pass over the categories keeps per lane the top two
/// approximate choices `t'_j = s_j * recip_j`, each with the index `j` written into its low [`INDEX_BITS`] bits
/// (as `2^INDEX_BITS - 1 - j`, so that equal `t'` order by lowest index and one `max` tracks value and index). If
/// the runner-up is below [`lower_bound_packed`] of the top, the top category's exact `T` beats every other exact
/// `T` (the bound covers the index bits and the roundings of both `t'` with a wide margin, see [`lower_bound`]),
/// so it is the exact argmax; otherwise (a tie or near tie, rare except for duplicate categories) the lane is
/// recomputed with [`best`]. Either way the result is the exact argmax. `s_j` is summed in the kernel's order
/// but from the first term (no `0 +`) and with the `min` operands swapped, which changes at most the sign of a
/// zero: the same real numbers, which is all the certificate needs. `scratch` is only used for dimensions
/// without an unrolled path.
pub(crate) fn best_block(c: &Categories<'_>, m: usize, rows: &[f64], scratch: &mut Vec<f64>, out: &mut [usize; BLOCK]) {
    debug_assert!(m >= 1 && !rows.is_empty() && rows.len().is_multiple_of(m) && rows.len() / m <= BLOCK);
    debug_assert!(!c.weights.is_empty() && c.weights.len().is_multiple_of(2 * m));
    // Every packed path writes the index into INDEX_BITS bits: more categories than that, the exact kernel.
    if c.weights.len() / (2 * m) > 1 << INDEX_BITS {
        return recompute(c, m, rows, 0, out);
    }
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx512f") {
        // SAFETY: the CPU supports AVX-512F (checked just above).
        return unsafe { best_block_avx512(c, m, rows, scratch, out) };
    }
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        return unsafe { best_block_avx2(c, m, rows, scratch, out) };
    }
    best_block_impl(c, m, rows, scratch, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn best_block_avx2(
    c: &Categories<'_>,
    m: usize,
    rows: &[f64],
    scratch: &mut Vec<f64>,
    out: &mut [usize; BLOCK],
) {
    // Intrinsics for the unrolled dimensions: LLVM turns the portable top-two update into compare-and-blend
    // sequences instead of plain `minpd` / `maxpd`.
    // SAFETY: AVX2 is enabled for this function (every `block_fixed` and `finish` needs only it).
    unsafe {
        let lanes = by_dimension!(m, avx2, c, rows, return best_block_impl(c, m, rows, scratch, out));
        recompute(c, m, rows, avx2::finish(&lanes, out), out)
    }
}

/// [`best_block`] with AVX-512F: the 16 lanes of a block are two 512-bit registers, so with 32 registers the
/// running top two never leave them (AVX2 spills them on every category), and the index packing `(t & keep) |
/// code` is one ternary-logic instruction. The same values as the AVX2 and portable paths (same IEEE operations on
/// the same operands; `vminpd`/`vmaxpd` have the same operand rule), so the same winners.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn best_block_avx512(
    c: &Categories<'_>,
    m: usize,
    rows: &[f64],
    scratch: &mut Vec<f64>,
    out: &mut [usize; BLOCK],
) {
    // SAFETY: AVX-512F is enabled for this function (every `block_fixed` and `finish` needs only it).
    unsafe {
        let lanes = by_dimension!(m, avx512, c, rows, return best_block_impl(c, m, rows, scratch, out));
        recompute(c, m, rows, avx512::finish(&lanes, out), out)
    }
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use super::{BLOCK, Categories, INDEX_MASK};
    use std::arch::x86_64::*;

    /// 8 lanes per register.
    const V: usize = BLOCK / 8;

    /// `(a & b) | c` as a ternary-logic truth table (bit `4a + 2b + c` of the immediate).
    const AND_OR: i32 = 0xEA;

    /// `avx2::block_fixed` on 512-bit registers.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn block_fixed<const M: usize>(c: &Categories<'_>, rows: &[f64]) -> Lanes {
        let last = rows.len() / M - 1;
        let one = _mm512_set1_pd(1.0);
        let mut x_on = [[_mm512_setzero_pd(); V]; M];
        let mut x_off = [[_mm512_setzero_pd(); V]; M];
        if M == 2 && rows.len() == 2 * BLOCK {
            // Full block of 2-D points: two loads and two two-source permutes per 8 points.
            let even = _mm512_set_epi64(14, 12, 10, 8, 6, 4, 2, 0);
            let odd = _mm512_set_epi64(15, 13, 11, 9, 7, 5, 3, 1);
            for v in 0..V {
                // SAFETY: 16 in-bounds f64 (rows.len() == 2 * BLOCK); unaligned loads.
                let (l0, l1) =
                    unsafe { (_mm512_loadu_pd(rows[16 * v..].as_ptr()), _mm512_loadu_pd(rows[16 * v + 8..].as_ptr())) };
                x_on[0][v] = _mm512_permutex2var_pd(l0, even, l1);
                // (`1 % M`: the index must compile for every M; this branch only runs for M = 2.)
                x_on[1 % M][v] = _mm512_permutex2var_pd(l0, odd, l1);
            }
        } else {
            for v in 0..V {
                let p: [usize; 8] = std::array::from_fn(|l| (v * 8 + l).min(last) * M);
                for k in 0..M {
                    x_on[k][v] = _mm512_set_pd(
                        rows[p[7] + k],
                        rows[p[6] + k],
                        rows[p[5] + k],
                        rows[p[4] + k],
                        rows[p[3] + k],
                        rows[p[2] + k],
                        rows[p[1] + k],
                        rows[p[0] + k],
                    );
                }
            }
        }
        for k in 0..M {
            for v in 0..V {
                x_off[k][v] = _mm512_sub_pd(one, x_on[k][v]);
            }
        }
        let mut top = [_mm512_set1_pd(f64::NEG_INFINITY); V];
        let mut second = [_mm512_set1_pd(f64::NEG_INFINITY); V];
        let keep = _mm512_set1_epi64(!INDEX_MASK as i64);
        let mut code = INDEX_MASK;
        for (w, &r) in c.weights.chunks_exact(2 * M).zip(c.recip) {
            let mut w_on = [_mm512_setzero_pd(); M];
            let mut w_off = [_mm512_setzero_pd(); M];
            for k in 0..M {
                w_on[k] = _mm512_set1_pd(w[k]);
                w_off[k] = _mm512_set1_pd(w[M + k]);
            }
            let rv = _mm512_set1_pd(r);
            let cv = _mm512_set1_epi64(code as i64);
            for v in 0..V {
                let mut s = _mm512_min_pd(w_on[0], x_on[0][v]);
                for k in 1..M {
                    s = _mm512_add_pd(s, _mm512_min_pd(w_on[k], x_on[k][v]));
                }
                for k in 0..M {
                    s = _mm512_add_pd(s, _mm512_min_pd(w_off[k], x_off[k][v]));
                }
                let prod = _mm512_castpd_si512(_mm512_mul_pd(s, rv));
                let t = _mm512_castsi512_pd(_mm512_ternarylogic_epi64::<AND_OR>(prod, keep, cv));
                second[v] = _mm512_max_pd(second[v], _mm512_min_pd(t, top[v]));
                top[v] = _mm512_max_pd(t, top[v]);
            }
            code = code.wrapping_sub(1);
        }
        Lanes { top, second }
    }

    /// `avx2::finish` on 512-bit registers.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn finish(lanes: &Lanes, out: &mut [usize; BLOCK]) -> u32 {
        let (c, tiny) = (_mm512_set1_pd(1.0 - 1e-8), _mm512_set1_pd(1e-300));
        let inf = _mm512_set1_pd(f64::INFINITY);
        let index_mask = _mm512_set1_epi64(INDEX_MASK as i64);
        let mut certain = 0u32;
        for v in 0..V {
            let top = lanes.top[v];
            let bound = _mm512_sub_pd(_mm512_mul_pd(top, c), tiny);
            let ok = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(lanes.second[v], bound)
                & _mm512_cmp_pd_mask::<_CMP_LT_OQ>(_mm512_abs_pd(top), inf);
            certain |= u32::from(ok) << (8 * v);
            let index = _mm512_sub_epi64(index_mask, _mm512_and_si512(_mm512_castpd_si512(top), index_mask));
            // SAFETY: 8 in-bounds usize (64-bit on x86_64); unaligned store.
            unsafe { _mm512_storeu_si512(out[8 * v..].as_mut_ptr().cast(), index) };
        }
        certain
    }

    /// Per lane, in registers: the largest and second largest packed approximate choice.
    pub(super) struct Lanes {
        top: [__m512d; V],
        second: [__m512d; V],
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{BLOCK, Categories, INDEX_MASK};
    use std::arch::x86_64::*;

    /// 4 lanes per register.
    const V: usize = BLOCK / 4;

    /// `block_fixed` with AVX2 intrinsics: the same values (`_mm256_min_pd(w, x)` is `min_w(w, x)`, and the
    /// top-two update picks the same values, up to the sign of a zero).
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn block_fixed<const M: usize>(c: &Categories<'_>, rows: &[f64]) -> Lanes {
        // The inputs complement-coded into lanes, straight from the rows (no round trip through memory, which
        // would stall on store forwarding); lanes past the last row repeat it, as in `lanes_of`.
        let last = rows.len() / M - 1;
        let one = _mm256_set1_pd(1.0);
        let mut x_on = [[_mm256_setzero_pd(); V]; M];
        let mut x_off = [[_mm256_setzero_pd(); V]; M];
        if M == 2 && rows.len() == 2 * BLOCK {
            // Full block of 2-D points: two loads and a de-interleave per 4 points.
            for v in 0..V {
                // SAFETY: 8 in-bounds f64 (rows.len() == 2 * BLOCK); unaligned loads.
                let (l0, l1) =
                    unsafe { (_mm256_loadu_pd(rows[8 * v..].as_ptr()), _mm256_loadu_pd(rows[8 * v + 4..].as_ptr())) };
                // unpacklo = [x0 x2 x1 x3], unpackhi = [y0 y2 y1 y3]; 0xD8 puts them in order.
                x_on[0][v] = _mm256_permute4x64_pd::<0xD8>(_mm256_unpacklo_pd(l0, l1));
                // (`1 % M`: the index must compile for every M; this branch only runs for M = 2.)
                x_on[1 % M][v] = _mm256_permute4x64_pd::<0xD8>(_mm256_unpackhi_pd(l0, l1));
            }
        } else {
            for v in 0..V {
                let [p0, p1, p2, p3] = [0, 1, 2, 3].map(|l| (v * 4 + l).min(last) * M);
                for k in 0..M {
                    x_on[k][v] = _mm256_set_pd(rows[p3 + k], rows[p2 + k], rows[p1 + k], rows[p0 + k]);
                }
            }
        }
        for k in 0..M {
            for v in 0..V {
                // 1 - a, the same IEEE subtraction as the scalar code.
                x_off[k][v] = _mm256_sub_pd(one, x_on[k][v]);
            }
        }
        let mut top = [_mm256_set1_pd(f64::NEG_INFINITY); V];
        let mut second = [_mm256_set1_pd(f64::NEG_INFINITY); V];
        let keep = _mm256_castsi256_pd(_mm256_set1_epi64x(!INDEX_MASK as i64));
        let mut code = INDEX_MASK;
        for (w, &r) in c.weights.chunks_exact(2 * M).zip(c.recip) {
            let mut w_on = [_mm256_setzero_pd(); M];
            let mut w_off = [_mm256_setzero_pd(); M];
            for k in 0..M {
                w_on[k] = _mm256_set1_pd(w[k]);
                w_off[k] = _mm256_set1_pd(w[M + k]);
            }
            let rv = _mm256_set1_pd(r);
            let cv = _mm256_castsi256_pd(_mm256_set1_epi64x(code as i64));
            for v in 0..V {
                let mut s = _mm256_min_pd(w_on[0], x_on[0][v]);
                for k in 1..M {
                    s = _mm256_add_pd(s, _mm256_min_pd(w_on[k], x_on[k][v]));
                }
                for k in 0..M {
                    s = _mm256_add_pd(s, _mm256_min_pd(w_off[k], x_off[k][v]));
                }
                let t = _mm256_or_pd(_mm256_and_pd(_mm256_mul_pd(s, rv), keep), cv);
                // min(t, top) is t < top ? t : top (top when t is NaN); max(t, top) is t > top ? t : top.
                second[v] = _mm256_max_pd(second[v], _mm256_min_pd(t, top[v]));
                top[v] = _mm256_max_pd(t, top[v]);
            }
            code = code.wrapping_sub(1);
        }
        Lanes { top, second }
    }

    /// `finish_block` without its exact path: writes every lane's packed index into `out` and returns the mask of
    /// the lanes whose winner is certain (the others need the exact kernel).
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn finish(lanes: &Lanes, out: &mut [usize; BLOCK]) -> u32 {
        let (c, tiny) = (_mm256_set1_pd(1.0 - 1e-8), _mm256_set1_pd(1e-300));
        let (abs, inf) = (_mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX)), _mm256_set1_pd(f64::INFINITY));
        let index_mask = _mm256_set1_epi64x(INDEX_MASK as i64);
        let mut certain = 0u32;
        for v in 0..V {
            let top = lanes.top[v];
            // As `lower_bound_packed` and the scalar test: ordered `<`, false on NaN; |top| < inf: finite.
            let bound = _mm256_sub_pd(_mm256_mul_pd(top, c), tiny);
            let ok = _mm256_and_pd(
                _mm256_cmp_pd::<_CMP_LT_OQ>(lanes.second[v], bound),
                _mm256_cmp_pd::<_CMP_LT_OQ>(_mm256_and_pd(top, abs), inf),
            );
            certain |= (_mm256_movemask_pd(ok) as u32) << (4 * v);
            let index = _mm256_sub_epi64(index_mask, _mm256_and_si256(_mm256_castpd_si256(top), index_mask));
            // SAFETY: 4 in-bounds usize (64-bit on x86_64); unaligned store.
            unsafe { _mm256_storeu_si256(out[4 * v..].as_mut_ptr().cast(), index) };
        }
        certain
    }

    /// Per lane, in registers: the largest and second largest packed approximate choice.
    pub(super) struct Lanes {
        top: [__m256d; V],
        second: [__m256d; V],
    }

    /// Whether every value is in [0, 1] (false on NaN), vectorised with AVX2.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn all_in_unit(x: &[f64]) -> bool {
        super::all_in_unit_impl(x)
    }
}

/// Whether every value of `x` is in [0, 1] (false on NaN or infinity); branch-free, so that it vectorises.
pub(crate) fn all_in_unit(x: &[f64]) -> bool {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        return unsafe { avx2::all_in_unit(x) };
    }
    all_in_unit_impl(x)
}

#[inline(always)]
fn all_in_unit_impl(x: &[f64]) -> bool {
    // `&`, not `&&`: no early exit inside a chunk, so the loop vectorises; NaN fails the range test.
    x.chunks(256).all(|chunk| chunk.iter().fold(true, |ok, v| ok & (0.0..=1.0).contains(v)))
}

/// The results of every SIMD path of [`best_block`] this CPU can run (AVX-512F, AVX2), for the test that all paths
/// agree: the dispatch takes only the widest.
#[cfg(test)]
pub(crate) fn best_block_simd_paths(
    c: &Categories<'_>,
    m: usize,
    rows: &[f64],
    scratch: &mut Vec<f64>,
) -> Vec<(&'static str, [usize; BLOCK])> {
    #[allow(unused_mut)]
    let mut paths = Vec::new();
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx512f") {
            let mut out = [usize::MAX; BLOCK];
            // SAFETY: the CPU supports AVX-512F (checked just above).
            unsafe { best_block_avx512(c, m, rows, scratch, &mut out) };
            paths.push(("avx512f", out));
        }
        if std::is_x86_feature_detected!("avx2") {
            let mut out = [usize::MAX; BLOCK];
            // SAFETY: the CPU supports AVX2 (checked just above).
            unsafe { best_block_avx2(c, m, rows, scratch, &mut out) };
            paths.push(("avx2", out));
        }
    }
    paths
}

/// [`best_block`] without dispatch, for the test that all paths agree.
#[cfg(test)]
pub(crate) fn best_block_baseline(
    c: &Categories<'_>,
    m: usize,
    rows: &[f64],
    scratch: &mut Vec<f64>,
    out: &mut [usize; BLOCK],
) {
    best_block_impl(c, m, rows, scratch, out)
}

/// The portable pass for at most `2^INDEX_BITS` categories (the caller checks).
#[inline(always)]
fn best_block_impl(c: &Categories<'_>, m: usize, rows: &[f64], scratch: &mut Vec<f64>, out: &mut [usize; BLOCK]) {
    let lanes = by_dimension!(m, self, c, rows, block_dyn(c, m, rows, scratch));
    finish_block(c, m, rows, &lanes, out)
}

/// Reads each lane's winner off its packed top, or recomputes it exactly when the runner-up is too close.
#[inline(always)]
fn finish_block(c: &Categories<'_>, m: usize, rows: &[f64], lanes: &Lanes, out: &mut [usize; BLOCK]) {
    let exact = |a: &[f64]| best(c.cols, c.stride, c.denom, c.recip, a).expect("at least one category").0;
    for (p, a) in rows.chunks_exact(m).enumerate() {
        let top = lanes.top[p];
        // Written so that a NaN (only possible with a pathological alpha) takes the exact path.
        let certain = top.is_finite() && lanes.second[p] < lower_bound_packed(top);
        out[p] = if certain { (INDEX_MASK - (top.to_bits() & INDEX_MASK)) as usize } else { exact(a) };
    }
}

/// Per lane: the largest and second largest packed approximate choice so far (equal only before any category).
struct Lanes {
    top: [f64; BLOCK],
    second: [f64; BLOCK],
}

impl Lanes {
    #[inline(always)]
    fn new() -> Self {
        Lanes { top: [f64::NEG_INFINITY; BLOCK], second: [f64::NEG_INFINITY; BLOCK] }
    }

    /// Takes one category's `s_j` for every lane; `code = 2^INDEX_BITS - 1 - j`. Branch-free: a multiply, two
    /// bit operations, one `min`, two `max`.
    #[inline(always)]
    fn push(&mut self, code: u64, s: &[f64; BLOCK], recip: f64) {
        for p in 0..BLOCK {
            let t = f64::from_bits(((s[p] * recip).to_bits() & !INDEX_MASK) | code);
            let top = self.top[p];
            // Top two of the values seen: the new runner-up is max(second, min(t, top)).
            let lo = if t < top { t } else { top };
            self.second[p] = if self.second[p] < lo { lo } else { self.second[p] };
            self.top[p] = if t > top { t } else { top };
        }
    }
}

/// `min` with the weight first, so that the input can be a memory operand of `minpd`; differs from [`min`] only
/// in the sign of a zero result.
#[inline(always)]
fn min_w(w: f64, x: f64) -> f64 {
    if w < x { w } else { x }
}

/// The block's inputs complement-coded into lanes: `on[k][p] = a_p[k]`, `off[k][p] = 1 - a_p[k]`. Lanes past the
/// last row repeat it (any valid input would do; their results are ignored).
#[inline(always)]
fn lanes_of<const M: usize>(rows: &[f64]) -> ([[f64; BLOCK]; M], [[f64; BLOCK]; M]) {
    let n_rows = rows.len() / M;
    let mut on = [[0.0f64; BLOCK]; M];
    let mut off = [[0.0f64; BLOCK]; M];
    for p in 0..BLOCK {
        let a: &[f64; M] = rows[p.min(n_rows - 1) * M..][..M].try_into().expect("row in range");
        for k in 0..M {
            on[k][p] = a[k];
            off[k][p] = 1.0 - a[k];
        }
    }
    (on, off)
}

#[inline(always)]
fn block_fixed<const M: usize>(c: &Categories<'_>, rows: &[f64]) -> Lanes {
    let (on, off) = lanes_of::<M>(rows);
    let mut lanes = Lanes::new();
    let mut code = INDEX_MASK;
    for (w, &r) in c.weights.chunks_exact(2 * M).zip(c.recip) {
        let (w_on, w_off) = w.split_at(M);
        let w_on: &[f64; M] = w_on.try_into().expect("2M weights");
        let w_off: &[f64; M] = w_off.try_into().expect("2M weights");
        // s_j = |I ∧ w_j|, terms in the order k = 0, 1, ..., 2M - 1.
        let mut s = [0.0f64; BLOCK];
        for p in 0..BLOCK {
            s[p] = min_w(w_on[0], on[0][p]);
        }
        for k in 1..M {
            for p in 0..BLOCK {
                s[p] += min_w(w_on[k], on[k][p]);
            }
        }
        for k in 0..M {
            for p in 0..BLOCK {
                s[p] += min_w(w_off[k], off[k][p]);
            }
        }
        lanes.push(code, &s, r);
        code = code.wrapping_sub(1);
    }
    lanes
}

#[inline(always)]
fn block_dyn(c: &Categories<'_>, m: usize, rows: &[f64], scratch: &mut Vec<f64>) -> Lanes {
    let n_rows = rows.len() / m;
    // scratch[k * BLOCK + p]: component k of the complement-coded input of lane p.
    scratch.clear();
    scratch.resize(2 * m * BLOCK, 0.0);
    for p in 0..BLOCK {
        let a = &rows[p.min(n_rows - 1) * m..][..m];
        for k in 0..m {
            scratch[k * BLOCK + p] = a[k];
            scratch[(m + k) * BLOCK + p] = 1.0 - a[k];
        }
    }
    let mut lanes = Lanes::new();
    let mut code = INDEX_MASK;
    for (w, &r) in c.weights.chunks_exact(2 * m).zip(c.recip) {
        let mut s = [0.0f64; BLOCK];
        for (x, &wk) in scratch.chunks_exact(BLOCK).zip(w) {
            let x: &[f64; BLOCK] = x.try_into().expect("BLOCK lanes");
            for p in 0..BLOCK {
                s[p] += min_w(wk, x[p]);
            }
        }
        lanes.push(code, &s, r);
        code = code.wrapping_sub(1);
    }
    lanes
}
