//! Distinct solution branches of one target.

// Index loops mirror the matrix formulas (rows × joints) and stay readable.
#![allow(clippy::needless_range_loop)]

use super::analytic::{self, Method};
use super::options::{check_one, IkOptions, Target};
use super::path::POSTURE_WEIGHT;
use super::report::{errors, IkReport, Reason};
use super::restarts::RestartDraw;
use super::solver::{Budget, IkSolver};
use crate::error::{Error, Result};
use crate::math::norm_n;
use crate::model::Chain;
use crate::watch::Watch;

impl Chain {
    /// Distinct configurations inside the limits that reach one target: the
    /// solution branches (elbow up/down, wrist flip, shoulder left/right of a 6R
    /// arm; a spread of the self-motion of a redundant arm).
    ///
    /// Attempts start from `q0` (or the middle of the limits), then from the
    /// restart sequence ([`IkOptions::restarts`] more at most, `seed`, `timeout`);
    /// every converged attempt whose configuration differs from each one kept so far
    /// by more than `min_distance` in some joint (radians or length units) is kept,
    /// until `max_solutions`. Each comes with its report (errors from FK,
    /// `restarts` = the index of the attempt that found it). A target proven out of
    /// reach gives none.
    ///
    /// # Errors
    /// As [`Chain::ik`], plus `max_solutions == 0` or `min_distance` not finite and
    /// positive.
    ///
    /// # Examples
    /// ```
    /// use arm5dof::{ik::{IkOptions, Target}, Chain};
    /// let arm = Chain::paper_arm();
    /// let p = arm.position(&[0.3, 120.0, 0.5, 0.2, 0.1]).unwrap();
    /// let sols = arm
    ///     .ik_solutions(&Target::Position(p), None, &IkOptions::default(), 8, 1e-3)
    ///     .unwrap();
    /// assert!(!sols.is_empty() && sols.len() <= 8);
    /// assert!(sols.iter().all(|(q, rep)| rep.success && arm.within_limits(q, 0.0)));
    /// ```
    pub fn ik_solutions(
        &self,
        target: &Target,
        q0: Option<&[f64]>,
        opts: &IkOptions,
        max_solutions: usize,
        min_distance: f64,
    ) -> Result<Vec<(Vec<f64>, IkReport)>> {
        self.ik_solutions_with(target, q0, opts, max_solutions, min_distance, &mut || false)
    }

    /// [`Chain::ik_solutions`] with a cancellation check before every attempt after
    /// the first and every [`poll_stride`] iterations; a cancelled search returns
    /// the solutions found so far.
    ///
    /// # Errors
    /// As [`Chain::ik_solutions`].
    pub fn ik_solutions_with(
        &self,
        target: &Target,
        q0: Option<&[f64]>,
        opts: &IkOptions,
        max_solutions: usize,
        min_distance: f64,
        cancelled: &mut dyn FnMut() -> bool,
    ) -> Result<Vec<(Vec<f64>, IkReport)>> {
        check_one(target, opts)?;
        analytic::check_method(self, target, opts)?;
        if max_solutions == 0 {
            return Err(Error::OutOfRange {
                name: "max_solutions",
                message: "expected an integer >= 1, got 0".into(),
            });
        }
        if !(min_distance.is_finite() && min_distance > 0.0) {
            return Err(Error::OutOfRange {
                name: "min_distance",
                message: format!("expected a finite number > 0, got {min_distance}"),
            });
        }
        let start = self.start_from(q0)?;
        let mut solver = IkSolver::try_new(self)?;
        Ok(solver.solutions(target, &start, opts, max_solutions, min_distance, cancelled))
    }

