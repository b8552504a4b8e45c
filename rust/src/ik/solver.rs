//! The projected Levenberg–Marquardt solver: its buffers, one solve and its attempts.

// Index loops mirror the matrix formulas (rows × joints) and stay readable.
#![allow(clippy::needless_range_loop)]

use super::analytic::{self, Method};
use super::options::{residual_rows, IkOptions, Target};
use super::report::{errors, IkReport, Reason};
use super::restarts::RestartDraw;
use crate::alloc::try_filled;
use crate::error::Result;
use crate::kin::frame_eval::FrameEval;
use crate::kin::Pose;
use crate::math::{norm_n, rows3};
use crate::model::{Chain, JointKind};
use std::time::Instant;

/// Maximum number of residual rows (3 position + 9 rotation).
pub(super) const MAX_ROWS: usize = 12;
/// Stationarity threshold: cosine between the residual and a free Jacobian column.
pub(super) const GTOL: f64 = 1e-10;
/// Relative cost reduction (actual and predicted) below which an attempt has
/// stalled (MINPACK's `ftol` test, Moré, Garbow & Hillstrom 1980).
const FTOL: f64 = 1e-12;
/// Relative cost difference within which two failed attempts count as having
/// found the same minimum (early end of the restarts).
const SAME_COST_RTOL: f64 = 1e-9;
/// Initial damping (relative to Marquardt's scaling `D`) of a problem with only
/// the three position rows, and of one with rotation rows.
const MU0_POSITION: f64 = 1e-3;
const MU0_POSE: f64 = 1e-1;
/// The first restart of a failed solve starts from the end of the first attempt
/// with every joint within this fraction of its span from a limit put on that limit
/// (see [`IkSolver::snapped_start`]).
const SNAP_FRACTION: f64 = 0.05;
/// Damping beyond which no step can decrease the cost any more.
const MU_MAX: f64 = 1e30;
/// Rows of a Cholesky factorisation between two polls of the budget (row `a`
/// costs about `a²`; chains of fewer joints are never polled there).
pub(super) const FACTOR_POLL_ROWS: usize = 64;

/// The outcome of one LM attempt (the configuration is in the solver's `q`).
#[derive(Debug, Clone, Copy)]
pub(super) struct Attempt {
    pub(super) cost: f64,
    pub(super) iterations: usize,
    pub(super) reason: Reason,
}

/// Iterations of an attempt between two polls of the timeout and the caller's
/// cancellation check on a chain of `dof` joints: one iteration costs about
/// `dof²` (`dof³` for large chains), so a poll (a clock read and a call) stays a
/// small share of the work while a large chain is polled every iteration.
pub fn poll_stride(dof: usize) -> usize {
    (64 / dof.max(1)).max(1)
}

/// What can end a solve before its restarts run out: the deadline of
/// [`IkOptions::timeout`] and the caller's cancellation check.
pub(super) struct Budget<'c> {
    pub(super) deadline: Option<Instant>,
    pub(super) cancelled: &'c mut dyn FnMut() -> bool,
    /// Why the budget ended, once it has.
    pub(super) ended: Option<Reason>,
    /// [`poll_stride`].
    pub(super) stride: usize,
}

impl<'c> Budget<'c> {
    pub(super) fn new(
        opts: &IkOptions,
        dof: usize,
        cancelled: &'c mut dyn FnMut() -> bool,
    ) -> Self {
        Budget {
            deadline: opts.deadline(),
            cancelled,
            ended: None,
            stride: poll_stride(dof),
        }
    }

    /// Whether the budget has ended (reading the clock and asking the caller until
    /// it does).
    pub(super) fn over(&mut self) -> bool {
        if self.ended.is_none() {
            if self.deadline.is_some_and(|d| Instant::now() >= d) {
                self.ended = Some(Reason::Timeout);
            } else if (self.cancelled)() {
                self.ended = Some(Reason::Cancelled);
            }
        }
        self.ended.is_some()
    }

    /// [`Budget::over`] at iteration `it` of an attempt, every `stride` iterations.
    fn over_at(&mut self, it: usize) -> bool {
        it.is_multiple_of(self.stride) && self.over()
    }
}

