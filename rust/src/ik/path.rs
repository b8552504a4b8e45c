//! IK along a path: warm starts, the jump detector and the minimal-motion sweep.

// Index loops mirror the matrix formulas (rows × joints) and stay readable.
#![allow(clippy::needless_range_loop)]

use super::options::{IkOptions, Target};
use super::report::IkReport;
use super::solver::{Budget, IkSolver};
use crate::alloc::{try_filled, try_with_capacity};
use crate::error::{Error, Result};
use crate::model::Chain;
use crate::watch::Watch;

impl Chain {
    /// A path of targets solved in order, each warm-started from the previous
    /// solution (the paper's eq. 5); the first from `q0` or the middle of the
    /// limits. When a point's warm start fails, every restart is run and the
    /// converged solution nearest the previous one (in joint steps normalised by
    /// [`Chain::joint_spans`]) is kept.
    ///
    /// With `minimal_motion`, the solved path is then shortened: its *total joint
    /// motion* `Σ_k ‖(q_k − q_{k−1}) / span‖` ([`path_motion`], `q_0` the start)
    /// is lowered by sweeps of [`Chain::minimal_motion_sweep`] over the points
    /// until a sweep lowers it by less than a relative `1e-6` (at most
    /// [`MINIMAL_MOTION_SWEEPS`]). Each point of a redundant arm then moves along
    /// its self-motion only as far as the neighbouring points need; no point's
    /// solution changes unless that lowers the motion, so the result never moves
    /// more than the plain warm start, and every point still meets the tolerances.
    ///
    /// # Errors
    /// As [`Chain::ik_batch`].
    pub fn ik_path(
        &self,
        targets: &[Target],
        q0: Option<&[f64]>,
        opts: &IkOptions,
        minimal_motion: bool,
        q_out: &mut [f64],
        reports: &mut [IkReport],
    ) -> Result<()> {
        let start = self.check_many(targets, q0, opts, q_out, reports)?;
        self.ik_path_unchecked(targets, &start, opts, minimal_motion, q_out, reports);
        Ok(())
    }

    /// [`Chain::ik_path`] without validation.
    pub fn ik_path_unchecked(
        &self,
        targets: &[Target],
        start: &[f64],
        opts: &IkOptions,
        minimal_motion: bool,
        q_out: &mut [f64],
        reports: &mut [IkReport],
    ) {
        let never = |_: u64, _: u64| Ok::<(), std::convert::Infallible>(());
        let Ok(()) =
            self.ik_path_watched(targets, start, opts, minimal_motion, q_out, reports, never);
    }

    /// [`Chain::ik_path_unchecked`] watched by the caller (see [`crate::watch`]),
    /// on the calling thread: `between(done, total)` runs every
    /// [`crate::watch::POLL`] with the points solved so far (each sweep of
    /// `minimal_motion` adds the number of points to `total`); its error stops the
    /// path and is returned, `q_out` and `reports` then partly written.
    ///
    /// # Errors
    /// The error of `between`.
    #[allow(clippy::too_many_arguments)]
    pub fn ik_path_watched<E>(
        &self,
        targets: &[Target],
        start: &[f64],
        opts: &IkOptions,
        minimal_motion: bool,
        q_out: &mut [f64],
        reports: &mut [IkReport],
        mut between: impl FnMut(u64, u64) -> std::result::Result<(), E>,
    ) -> std::result::Result<(), E> {
        let count = targets.len() as u64;
        let mut watch = Watch::new(count, &mut between);
        self.warm_path(targets, start, opts, q_out, reports, &mut watch);
        if minimal_motion {
            for _ in 0..MINIMAL_MOTION_SWEEPS {
                watch.grow(count);
                let more =
                    self.minimal_motion_sweep(targets, start, opts, q_out, reports, &mut watch);
                if watch.stop() || !more {
                    break;
                }
            }
        }
        watch.finish()
    }

