//! Small dense linear algebra: 3-vectors and slices.

// Index loops mirror the matrix formulas (rows × joints) and stay readable.
#![allow(clippy::needless_range_loop)]
use crate::math::Real;

/// `a u + b v`.
#[inline(always)]
pub fn lin2<R: Real>(a: R, u: &[R; 3], b: R, v: &[R; 3]) -> [R; 3] {
    [
        a * u[0] + b * v[0],
        a * u[1] + b * v[1],
        a * u[2] + b * v[2],
    ]
}

/// `u · v`.
#[inline(always)]
pub fn dot<R: Real>(u: &[R; 3], v: &[R; 3]) -> R {
    u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
}

/// `u × v`.
#[inline(always)]
pub fn cross(u: &[f64; 3], v: &[f64; 3]) -> [f64; 3] {
    [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ]
}

/// `u − v`.
#[inline(always)]
pub fn sub(u: &[f64; 3], v: &[f64; 3]) -> [f64; 3] {
    [u[0] - v[0], u[1] - v[1], u[2] - v[2]]
}

/// Euclidean norm, scaled so that it neither overflows nor underflows.
pub fn norm(v: &[f64; 3]) -> f64 {
    v[0].hypot(v[1]).hypot(v[2])
}

/// Inverse of the symmetric 3 × 3 matrix `a` given by its packed lower triangle
/// `[a00, a10, a11, a20, a21, a22]`, packed the same way: its adjugate (the
/// cofactors) over its determinant. `None` unless `a` is positive definite by its
/// leading principal minors (Sylvester's criterion) with a finite determinant.
pub(crate) fn spd_inverse3(a: &[f64; 6]) -> Option<[f64; 6]> {
    let [a00, a10, a11, a20, a21, a22] = *a;
    let c00 = a11 * a22 - a21 * a21;
    let c10 = a21 * a20 - a10 * a22;
    let c20 = a10 * a21 - a11 * a20;
    let c11 = a00 * a22 - a20 * a20;
    let c21 = a10 * a20 - a00 * a21;
    let c22 = a00 * a11 - a10 * a10;
    let det = a00 * c00 + a10 * c10 + a20 * c20;
    // (`0 < x ≤ f64::MAX`: positive and finite; NaN fails)
    let positive = |x: f64| x > 0.0 && x <= f64::MAX;
    if !(positive(a00) && positive(c22) && positive(det)) {
        return None;
    }
    let s = 1.0 / det;
    Some([c00 * s, c10 * s, c11 * s, c20 * s, c21 * s, c22 * s])
}

/// The three rows (each `n` long) at the start of the row-major `jac`.
#[inline(always)]
pub(crate) fn rows3(jac: &[f64], n: usize) -> [&[f64]; 3] {
    let (j0, rest) = jac[..3 * n].split_at(n);
    let (j1, j2) = rest.split_at(n);
    [j0, j1, j2]
}

/// Euclidean norm whose squares neither overflow nor underflow (hypot-style): the
/// plain `√Σx²` while the largest magnitude lies in `[1e-150, 1e150]`, else the
/// sum of squares of `x / max|x|`, times `max|x|`.
pub(crate) fn norm_n(v: &[f64]) -> f64 {
    let m = v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    if (1e-150..=1e150).contains(&m) {
        v.iter().map(|x| x * x).sum::<f64>().sqrt()
    } else if m == 0.0 || !m.is_finite() {
        m
    } else {
        m * v.iter().map(|x| (x / m) * (x / m)).sum::<f64>().sqrt()
    }
}
