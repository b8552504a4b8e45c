//! The Paden–Kahan subproblems 1–4 in the form of IK-Geo: A. J. Elias and
//! J. T. Wen, "IK-Geo: Unified robot inverse kinematics using subproblem
//! decomposition", Mechanism and Machine Theory 209 (2025) 105971
//! (arXiv:2211.05737, 2022), section 3; B. Paden, *Kinematics and control of robot
//! manipulators*, PhD thesis, UC Berkeley, 1985; R. M. Murray, Z. Li and
//! S. S. Sastry, *A mathematical introduction to robotic manipulation*, 1994,
//! section 3.3.
//!
//! Every axis `k` is a unit vector; `rot(k, θ)` is the rotation by `θ` about it
//! (Rodrigues' formula). Each subproblem returns its exact solutions when they
//! exist and otherwise the least-squares one, flagged (`exact = false`): the
//! callers polish and verify every candidate by FK, so a least-squares candidate
//! that is exact up to rounding (a tangent case) is kept and a far one dropped.
//! A *degenerate* subproblem (every `θ` solves it: the vector lies on the axis)
//! returns `θ = 0`, the representative of the continuum, flagged.

use nalgebra::{Matrix3, Vector3};

pub type V3 = Vector3<f64>;
pub type M3 = Matrix3<f64>;

/// Below this squared length a projection onto the plane normal to an axis is
/// taken as zero (the vector lies on the axis: a degenerate subproblem).
const DEGENERATE: f64 = 1e-20;

/// `a b`, written out so that it is inlined whatever the codegen units (the
/// generic product is a loop call when it is not); `tmul` is `aᵀ b`, `mult` is
/// `a bᵀ`, `mulv` is `a v`, `tmulv` is `aᵀ v`.
#[inline(always)]
pub fn mul(a: &M3, b: &M3) -> M3 {
    let e =
        |i: usize, j: usize| a[(i, 0)] * b[(0, j)] + a[(i, 1)] * b[(1, j)] + a[(i, 2)] * b[(2, j)];
    M3::new(
        e(0, 0),
        e(0, 1),
        e(0, 2),
        e(1, 0),
        e(1, 1),
        e(1, 2),
        e(2, 0),
        e(2, 1),
        e(2, 2),
    )
}

#[inline(always)]
pub fn tmul(a: &M3, b: &M3) -> M3 {
    let e =
        |i: usize, j: usize| a[(0, i)] * b[(0, j)] + a[(1, i)] * b[(1, j)] + a[(2, i)] * b[(2, j)];
    M3::new(
        e(0, 0),
        e(0, 1),
        e(0, 2),
        e(1, 0),
        e(1, 1),
        e(1, 2),
        e(2, 0),
        e(2, 1),
        e(2, 2),
    )
}

#[inline(always)]
pub fn mult(a: &M3, b: &M3) -> M3 {
    let e =
        |i: usize, j: usize| a[(i, 0)] * b[(j, 0)] + a[(i, 1)] * b[(j, 1)] + a[(i, 2)] * b[(j, 2)];
    M3::new(
        e(0, 0),
        e(0, 1),
        e(0, 2),
        e(1, 0),
        e(1, 1),
        e(1, 2),
        e(2, 0),
        e(2, 1),
        e(2, 2),
    )
}

#[inline(always)]
pub fn mulv(a: &M3, v: &V3) -> V3 {
    let e = |i: usize| a[(i, 0)] * v.x + a[(i, 1)] * v.y + a[(i, 2)] * v.z;
    V3::new(e(0), e(1), e(2))
}

#[inline(always)]
pub fn tmulv(a: &M3, v: &V3) -> V3 {
    let e = |i: usize| a[(0, i)] * v.x + a[(1, i)] * v.y + a[(2, i)] * v.z;
    V3::new(e(0), e(1), e(2))
}

/// `rot(k, θ)`, Rodrigues' formula, for a unit `k`.
#[inline]
pub fn rot(k: &V3, theta: f64) -> M3 {
    let (s, c) = theta.sin_cos();
    rot_cs(k, (c, s))
}

/// [`rot`] of the angle whose `(cos θ, sin θ)` is `cs` (as the subproblems
/// return it: no sine or cosine to evaluate).
#[inline]
pub fn rot_cs(k: &V3, cs: (f64, f64)) -> M3 {
    let (c, s) = cs;
    let v = 1.0 - c;
    let (x, y, z) = (k.x, k.y, k.z);
    M3::new(
        c + x * x * v,
        x * y * v - z * s,
        x * z * v + y * s,
        x * y * v + z * s,
        c + y * y * v,
        y * z * v - x * s,
        x * z * v - y * s,
        y * z * v + x * s,
        c + z * z * v,
    )
}

