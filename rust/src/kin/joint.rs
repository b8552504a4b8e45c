//! One joint's step of forward kinematics, per model (standard DH, modified DH,
//! general joint; formulas in [`crate::kin`]'s module documentation), the model
//! as a const generic, the [`by_model`] dispatch every kernel uses, and the
//! geometric Jacobian column of one joint.

use crate::math::{cross, lin2, sub, Pose, Real};
use crate::model::{JointConst, JointKind};
use crate::simd::trig::sincos;

/// The model as a const generic parameter of the kernels (see [`by_model`]).
pub(crate) const DH_STANDARD: u8 = 0;
pub(crate) const DH_MODIFIED: u8 = 1;
pub(crate) const GENERAL: u8 = 2;

/// Evaluates `$body` with the const `$m` set to the chain's model, one match arm
/// per model, so that each arm compiles to its own loop with the model known at
/// compile time (closures passed to the batch drivers included).
macro_rules! by_model {
    ($model:expr, $m:ident => $body:expr) => {
        match $model {
            $crate::model::Model::DhStandard => {
                const $m: u8 = $crate::kin::joint::DH_STANDARD;
                $body
            }
            $crate::model::Model::DhModified => {
                const $m: u8 = $crate::kin::joint::DH_MODIFIED;
                $body
            }
            $crate::model::Model::General => {
                const $m: u8 = $crate::kin::joint::GENERAL;
                $body
            }
        }
    };
}

/// `(sin θ, cos θ, d)` of one joint at joint value `q`.
#[inline(always)]
pub(crate) fn joint_trig(j: &JointConst, q: f64) -> (f64, f64, f64) {
    match j.kind {
        JointKind::Revolute => {
            let (s, c) = sincos(j.theta + q);
            (s, c, j.d)
        }
        JointKind::Prismatic => (j.st, j.ct, j.d + q),
    }
}

/// `F_{i-1} · A_i` for one DH row or general joint, from the joint's
/// `(sin θ, cos θ, d)` (see [`joint_trig`]), so that grid enumeration computes
/// each sine once.
#[inline(always)]
pub(crate) fn step_model<const M: u8>(p: &Pose, j: &JointConst, trig: (f64, f64, f64)) -> Pose {
    step_any::<M, f64>(p, j, trig)
}

/// [`step_model`] for any [`Real`]: on [`crate::math::Lanes`], `L` frames at
/// once with the scalar path's operations in every lane.
#[inline(always)]
pub(crate) fn step_any<const M: u8, R: Real>(
    p: &Pose<R>,
    j: &JointConst,
    (st, ct, d): (R, R, R),
) -> Pose<R> {
    let t = &p.translation;
    let (ca, sa, a) = (R::splat(j.ca), R::splat(j.sa), R::splat(j.a));
    match M {
        DH_STANDARD => {
            let x1 = lin2(ct, &p.x, st, &p.y);
            let y1 = lin2(-st, &p.x, ct, &p.y);
            Pose {
                x: x1,
                y: lin2(ca, &y1, sa, &p.z),
                z: lin2(-sa, &y1, ca, &p.z),
                translation: [
                    t[0] + d * p.z[0] + a * x1[0],
                    t[1] + d * p.z[1] + a * x1[1],
                    t[2] + d * p.z[2] + a * x1[2],
                ],
            }
        }
        DH_MODIFIED => {
            let y1 = lin2(ca, &p.y, sa, &p.z);
            let z1 = lin2(-sa, &p.y, ca, &p.z);
            Pose {
                x: lin2(ct, &p.x, st, &y1),
                y: lin2(-st, &p.x, ct, &y1),
                z: z1,
                translation: [
                    t[0] + a * p.x[0] + d * z1[0],
                    t[1] + a * p.x[1] + d * z1[1],
                    t[2] + a * p.x[2] + d * z1[2],
                ],
            }
        }
        _ => {
            let k = j.k.splat::<R>();
            // K Rz(θ) Tz(d): rotate K's first two columns, then map by F_{i-1}.
            let kx = lin2(ct, &k.x, st, &k.y);
            let ky = lin2(-st, &k.x, ct, &k.y);
            let kt = [
                k.translation[0] + d * k.z[0],
                k.translation[1] + d * k.z[1],
                k.translation[2] + d * k.z[2],
            ];
            Pose {
                x: p.rotate(&kx),
                y: p.rotate(&ky),
                z: p.rotate(&k.z),
                translation: p.apply(&kt),
            }
        }
    }
}

/// `A_i(q) v` for a point `v` given in frame `i`.
#[inline(always)]
pub(crate) fn apply_model<const M: u8>(j: &JointConst, q: f64, v: [f64; 3]) -> [f64; 3] {
    apply_trig::<M>(j, joint_trig(j, q), v)
}

/// `A_i v` from the joint's `(sin θ, cos θ, d)` (see [`joint_trig`]).
#[inline(always)]
pub(crate) fn apply_trig<const M: u8>(
    j: &JointConst,
    trig: (f64, f64, f64),
    v: [f64; 3],
) -> [f64; 3] {
    apply_any::<M, f64>(j, trig, v)
}

/// [`apply_trig`] for any [`Real`] (see [`step_any`]).
#[inline(always)]
pub(crate) fn apply_any<const M: u8, R: Real>(
    j: &JointConst,
    (st, ct, d): (R, R, R),
    v: [R; 3],
) -> [R; 3] {
    let (ca, sa, a) = (R::splat(j.ca), R::splat(j.sa), R::splat(j.a));
    match M {
        DH_STANDARD => {
            // Rz(θ) Tz(d) Tx(a) Rx(α) v
            let w0 = v[0] + a;
            let w1 = ca * v[1] - sa * v[2];
            let w2 = sa * v[1] + ca * v[2] + d;
            [ct * w0 - st * w1, st * w0 + ct * w1, w2]
        }
        DH_MODIFIED => {
            // Rx(α) Tx(a) Rz(θ) Tz(d) v
            let w0 = ct * v[0] - st * v[1] + a;
            let w1 = st * v[0] + ct * v[1];
            let w2 = v[2] + d;
            [w0, ca * w1 - sa * w2, sa * w1 + ca * w2]
        }
        _ => {
            j.k.splat::<R>()
                .apply(&[ct * v[0] - st * v[1], st * v[0] + ct * v[1], v[2] + d])
        }
    }
}

pub(crate) use by_model;

/// One column of the geometric Jacobian (Siciliano et al., *Robotics: Modelling,
/// Planning and Control*, 2009, eq. 3.30) at the tool point `p`: a revolute joint
/// about the unit axis `z` through the point `o` gives `(z × (p − o), z)`, a
/// prismatic joint along `z` gives `(z, 0)`.
#[inline(always)]
pub fn axis_column(
    kind: JointKind,
    z: &[f64; 3],
    o: &[f64; 3],
    p: &[f64; 3],
) -> ([f64; 3], [f64; 3]) {
    match kind {
        JointKind::Revolute => (cross(z, &sub(p, o)), *z),
        JointKind::Prismatic => (*z, [0.0; 3]),
    }
}

/// [`axis_column`] for an axis given as the direction `axis` through the point
/// `point` in the frame `f`.
#[inline(always)]
pub fn jacobian_column(
    kind: JointKind,
    f: &Pose,
    axis: &[f64; 3],
    point: &[f64; 3],
    p: &[f64; 3],
) -> ([f64; 3], [f64; 3]) {
    axis_column(kind, &f.rotate(axis), &f.apply(point), p)
}
