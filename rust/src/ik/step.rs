//! One Levenberg–Marquardt step: the active set, the damped factorisation, the trial point.

// Index loops mirror the matrix formulas (rows × joints) and stay readable.
#![allow(clippy::needless_range_loop)]

use super::options::IkOptions;
use super::report::Reason;
use super::solver::{Attempt, Budget, IkSolver, FACTOR_POLL_ROWS, GTOL};
use crate::math::{norm_n, rows3, spd_inverse3};

impl IkSolver<'_> {
    /// The free joints into `self.free` (those not held on a limit by an outward
    /// gradient); true when every free joint is stationary.
    pub(super) fn active_set(&mut self, m: usize) -> bool {
        let n = self.chain.dof();
        self.free.clear();
        let rn = norm_n(&self.r[..m]);
        let (q, g, lo, hi) = (
            &self.q[..n],
            &self.g[..n],
            &self.lower[..n],
            &self.upper[..n],
        );
        let jtj = &self.jtj[..n * n];
        let mut stationary = true;
        for i in 0..n {
            let gi = g[i];
            let at_lo = q[i] <= lo[i] && gi > 0.0;
            let at_hi = q[i] >= hi[i] && gi < 0.0;
            if !(at_lo || at_hi) {
                self.free.push(i);
                if stationary && gi.abs() > GTOL * rn * jtj[i * n + i].sqrt() {
                    stationary = false;
                }
            }
        }
        stationary
    }

    /// Cholesky factor of the damped normal matrix `JᵀJ + μD` on the free block into
    /// `self.chol`; false when it is not positive definite (numerically). The
    /// factorisation of a large block (`k³/3` operations) polls `budget` every
    /// [`FACTOR_POLL_ROWS`] rows: `None` when it ran out.
    pub(super) fn factor(&mut self, mu: f64, budget: &mut Budget<'_>) -> Option<bool> {
        if self.three_rows {
            return Some(self.factor_rows(mu));
        }
        let n = self.chain.dof();
        let k = self.free.len();
        for a in 0..k {
            if a % FACTOR_POLL_ROWS == FACTOR_POLL_ROWS - 1 && budget.over() {
                return None;
            }
            let ia = self.free[a];
            for b in 0..=a {
                let ib = self.free[b];
                let mut s = self.jtj[ia * n + ib];
                if a == b {
                    s += mu * self.diag[ia];
                }
                for c in 0..b {
                    s -= self.chol[a * n + c] * self.chol[b * n + c];
                }
                if a == b {
                    if s <= 0.0 || !s.is_finite() {
                        return Some(false);
                    }
                    self.chol[a * n + a] = s.sqrt();
                } else {
                    self.chol[a * n + b] = s / self.chol[b * n + b];
                }
            }
        }
        Some(true)
    }

    /// The three-row form of the step: with `g = Jᵀr` (no posture term) and three
    /// rows, `(J_FᵀJ_F + μD_F)⁻¹ J_Fᵀ = D_F⁻¹J_Fᵀ (J_F D_F⁻¹J_Fᵀ + μI)⁻¹` (multiply
    /// both sides by `JᵀJ + μD` on the left: `JᵀJD⁻¹Jᵀ + μJᵀ` either way), so the
    /// step is `h_F = −D_F⁻¹J_Fᵀ y` with `(J_F D_F⁻¹J_Fᵀ + μI) y = r`: a 3 × 3
    /// system instead of one of the free block, solved by the inverse of its
    /// matrix ([`spd_inverse3`]: its adjugate over its determinant, one division,
    /// where a Cholesky factor chains three square roots and six divisions on the
    /// critical path of every iteration). The inverse goes into `self.inv3`; false
    /// when the matrix is not positive definite (numerically).
    pub(super) fn factor_rows(&mut self, mu: f64) -> bool {
        let n = self.chain.dof();
        // packed lower triangle of J_F D_F⁻¹ J_Fᵀ + μI
        let mut a = [mu, 0.0, mu, 0.0, 0.0, mu];
        let [j0, j1, j2] = rows3(&self.jac, n);
        let inv_diag = &self.inv_diag[..n];
        for &i in &self.free {
            let (x, y, z) = (j0[i], j1[i], j2[i]);
            let w = inv_diag[i];
            let (wx, wy, wz) = (w * x, w * y, w * z);
            a[0] += wx * x;
            a[1] += wy * x;
            a[2] += wy * y;
            a[3] += wz * x;
            a[4] += wz * y;
            a[5] += wz * z;
        }
        match spd_inverse3(&a) {
            Some(inv) => {
                self.inv3 = inv;
                true
            }
            None => false,
        }
    }

    /// Solves `L Lᵀ h_F = −g_F` (the step of the free joints, in `self.h[..k]`).
    pub(super) fn back_substitute(&mut self) {
        if self.three_rows {
            return self.back_substitute_rows();
        }
        let n = self.chain.dof();
        let k = self.free.len();
        for a in 0..k {
            let mut s = -self.g[self.free[a]];
            for c in 0..a {
                s -= self.chol[a * n + c] * self.h[c];
            }
            self.h[a] = s / self.chol[a * n + a];
        }
        for a in (0..k).rev() {
            let mut s = self.h[a];
            for c in a + 1..k {
                s -= self.chol[c * n + a] * self.h[c];
            }
            self.h[a] = s / self.chol[a * n + a];
        }
    }

    /// The three-row step `h_F = −D_F⁻¹J_Fᵀ y`, `y = (J_F D_F⁻¹J_Fᵀ + μI)⁻¹ r` with
    /// the inverse of [`IkSolver::factor_rows`] (in `self.h[..k]`).
    fn back_substitute_rows(&mut self) {
        let n = self.chain.dof();
        let [i00, i10, i11, i20, i21, i22] = self.inv3;
        let r = &self.r;
        let y0 = i00 * r[0] + i10 * r[1] + i20 * r[2];
        let y1 = i10 * r[0] + i11 * r[1] + i21 * r[2];
        let y2 = i20 * r[0] + i21 * r[1] + i22 * r[2];
        let [j0, j1, j2] = rows3(&self.jac, n);
        let (inv_diag, h) = (&self.inv_diag[..n], &mut self.h[..n]);
        for (a, &i) in self.free.iter().enumerate() {
            let jy = j0[i] * y0 + j1[i] * y1 + j2[i] * y2;
            h[a] = -inv_diag[i] * jy;
        }
    }

    /// The projected trial point `P(q + h)` into `self.q_new`; false when every
    /// joint's step is below `step_tol (1 + |q_i|)`.
    pub(super) fn trial_point(&mut self, opts: &IkOptions) -> bool {
        let n = self.chain.dof();
        let (q, q_new, h) = (&self.q[..n], &mut self.q_new[..n], &self.h[..n]);
        let (lo, hi) = (&self.lower[..n], &self.upper[..n]);
        q_new.copy_from_slice(q);
        for (a, &i) in self.free.iter().enumerate() {
            q_new[i] = (q[i] + h[a]).clamp(lo[i], hi[i]);
        }
        let mut moved = false;
        for i in 0..n {
            moved |= (q_new[i] - q[i]).abs() > opts.step_tol * (1.0 + q[i].abs());
        }
        moved
    }

    /// The decrease `L(0) − L(h_eff)` the linear model predicts for the projected
    /// step `h_eff = q_new − q`.
    pub(super) fn predicted_decrease(&self, m: usize) -> f64 {
        let n = self.chain.dof();
        let (g, q, q_new) = (&self.g[..n], &self.q[..n], &self.q_new[..n]);
        let mut gh = 0.0;
        for i in 0..n {
            gh += g[i] * (q_new[i] - q[i]);
        }
        let mut jh2 = 0.0;
        for row in self.jac[..m * n].chunks_exact(n) {
            let mut s = 0.0;
            for i in 0..n {
                s += row[i] * (q_new[i] - q[i]);
            }
            jh2 += s * s;
        }
        if self.posture != 0.0 {
            for i in 0..n {
                jh2 += self.posture * self.diag[i] * (self.q_new[i] - self.q[i]).powi(2);
            }
        }
        -gh - 0.5 * jh2
    }

    /// Makes the trial point the current one.
    pub(super) fn accept(&mut self) {
        std::mem::swap(&mut self.q, &mut self.q_new);
        std::mem::swap(&mut self.frames, &mut self.frames_new);
        std::mem::swap(&mut self.axes, &mut self.axes_new);
        std::mem::swap(&mut self.tool, &mut self.tool_new);
        std::mem::swap(&mut self.r, &mut self.r_new);
    }

    /// A stationary point: at a bound if a limit blocks any joint.
    pub(super) fn stall(&self, cost: f64, it: usize) -> Attempt {
        let blocked = (0..self.chain.dof()).any(|i| {
            let g = self.g[i];
            (self.q[i] <= self.lower[i] && g > 0.0) || (self.q[i] >= self.upper[i] && g < 0.0)
        });
        Attempt {
            cost,
            iterations: it,
            reason: if blocked {
                Reason::StalledAtBound
            } else {
                Reason::LocalMinimum
            },
        }
    }
}