/// A reusable solver: every buffer of a solve, sized for one chain.
///
/// # Examples
/// ```
/// use arm5dof::{ik::{IkOptions, IkSolver, Target}, Chain};
/// let arm = Chain::paper_arm();
/// let mut solver = IkSolver::new(&arm);
/// let mut q = [0.0; 5];
/// let rep = solver.solve(&Target::Position([80.0, -90.0, 20.0]), &arm.mid(), &IkOptions::default(), None, &mut q);
/// assert!(arm.within_limits(&q, 0.0));
/// assert!(rep.position_error >= 0.0);
/// ```
#[derive(Debug, Clone)]
pub struct IkSolver<'a> {
    pub(super) chain: &'a Chain,
    pub(super) lower: &'a [f64],
    pub(super) upper: &'a [f64],
    pub(super) spans: Vec<f64>,
    /// [`Chain::reach_bound`].
    pub(super) reach: f64,
    /// Evaluates the frames of a configuration.
    pub(super) eval: FrameEval,
    /// Whether the problem has only the three position rows: an evaluation then
    /// gives only the tool position and the joint axes ([`FrameEval::axes_into`]),
    /// not the frames.
    pub(super) position_rows: bool,
    pub(super) frames: Vec<Pose>,
    pub(super) frames_new: Vec<Pose>,
    /// Per joint, the unit axis and a point on it in the base frame (problems of
    /// three position rows), at `q` and at the trial point.
    pub(super) axes: Vec<[[f64; 3]; 2]>,
    pub(super) axes_new: Vec<[[f64; 3]; 2]>,
    /// The tool position at `q` and at the trial point (problems of three position
    /// rows).
    pub(super) tool: [f64; 3],
    pub(super) tool_new: [f64; 3],
    /// The start of the last attempt at a problem of three position rows, with its
    /// axes and tool position (`start_valid`: evaluated): a batch starts every
    /// target at the same configuration, whose kinematics do not depend on the
    /// target.
    pub(super) start_q: Vec<f64>,
    pub(super) start_axes: Vec<[[f64; 3]; 2]>,
    pub(super) start_tool: [f64; 3],
    pub(super) start_valid: bool,
    /// At that start, for the three-row step without a mask (`start_lin_valid`:
    /// computed): the residual Jacobian, the diagonal of `JᵀJ`, the scaling `D`
    /// and `1 / D_ii`, none of which depends on the target.
    pub(super) start_jac: Vec<f64>,
    pub(super) start_jtj_diag: Vec<f64>,
    pub(super) start_diag: Vec<f64>,
    pub(super) start_inv_diag: Vec<f64>,
    pub(super) start_lin_valid: bool,
    pub(super) jac6: Vec<f64>,
    /// Residual Jacobian, row-major `MAX_ROWS × n`.
    pub(super) jac: Vec<f64>,
    pub(super) r: [f64; MAX_ROWS],
    pub(super) r_new: [f64; MAX_ROWS],
    pub(super) g: Vec<f64>,
    /// `JᵀJ`, row-major `n × n`.
    pub(super) jtj: Vec<f64>,
    pub(super) diag: Vec<f64>,
    /// `1 / D_ii`, for the three-row step.
    pub(super) inv_diag: Vec<f64>,
    /// Whether the attempt takes the three-row step ([`IkSolver::factor_rows`]):
    /// three residual rows and no posture term. `JᵀJ` then holds only its diagonal.
    pub(super) three_rows: bool,
    /// Cholesky factor of the free block, row-major `n × n`.
    pub(super) chol: Vec<f64>,
    /// Inverse of the three-row step's `J_F D_F⁻¹ J_Fᵀ + μI`, packed lower triangle
    /// `[i00, i10, i11, i20, i21, i22]`.
    pub(super) inv3: [f64; 6],
    pub(super) h: Vec<f64>,
    pub(super) free: Vec<usize>,
    pub(super) q: Vec<f64>,
    pub(super) q_new: Vec<f64>,
    pub(super) best: Vec<f64>,
    pub(super) trial: Vec<f64>,
    /// The posture term's reference configuration and weight `κ` (0: off).
    pub(super) posture_ref: Vec<f64>,
    pub(super) posture: f64,
    /// The chain's closed form, detected at the first solve that may use it
    /// (`Some(None)`: it has none).
    pub(super) analytic: Option<Option<Box<analytic::Analytic>>>,
}

