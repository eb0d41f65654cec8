//! The hot loop: `|I ∧ w_j|` and the choice `T_j` (eq. 2) for every committed category at once.
//!
//! Weights are read from the column-major mirror (`cols[k][j]` = component `k` of category `j`), so one chunk of
//! [`LANES`] categories is a set of contiguous, aligned-enough loads and the min/add/div run as SIMD lanes across
//! categories. The complement-coded input `I = (a, 1 - a)` (eq. 16) is never materialised: component `k < M` is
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

/// `|I ∧ w_j|` for the [`LANES`] categories starting at `j0`.
#[inline(always)]
fn chunk_sums(cols: &[Vec<f64>], a: &[f64], j0: usize) -> [f64; LANES] {
    let m = a.len();
    let mut s = [0.0f64; LANES];
    for (k, &x) in a.iter().enumerate() {
        let w: &[f64; LANES] = cols[k][j0..j0 + LANES].try_into().expect("chunk in range");
        for l in 0..LANES {
            s[l] += min(x, w[l]);
        }
    }
    for (k, &ak) in a.iter().enumerate() {
        let x = 1.0 - ak;
        let w: &[f64; LANES] = cols[m + k][j0..j0 + LANES].try_into().expect("chunk in range");
        for l in 0..LANES {
            s[l] += min(x, w[l]);
        }
    }
    s
}

/// `|I ∧ w_j|` for one category (the scalar tail), summed in the same order as [`chunk_sums`].
#[inline(always)]
fn single_sum(cols: &[Vec<f64>], a: &[f64], j: usize) -> f64 {
    let m = a.len();
    let mut s = 0.0f64;
    for (k, &x) in a.iter().enumerate() {
        s += min(x, cols[k][j]);
    }
    for (k, &ak) in a.iter().enumerate() {
        s += min(1.0 - ak, cols[m + k][j]);
    }
    s
}

#[inline(always)]
fn scores_impl(cols: &[Vec<f64>], denom: &[f64], a: &[f64], s_out: &mut [f64], t_out: &mut [f64]) {
    let n = denom.len();
    let full = n - n % LANES;
    let mut j0 = 0;
    while j0 < full {
        let s = chunk_sums(cols, a, j0);
        let d: &[f64; LANES] = denom[j0..j0 + LANES].try_into().expect("chunk in range");
        for l in 0..LANES {
            s_out[j0 + l] = s[l];
            t_out[j0 + l] = s[l] / d[l];
        }
        j0 += LANES;
    }
    for j in full..n {
        let s = single_sum(cols, a, j);
        s_out[j] = s;
        t_out[j] = s / denom[j];
    }
}

#[inline(always)]
fn best_impl(cols: &[Vec<f64>], denom: &[f64], a: &[f64]) -> Option<(usize, f64)> {
    let n = denom.len();
    if n == 0 {
        return None;
    }
    let full = n - n % LANES;
    let mut bt = [f64::NEG_INFINITY; LANES];
    let mut bj = [0usize; LANES];
    let mut j0 = 0;
    while j0 < full {
        let s = chunk_sums(cols, a, j0);
        let d: &[f64; LANES] = denom[j0..j0 + LANES].try_into().expect("chunk in range");
        for l in 0..LANES {
            let t = s[l] / d[l];
            // Strict `>`: within a lane indices increase, so the first (lowest) index of a tie is kept.
            let better = t > bt[l];
            bt[l] = if better { t } else { bt[l] };
            bj[l] = if better { j0 + l } else { bj[l] };
        }
        j0 += LANES;
    }
    let (mut best_j, mut best_t) = (usize::MAX, f64::NEG_INFINITY);
    for l in 0..LANES {
        if bt[l] > best_t || (bt[l] == best_t && bj[l] < best_j) {
            best_t = bt[l];
            best_j = bj[l];
        }
    }
    for j in full..n {
        let t = single_sum(cols, a, j) / denom[j];
        if t > best_t {
            best_t = t;
            best_j = j;
        }
    }
    Some((best_j, best_t))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn scores_avx2(cols: &[Vec<f64>], denom: &[f64], a: &[f64], s_out: &mut [f64], t_out: &mut [f64]) {
    scores_impl(cols, denom, a, s_out, t_out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn best_avx2(cols: &[Vec<f64>], denom: &[f64], a: &[f64]) -> Option<(usize, f64)> {
    best_impl(cols, denom, a)
}

/// Writes `s_j = |I ∧ w_j|` and `T_j = s_j / (alpha + |w_j|)` (eq. 2) for all `j`. `denom[j]` holds
/// `alpha + |w_j|`; `s_out` and `t_out` have `denom.len()` elements.
pub(crate) fn scores(cols: &[Vec<f64>], denom: &[f64], a: &[f64], s_out: &mut [f64], t_out: &mut [f64]) {
    debug_assert_eq!(s_out.len(), denom.len());
    debug_assert_eq!(t_out.len(), denom.len());
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        return unsafe { scores_avx2(cols, denom, a, s_out, t_out) };
    }
    scores_impl(cols, denom, a, s_out, t_out)
}

/// `argmax_j T_j` with ties to the lowest index, and its `T_J`; `None` without categories.
pub(crate) fn best(cols: &[Vec<f64>], denom: &[f64], a: &[f64]) -> Option<(usize, f64)> {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        return unsafe { best_avx2(cols, denom, a) };
    }
    best_impl(cols, denom, a)
}

/// `best` without dispatch, for the test that all paths agree.
#[cfg(test)]
pub(crate) fn best_baseline(cols: &[Vec<f64>], denom: &[f64], a: &[f64]) -> Option<(usize, f64)> {
    best_impl(cols, denom, a)
}

/// `scores` without dispatch, for the test that all paths agree.
#[cfg(test)]
pub(crate) fn scores_baseline(cols: &[Vec<f64>], denom: &[f64], a: &[f64], s_out: &mut [f64], t_out: &mut [f64]) {
    scores_impl(cols, denom, a, s_out, t_out)
}
