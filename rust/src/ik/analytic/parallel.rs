//! 6-joint chains with axes 2 ∥ 3 ∥ 4 (`= h`) and axes 5, 6 meeting (the UR
//! family; IK-Geo's `IK_3_parallel_2_intersecting`, Elias & Wen 2022,
//! section 5.3). Rotations about `h` keep `h`'s component, so
//! * `hᵀ R_1ᵀ (o_6(q) − o_1) = hᵀ (p_12 + p_23 + p_34 + p_45)` gives `q1`
//!   (subproblem 4),
//! * `hᵀ R_1ᵀ R_06 h_6 = hᵀ R_5 h_6` gives `q5` (subproblem 4),
//! * `R_6ᵀ R_5ᵀ h = R_06ᵀ R_1 h` gives `q6` (subproblem 1; singular when
//!   `R_5ᵀ h ∥ h_6`),
//! * the planar arm `R_2 (p_23 + R_3 p_34) = R_1ᵀ (o_6 − o_1) − p_12 − R_14 p_45`
//!   gives `q3` (subproblem 3) and `q2` (subproblem 1), and `q4` closes
//!   `q2 + q3 + q4`, the angle of `R_14 = R_1ᵀ R_06 R_6ᵀ R_5ᵀ` about `h`.

use super::detect::Kin;
use super::raw::{angle_about, RawSet};
use super::subproblems::{mul, mult, mulv, rot_cs, sp1, sp3, sp4, tmul, tmulv, wrap, M3, V3};

/// Every raw branch of the target `(r, p)` on `kin` (`o_5 = o_6`).
pub fn solve(kin: &Kin, r: &M3, p: &V3, out: &mut RawSet) {
    let h = &kin.h;
    let hh = h[1];
    let r06 = mult(r, &kin.m_rot);
    let o = &kin.o;
    let p16 = p - mulv(&r06, &(kin.m_pos - o[5])) - o[0];
    let (p12, p23, p34, p45) = (o[1] - o[0], o[2] - o[1], o[3] - o[2], o[4] - o[3]);
    let s1 = sp4(&hh, &p16, &(-h[0]), hh.dot(&(p12 + p23 + p34 + p45)));
    for (q1, cs1) in s1.each() {
        let r1 = rot_cs(&h[0], cs1);
        let s5 = sp4(&hh, &h[5], &h[4], hh.dot(&tmulv(&r1, &mulv(&r06, &h[5]))));
        for (q5, cs5) in s5.each() {
            let r5 = rot_cs(&h[4], cs5);
            let s6 = sp1(&tmulv(&r06, &mulv(&r1, &hh)), &tmulv(&r5, &hh), &h[5]);
            let q6 = s6.theta[0];
            // R_14 = R_1ᵀ R_06 (R_5 R_6)ᵀ
            let r14 = tmul(&r1, &mult(&r06, &mul(&r5, &rot_cs(&h[5], s6.cs[0]))));
            let q234 = angle_about(&hh, &r14);
            let d = tmulv(&r1, &p16) - p12 - mulv(&r14, &p45);
            let s3 = sp3(&p34, &(-p23), &h[2], d.norm());
            for (q3, cs3) in s3.each() {
                let v = p23 + mulv(&rot_cs(&h[2], cs3), &p34);
                let s2 = sp1(&v, &d, &h[1]);
                let q2 = s2.theta[0];
                let singular = s1.degenerate || s5.degenerate || s6.degenerate || s2.degenerate;
                out.push([q1, q2, q3, q234 - q2 - q3, q5, q6].map(wrap), singular);
            }
        }
    }
}
