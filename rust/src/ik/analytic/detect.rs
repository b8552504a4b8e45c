//! Which closed-form decomposition a chain admits, from its joint axes.
//!
//! The chain is read in product-of-exponentials form at the zero configuration
//! (Murray, Li & Sastry 1994, section 3.2): the world-frame unit axis `h_i` of
//! each joint, a point `o_i` on it, and the tool pose `M` at `q = 0` (base and
//! tool transforms included), so that `T(q) = e^{ξ_1 q_1} ⋯ e^{ξ_n q_n} M` for
//! DH and general chains alike. The decompositions are the closed-form cases of
//! IK-Geo (Elias & Wen 2022, section 5) that EAIK detects from the axes
//! (Ostermeier, Külz and Althoff, "Automatic geometric decomposition for analytical
//! inverse kinematics", IEEE RA-L 2025, arXiv:2409.14815): a spherical wrist with
//! two parallel or two intersecting axes before it, and three parallel axes with
//! the last two intersecting (the UR family); each also for the chain reversed
//! (base and tool swapped: the same structure at the other end). A 7-joint chain
//! is decomposable when locking one joint leaves a decomposable 6-joint chain
//! whatever the locked value.
//!
//! Axes are parallel when `‖h_i × h_j‖ ≤ 1e-9` and intersect when their distance
//! is at most `1e-9 ·` the arm's length scale: numerical noise of the model passes,
//! an axis off by `1e-6` does not (that arm is solved numerically).

use super::subproblems::{rot, M3, V3};
use crate::kin::Pose;
use crate::model::{Chain, JointKind};

/// Tolerance of the parallel and intersection tests (relative).
pub const AXIS_TOL: f64 = 1e-9;

/// A closed-form case, named as in IK-Geo.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Family {
    /// Axes 4, 5, 6 meet (a spherical wrist) and axes 2 ∥ 3 (Puma, IRB, KR).
    SphericalTwoParallel,
    /// Axes 4, 5, 6 meet and axes 1, 2 meet.
    SphericalTwoIntersecting,
    /// Axes 2 ∥ 3 ∥ 4 and axes 5, 6 meet (UR).
    ThreeParallelTwoIntersecting,
}

impl Family {
    /// The family's name (IK-Geo's solver names).
    pub fn name(self) -> &'static str {
        match self {
            Family::SphericalTwoParallel => "spherical_two_parallel",
            Family::SphericalTwoIntersecting => "spherical_two_intersecting",
            Family::ThreeParallelTwoIntersecting => "three_parallel_two_intersecting",
        }
    }
}

/// A chain of revolute joints at the zero configuration: unit axes `h`, a point
/// `o` on each, and the tool pose `m` (rotation, position), all in the world frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Kin {
    pub h: Vec<V3>,
    pub o: Vec<V3>,
    pub m_rot: M3,
    pub m_pos: V3,
}

/// `pose` as (rotation, position).
pub fn pose_parts(p: &Pose) -> (M3, V3) {
    let c = |v: [f64; 3]| V3::new(v[0], v[1], v[2]);
    (
        M3::from_columns(&[c(p.x), c(p.y), c(p.z)]),
        c(p.translation),
    )
}

impl Kin {
    /// The chain's kinematics at `q = 0`; `None` when a joint is prismatic or
    /// coupled (mimic joints: one value of `q` moves several joints).
    pub fn of(chain: &Chain) -> Option<Kin> {
        if chain.has_coupling()
            || chain
                .joint_kinds()
                .iter()
                .any(|k| *k != JointKind::Revolute)
        {
            return None;
        }
        let n = chain.dof();
        let mut frames = vec![Pose::IDENTITY; n + 1];
        chain.frames_into(&vec![0.0; n], &mut frames);
        let (mut h, mut o) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for i in 0..n {
            let f = &frames[chain.jac_frame(i)];
            let a = f.rotate(&chain.jac_axis()[i]);
            let p = f.apply(&chain.jac_point()[i]);
            h.push(V3::new(a[0], a[1], a[2]).normalize());
            o.push(V3::new(p[0], p[1], p[2]));
        }
        let (m_rot, m_pos) = pose_parts(&frames[n]);
        Some(Kin { h, o, m_rot, m_pos })
    }

    pub fn dof(&self) -> usize {
        self.h.len()
    }

    /// The length scale of the tests: the largest distance of a point or the tool
    /// from the world origin, at least 1.
    pub fn scale(&self) -> f64 {
        self.o
            .iter()
            .map(|p| p.norm())
            .fold(self.m_pos.norm(), f64::max)
            .max(1.0)
    }

    /// The chain reversed: `T⁻¹ = e^{ξ'_n (−q_n)} ⋯ e^{ξ'_1 (−q_1)} M⁻¹` with the
    /// axes moved into the tool frame at `q = 0`; joint `k` of the reversed chain
    /// is joint `n − 1 − k` here, its axis negated so that its angle is the same.
    pub fn reversed(&self) -> Kin {
        let rt = self.m_rot.transpose();
        let inv = |p: &V3| rt * (p - self.m_pos);
        Kin {
            h: self.h.iter().rev().map(|h| -(rt * h)).collect(),
            o: self.o.iter().rev().map(inv).collect(),
            m_rot: rt,
            m_pos: -(rt * self.m_pos),
        }
    }