impl<'a> IkSolver<'a> {
    /// Allocates the buffers for `chain` (once; solves reuse them).
    ///
    /// # Panics
    /// When the `dof × dof` buffers cannot be allocated; see
    /// [`IkSolver::try_new`].
    pub fn new(chain: &'a Chain) -> Self {
        let n = chain.dof();
        Self::with_square(chain, vec![0.0; n * n], vec![0.0; n * n])
    }

    /// [`IkSolver::new`] that reports a failed allocation of its `dof × dof`
    /// buffers (`JᵀJ` and its Cholesky factor; 16 MB at 1,000 joints).
    ///
    /// # Errors
    /// [`Error::OutOfMemory`].
    pub fn try_new(chain: &'a Chain) -> Result<Self> {
        let n = chain.dof();
        let len = n.saturating_mul(n);
        let jtj = try_filled(len, 0.0, "the IK solver's normal matrix")?;
        let chol = try_filled(len, 0.0, "the IK solver's normal matrix")?;
        Ok(Self::with_square(chain, jtj, chol))
    }

    fn with_square(chain: &'a Chain, jtj: Vec<f64>, chol: Vec<f64>) -> Self {
        let n = chain.dof();
        IkSolver {
            chain,
            lower: chain.lower(),
            upper: chain.upper(),
            spans: chain.joint_spans(),
            reach: chain.reach_bound(),
            eval: FrameEval::new(chain),
            position_rows: false,
            // frames and axes of the full joint vector (coupled joints included)
            frames: vec![Pose::IDENTITY; chain.joint_count() + 1],
            frames_new: vec![Pose::IDENTITY; chain.joint_count() + 1],
            axes: vec![[[0.0; 3]; 2]; chain.joint_count()],
            axes_new: vec![[[0.0; 3]; 2]; chain.joint_count()],
            tool: [0.0; 3],
            tool_new: [0.0; 3],
            start_q: vec![0.0; n],
            start_axes: vec![[[0.0; 3]; 2]; chain.joint_count()],
            start_tool: [0.0; 3],
            start_valid: false,
            start_jac: vec![0.0; 3 * n],
            start_jtj_diag: vec![0.0; n],
            start_diag: vec![0.0; n],
            start_inv_diag: vec![0.0; n],
            start_lin_valid: false,
            jac6: vec![0.0; 6 * n],
            jac: vec![0.0; MAX_ROWS * n],
            r: [0.0; MAX_ROWS],
            r_new: [0.0; MAX_ROWS],
            g: vec![0.0; n],
            jtj,
            diag: vec![0.0; n],
            inv_diag: vec![0.0; n],
            three_rows: false,
            chol,
            inv3: [0.0; 6],
            h: vec![0.0; n],
            free: Vec::with_capacity(n),
            q: vec![0.0; n],
            q_new: vec![0.0; n],
            best: vec![0.0; n],
            trial: vec![0.0; n],
            posture_ref: vec![0.0; n],
            posture: 0.0,
            analytic: None,
        }
    }

    /// Solves one target from `start` (clamped into the limits), writing the best
    /// configuration into `q_out`. With `near = Some(q_prev)` (paths), a failed
    /// first attempt runs every restart and keeps the converged solution nearest
    /// `q_prev`. Inputs are not validated (see [`Chain::ik`]).
    pub fn solve(
        &mut self,
        target: &Target,
        start: &[f64],
        opts: &IkOptions,
        near: Option<&[f64]>,
        q_out: &mut [f64],
    ) -> IkReport {
        self.solve_with(target, start, opts, near, q_out, &mut || false)
    }

