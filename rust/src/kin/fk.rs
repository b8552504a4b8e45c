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
//!
//! A general joint (see [`Chain::general`]) is evaluated in a basis that puts its
//! axis on z: `F_i = F_{i-1} · K_i · Rz(q)` (revolute) or `· Tz(q)` (prismatic),
//! with the constant `K_i` computed when the chain is built, one rigid product and
//! a rotation about z per joint. The frame reported for joint `i` is the URDF link
//! frame `F_i · S_iᵀ`; the last reported frame is the tool, `F_n · (tip · tool)`.
//! Every chain starts from its base transform.

use crate::error::{Error, Result};
use crate::kin::batch::{Batch, Fk, Position, RowKernel, Stores};
use crate::kin::joint::{
    apply_model, axis_column, by_model, jacobian_column, joint_trig, step_model,
};
use crate::math::Real;
use crate::model::{Chain, JointConst};
use crate::par::{first_non_finite, map_chunks, map_chunks_finite, map_rows};
use crate::simd;

pub use crate::math::Pose;

impl Chain {
    /// `F_{i-1} A_i` from the joint's precomputed `(sin θ, cos θ, d)`, in the
    /// evaluation frames (see the module documentation).
    #[inline(always)]
    pub(crate) fn step_trig(&self, i: usize, p: &Pose, trig: (f64, f64, f64)) -> Pose {
        by_model!(self.model, M => step_model::<M>(p, &self.consts[i], trig))
    }

    /// The frame reported for joint `i` (frame `i + 1`) from evaluation frame `f`:
    /// the tool pose for the last joint.
    #[inline(always)]
    pub(crate) fn reported(&self, i: usize, f: &Pose) -> Pose {
        if i + 1 == self.joint_count() {
            self.finish(f)
        } else if let Some(c) = self.links.get(i).and_then(|l| l.corr.as_ref()) {
            f.compose(c)
        } else {
            *f
        }
    }

    /// The tool pose from the last evaluation frame.
    #[inline(always)]
    pub(crate) fn finish<R: Real>(&self, f: &Pose<R>) -> Pose<R> {
        match &self.post {
            Some(t) => f.compose(&t.splat()),
            None => *f,
        }
    }

    /// The tool point in the last evaluation frame.
    #[inline(always)]
    pub(crate) fn tool_point(&self) -> [f64; 3] {
        self.post.map_or([0.0; 3], |t| t.translation)
    }

    /// Jacobian column of joint `i` (of the full joint vector) from its
    /// evaluation frame `f` (`F_{jac_frame(i)}`): the axis is `f`'s z through
    /// `f`'s origin.
    #[inline(always)]
    pub(crate) fn eval_column(&self, i: usize, f: &Pose, p: &[f64; 3]) -> ([f64; 3], [f64; 3]) {
        axis_column(self.consts[i].kind, &f.z, &f.translation, p)
    }

    /// Jacobian column of joint `i` of the full joint vector at the tool point
    /// `p` from the frames of [`Chain::frames_into`]: (linear, angular) velocity
    /// per unit joint speed.
    #[inline(always)]
    pub fn jacobian_column(&self, i: usize, frames: &[Pose], p: &[f64; 3]) -> ([f64; 3], [f64; 3]) {
        jacobian_column(
            self.consts[i].kind,
            &frames[self.jac_frame(i)],
            &self.jac_axis()[i],
            &self.jac_point()[i],
            p,
        )
    }

    #[inline(always)]
    fn fk_model<const M: u8>(&self, q: &[f64]) -> Pose {
        let step =
            |p: Pose, (j, &qi): (&JointConst, &f64)| step_model::<M>(&p, j, joint_trig(j, qi));
        let f = match &self.pre {
            None => self.consts.iter().zip(q).fold(Pose::IDENTITY, step),
            Some(b) => self.consts.iter().zip(q).fold(*b, step),
        };
        self.finish(&f)
    }

    #[inline(always)]
    fn position_model<const M: u8>(&self, q: &[f64]) -> [f64; 3] {
        let v = self
            .consts
            .iter()
            .zip(q)
            .rev()
            .fold(self.tool_point(), |v, (j, &qi)| apply_model::<M>(j, qi, v));
        match &self.pre {
            Some(b) => b.apply(&v),
            None => v,
        }
    }

    #[inline(always)]
    fn frames_model<const M: u8>(&self, q: &[f64], mut visit: impl FnMut(usize, &Pose)) {
        let mut f = self.base();
        visit(0, &f);
        for (i, (j, &qi)) in self.consts.iter().zip(q).enumerate() {
            f = step_model::<M>(&f, j, joint_trig(j, qi));
            visit(i + 1, &self.reported(i, &f));
        }
    }

