//! SO(3): the rotation angle and logarithm between two poses and the inverse left Jacobian.

use crate::math::norm_n;
use crate::math::Pose;
use crate::math::{cross, dot};

/// Rotation angle between two rotation matrices given by columns, from
/// `M = R̂ᵀR`: `cos θ = (tr M − 1)/2`, `sin θ = ‖vee(M − Mᵀ)‖/2`, `θ = atan2`.
pub(crate) fn rotation_angle(a: &Pose, b: &Pose) -> f64 {
    let ca = [a.x, a.y, a.z];
    let cb = [b.x, b.y, b.z];
    let m = |i: usize, j: usize| dot(&ca[i], &cb[j]);
    let tr = m(0, 0) + m(1, 1) + m(2, 2);
    let v = [m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1)];
    let s = 0.5 * dot(&v, &v).sqrt();
    let c = 0.5 * (tr - 1.0);
    s.atan2(c)
}

/// The rotation vector `φ = log(R_a R_bᵀ)` in the base frame (`R_a = exp([φ]×) R_b`),
/// `‖φ‖ = θ ∈ [0, π]` the rotation angle of [`rotation_angle`].
///
/// With `E = R_a R_bᵀ`, `v = vee(E − Eᵀ) = 2 sin θ · a` and `cos θ = (tr E − 1)/2`:
/// `φ = θ/(2 sin θ) · v` (series `½(1 + θ²/6)` for `θ < 1e-4`). Near `π`
/// (`cos θ < −0.9`), where `v` loses its digits, the axis comes from the symmetric
/// part `(E + Eᵀ)/2 − cos θ·I = (1 − cos θ) a aᵀ` (largest diagonal column), its
/// sign from `v` (Murray, Li & Sastry 1994, §2.2; Barfoot 2017, §7.1.2).
pub(crate) fn rotation_log(a: &Pose, b: &Pose) -> [f64; 3] {
    let ca = [a.x, a.y, a.z];
    let cb = [b.x, b.y, b.z];
    let mut e = [[0.0; 3]; 3];
    for (i, row) in e.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = ca[0][i] * cb[0][j] + ca[1][i] * cb[1][j] + ca[2][i] * cb[2][j];
        }
    }
    let v = [e[2][1] - e[1][2], e[0][2] - e[2][0], e[1][0] - e[0][1]];
    let s = 0.5 * norm_n(&v);
    let c = 0.5 * (e[0][0] + e[1][1] + e[2][2] - 1.0);
    let theta = s.atan2(c);
    if c > -0.9 {
        let f = if theta < 1e-4 {
            0.5 * (1.0 + theta * theta / 6.0)
        } else {
            0.5 * theta / s
        };
        return [f * v[0], f * v[1], f * v[2]];
    }
    let b = |i: usize, j: usize| 0.5 * (e[i][j] + e[j][i]) - if i == j { c } else { 0.0 };
    let j = (0..3)
        .max_by(|&x, &y| b(x, x).total_cmp(&b(y, y)))
        .unwrap_or(0);
    let col = [b(0, j), b(1, j), b(2, j)];
    let len = norm_n(&col);
    if len == 0.0 {
        return [0.0; 3];
    }
    let sign = if dot(&col, &v) < 0.0 { -1.0 } else { 1.0 };
    let f = sign * theta / len;
    [f * col[0], f * col[1], f * col[2]]
}

/// `J_l⁻¹(φ) w` with the inverse left Jacobian of SO(3),
/// `J_l⁻¹(φ) = I − ½[φ]× + (1/θ² − cot(θ/2)/(2θ)) [φ]×²`, `θ = ‖φ‖`
/// (Barfoot, *State Estimation for Robotics*, 2017, eq. 7.94; series
/// `1/12 + θ²/720` for `θ < 1e-2`). It maps the angular velocity `ω` of `R_a` to
/// `φ̇` for `φ = log(R_a R_bᵀ)`, `R_b` fixed; bounded for `θ ≤ π`.
pub(crate) fn left_jacobian_inv_mul(phi: &[f64; 3], w: &[f64; 3]) -> [f64; 3] {
    let t2 = dot(phi, phi);
    let theta = t2.sqrt();
    let k = if theta < 1e-2 {
        1.0 / 12.0 + t2 / 720.0
    } else {
        1.0 / t2 - 1.0 / (2.0 * theta * (0.5 * theta).tan())
    };
    let pw = cross(phi, w);
    let ppw = cross(phi, &pw);
    [
        w[0] - 0.5 * pw[0] + k * ppw[0],
        w[1] - 0.5 * pw[1] + k * ppw[1],
        w[2] - 0.5 * pw[2] + k * ppw[2],
    ]
}