/// Up to two angles, with flags.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Angles {
    pub theta: [f64; 2],
    /// `(cos θ, sin θ)` of each angle, from the same geometry as `θ` (so that
    /// [`rot_cs`] needs no sine or cosine).
    pub cs: [(f64, f64); 2],
    /// How many of `theta` hold solutions (1 or 2).
    pub count: usize,
    /// Whether they solve the subproblem exactly (else: the least-squares angle).
    pub exact: bool,
    /// Whether every angle solves it (the returned one is `0`).
    pub degenerate: bool,
}

impl Angles {
    fn one(theta: f64, cs: (f64, f64), exact: bool, degenerate: bool) -> Self {
        Angles {
            theta: [theta, theta],
            cs: [cs, cs],
            count: 1,
            exact,
            degenerate,
        }
    }

    /// The angles found.
    pub fn as_slice(&self) -> &[f64] {
        &self.theta[..self.count]
    }

    /// The angles found with their `(cos θ, sin θ)`.
    pub fn each(&self) -> impl Iterator<Item = (f64, (f64, f64))> + '_ {
        self.theta.iter().copied().zip(self.cs).take(self.count)
    }
}

/// `(atan2(y, x), (cos, sin))` of the angle of the plane vector `(x, y)`; the
/// angle 0 for the zero vector.
#[inline]
fn angle_of(x: f64, y: f64) -> (f64, (f64, f64)) {
    let r = (x * x + y * y).sqrt();
    if r == 0.0 || !r.is_finite() {
        return (y.atan2(x), (1.0, 0.0));
    }
    (y.atan2(x), (x / r, y / r))
}

/// Subproblem 1: `θ` with `rot(k, θ) p1 = p2` (least squares: the angle between
/// the projections of `p1` and `p2` onto the plane normal to `k`). Degenerate when
/// `p1` or `p2` lies on the axis.
pub fn sp1(p1: &V3, p2: &V3, k: &V3) -> Angles {
    let a = p1 - k * k.dot(p1);
    let b = p2 - k * k.dot(p2);
    if a.norm_squared() <= DEGENERATE * p1.norm_squared().max(1.0)
        || b.norm_squared() <= DEGENERATE * p2.norm_squared().max(1.0)
    {
        return Angles::one(
            0.0,
            (1.0, 0.0),
            (p1 - p2).norm_squared() <= DEGENERATE,
            true,
        );
    }
    let (theta, cs) = angle_of(a.dot(&b), k.dot(&a.cross(&b)));
    let exact = (a.norm() - b.norm()).abs() <= 1e-9 * a.norm().max(b.norm())
        && (k.dot(p1) - k.dot(p2)).abs() <= 1e-9 * p1.norm().max(p2.norm()).max(1.0);
    Angles::one(theta, cs, exact, false)
}

/// Subproblem 4: `θ` with `hᵀ rot(k, θ) p = d` (`h` any vector; two solutions, one
/// at a tangency, else the least-squares one that brings `hᵀ rot(k, θ) p` nearest
/// `d`). Degenerate when the left side does not depend on `θ`.
pub fn sp4(h: &V3, p: &V3, k: &V3, d: f64) -> Angles {
    // hᵀ rot(k, θ) p = hᵀk kᵀp + cos θ hᵀ(p − k kᵀp) + sin θ hᵀ(k × p)
    let kp = k.cross(p);
    let a_c = h.dot(p) - h.dot(k) * k.dot(p);
    let a_s = h.dot(&kp);
    let b = d - h.dot(k) * k.dot(p);
    let r = (a_c * a_c + a_s * a_s).sqrt();
    let scale = h.norm() * p.norm();
    if r <= 1e-10 * scale.max(f64::MIN_POSITIVE) {
        return Angles::one(0.0, (1.0, 0.0), b.abs() <= 1e-10 * scale.max(1.0), true);
    }
    // θ = φ ± w with (cos φ, sin φ) = (a_c, a_s) / r and cos w = b / r
    let (cp, sp) = (a_c / r, a_s / r);
    let c = b / r;
    if c.abs() > 1.0 {
        let (x, y) = if c > 0.0 { (cp, sp) } else { (-cp, -sp) };
        return Angles::one(y.atan2(x), (x, y), false, false);
    }
    let sw = (1.0 - c * c).sqrt();
    let plus = (cp * c - sp * sw, sp * c + cp * sw);
    let minus = (cp * c + sp * sw, sp * c - cp * sw);
    Angles {
        theta: [wrap(plus.1.atan2(plus.0)), wrap(minus.1.atan2(minus.0))],
        cs: [plus, minus],
        count: if sw == 0.0 { 1 } else { 2 },
        exact: true,
        degenerate: false,
    }
}