    /// Tool pose `base · A_1(q_1) ⋯ A_n(q_n) · tool`; `q` is not validated (any
    /// finite values).
    #[inline]
    pub fn fk_unchecked(&self, q: &[f64]) -> Pose {
        self.with_joint_values(q, |q| self.fk_full(q))
    }

    /// [`Chain::fk_unchecked`] of the full joint vector.
    #[inline(always)]
    pub(crate) fn fk_full(&self, q: &[f64]) -> Pose {
        by_model!(self.model, M => self.fk_model::<M>(q))
    }

    /// Tool pose in the world frame (the base and tool transforms included).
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

    /// Every frame into `frames` (length `m + 1`, `m` = [`Chain::joint_count`]):
    /// `T_0` the base, `T_i` the frame of joint `i` (the DH frame, or the URDF
    /// child link of joint `i`; coupled joints included), and `T_m` the tool pose
    /// (equal to [`Chain::fk_unchecked`]).
    #[inline]
    pub fn frames_into(&self, q: &[f64], frames: &mut [Pose]) {
        let visit = |i: usize, f: &Pose| frames[i] = *f;
        self.with_joint_values(
            q,
            |q| by_model!(self.model, M => self.frames_model::<M>(q, visit)),
        )
    }

    /// Every frame `T_0 … T_n` of configuration `q` (see [`Chain::frames_into`]).
    ///
    /// # Errors
    /// `q` of the wrong length or with a non-finite value.
    pub fn fk_frames(&self, q: &[f64]) -> Result<Vec<Pose>> {
        self.check_config(q, "q")?;
        let mut frames = vec![Pose::IDENTITY; self.joint_count() + 1];
        self.frames_into(q, &mut frames);
        Ok(frames)
    }

    /// Tool position only, the fast path: the tool point is carried from the last
    /// frame to the base one joint at a time, three coordinates instead of a frame.
    #[inline]
    pub fn position_unchecked(&self, q: &[f64]) -> [f64; 3] {
        self.with_joint_values(q, |q| self.position_full(q))
    }

    /// [`Chain::position_unchecked`] of the full joint vector.
    #[inline(always)]
    pub(crate) fn position_full(&self, q: &[f64]) -> [f64; 3] {
        by_model!(self.model, M => self.position_model::<M>(q))
    }

    /// Tool position in the world frame.
    ///
    /// # Errors
    /// `q` of the wrong length or with a non-finite value.
    pub fn position(&self, q: &[f64]) -> Result<[f64; 3]> {
        self.check_config(q, "q")?;
        Ok(self.position_unchecked(q))
    }