    /// This chain with joint `j` locked at `theta`: the joints after it and the
    /// tool moved by its rotation, joint `j` removed.
    pub fn locked(&self, j: usize, theta: f64) -> Kin {
        let r = rot(&self.h[j], theta);
        let c = self.o[j];
        let mv = |p: &V3| c + r * (p - c);
        let mut out = Kin {
            h: Vec::with_capacity(self.dof() - 1),
            o: Vec::with_capacity(self.dof() - 1),
            m_rot: r * self.m_rot,
            m_pos: mv(&self.m_pos),
        };
        for i in 0..self.dof() {
            if i < j {
                out.h.push(self.h[i]);
                out.o.push(self.o[i]);
            } else if i > j {
                out.h.push(r * self.h[i]);
                out.o.push(mv(&self.o[i]));
            }
        }
        out
    }

    pub fn parallel(&self, i: usize, j: usize) -> bool {
        self.h[i].cross(&self.h[j]).norm() <= AXIS_TOL
    }

    /// The point where axes `i` and `j` meet (midpoint of the common normal), or
    /// `None` when they are parallel or farther apart than the tolerance.
    pub fn meet(&self, i: usize, j: usize) -> Option<V3> {
        if self.parallel(i, j) {
            return None;
        }
        let (hi, hj) = (self.h[i], self.h[j]);
        let w = self.o[i] - self.o[j];
        let b = hi.dot(&hj);
        let den = 1.0 - b * b;
        let (d, e) = (hi.dot(&w), hj.dot(&w));
        let si = (b * e - d) / den;
        let sj = (e - b * d) / den;
        let pi = self.o[i] + hi * si;
        let pj = self.o[j] + hj * sj;
        ((pi - pj).norm() <= AXIS_TOL * self.scale()).then(|| 0.5 * (pi + pj))
    }

    /// The point where axes `i`, `j`, `k` meet: where two of them that are not
    /// parallel meet, on the third (which may be parallel to one of them, as the
    /// wrist's first and last axes at a wrist singularity).
    pub fn meet3(&self, i: usize, j: usize, k: usize) -> Option<V3> {
        let (p, other) = [(i, j, k), (j, k, i), (i, k, j)]
            .iter()
            .find_map(|&(a, b, c)| self.meet(a, b).map(|p| (p, c)))?;
        let v = p - self.o[other];
        let d = v - self.h[other] * self.h[other].dot(&v);
        (d.norm() <= AXIS_TOL * self.scale()).then_some(p)
    }

    /// The family of this 6-joint chain read forwards, with the chain whose points
    /// sit at the intersections the family's solver relies on.
    pub fn family(&self) -> Option<(Family, Kin)> {
        if self.dof() != 6 {
            return None;
        }
        let mut k = self.clone();
        if let Some(w) = self.meet3(3, 4, 5) {
            for i in 3..6 {
                k.o[i] = w;
            }
            if self.parallel(1, 2) && !self.parallel(0, 1) {
                return Some((Family::SphericalTwoParallel, k));
            }
            if let Some(s) = self.meet(0, 1) {
                k.o[0] = s;
                k.o[1] = s;
                return Some((Family::SphericalTwoIntersecting, k));
            }
        }
        let three = self.parallel(1, 2) && self.parallel(2, 3) && !self.parallel(0, 1);
        if three && !self.parallel(3, 4) {
            if let Some(s) = self.meet(4, 5) {
                k.o[4] = s;
                k.o[5] = s;
                return Some((Family::ThreeParallelTwoIntersecting, k));
            }
        }
        None
    }
}

/// How a 6-joint chain is solved: the family, whether on the reversed chain, and
/// that chain with its points at the family's intersections.
#[derive(Debug, Clone, PartialEq)]
pub struct Decomposition {
    pub family: Family,
    pub reversed: bool,
    pub kin: Kin,
}

/// The decomposition of a 6-joint chain: forwards first, then reversed.
pub fn decompose6(kin: &Kin) -> Option<Decomposition> {
    if let Some((family, k)) = kin.family() {
        return Some(Decomposition {
            family,
            reversed: false,
            kin: k,
        });
    }
    kin.reversed().family().map(|(family, k)| Decomposition {
        family,
        reversed: true,
        kin: k,
    })
}

/// Two locked values at which a 7-joint decomposition must hold (any two values
/// away from the special ones where axes line up by chance).
const PROBE: [f64; 2] = [0.4137, -1.9071];

/// The joint of a 7-joint chain to lock (the redundancy parameter) and the family
/// the rest has whatever the locked value: the first joint that works.
pub fn decompose7(kin: &Kin) -> Option<(usize, Family, bool)> {
    if kin.dof() != 7 {
        return None;
    }
    (0..7).find_map(|j| {
        let a = decompose6(&kin.locked(j, PROBE[0]))?;
        let b = decompose6(&kin.locked(j, PROBE[1]))?;
        (a.family == b.family && a.reversed == b.reversed).then_some((j, a.family, a.reversed))
    })
}
