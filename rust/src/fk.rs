//! Forward kinematics: tool pose, every frame, tool position, geometric Jacobian.
//!
//! One DH row is applied to the running frame `T_{i-1}` column by column, exploiting
//! the structure of `A_i` (a rotation about z, one about x, two translations)
//! instead of a general 4×4 product:
//!
//! * standard (paper, eq. of section 2.1): `A_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)`;
//! * modified (Craig, *Introduction to Robotics*, 3rd ed., eq. 3.6):
//!   `A_i = Rx(α_{i-1}) Tx(a_{i-1}) Rz(θ_i) Tz(d_i)`.
//!
//! The geometric Jacobian follows Siciliano et al., *Robotics: Modelling, Planning
//! and Control* (2009), eq. 3.30: a revolute joint about unit axis `z` through point
//! `o` contributes `(z × (p_n − o), z)`, a prismatic joint along `z` contributes
//! `(z, 0)`. In the standard convention joint `i` moves along `z_{i-1}` through
//! `o_{i-1}`; in the modified convention along `z_i` through `o_i`.

use crate::dh::{Chain, Convention, JointConst, JointKind};
use crate::error::{Error, Result};
use crate::par::map_rows;
use crate::trig::sincos;
use nalgebra::{Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion};

/// A rigid transform: rotation columns `x`, `y`, `z` and the `translation`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub x: [f64; 3],
    pub y: [f64; 3],
    pub z: [f64; 3],
    pub translation: [f64; 3],
}

impl Pose {
    /// The identity transform.
    pub const IDENTITY: Pose = Pose {
        x: [1.0, 0.0, 0.0],
        y: [0.0, 1.0, 0.0],
        z: [0.0, 0.0, 1.0],
        translation: [0.0, 0.0, 0.0],
    };

    /// The homogeneous 4×4 matrix.
    pub fn to_matrix(&self) -> Matrix4<f64> {
        let mut m = Matrix4::identity();
        for r in 0..3 {
            m[(r, 0)] = self.x[r];
            m[(r, 1)] = self.y[r];
            m[(r, 2)] = self.z[r];
            m[(r, 3)] = self.translation[r];
        }
        m
    }

    /// The rotation part as a 3×3 matrix.
    pub fn rotation(&self) -> Matrix3<f64> {
        Matrix3::from_columns(&[self.x.into(), self.y.into(), self.z.into()])
    }

    /// As an nalgebra isometry (the rotation is re-orthonormalised by the quaternion).
    pub fn to_isometry(&self) -> Isometry3<f64> {
        let rot = Rotation3::from_matrix_unchecked(self.rotation());
        Isometry3::from_parts(
            Translation3::from(self.translation),
            UnitQuaternion::from_rotation_matrix(&rot),
        )
    }

    /// Writes the homogeneous matrix row-major into `out[..16]`.
    #[inline]
    pub fn write_row_major(&self, out: &mut [f64]) {
        for r in 0..3 {
            out[4 * r] = self.x[r];
            out[4 * r + 1] = self.y[r];
            out[4 * r + 2] = self.z[r];
            out[4 * r + 3] = self.translation[r];
        }
        out[12] = 0.0;
        out[13] = 0.0;
        out[14] = 0.0;
        out[15] = 1.0;
    }
}

#[inline(always)]
pub(crate) fn lin2(a: f64, u: &[f64; 3], b: f64, v: &[f64; 3]) -> [f64; 3] {
    [
        a * u[0] + b * v[0],
        a * u[1] + b * v[1],
        a * u[2] + b * v[2],
    ]
}

