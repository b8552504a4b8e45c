//! The raw branches of a 6-joint closed form: angles in `(−π, π]`, before the
//! limits, the polish and the check by FK.

use super::subproblems::{mul, mulv, rot_cs, sp1, sp2, tmul, M3, V3};

/// At most this many branches (three binary choices).
pub const MAX_RAW: usize = 8;

/// Raw branches in a fixed buffer (no allocation).
#[derive(Debug, Clone, Copy)]
pub struct RawSet {
    pub q: [[f64; 6]; MAX_RAW],
    /// A subproblem on the way had a continuum of solutions (a singular pose):
    /// this branch is one representative.
    pub singular: [bool; MAX_RAW],
    pub len: usize,
}

impl Default for RawSet {
    fn default() -> Self {
        RawSet {
            q: [[0.0; 6]; MAX_RAW],
            singular: [false; MAX_RAW],
            len: 0,
        }
    }
}

impl RawSet {
    pub fn push(&mut self, q: [f64; 6], singular: bool) {
        if self.len < MAX_RAW {
            self.q[self.len] = q;
            self.singular[self.len] = singular;
            self.len += 1;
        }
    }

    pub fn clear(&mut self) {
        self.len = 0;
    }
}

/// A unit vector normal to the unit `k`.
pub fn normal_to(k: &V3) -> V3 {
    let a = if k.x.abs() < 0.9 { V3::x() } else { V3::y() };
    (a - k * k.dot(&a)).normalize()
}

/// `θ` of the rotation `r` about the unit `k` (`r = rot(k, θ)` up to the noise
/// of a near-decomposition): subproblem 1 on a vector normal to `k`.
pub fn angle_about(k: &V3, r: &M3) -> f64 {
    let x = normal_to(k);
    sp1(&x, &mulv(r, &x), k).theta[0]
}

/// The spherical wrist: every `(q4, q5, q6)` with `rot(h4, q4) rot(h5, q5)
/// rot(h6, q6) = r36`; IK-Geo's subproblem 2 on `h6`, then subproblem 1.
/// Calls `emit(q4, q5, q6, singular)` per branch (two, one at `q5` singular).
pub fn wrist(h: &[V3], r36: &M3, mut emit: impl FnMut(f64, f64, f64, bool)) {
    let (h4, h5, h6) = (h[3], h[4], h[5]);
    let Some(s) = sp2(&mulv(r36, &h6), &h6, &(-h4), &h5) else {
        return;
    };
    for i in 0..s.count {
        let (q4, q5) = (s.theta1[i], s.theta2[i]);
        let r6 = tmul(&mul(&rot_cs(&h4, s.cs1[i]), &rot_cs(&h5, s.cs2[i])), r36);
        emit(q4, q5, angle_about(&h6, &r6), s.degenerate);
    }
}