/// Subproblem 3: `θ` with `‖rot(k, θ) p1 − p2‖ = d` (`d ≥ 0`), as subproblem 4:
/// `p2ᵀ rot(k, θ) p1 = (‖p1‖² + ‖p2‖² − d²) / 2`.
pub fn sp3(p1: &V3, p2: &V3, k: &V3, d: f64) -> Angles {
    sp4(
        p2,
        p1,
        k,
        0.5 * (p1.norm_squared() + p2.norm_squared() - d * d),
    )
}

/// Up to two angle pairs of subproblem 2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pairs {
    pub theta1: [f64; 2],
    pub theta2: [f64; 2],
    /// `(cos θ, sin θ)` of `theta1` and `theta2` (see [`Angles::cs`]).
    pub cs1: [(f64, f64); 2],
    pub cs2: [(f64, f64); 2],
    pub count: usize,
    pub exact: bool,
    /// Some pair's angle is arbitrary (a vector on its axis): its `0` is returned.
    pub degenerate: bool,
}

/// Subproblem 2: `(θ1, θ2)` with `rot(k1, θ1) p1 = rot(k2, θ2) p2` for
/// non-parallel `k1`, `k2`: the common vector `c` has `k1ᵀc = k1ᵀp1`,
/// `k2ᵀc = k2ᵀp2` and `‖c‖ = ‖p1‖` (Murray, Li & Sastry, section 3.3.2), so
/// `c = α k1 + β k2 ± γ k1 × k2`; then subproblem 1 on each side. Least squares
/// (`γ = 0`) when the circles do not meet. `None` when `k1 ∥ k2`.
pub fn sp2(p1: &V3, p2: &V3, k1: &V3, k2: &V3) -> Option<Pairs> {
    let kk = k1.dot(k2);
    let n = k1.cross(k2);
    let n2 = n.norm_squared();
    if n2 <= 1e-18 {
        return None;
    }
    let (a, b) = (k1.dot(p1), k2.dot(p2));
    let alpha = (a - kk * b) / n2;
    let beta = (b - kk * a) / n2;
    let len2 = 0.5 * (p1.norm_squared() + p2.norm_squared());
    let base = k1 * alpha + k2 * beta;
    let g2 = (len2 - base.norm_squared()) / n2;
    let (gammas, count, exact) = if g2 >= 0.0 {
        let g = g2.sqrt();
        ([g, -g], if g == 0.0 { 1 } else { 2 }, true)
    } else {
        ([0.0, 0.0], 1, false)
    };
    let mut out = Pairs {
        theta1: [0.0; 2],
        theta2: [0.0; 2],
        cs1: [(1.0, 0.0); 2],
        cs2: [(1.0, 0.0); 2],
        count,
        exact,
        degenerate: false,
    };
    for (i, g) in gammas.iter().take(count).enumerate() {
        let c = base + n * *g;
        let s1 = sp1(p1, &c, k1);
        let s2 = sp1(p2, &c, k2);
        out.theta1[i] = s1.theta[0];
        out.theta2[i] = s2.theta[0];
        out.cs1[i] = s1.cs[0];
        out.cs2[i] = s2.cs[0];
        out.degenerate |= s1.degenerate || s2.degenerate;
    }
    Some(out)
}