    /// The warm-started pass of [`Chain::ik_path`] (without `minimal_motion`), not
    /// validated: `start` is the configuration before the first point. Ends early
    /// when `watch` says stop.
    fn warm_path<E>(
        &self,
        targets: &[Target],
        start: &[f64],
        opts: &IkOptions,
        q_out: &mut [f64],
        reports: &mut [IkReport],
        watch: &mut Watch<'_, E>,
    ) {
        let n = self.dof();
        let mut solver = IkSolver::new(self);
        let mut prev = start.to_vec();
        for ((t, q), r) in targets
            .iter()
            .zip(q_out.chunks_exact_mut(n))
            .zip(reports.iter_mut())
        {
            if watch.stop() {
                return;
            }
            *r = solver.solve_with(t, &prev, opts, Some(&prev), q, &mut || watch.stop());
            prev.copy_from_slice(q);
            watch.advance(1);
        }
    }

    /// One Gauss–Seidel sweep of `minimal_motion` over a solved path (`q`,
    /// `reports`, started from `start`; not validated). At each converged point
    /// `k`, in path order, the task is solved from `q_k` with a damped posture term
    /// pulling toward a reference, `½‖r(q)‖² + ½κ Σ_i D_ii (q_i − q_ref,i)²` (`D`
    /// the solver's Marquardt scaling, `κ` = [`POSTURE_WEIGHT`]; Nakamura &
    /// Hanafusa's damped least squares, J. Dyn. Sys. Meas. Control 108 (1986)
    /// 163–171) until stationary, then the task alone from there; the result
    /// replaces `q_k` only when it converges and lowers the point's share of the
    /// motion, `‖(q_k − q_{k−1}) / span‖ + ‖(q_{k+1} − q_k) / span‖`. The
    /// reference is Weiszfeld's step for that sum (Weiszfeld, Tôhoku Math. J. 43
    /// (1937) 355–386): `q_ref = (w_a q_{k−1} + w_b q_{k+1}) / (w_a + w_b)` with
    /// `w_a`, `w_b` the inverse span-normalised distances of `q_k` to its
    /// neighbours (the minimiser of `w_a‖q − q_{k−1}‖² + w_b‖q − q_{k+1}‖²`, whose
    /// gradient at `q_k` is the sum's); `q_{k−1}` for the last point. Returns
    /// whether the sweep lowered [`path_motion`] by more than a relative `1e-6`.
    /// Each point visited counts one unit of `watch`, and the sweep ends early
    /// (returning false) when `watch` says stop.
    pub fn minimal_motion_sweep<E>(
        &self,
        targets: &[Target],
        start: &[f64],
        opts: &IkOptions,
        q: &mut [f64],
        reports: &mut [IkReport],
        watch: &mut Watch<'_, E>,
    ) -> bool {
        let n = self.dof();
        let spans = self.joint_spans();
        let before = path_motion(&spans, start, q);
        let mut solver = IkSolver::new(self);
        let mut reference = vec![0.0; n];
        let mut cand = vec![0.0; n];
        let count = targets.len();
        for k in 0..count {
            let target = &targets[k];
            if watch.stop() {
                return false;
            }
            watch.advance(1);
            if !reports[k].success {
                continue;
            }
            let (head, tail) = q.split_at_mut(k * n);
            let prev = if k == 0 { start } else { &head[(k - 1) * n..] };
            let (cur, rest) = tail.split_at_mut(n);
            let next = rest.get(..n);
            // Weiszfeld's weights (distances floored at 1e-12)
            let (wa, wb) = match next {
                Some(nx) => (
                    1.0 / step_norm(&spans, prev, cur).max(1e-12),
                    1.0 / step_norm(&spans, cur, nx).max(1e-12),
                ),
                None => (1.0, 0.0),
            };
            for i in 0..n {
                let b = next.map_or(0.0, |nx| nx[i]);
                reference[i] = (wa * prev[i] + wb * b) / (wa + wb);
            }
            let mut stop = || watch.stop();
            let mut budget = Budget::new(opts, n, &mut stop);
            let found =
                solver.nearest_solution(target, cur, &reference, opts, &mut cand, &mut budget);
            let Some(rep) = found else {
                continue;
            };
            let local = |x: &[f64]| {
                step_norm(&spans, prev, x) + next.map_or(0.0, |nx| step_norm(&spans, x, nx))
            };
            if local(&cand) < local(cur) {
                cur.copy_from_slice(&cand);
                reports[k] = IkReport {
                    iterations: reports[k].iterations + rep.iterations,
                    ..rep
                };
            }
        }
        before - path_motion(&spans, start, q) > SWEEP_RTOL * before
    }
}