    /// [`IkSolver::solve`] with a cancellation check, called before every restart
    /// and every [`poll_stride`] iterations of an attempt: when it returns true the
    /// solve ends with the best configuration found so far and the reason
    /// [`Reason::Cancelled`] (unless that configuration converged).
    pub fn solve_with(
        &mut self,
        target: &Target,
        start: &[f64],
        opts: &IkOptions,
        near: Option<&[f64]>,
        q_out: &mut [f64],
        cancelled: &mut dyn FnMut() -> bool,
    ) -> IkReport {
        if let Some(rep) = self.closed_form(target, start, opts, q_out) {
            return rep;
        }
        let n = self.chain.dof();
        let mut budget = Budget::new(opts, n, cancelled);
        let first = self.attempt(target, start, opts, &mut budget);
        let first = self.accepted(first, opts);
        self.best.copy_from_slice(&self.q);
        let mut best = first;
        let mut iterations = first.iterations;
        let mut used = 0;
        let mut best_dist = f64::INFINITY;
        let mut same_cost = 1usize;
        let unreachable = self.provably_unreachable(target, opts);
        let k_stop = match opts.unreachable_patience {
            0 => usize::MAX,
            k if unreachable => k,
            _ => usize::MAX,
        };
        if best.reason != Reason::Converged && opts.restarts > 0 {
            let mut draw = RestartDraw::new(opts.seed);
            let reach = self.chain.sample_length() + norm_n(&target.position());
            let mut trial = std::mem::take(&mut self.trial);
            for _ in 0..opts.restarts {
                if best.reason != Reason::Converged && same_cost >= k_stop {
                    break;
                }
                if budget.over() {
                    break;
                }
                used += 1;
                if !(used == 1 && self.snapped_start(&mut trial)) {
                    draw.next_into(self.chain, self.lower, self.upper, reach, &mut trial);
                }
                let a = self.attempt(target, &trial, opts, &mut budget);
                let a = self.accepted(a, opts);
                iterations += a.iterations;
                let ok = a.reason == Reason::Converged;
                if !ok && best.reason != Reason::Converged {
                    if (a.cost - best.cost).abs() <= SAME_COST_RTOL * best.cost.max(a.cost) {
                        same_cost += 1;
                    } else if a.cost < best.cost {
                        same_cost = 1;
                    }
                }
                self.keep_better(a, &mut best, near, &mut best_dist);
                if ok && near.is_none() {
                    break;
                }
            }
            self.trial = trial;
        }
        q_out[..n].copy_from_slice(&self.best);
        let (pe, oe, task) = errors(self.chain, target, opts, &self.best);
        let success = best.reason == Reason::Converged;
        let reason = if success {
            Reason::Converged
        } else if unreachable {
            Reason::Unreachable
        } else if best.reason == Reason::InCollision {
            Reason::InCollision
        } else if let Some(r) = budget.ended {
            r
        } else if used > 0 && used == opts.restarts {
            Reason::RestartsExhausted
        } else {
            best.reason
        };
        IkReport {
            success,
            position_error: pe,
            orientation_error: oe,
            task_error: task,
            iterations,
            restarts: used,
            reason,
            method: Method::Numeric,
            singular: false,
        }
    }

    /// The one place a numeric attempt (its configuration in `self.q`) becomes a
    /// solution: converged and [`IkOptions::collision_free`]. A converged attempt
    /// that collides is returned as [`Reason::InCollision`], a failed attempt:
    /// the restarts go on past it.
    pub(super) fn accepted(&self, a: Attempt, opts: &IkOptions) -> Attempt {
        if a.reason == Reason::Converged && !opts.collision_free(&self.q) {
            return Attempt {
                reason: Reason::InCollision,
                ..a
            };
        }
        a
    }

