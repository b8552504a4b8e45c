//! 6-joint chains with a spherical wrist (axes 4, 5, 6 meet at the wrist centre
//! `w`): the wrist centre's position fixes joints 1–3, the orientation the wrist
//! (Pieper 1968; IK-Geo's `IK_spherical_two_parallel` and
//! `IK_spherical_two_intersecting`, Elias & Wen 2022, section 5.2).
//!
//! With `p_ij = o_j − o_i` at `q = 0` and `R_i = rot(h_i, q_i)`:
//! `w(q) − o_1 = R_1 (p_12 + R_2 (p_23 + R_3 p_34))`, `p_34 = w − o_3`.

use super::detect::{Family, Kin};
use super::raw::{wrist, RawSet};
use super::subproblems::{mul, mult, mulv, rot_cs, sp1, sp2, sp3, sp4, tmul, tmulv, wrap, M3, V3};

/// Every raw branch of the target `(r, p)` (world frame) on `kin` (points at the
/// family's intersections), written into `out`.
pub fn solve(family: Family, kin: &Kin, r: &M3, p: &V3, out: &mut RawSet) {
    let h = &kin.h;
    let r06 = mult(r, &kin.m_rot);
    let w = kin.o[3];
    // the wrist centre of the target, from the first joint's point
    let p16 = p - mulv(&r06, &(kin.m_pos - w)) - kin.o[0];
    let (p12, p23, p34) = (kin.o[1] - kin.o[0], kin.o[2] - kin.o[1], w - kin.o[2]);
    // joints 1–3 as (θ, (cos θ, sin θ)), then the wrist
    type Joint = (f64, (f64, f64));
    let arm =
        |(q1, c1): Joint, (q2, c2): Joint, (q3, c3): Joint, singular: bool, out: &mut RawSet| {
            let r03 = mul(
                &mul(&rot_cs(&h[0], c1), &rot_cs(&h[1], c2)),
                &rot_cs(&h[2], c3),
            );
            wrist(h, &tmul(&r03, &r06), |q4, q5, q6, s| {
                out.push([q1, q2, q3, q4, q5, q6].map(wrap), singular || s);
            });
        };
    match family {
        Family::SphericalTwoParallel => {
            // h2 ∥ h3: hᵀ R_1ᵀ (w − o_1) = hᵀ (p_12 + p_23 + p_34) (subproblem 4)
            let hh = h[1];
            let s1 = sp4(&hh, &p16, &(-h[0]), hh.dot(&(p12 + p23 + p34)));
            for j1 in s1.each() {
                let d = tmulv(&rot_cs(&h[0], j1.1), &p16) - p12;
                let s3 = sp3(&p34, &(-p23), &h[2], d.norm());
                for j3 in s3.each() {
                    let v = p23 + mulv(&rot_cs(&h[2], j3.1), &p34);
                    let s2 = sp1(&v, &d, &h[1]);
                    let j2 = (s2.theta[0], s2.cs[0]);
                    arm(j1, j2, j3, s1.degenerate || s2.degenerate, out);
                }
            }
        }
        Family::SphericalTwoIntersecting => {
            // o_1 = o_2: ‖w − o_1‖ = ‖p_23 + R_3 p_34‖ (subproblem 3), then
            // R_1 R_2 v = w − o_1 (subproblem 2)
            let s3 = sp3(&p34, &(-p23), &h[2], p16.norm());
            for j3 in s3.each() {
                let v = p23 + mulv(&rot_cs(&h[2], j3.1), &p34);
                let Some(s) = sp2(&p16, &v, &(-h[0]), &h[1]) else {
                    continue;
                };
                for i in 0..s.count {
                    let (j1, j2) = ((s.theta1[i], s.cs1[i]), (s.theta2[i], s.cs2[i]));
                    arm(j1, j2, j3, s.degenerate, out);
                }
            }
        }
        Family::ThreeParallelTwoIntersecting => {}
    }
}
