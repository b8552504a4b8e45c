//! 6-joint chains with a spherical wrist (axes 4, 5, 6 meet at the wrist centre
//! `w`): the wrist centre's position fixes joints 1–3, the orientation the wrist
//! (Pieper 1968; IK-Geo's `IK_spherical_two_parallel` and
//! `IK_spherical_two_intersecting`, Elias & Wen 2022, section 5.2).
//!
//! With `p_ij = o_j − o_i` at `q = 0` and `R_i = rot(h_i, q_i)`:
//! `w(q) − o_1 = R_1 (p_12 + R_2 (p_23 + R_3 p_34))`, `p_34 = w − o_3`.

use super::detect::{Family, Kin};
use super::raw::{each, wrist, RawSet};
use super::subproblems::{rot, sp1, sp2, sp3, sp4, wrap, M3, V3};

/// Every raw branch of the target `(r, p)` (world frame) on `kin` (points at the
/// family's intersections), written into `out`.
pub fn solve(family: Family, kin: &Kin, r: &M3, p: &V3, out: &mut RawSet) {
    let h = &kin.h;
    let r06 = r * kin.m_rot.transpose();
    let w = kin.o[3];
    // the wrist centre of the target, from the first joint's point
    let p16 = p - r06 * (kin.m_pos - w) - kin.o[0];
    let (p12, p23, p34) = (kin.o[1] - kin.o[0], kin.o[2] - kin.o[1], w - kin.o[2]);
    let arm = |q1: f64, q2: f64, q3: f64, singular: bool, out: &mut RawSet| {
        let r03 = rot(&h[0], q1) * rot(&h[1], q2) * rot(&h[2], q3);
        wrist(h, &(r03.transpose() * r06), |q4, q5, q6, s| {
            out.push([q1, q2, q3, q4, q5, q6].map(wrap), singular || s);
        });
    };
    match family {
        Family::SphericalTwoParallel => {
            // h2 ∥ h3: hᵀ R_1ᵀ (w − o_1) = hᵀ (p_12 + p_23 + p_34) (subproblem 4)
            let hh = h[1];
            let s1 = sp4(&hh, &p16, &(-h[0]), hh.dot(&(p12 + p23 + p34)));
            for &q1 in each(&s1) {
                let d = rot(&h[0], q1).transpose() * p16 - p12;
                let s3 = sp3(&p34, &(-p23), &h[2], d.norm());
                for &q3 in each(&s3) {
                    let v = p23 + rot(&h[2], q3) * p34;
                    let s2 = sp1(&v, &d, &h[1]);
                    arm(q1, s2.theta[0], q3, s1.degenerate || s2.degenerate, out);
                }
            }
        }
        Family::SphericalTwoIntersecting => {
            // o_1 = o_2: ‖w − o_1‖ = ‖p_23 + R_3 p_34‖ (subproblem 3), then
            // R_1 R_2 v = w − o_1 (subproblem 2)
            let s3 = sp3(&p34, &(-p23), &h[2], p16.norm());
            for &q3 in each(&s3) {
                let v = p23 + rot(&h[2], q3) * p34;
                let Some(s) = sp2(&p16, &v, &(-h[0]), &h[1]) else {
                    continue;
                };
                for i in 0..s.count {
                    arm(s.theta1[i], s.theta2[i], q3, s.degenerate, out);
                }
            }
        }
        Family::ThreeParallelTwoIntersecting => {}
    }
}