    /// Geometric Jacobian at the tool point in the world frame, from the frames of
    /// [`Chain::frames_into`], written row-major into `out` (6 × n): rows 0–2
    /// linear velocity, 3–5 angular velocity. With coupled joints, column `i` is
    /// the sum of the columns of the joints that follow `q[i]`, each times its
    /// multiplier (the chain rule through `multiplier · q[i] + offset`).
    #[inline]
    pub fn jacobian_from_frames(&self, frames: &[Pose], out: &mut [f64]) {
        let n = self.dof();
        let Some(coupling) = &self.coupling() else {
            let p = frames[n].translation;
            for i in 0..n {
                let (lin, ang) = self.jacobian_column(i, frames, &p);
                for k in 0..3 {
                    out[k * n + i] = lin[k];
                    out[(k + 3) * n + i] = ang[k];
                }
            }
            return;
        };
        let p = frames[self.joint_count()].translation;
        out[..6 * n].fill(0.0);
        for (j, c) in coupling.iter().enumerate() {
            let (lin, ang) = self.jacobian_column(j, frames, &p);
            let (i, w) = (c.source, c.multiplier);
            for k in 0..3 {
                out[k * n + i] += w * lin[k];
                out[(k + 3) * n + i] += w * ang[k];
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
        let rows = self.batch_rows(qs, name)?;
        match first_non_finite(qs) {
            Some(k) => Err(self.non_finite(qs, k, name)),
            None => Ok(rows),
        }
    }

    /// The number of rows of a row-major `(N, n)` batch, or the error of a length
    /// that is not a multiple of `n`.
    fn batch_rows(&self, qs: &[f64], name: &'static str) -> Result<usize> {
        let n = self.dof();
        if !qs.len().is_multiple_of(n) {
            return Err(Error::ConfigLength {
                name,
                expected: n,
                got: qs.len() % n,
            });
        }
        Ok(qs.len() / n)
    }

    /// The error of the non-finite value `qs[k]` of a batch.
    fn non_finite(&self, qs: &[f64], k: usize, name: &'static str) -> Error {
        let n = self.dof();
        Error::NonFiniteBatch {
            name,
            row: k / n,
            col: k % n,
            value: qs[k],
        }
    }

    /// [`Chain::fk_batch`] with the checks of [`Chain::check_batch`], fused with
    /// the kernel (the input is read once).
    ///
    /// Large outputs are written with non-temporal stores (`out` taken as a
    /// reused buffer; see `kin::batch::Stores`).
    ///
    /// # Errors
    /// As [`Chain::check_batch`]; `out` may then be partly written.
    pub fn fk_batch_checked(&self, qs: &[f64], out: &mut [f64], name: &'static str) -> Result<()> {
        self.batch_checked::<Fk>(qs, out, name, Stores::Reused)
    }

    /// [`Chain::fk_batch_checked`] writing `out` with the stores `stores`.
    ///
    /// # Errors
    /// As [`Chain::fk_batch_checked`].
    #[cfg_attr(not(feature = "python"), allow(dead_code))] // the bindings' outputs
    pub(crate) fn fk_batch_checked_with(
        &self,
        qs: &[f64],
        out: &mut [f64],
        name: &'static str,
        stores: Stores,
    ) -> Result<()> {
        self.batch_checked::<Fk>(qs, out, name, stores)
    }

    /// [`Chain::position_batch`] with the checks of [`Chain::check_batch`], fused
    /// with the kernel.
    ///
    /// # Errors
    /// As [`Chain::fk_batch_checked`].
    pub fn position_batch_checked(
        &self,
        qs: &[f64],
        out: &mut [f64],
        name: &'static str,
    ) -> Result<()> {
        self.batch_checked::<Position>(qs, out, name, Stores::Reused)
    }

    fn batch_checked<R: RowKernel>(
        &self,
        qs: &[f64],
        out: &mut [f64],
        name: &'static str,
        stores: Stores,
    ) -> Result<()> {
        self.batch_rows(qs, name)?;
        let stream = stores.stream(out);
        let kernel = |q: &[f64], o: &mut [f64]| {
            let batch = Batch::<R>::streaming(self, stream);
            self.with_batch_values(q, |q| simd::run_vectors(&batch, q, o));
            batch.all_finite()
        };
        map_chunks_finite(qs, self.dof(), out, R::OUT, kernel)
            .map_err(|k| self.non_finite(qs, k, name))
    }

    /// Batch tool poses: `qs` row-major (N, n), `out` row-major (N, 4, 4). Parallel.
    /// `qs` must have passed [`Chain::check_batch`].
    /// Large outputs are written as by [`Chain::fk_batch_checked`].
    pub fn fk_batch(&self, qs: &[f64], out: &mut [f64]) {
        let stream = Stores::Reused.stream(out);
        map_chunks(qs, self.dof(), out, 16, |q, o| {
            let batch = Batch::<Fk>::streaming(self, stream);
            self.with_batch_values(q, |q| simd::run_vectors(&batch, q, o))
        });
    }

    /// Batch tool positions: `out` row-major (N, 3). Parallel.
    pub fn position_batch(&self, qs: &[f64], out: &mut [f64]) {
        map_chunks(qs, self.dof(), out, 3, |q, o| {
            let batch = Batch::<Position>::new(self);
            self.with_batch_values(q, |q| simd::run_vectors(&batch, q, o))
        });
    }

    /// Batch frames: `out` row-major (N, m + 1, 4, 4), `m` =
    /// [`Chain::joint_count`]. Parallel.
    pub fn frames_batch(&self, qs: &[f64], out: &mut [f64]) {
        let (n, m) = (self.dof(), self.joint_count());
        by_model!(self.model, M => map_rows(qs, n, out, 16 * (m + 1), |q, o| {
            let visit = |i: usize, f: &Pose| f.write_row_major(&mut o[16 * i..16 * (i + 1)]);
            self.with_joint_values(q, |q| self.frames_model::<M>(q, visit))
        }));
    }

    /// Batch Jacobians: `out` row-major (N, 6, n). Parallel.
    pub fn jacobian_batch(&self, qs: &[f64], out: &mut [f64]) {
        let (n, m) = (self.dof(), self.joint_count());
        map_rows(qs, n, out, 6 * n, |q, o| {
            // frames on the stack for chains of up to 31 joints, no allocation per row
            let mut stack = [Pose::IDENTITY; 32];
            let mut heap = Vec::new();
            let frames: &mut [Pose] = if m < stack.len() {
                &mut stack[..=m]
            } else {
                heap.resize(m + 1, Pose::IDENTITY);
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
