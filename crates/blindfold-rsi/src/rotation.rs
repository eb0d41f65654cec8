//! Rotation conventions: Blindfold's small rotation vectors (rad, world frame) versus RSI's
//! A, B, C (degrees, Euler angles about Z, Y', X'', i.e. `R = Rz(A) Ry(B) Rx(C)`).
//!
//! The exact mapping goes through the rotation matrix: `R = exp([w]x)`, then A, B, C are read off
//! `R`. For small angles `R ~ I + [w]x` and `Rz(A) Ry(B) Rx(C) ~ I + [(C, B, A)]x`, so to first order
//! **A = drz, B = dry, C = drx** (converted to degrees); the second-order difference is below
//! `|w|^2 / 2`, i.e. about 1.5e-5 rad for a 0.3 degree step. A rotation about a single world axis
//! (every rotational primitive motion of the paper) maps exactly onto one of A, B, C, and splitting
//! it into per-cycle parts is exact because rotations about one axis commute.

type Mat = [[f64; 3]; 3];

fn exp_so3(w: [f64; 3]) -> Mat {
    let th = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
    let (a, b) = if th < 1e-9 {
        (1.0 - th * th / 6.0, 0.5 - th * th / 24.0)
    } else {
        (th.sin() / th, (1.0 - th.cos()) / (th * th))
    };
    let k = [[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]];
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let kk: f64 = (0..3).map(|m| k[i][m] * k[m][j]).sum();
            r[i][j] = f64::from(u8::from(i == j)) + a * k[i][j] + b * kk;
        }
    }
    r
}

fn log_so3(r: &Mat) -> [f64; 3] {
    let tr = r[0][0] + r[1][1] + r[2][2];
    let c = ((tr - 1.0) / 2.0).clamp(-1.0, 1.0);
    let th = c.acos();
    let v = [r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1]];
    let k = if th < 1e-9 { 0.5 + th * th / 12.0 } else { th / (2.0 * th.sin()) };
    v.map(|x| x * k)
}

fn mul(a: &Mat, b: &Mat) -> Mat {
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = (0..3).map(|m| a[i][m] * b[m][j]).sum();
        }
    }
    r
}

/// A, B, C (degrees) of the rotation with rotation vector `w` (rad).
pub fn abc_from_rotation_vector(w: [f64; 3]) -> [f64; 3] {
    let r = exp_so3(w);
    let a = r[1][0].atan2(r[0][0]);
    let b = (-r[2][0]).clamp(-1.0, 1.0).asin();
    let c = r[2][1].atan2(r[2][2]);
    [a.to_degrees(), b.to_degrees(), c.to_degrees()]
}

/// Rotation vector (rad) of the rotation `Rz(A) Ry(B) Rx(C)` (degrees).
pub fn rotation_vector_from_abc(abc_deg: [f64; 3]) -> [f64; 3] {
    let [a, b, c] = abc_deg.map(f64::to_radians);
    let rz = exp_so3([0.0, 0.0, a]);
    let ry = exp_so3([0.0, b, 0.0]);
    let rx = exp_so3([c, 0.0, 0.0]);
    log_so3(&mul(&mul(&rz, &ry), &rx))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_axis_rotations_map_onto_one_angle() {
        let d = 0.01_f64;
        let [a, b, c] = abc_from_rotation_vector([0.0, 0.0, d]);
        assert!((a - d.to_degrees()).abs() < 1e-12 && b.abs() < 1e-12 && c.abs() < 1e-12);
        let [a, b, c] = abc_from_rotation_vector([d, 0.0, 0.0]);
        assert!((c - d.to_degrees()).abs() < 1e-12 && a.abs() < 1e-12 && b.abs() < 1e-12);
        let [a, b, c] = abc_from_rotation_vector([0.0, -d, 0.0]);
        assert!((b + d.to_degrees()).abs() < 1e-12 && a.abs() < 1e-12 && c.abs() < 1e-12);
    }

    #[test]
    fn round_trip_and_small_angle_mapping() {
        let w = [0.003, -0.002, 0.004];
        let abc = abc_from_rotation_vector(w);
        let back = rotation_vector_from_abc(abc);
        for i in 0..3 {
            assert!((back[i] - w[i]).abs() < 1e-12, "{back:?}");
        }
        // First order: A ~ drz, B ~ dry, C ~ drx; second-order error bounded by |w|^2 / 2.
        let err = (abc[0].to_radians() - w[2]).abs().max((abc[2].to_radians() - w[0]).abs());
        assert!(err < 0.5 * 29e-6 + 1e-12, "{err}");
    }
}