#[inline(always)]
pub(crate) fn cross(u: &[f64; 3], v: &[f64; 3]) -> [f64; 3] {
    [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ]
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

/// `T_{i-1} A_i(q)`.
#[inline(always)]
fn step(p: &Pose, j: &JointConst, q: f64, convention: Convention) -> Pose {
    let (st, ct, d) = joint_trig(j, q);
    step_trig(p, j, (st, ct, d), convention)
}

/// `T_{i-1} A_i` from the joint's precomputed `(sin θ, cos θ, d)` (see
/// [`joint_trig`]), so that grid enumeration computes each sine once.
#[inline(always)]
pub(crate) fn step_trig(
    p: &Pose,
    j: &JointConst,
    (st, ct, d): (f64, f64, f64),
    convention: Convention,
) -> Pose {
    let t = &p.translation;
    match convention {
        Convention::Standard => {
            let x1 = lin2(ct, &p.x, st, &p.y);
            let y1 = lin2(-st, &p.x, ct, &p.y);
            Pose {
                x: x1,
                y: lin2(j.ca, &y1, j.sa, &p.z),
                z: lin2(-j.sa, &y1, j.ca, &p.z),
                translation: [
                    t[0] + d * p.z[0] + j.a * x1[0],
                    t[1] + d * p.z[1] + j.a * x1[1],
                    t[2] + d * p.z[2] + j.a * x1[2],
                ],
            }
        }
        Convention::Modified => {
            let y1 = lin2(j.ca, &p.y, j.sa, &p.z);
            let z1 = lin2(-j.sa, &p.y, j.ca, &p.z);
            Pose {
                x: lin2(ct, &p.x, st, &y1),
                y: lin2(-st, &p.x, ct, &y1),
                z: z1,
                translation: [
                    t[0] + j.a * p.x[0] + d * z1[0],
                    t[1] + j.a * p.x[1] + d * z1[1],
                    t[2] + j.a * p.x[2] + d * z1[2],
                ],
            }
        }
    }
}

/// `A_i(q) v` for a point `v` given in frame `i`.
#[inline(always)]
fn apply_joint(j: &JointConst, q: f64, v: [f64; 3], convention: Convention) -> [f64; 3] {
    let (st, ct, d) = joint_trig(j, q);
    match convention {
        Convention::Standard => {
            // Rz(θ) Tz(d) Tx(a) Rx(α) v
            let w0 = v[0] + j.a;
            let w1 = j.ca * v[1] - j.sa * v[2];
            let w2 = j.sa * v[1] + j.ca * v[2] + d;
            [ct * w0 - st * w1, st * w0 + ct * w1, w2]
        }
        Convention::Modified => {
            // Rx(α) Tx(a) Rz(θ) Tz(d) v
            let w0 = ct * v[0] - st * v[1] + j.a;
            let w1 = st * v[0] + ct * v[1];
            let w2 = v[2] + d;
            [w0, j.ca * w1 - j.sa * w2, j.sa * w1 + j.ca * w2]
        }
    }
}

impl Chain {
    /// Tool pose `T_n(q)`; `q` is not validated (any finite values).
    #[inline]
    pub fn fk_unchecked(&self, q: &[f64]) -> Pose {
        let conv = self.convention();
        self.consts
            .iter()
            .zip(q)
            .fold(Pose::IDENTITY, |p, (j, &qi)| step(&p, j, qi, conv))
    }

    /// Tool pose `T_n(q)` in the base frame.
    ///
    /// # Errors
    /// `q` of the wrong length or with a non-finite value.
    ///
    /// # Examples
    /// ```
    /// let arm = arm5dof::Chain::paper_arm();
    /// let t = arm.fk(&[0.0; 5]).unwrap();
    /// assert_eq!(t.translation, [0.0, 0.0, 18.0]);
    /// ```
    pub fn fk(&self, q: &[f64]) -> Result<Pose> {
        self.check_config(q, "q")?;
        Ok(self.fk_unchecked(q))
    }

    /// Every frame `T_0 = I, T_1, …, T_n` into `frames` (length `n + 1`).
    #[inline]
    pub fn frames_into(&self, q: &[f64], frames: &mut [Pose]) {
        let conv = self.convention();
        frames[0] = Pose::IDENTITY;
        for (i, (j, &qi)) in self.consts.iter().zip(q).enumerate() {
            frames[i + 1] = step(&frames[i], j, qi, conv);
        }
    }

    /// Every frame `T_0 = I, T_1, …, T_n` of configuration `q`.
    ///
    /// # Errors
    /// `q` of the wrong length or with a non-finite value.
    pub fn fk_frames(&self, q: &[f64]) -> Result<Vec<Pose>> {
        self.check_config(q, "q")?;
        let mut frames = vec![Pose::IDENTITY; self.dof() + 1];
        self.frames_into(q, &mut frames);
        Ok(frames)
    }

    /// Tool position only (`T_n`'s translation), the fast path: the tool origin is
    /// carried from the last frame to the base one joint at a time, three
    /// coordinates instead of a full frame.
    #[inline]
    pub fn position_unchecked(&self, q: &[f64]) -> [f64; 3] {
        let conv = self.convention();
        self.consts
            .iter()
            .zip(q)
            .rev()
            .fold([0.0; 3], |v, (j, &qi)| apply_joint(j, qi, v, conv))
    }

    /// Tool position in the base frame.
    ///
    /// # Errors
    /// `q` of the wrong length or with a non-finite value.
    pub fn position(&self, q: &[f64]) -> Result<[f64; 3]> {
        self.check_config(q, "q")?;
        Ok(self.position_unchecked(q))
    }

    /// Geometric Jacobian from precomputed frames (`frames_into`), written row-major
    /// into `out` (6 × n): rows 0–2 linear velocity, 3–5 angular velocity.
    #[inline]
    pub fn jacobian_from_frames(&self, frames: &[Pose], out: &mut [f64]) {
        let n = self.dof();
        let p = frames[n].translation;
        let modified = self.convention() == Convention::Modified;
        for (i, j) in self.consts.iter().enumerate() {
            let f = if modified { &frames[i + 1] } else { &frames[i] };
            let (lin, ang) = match j.kind {
                JointKind::Revolute => {
                    let o = f.translation;
                    let r = [p[0] - o[0], p[1] - o[1], p[2] - o[2]];
                    (cross(&f.z, &r), f.z)
                }
                JointKind::Prismatic => (f.z, [0.0; 3]),
            };
            for k in 0..3 {
                out[k * n + i] = lin[k];
                out[(k + 3) * n + i] = ang[k];
            }
        }
    }

    /// Geometric Jacobian (6 × n, row-major) in the base frame.
    ///
    /// # Errors
    /// `q` of the wrong length or with a non-finite value.
    pub fn jacobian(&self, q: &[f64]) -> Result<Vec<f64>> {
        let frames = self.fk_frames(q)?;
        let mut out = vec![0.0; 6 * self.dof()];
        self.jacobian_from_frames(&frames, &mut out);
        Ok(out)
    }

    /// Checks a row-major `(N, n)` batch: length a multiple of `n`, all finite.
    pub fn check_batch(&self, qs: &[f64], name: &'static str) -> Result<usize> {
        let n = self.dof();
        if qs.len() % n != 0 {
            return Err(Error::ConfigLength {
                name,
                expected: n,
                got: qs.len() % n,
            });
        }
        if let Some(k) = qs.iter().position(|x| !x.is_finite()) {
            return Err(Error::NonFiniteBatch {
                name,
                row: k / n,
                col: k % n,
                value: qs[k],
            });
        }
        Ok(qs.len() / n)
    }

    /// Batch tool poses: `qs` row-major (N, n), `out` row-major (N, 4, 4). Parallel.
    /// `qs` must have passed [`Chain::check_batch`].
    pub fn fk_batch(&self, qs: &[f64], out: &mut [f64]) {
        map_rows(qs, self.dof(), out, 16, |q, o| {
            self.fk_unchecked(q).write_row_major(o)
        });
    }

    /// Batch tool positions: `out` row-major (N, 3). Parallel.
    pub fn position_batch(&self, qs: &[f64], out: &mut [f64]) {
        map_rows(qs, self.dof(), out, 3, |q, o| {
            o.copy_from_slice(&self.position_unchecked(q))
        });
    }

    /// Batch frames: `out` row-major (N, n + 1, 4, 4). Parallel.
    pub fn frames_batch(&self, qs: &[f64], out: &mut [f64]) {
        let n = self.dof();
        map_rows(qs, n, out, 16 * (n + 1), |q, o| {
            let conv = self.convention();
            let mut p = Pose::IDENTITY;
            p.write_row_major(&mut o[..16]);
            for (i, (j, &qi)) in self.consts.iter().zip(q).enumerate() {
                p = step(&p, j, qi, conv);
                p.write_row_major(&mut o[16 * (i + 1)..16 * (i + 2)]);
            }
        });
    }

    /// Batch Jacobians: `out` row-major (N, 6, n). Parallel.
    pub fn jacobian_batch(&self, qs: &[f64], out: &mut [f64]) {
        let n = self.dof();
        map_rows(qs, n, out, 6 * n, |q, o| {
            // frames on the stack for chains of up to 31 joints, no allocation per row
            let mut stack = [Pose::IDENTITY; 32];
            let mut heap = Vec::new();
            let frames: &mut [Pose] = if n < stack.len() {
                &mut stack[..=n]
            } else {
                heap.resize(n + 1, Pose::IDENTITY);
                &mut heap
            };
            self.frames_into(q, frames);
            self.jacobian_from_frames(frames, o);
        });
    }

    /// Batch limit check: `out[k]` is whether row `k` lies within the limits.
    pub fn within_limits_batch(&self, qs: &[f64], tol: f64, out: &mut [bool]) {
        map_rows(qs, self.dof(), out, 1, |q, o| {
            o[0] = self.within_limits(q, tol)
        });
    }
}