/// The most sweeps of [`Chain::minimal_motion_sweep`] that `minimal_motion` runs.
pub const MINIMAL_MOTION_SWEEPS: usize = 500;
/// Relative decrease of the total motion below which the sweeps stop.
const SWEEP_RTOL: f64 = 1e-6;

/// `‖(b − a) / span‖`, the span-normalised length of one joint step.
fn step_norm(spans: &[f64], a: &[f64], b: &[f64]) -> f64 {
    let s: f64 = a
        .iter()
        .zip(b)
        .zip(spans)
        .map(|((x, y), w)| ((y - x) / w).powi(2))
        .sum();
    s.sqrt()
}

/// Total joint motion of a path `q` (row-major, `N × n`) started from `start`:
/// `Σ_k ‖(q_k − q_{k−1}) / span‖`, `q_0 = start`, with `spans` from
/// [`Chain::joint_spans`] (what `minimal_motion` lowers).
pub fn path_motion(spans: &[f64], start: &[f64], q: &[f64]) -> f64 {
    let n = spans.len();
    let mut prev = start;
    let mut total = 0.0;
    for row in q.chunks_exact(n.max(1)) {
        total += step_norm(spans, prev, row);
        prev = row;
    }
    total
}

/// The weight `κ` of the posture term of [`Chain::minimal_motion_sweep`],
/// relative to the solver's Marquardt scaling `D`.
pub const POSTURE_WEIGHT: f64 = 1.0;

/// The jump detector of a path: joint steps between consecutive solutions and the
/// points where a step exceeds a fraction of a joint's span.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JumpDetector {
    pub(super) tol: f64,
}

/// Joint steps of a solved path ([`JumpDetector::steps`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PathSteps {
    /// `q[k] − q[k−1]`, row-major `(N, n)`; row 0 is `q[0] − q0`.
    pub joint_step: Vec<f64>,
    /// `max_i |joint_step[k, i]| / span_i` ([`Chain::joint_spans`]); 0 for `k = 0`.
    pub max_joint_step: Vec<f64>,
    /// `max_joint_step[k] > tol`: the path left its IK branch at point `k`.
    pub jump: Vec<bool>,
}

impl JumpDetector {
    /// A detector flagging steps above `tol` of a joint's span.
    ///
    /// # Errors
    /// `tol` not finite and positive.
    pub fn new(tol: f64) -> Result<Self> {
        if !(tol.is_finite() && tol > 0.0) {
            return Err(Error::OutOfRange {
                name: "jump_tol",
                message: format!("expected a finite number > 0, got {tol}"),
            });
        }
        Ok(JumpDetector { tol })
    }

    /// The steps of the path `q` (row-major, `N × dof`) started from `start`.
    ///
    /// # Errors
    /// [`Error::OutOfMemory`] when the step arrays cannot be allocated.
    pub fn steps(&self, chain: &Chain, start: &[f64], q: &[f64]) -> Result<PathSteps> {
        let n = chain.dof();
        let spans = chain.joint_spans();
        let count = q.len() / n.max(1);
        let mut joint_step = try_filled(count * n, 0.0, "joint_step")?;
        let mut max_joint_step = try_filled(count, 0.0, "max_joint_step")?;
        for k in 0..count {
            let prev = if k == 0 {
                start
            } else {
                &q[(k - 1) * n..k * n]
            };
            let mut m: f64 = 0.0;
            for i in 0..n {
                let d = q[k * n + i] - prev[i];
                joint_step[k * n + i] = d;
                m = m.max(d.abs() / spans[i]);
            }
            max_joint_step[k] = if k == 0 { 0.0 } else { m };
        }
        let mut jump = try_with_capacity(count, "jump")?;
        jump.extend(max_joint_step.iter().map(|m| *m > self.tol));
        Ok(PathSteps {
            joint_step,
            max_joint_step,
            jump,
        })
    }
}