/// `x` in `(−π, π]`.
pub fn wrap(x: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if -PI < x && x <= PI {
        return x;
    }
    let y = x - TAU * (x / TAU).round();
    if y <= -PI {
        y + TAU
    } else {
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::SplitMix64;

    fn unit(rng: &mut SplitMix64) -> V3 {
        loop {
            let v = V3::new(
                2.0 * rng.next_f64() - 1.0,
                2.0 * rng.next_f64() - 1.0,
                2.0 * rng.next_f64() - 1.0,
            );
            if v.norm() > 0.1 && v.norm() < 1.0 {
                return v.normalize();
            }
        }
    }

    fn vec(rng: &mut SplitMix64) -> V3 {
        unit(rng) * (0.2 + 2.0 * rng.next_f64())
    }

    fn angle(rng: &mut SplitMix64) -> f64 {
        (2.0 * rng.next_f64() - 1.0) * std::f64::consts::PI
    }

    /// Whether `want` is among `got` (modulo 2π).
    fn has(got: &[f64], want: f64) -> bool {
        got.iter().any(|g| wrap(g - want).abs() < 1e-8)
    }

    #[test]
    fn sp1_recovers_the_angle() {
        let mut rng = SplitMix64(1);
        for _ in 0..1000 {
            let (k, p, t) = (unit(&mut rng), vec(&mut rng), angle(&mut rng));
            let s = sp1(&p, &(rot(&k, t) * p), &k);
            assert!(s.exact && !s.degenerate && has(s.as_slice(), t));
        }
    }

    #[test]
    fn cosines_and_sines_are_those_of_the_angles() {
        let mut rng = SplitMix64(4);
        let close = |a: &Angles| {
            a.each()
                .all(|(t, (c, s))| (c - t.cos()).abs() < 1e-12 && (s - t.sin()).abs() < 1e-12)
        };
        for _ in 0..1000 {
            let (k, h, p, t) = (
                unit(&mut rng),
                vec(&mut rng),
                vec(&mut rng),
                angle(&mut rng),
            );
            let d = h.dot(&(rot(&k, t) * p)) + 0.5 * (rng.next_f64() - 0.5);
            assert!(close(&sp4(&h, &p, &k, d)), "sp4");
            assert!(close(&sp1(&p, &h, &k)), "sp1");
            if let Some(s) = sp2(&p, &h, &k, &unit(&mut rng)) {
                for i in 0..s.count {
                    let (c1, c2) = (s.cs1[i], s.cs2[i]);
                    assert!((c1.0 - s.theta1[i].cos()).abs() < 1e-12);
                    assert!((c2.1 - s.theta2[i].sin()).abs() < 1e-12);
                }
            }
        }
    }

    #[test]
    fn sp1_on_the_axis_is_degenerate() {
        let k = V3::z();
        let s = sp1(&(k * 2.0), &(k * 2.0), &k);
        assert!(s.degenerate && s.exact && s.theta[0] == 0.0);
    }

    #[test]
    fn sp4_and_sp3_recover_the_angle() {
        let mut rng = SplitMix64(2);
        for _ in 0..1000 {
            let (k, h, p, t) = (
                unit(&mut rng),
                vec(&mut rng),
                vec(&mut rng),
                angle(&mut rng),
            );
            let d = h.dot(&(rot(&k, t) * p));
            let s = sp4(&h, &p, &k, d);
            assert!(s.exact && has(s.as_slice(), t), "sp4 {s:?} {t}");
            for th in s.as_slice() {
                assert!((h.dot(&(rot(&k, *th) * p)) - d).abs() < 1e-9);
            }
            let p2 = vec(&mut rng);
            let dist = (rot(&k, t) * p - p2).norm();
            let s = sp3(&p, &p2, &k, dist);
            assert!(s.exact && has(s.as_slice(), t), "sp3 {s:?} {t}");
        }
    }

    #[test]
    fn sp4_without_solution_is_least_squares() {
        let (k, h, p) = (V3::z(), V3::x(), V3::x());
        let s = sp4(&h, &p, &k, 2.0);
        assert!(!s.exact && s.count == 1 && s.theta[0].abs() < 1e-12);
        let s = sp4(&h, &p, &k, -2.0);
        assert!(!s.exact && (s.theta[0].abs() - std::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn sp2_recovers_both_angles() {
        let mut rng = SplitMix64(3);
        for _ in 0..1000 {
            let (k1, k2, p2) = (unit(&mut rng), unit(&mut rng), vec(&mut rng));
            let (t1, t2) = (angle(&mut rng), angle(&mut rng));
            // rot(k1, t1) p1 = rot(k2, t2) p2
            let p1 = rot(&k1, -t1) * rot(&k2, t2) * p2;
            let s = sp2(&p1, &p2, &k1, &k2).unwrap();
            assert!(s.exact);
            let found = (0..s.count).any(|i| {
                wrap(s.theta1[i] - t1).abs() < 1e-7 && wrap(s.theta2[i] - t2).abs() < 1e-7
            });
            assert!(found, "{s:?} {t1} {t2}");
            for i in 0..s.count {
                let e = rot(&k1, s.theta1[i]) * p1 - rot(&k2, s.theta2[i]) * p2;
                assert!(e.norm() < 1e-8);
            }
        }
    }

    #[test]
    fn sp2_of_parallel_axes_is_none() {
        assert!(sp2(&V3::x(), &V3::y(), &V3::z(), &V3::z()).is_none());
    }

    #[test]
    fn wrap_lands_in_the_half_open_interval() {
        use std::f64::consts::PI;
        assert_eq!(wrap(PI), PI);
        assert_eq!(wrap(-PI), PI);
        assert!((wrap(3.0 * PI + 0.5) - (-PI + 0.5)).abs() < 1e-12);
    }
}
