//! The solver's residual and its exact Jacobian (see the module header of `ik`).

// Index loops mirror the matrix formulas (rows × joints) and stay readable.
#![allow(clippy::needless_range_loop)]

use super::options::{mask_axes, residual_rows, IkOptions, Target};
use super::solver::{IkSolver, MAX_ROWS};
use crate::kin::axis_column;
use crate::kin::Pose;
use crate::math::norm_n;
use crate::math::{cross, dot};
use crate::math::{left_jacobian_inv_mul, rotation_angle, rotation_log};

impl IkSolver<'_> {
    /// Residual of the tool frame `t` into `r`; returns the cost `½‖r‖²` and
    /// whether the tolerances hold.
    #[inline]
    pub(super) fn residual(
        target: &Target,
        opts: &IkOptions,
        t: &Pose,
        r: &mut [f64; MAX_ROWS],
    ) -> (f64, bool) {
        let p = &t.translation;
        if let Some(mk) = &opts.mask {
            let tp = target.position();
            let frame = mask_axes(target, opts);
            let d = frame.apply(&[p[0] - tp[0], p[1] - tp[1], p[2] - tp[2]]);
            // the unweighted masked components, for the tolerances
            let mut pe = [0.0; 3];
            for k in 0..3 {
                r[k] = mk[k] * d[k];
                if mk[k] != 0.0 {
                    pe[k] = d[k];
                }
            }
            let mut c = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
            let mut oe = [0.0; 3];
            if let (Target::Pose(pt), true) = (target, opts.masks_rotation()) {
                let phi = frame.apply(&rotation_log(t, pt));
                for k in 0..3 {
                    r[3 + k] = mk[3 + k] * phi[k];
                    c += r[3 + k] * r[3 + k];
                    if mk[3 + k] != 0.0 {
                        oe[k] = phi[k];
                    }
                }
            }
            let ok = norm_n(&pe) <= opts.tol && norm_n(&oe) <= opts.orientation_tol;
            return (0.5 * c, ok);
        }
        match target {
            Target::Position(pt) => {
                let d = [p[0] - pt[0], p[1] - pt[1], p[2] - pt[2]];
                r[..3].copy_from_slice(&d);
                (0.5 * dot(&d, &d), norm_n(&d) <= opts.tol)
            }
            Target::Pose(pt) => {
                let [wp, wo] = opts.weights;
                let tp = &pt.translation;
                let d = [p[0] - tp[0], p[1] - tp[1], p[2] - tp[2]];
                let pe = norm_n(&d);
                for k in 0..3 {
                    r[k] = wp * d[k];
                }
                let ws = wo * std::f64::consts::FRAC_1_SQRT_2;
                let cols = [(&t.x, &pt.x), (&t.y, &pt.y), (&t.z, &pt.z)];
                for (k, (a, b)) in cols.iter().enumerate() {
                    for c in 0..3 {
                        r[3 + 3 * k + c] = ws * (a[c] - b[c]);
                    }
                }
                let cost = 0.5 * r.iter().map(|x| x * x).sum::<f64>();
                let ok = pe <= opts.tol && rotation_angle(t, pt) <= opts.orientation_tol;
                (cost, ok)
            }
        }
    }

    /// Forward kinematics of `q` (`trial`: of `q_new`) — for a problem of three
    /// position rows only the tool position and the joint axes — and the residual
    /// there. Returns the cost `½‖r‖²` and whether the tolerances hold.
    pub(super) fn evaluate(
        &mut self,
        target: &Target,
        opts: &IkOptions,
        trial: bool,
    ) -> (f64, bool) {
        let s = &mut *self;
        let (q, frames, axes, tool, r) = if trial {
            let q = &s.q_new;
            (
                q,
                &mut s.frames_new,
                &mut s.axes_new,
                &mut s.tool_new,
                &mut s.r_new,
            )
        } else {
            (&s.q, &mut s.frames, &mut s.axes, &mut s.tool, &mut s.r)
        };
        if s.position_rows {
            *tool = s.eval.axes_into(s.chain, q, axes);
            let t = Pose {
                translation: *tool,
                ..Pose::IDENTITY
            };
            Self::residual(target, opts, &t, r)
        } else {
            s.eval.frames_into(s.chain, q, frames);
            Self::residual(target, opts, &frames[s.chain.joint_count()], r)
        }
    }

    /// [`IkSolver::evaluate`] of the start `q` of an attempt at a problem of three
    /// position rows: the kinematics of the previous attempt's start when `q` is
    /// the same bit for bit (then the same values, without evaluating them again).
    pub(super) fn evaluate_start(&mut self, target: &Target, opts: &IkOptions) -> (f64, bool) {
        let same = self.start_valid
            && (self.q.iter().zip(&self.start_q)).all(|(a, b)| a.to_bits() == b.to_bits());
        if same {
            self.axes.copy_from_slice(&self.start_axes);
            self.tool = self.start_tool;
        } else {
            self.tool = self.eval.axes_into(self.chain, &self.q, &mut self.axes);
            self.start_q.copy_from_slice(&self.q);
            self.start_axes.copy_from_slice(&self.axes);
            self.start_tool = self.tool;
            self.start_valid = true;
            self.start_lin_valid = false;
        }
        let t = Pose {
            translation: self.tool,
            ..Pose::IDENTITY
        };
        Self::residual(target, opts, &t, &mut self.r)
    }

    /// Residual Jacobian, gradient and `JᵀJ` at the current evaluation
    /// ([`IkSolver::evaluate`]).
    pub(super) fn linearise(&mut self, target: &Target, opts: &IkOptions) {
        let m = residual_rows(target, opts);
        if self.position_rows {
            self.position_jacobian(target, opts);
        } else {
            self.task_jacobian(target, opts, m);
        }
        if !self.three_rows {
            self.normal_equations(m);
        }
    }

    /// The residual Jacobian of a problem of three position rows into `self.jac`:
    /// the position rows of the geometric Jacobian from the joint axes, in the
    /// mask's axes and weighed by the mask when there is one. For the three-row
    /// step also the gradient `g = Jᵀr` and the diagonal of `JᵀJ` (all that step and
    /// the active set need).
    pub(super) fn position_jacobian(&mut self, target: &Target, opts: &IkOptions) {
        let n = self.chain.dof();
        let p = self.tool;
        let frame = mask_axes(target, opts);
        let w = opts.mask.map_or([1.0; 3], |m| [m[0], m[1], m[2]]);
        let kinds = &self.chain.joint_kinds()[..n];
        let (axes, jac) = (&self.axes[..n], &mut self.jac[..3 * n]);
        let (g, jtj, r) = (&mut self.g[..n], &mut self.jtj[..n * n], &self.r);
        for i in 0..n {
            let [z, o] = &axes[i];
            let (lin, _) = axis_column(kinds[i], z, o, &p);
            let d = frame.apply(&lin);
            let col = [w[0] * d[0], w[1] * d[1], w[2] * d[2]];
            for k in 0..3 {
                jac[k * n + i] = col[k];
            }
            if self.three_rows {
                let (mut s, mut dd) = (0.0, 0.0);
                for k in 0..3 {
                    s += col[k] * r[k];
                    dd += col[k] * col[k];
                }
                g[i] = s;
                jtj[i * n + i] = dd;
            }
        }
    }

    /// The residual Jacobian of a masked or pose problem (`m` rows) into `self.jac`.
    fn task_jacobian(&mut self, target: &Target, opts: &IkOptions, m: usize) {
        let n = self.chain.dof();
        self.chain
            .jacobian_from_frames(&self.frames, &mut self.jac6);
        match (target, &opts.mask) {
            (_, Some(mk)) => {
                let frame = mask_axes(target, opts);
                for i in 0..n {
                    let v = [self.jac6[i], self.jac6[n + i], self.jac6[2 * n + i]];
                    let d = frame.apply(&v);
                    for k in 0..3 {
                        self.jac[k * n + i] = mk[k] * d[k];
                    }
                }
                if let (Target::Pose(pt), 6) = (target, m) {
                    // ∂φ/∂q_i = J_l⁻¹(φ) ω_i (left Jacobian of SO(3)), then the
                    // constant change of axes of the mask frame.
                    let phi = rotation_log(&self.frames[self.chain.joint_count()], pt);
                    for i in 0..n {
                        let w = [
                            self.jac6[3 * n + i],
                            self.jac6[4 * n + i],
                            self.jac6[5 * n + i],
                        ];
                        let d = frame.apply(&left_jacobian_inv_mul(&phi, &w));
                        for k in 0..3 {
                            self.jac[(3 + k) * n + i] = mk[3 + k] * d[k];
                        }
                    }
                }
            }
            // chains with coupled joints only (others take `position_jacobian`)
            (Target::Position(_), None) => self.jac[..3 * n].copy_from_slice(&self.jac6[..3 * n]),
            (Target::Pose(_), None) => {
                let [wp, wo] = opts.weights;
                let ws = wo * std::f64::consts::FRAC_1_SQRT_2;
                for k in 0..3 * n {
                    self.jac[k] = wp * self.jac6[k];
                }
                let t = &self.frames[self.chain.joint_count()];
                let cols = [t.x, t.y, t.z];
                for i in 0..n {
                    let w = [
                        self.jac6[3 * n + i],
                        self.jac6[4 * n + i],
                        self.jac6[5 * n + i],
                    ];
                    for (k, v) in cols.iter().enumerate() {
                        let d = cross(&w, v);
                        for c in 0..3 {
                            self.jac[(3 + 3 * k + c) * n + i] = ws * d[c];
                        }
                    }
                }
            }
        }
    }

    /// Gradient `g = Jᵀr` and the full `JᵀJ` from the `m` rows of `self.jac`.
    fn normal_equations(&mut self, m: usize) {
        let n = self.chain.dof();
        for i in 0..n {
            let mut s = 0.0;
            for row in 0..m {
                s += self.jac[row * n + i] * self.r[row];
            }
            self.g[i] = s;
            for j in i..n {
                let mut s = 0.0;
                for row in 0..m {
                    s += self.jac[row * n + i] * self.jac[row * n + j];
                }
                self.jtj[i * n + j] = s;
                self.jtj[j * n + i] = s;
            }
        }
    }
}