    /// Makes attempt `a` (its configuration in `self.q`) the best one when it is
    /// better: converged beats not converged; between converged attempts of a path
    /// (`near = Some(q_prev)`) the one nearer `q_prev` ([`IkSolver::scaled_dist`],
    /// tracked in `best_dist`), else (no path) the first; between failed ones a
    /// colliding solution ([`Reason::InCollision`]) beats any other, then the
    /// lower cost.
    fn keep_better(
        &mut self,
        a: Attempt,
        best: &mut Attempt,
        near: Option<&[f64]>,
        best_dist: &mut f64,
    ) {
        let ok = a.reason == Reason::Converged;
        let better = match near {
            Some(prev) if ok => {
                let d = self.scaled_dist(prev);
                let nearer = best.reason != Reason::Converged || d < *best_dist;
                if nearer {
                    *best_dist = d;
                }
                nearer
            }
            Some(_) => best.reason != Reason::Converged && failed_better(&a, best),
            None => ok || failed_better(&a, best),
        };
        if better {
            *best = a;
            self.best.copy_from_slice(&self.q);
        }
    }
}

/// Between two attempts that are not solutions: a colliding solution beats any
/// other failure, then the lower cost wins.
fn failed_better(a: &Attempt, best: &Attempt) -> bool {
    let colliding = |x: &Attempt| x.reason == Reason::InCollision;
    match (colliding(a), colliding(best)) {
        (true, false) => true,
        (false, true) => false,
        _ => a.cost < best.cost,
    }
}

impl IkSolver<'_> {
    /// Whether no configuration can meet the position tolerance: the target lies
    /// beyond [`Chain::reach_bound`] by more than `tol` and every position axis
    /// counts (no mask, or a mask with all three position weights non-zero).
    pub(super) fn provably_unreachable(&self, target: &Target, opts: &IkOptions) -> bool {
        let all_axes = match &opts.mask {
            None => true,
            Some(m) => m[..3].iter().all(|w| *w != 0.0),
        };
        all_axes && norm_n(&target.position()) - self.reach > opts.tol
    }

    fn scaled_dist(&self, prev: &[f64]) -> f64 {
        self.q
            .iter()
            .zip(prev)
            .zip(&self.spans)
            .map(|((a, b), s)| ((a - b) / s).powi(2))
            .sum()
    }
}

