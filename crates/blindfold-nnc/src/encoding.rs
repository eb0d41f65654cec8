//! The ARTb input: how a primitive motion is presented to the network.
//!
//! Each motion is a 6-D signed-direction code over `[x, y, z, rx, ry, rz]`: `1` on its axis for a
//! positive motion, `0` for a negative one, `0.5` on every other axis (the same "0.5 = nothing"
//! convention as the F/T patterns). After complement coding, two different codes match each other
//! at `5/6 = 0.833`, below the paper's `rho_b = 0.9`, so ARTb keeps the twelve motions in twelve
//! distinct categories (tested below). Decoding takes the code nearest (L1) to the ARTb prototype.

use blindfold_core::PrimitiveMotion;

/// The ARTb code of `motion`.
pub fn encode(motion: PrimitiveMotion) -> [f64; 6] {
    let mut c = [0.5; 6];
    c[motion.axis().index()] = if motion.sign() == blindfold_core::Sign::Plus { 1.0 } else { 0.0 };
    c
}

/// The motion whose code is nearest (L1) to the first six components of `prototype` (the ARTb
/// weight or code; a complement-coded prototype of length 12 is accepted).
pub fn decode(prototype: &[f64]) -> PrimitiveMotion {
    let mut best = (f64::INFINITY, PrimitiveMotion::ZMinus);
    for m in PrimitiveMotion::ALL {
        let c = encode(m);
        let d: f64 = c.iter().zip(prototype).map(|(a, b)| (a - b).abs()).sum();
        if d < best.0 {
            best = (d, m);
        }
    }
    best.1
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fuzzy ART match of complement-coded `a` against complement-coded weight `w`.
    fn fuzzy_match(a: &[f64; 6], w: &[f64; 6]) -> f64 {
        let s: f64 = (0..6).map(|i| a[i].min(w[i]) + (1.0 - a[i]).min(1.0 - w[i])).sum();
        s / 6.0
    }

    #[test]
    fn codes_round_trip() {
        for m in PrimitiveMotion::ALL {
            assert_eq!(decode(&encode(m)), m);
        }
    }

    #[test]
    fn twelve_codes_are_distinct_categories_at_the_papers_rho_b() {
        for a in PrimitiveMotion::ALL {
            for b in PrimitiveMotion::ALL {
                let m = fuzzy_match(&encode(a), &encode(b));
                if a == b {
                    assert_eq!(m, 1.0);
                } else {
                    assert!(m < blindfold_core::paper::RHO_B, "{a} vs {b}: {m}");
                }
            }
        }
    }
}