    /// [`Chain::ik_solutions`] watched by the caller, as [`Chain::ik_watched`].
    ///
    /// # Errors
    /// Outer: the error of `between`; inner: as [`Chain::ik_solutions`].
    #[allow(clippy::type_complexity)]
    pub fn ik_solutions_watched<E>(
        &self,
        target: &Target,
        q0: Option<&[f64]>,
        opts: &IkOptions,
        (max_solutions, min_distance): (usize, f64),
        mut between: impl FnMut(u64, u64) -> std::result::Result<(), E>,
    ) -> std::result::Result<Result<Vec<(Vec<f64>, IkReport)>>, E> {
        let mut watch = Watch::new(1, &mut between);
        let out =
            self.ik_solutions_with(target, q0, opts, max_solutions, min_distance, &mut || {
                watch.stop()
            });
        watch.advance(1);
        watch.finish().map(|()| out)
    }
}

impl IkSolver<'_> {
    /// The minimal-motion solve of one path point (see
    /// [`Chain::minimal_motion_sweep`]): from `start`, the task plus the posture
    /// term toward `reference` until stationary, then the task alone. `None` when
    /// the second phase does not converge.
    pub(super) fn nearest_solution(
        &mut self,
        target: &Target,
        start: &[f64],
        reference: &[f64],
        opts: &IkOptions,
        q_out: &mut [f64],
        budget: &mut Budget<'_>,
    ) -> Option<IkReport> {
        self.posture_ref.copy_from_slice(reference);
        self.posture = POSTURE_WEIGHT;
        let first = self.attempt(target, start, opts, budget);
        self.posture = 0.0;
        let mut trial = std::mem::take(&mut self.trial);
        trial.copy_from_slice(&self.q);
        let second = self.attempt(target, &trial, opts, budget);
        let second = self.accepted(second, opts);
        self.trial = trial;
        if second.reason != Reason::Converged {
            return None;
        }
        q_out.copy_from_slice(&self.q);
        let (pe, oe, task) = errors(self.chain, target, opts, &self.q);
        Some(IkReport {
            success: true,
            position_error: pe,
            orientation_error: oe,
            task_error: task,
            iterations: first.iterations + second.iterations,
            restarts: 0,
            reason: Reason::Converged,
            method: Method::Numeric,
            singular: false,
        })
    }

    /// The search of [`Chain::ik_solutions`] (inputs not validated).
    pub(super) fn solutions(
        &mut self,
        target: &Target,
        start: &[f64],
        opts: &IkOptions,
        max_solutions: usize,
        min_distance: f64,
        cancelled: &mut dyn FnMut() -> bool,
    ) -> Vec<(Vec<f64>, IkReport)> {
        if let Some(found) =
            self.closed_form_solutions(target, start, opts, max_solutions, min_distance)
        {
            return found;
        }
        let mut found: Vec<(Vec<f64>, IkReport)> = Vec::new();
        if self.provably_unreachable(target, opts) {
            return found;
        }
        let mut budget = Budget::new(opts, self.chain.dof(), cancelled);
        let mut draw = RestartDraw::new(opts.seed);
        let reach = self.chain.sample_length() + norm_n(&target.position());
        let mut trial = start.to_vec();
        for k in 0..=opts.restarts {
            if found.len() >= max_solutions {
                break;
            }
            if k > 0 {
                if budget.over() {
                    break;
                }
                draw.next_into(self.chain, self.lower, self.upper, reach, &mut trial);
            }
            let a = self.attempt(target, &trial, opts, &mut budget);
            if self.accepted(a, opts).reason != Reason::Converged {
                continue;
            }
            let q = &self.q;
            let distinct = found
                .iter()
                .all(|(s, _)| s.iter().zip(q).any(|(x, y)| (x - y).abs() > min_distance));
            if distinct {
                let (pe, oe, task) = errors(self.chain, target, opts, q);
                let rep = IkReport {
                    success: true,
                    position_error: pe,
                    orientation_error: oe,
                    task_error: task,
                    iterations: a.iterations,
                    restarts: k,
                    reason: Reason::Converged,
                    method: Method::Numeric,
                    singular: false,
                };
                found.push((q.clone(), rep));
            }
        }
        found
    }
}