impl IkSolver<'_> {
    /// The best point so far with every joint within `SNAP_FRACTION` of its span
    /// from a limit put exactly on that limit, into `out`; false if no joint is near
    /// a limit (then `out` is untouched and a random restart is drawn instead).
    ///
    /// Projected LM converges only linearly to a solution on a corner of the box at
    /// which the Jacobian is singular: the damping swamps the vanishing curvature
    /// along the bound (on the paper arm: the target of `q = (0, 0, 0, 22.5°, 0)`,
    /// where the columns of joints 1, 3 and 5 are parallel, from
    /// `q = (0, 0, 0, 0, 30°)`); restarted from the snapped end of the first attempt
    /// it converges in a few iterations.
    pub(super) fn snapped_start(&self, out: &mut [f64]) -> bool {
        let mut any = false;
        for (i, o) in out.iter_mut().enumerate() {
            let near = SNAP_FRACTION * self.spans[i];
            let (lo, hi, q) = (self.lower[i], self.upper[i], self.best[i]);
            *o = if q > lo && q - lo <= near {
                any = true;
                lo
            } else if q < hi && hi - q <= near {
                any = true;
                hi
            } else {
                q
            };
        }
        any
    }

    /// One LM run from `start`; leaves its final configuration in `self.q`. Ends
    /// early, with the budget's reason, when `budget` runs out (polled every
    /// [`poll_stride`] iterations).
    pub(super) fn attempt(
        &mut self,
        target: &Target,
        start: &[f64],
        opts: &IkOptions,
        budget: &mut Budget<'_>,
    ) -> Attempt {
        let m = residual_rows(target, opts);
        let (mut cost, ok) = self.begin(target, start, opts);
        if ok {
            return Attempt {
                cost,
                iterations: 0,
                reason: Reason::Converged,
            };
        }
        let mut mu = if m == 3 { MU0_POSITION } else { MU0_POSE };
        let mut nu = 2.0;
        let mut it = 0;
        let mut wraps = 0;
        while it < opts.max_iter {
            if it > 0 && budget.over_at(it) {
                return Attempt {
                    cost,
                    iterations: it,
                    reason: budget.ended.unwrap_or(Reason::Cancelled),
                };
            }
            // (not with the posture term, whose pull is not periodic)
            if self.posture == 0.0 && wraps < 2 * self.chain.dof() && self.wrap_blocked() {
                wraps += 1;
                cost = self.refresh(target, opts);
            }
            if self.active_set(m) {
                return self.stall(cost, it);
            }
            it += 1;
            let factored = self.factor(mu, budget);
            if factored.is_none() {
                return Attempt {
                    cost,
                    iterations: it,
                    reason: budget.ended.unwrap_or(Reason::Cancelled),
                };
            }
            if factored == Some(false) {
                mu *= nu;
                nu *= 2.0;
                if mu > MU_MAX {
                    return self.stall(cost, it);
                }
                continue;
            }
            self.back_substitute();
            if !self.trial_point(opts) {
                return self.stall(cost, it);
            }
            let pred = self.predicted_decrease(m);
            let (cost_new, ok) = self.evaluate(target, opts, true);
            let cost_new = cost_new + self.posture_cost(&self.q_new);
            let ok = ok && self.posture == 0.0;
            if cost_new < cost {
                self.accept();
                let actual = cost - cost_new;
                let rho = actual / pred.max(f64::MIN_POSITIVE);
                let tiny = actual <= FTOL * cost && pred <= FTOL * cost;
                cost = cost_new;
                if ok {
                    return Attempt {
                        cost,
                        iterations: it,
                        reason: Reason::Converged,
                    };
                }
                self.linearise(target, opts);
                self.add_posture();
                if tiny {
                    return self.stall(cost, it);
                }
                let t = 2.0 * rho.min(1.0) - 1.0;
                mu *= (1.0 - t * t * t).max(1.0 / 3.0);
                nu = 2.0;
            } else {
                mu *= nu;
                nu *= 2.0;
                if mu > MU_MAX {
                    return self.stall(cost, it);
                }
            }
        }
        Attempt {
            cost,
            iterations: it,
            reason: Reason::IterationLimit,
        }
    }

    /// Starts an attempt at `start` clamped into the limits: frames, residual,
    /// linearisation and the diagonal scaling. Returns the cost and whether the
    /// tolerances already hold.
    pub(super) fn begin(
        &mut self,
        target: &Target,
        start: &[f64],
        opts: &IkOptions,
    ) -> (f64, bool) {
        let n = self.chain.dof();
        for i in 0..n {
            self.q[i] = start[i].clamp(self.lower[i], self.upper[i]);
        }
        // coupled joints sum Jacobian columns: the frames' path does that
        self.position_rows = residual_rows(target, opts) == 3 && !self.chain.has_coupling();
        let (cost, ok) = if self.position_rows {
            self.evaluate_start(target, opts)
        } else {
            self.evaluate(target, opts, false)
        };
        if ok && self.posture == 0.0 {
            return (cost, true);
        }
        self.three_rows = residual_rows(target, opts) == 3 && self.posture == 0.0;
        let unmasked_rows = self.three_rows && opts.mask.is_none();
        if unmasked_rows && self.start_lin_valid {
            self.start_linearisation();
            return (cost, false);
        }
        let posture = std::mem::replace(&mut self.posture, 0.0);
        self.linearise(target, opts);
        // Diagonal scaling in span-normalised joint coordinates `u_i = q_i / span_i`
        // (Marquardt's scaling of that coordinate system, Moré 1978 §3): the
        // damped step moves every joint by the least fraction of its range.
        let c = (0..n)
            .map(|i| self.jtj[i * n + i] * self.spans[i] * self.spans[i])
            .sum::<f64>()
            / n as f64;
        let c = if c > 0.0 && c.is_finite() { c } else { 1.0 };
        for i in 0..n {
            self.diag[i] = c / (self.spans[i] * self.spans[i]);
            self.inv_diag[i] = 1.0 / self.diag[i];
        }
        self.posture = posture;
        self.add_posture();
        if unmasked_rows {
            let n3 = 3 * n;
            self.start_jac.copy_from_slice(&self.jac[..n3]);
            for i in 0..n {
                self.start_jtj_diag[i] = self.jtj[i * n + i];
            }
            self.start_diag.copy_from_slice(&self.diag);
            self.start_inv_diag.copy_from_slice(&self.inv_diag);
            self.start_lin_valid = true;
        }
        (cost + self.posture_cost(&self.q), false)
    }

    /// The linearisation and scaling of [`IkSolver::begin`] at the previous
    /// attempt's start (see `start_jac`): the target-independent parts copied, the
    /// gradient `g = Jᵀr` computed as [`IkSolver::position_jacobian`] does.
    fn start_linearisation(&mut self) {
        let n = self.chain.dof();
        self.jac[..3 * n].copy_from_slice(&self.start_jac);
        self.diag.copy_from_slice(&self.start_diag);
        self.inv_diag.copy_from_slice(&self.start_inv_diag);
        let [j0, j1, j2] = rows3(&self.jac, n);
        let (g, jtj, r) = (&mut self.g[..n], &mut self.jtj[..n * n], &self.r);
        for i in 0..n {
            let col = [j0[i], j1[i], j2[i]];
            let mut s = 0.0;
            for k in 0..3 {
                s += col[k] * r[k];
            }
            g[i] = s;
            jtj[i * n + i] = self.start_jtj_diag[i];
        }
    }

    /// `½κ Σ D_ii (q_i − q_ref,i)²`, the posture term (0 when off).
    #[inline]
    fn posture_cost(&self, q: &[f64]) -> f64 {
        if self.posture == 0.0 {
            return 0.0;
        }
        let s: f64 = (0..q.len())
            .map(|i| self.diag[i] * (q[i] - self.posture_ref[i]).powi(2))
            .sum();
        0.5 * self.posture * s
    }

    /// Adds the posture term's gradient `κD(q − q_ref)` and curvature `κD` to `g`
    /// and `JᵀJ` (after [`IkSolver::linearise`]).
    fn add_posture(&mut self) {
        if self.posture == 0.0 {
            return;
        }
        let n = self.chain.dof();
        for i in 0..n {
            let k = self.posture * self.diag[i];
            self.g[i] += k * (self.q[i] - self.posture_ref[i]);
            self.jtj[i * n + i] += k;
        }
    }

    /// Moves every revolute joint that a limit holds against an outward gradient to
    /// its value one turn away (`q_i ∓ 2π`), when that lies inside the limits: the
    /// tool pose is the same, and the joint can go on descending from the other
    /// side of its range (a joint of limits `[−π, π]` blocked at `π` continues from
    /// `−π`). Nothing leaves the box. True if any joint moved.
    ///
    /// Without it the first attempt of a 6R arm with limits `±π` (UR5) from the
    /// middle of the limits ended on a limit for 59 % of random reachable poses.
    pub(super) fn wrap_blocked(&mut self) -> bool {
        const TURN: f64 = 2.0 * std::f64::consts::PI;
        let mut any = false;
        let n = self.chain.dof();
        let kinds = &self.chain.joint_kinds()[..n];
        let (qs, gs, los, his) = (
            &mut self.q[..n],
            &self.g[..n],
            &self.lower[..n],
            &self.upper[..n],
        );
        for i in 0..n {
            let (q, g, lo, hi) = (qs[i], gs[i], los[i], his[i]);
            if kinds[i] != JointKind::Revolute || (lo < q && q < hi) {
                continue;
            }
            let w = if q >= hi && g < 0.0 {
                q - TURN
            } else if q <= lo && g > 0.0 {
                q + TURN
            } else {
                continue;
            };
            // one turn across a range of exactly 2π lands on the other limit
            let slack = 1e-12 * (1.0 + w.abs());
            if lo - slack <= w && w <= hi + slack {
                qs[i] = w.clamp(lo, hi);
                any = true;
            }
        }
        any
    }

    /// Frames, residual and linearisation at `self.q`; returns the cost.
    fn refresh(&mut self, target: &Target, opts: &IkOptions) -> f64 {
        let (cost, _) = self.evaluate(target, opts, false);
        self.linearise(target, opts);
        self.add_posture();
        cost + self.posture_cost(&self.q)
    }
}
