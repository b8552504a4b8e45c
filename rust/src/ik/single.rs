//! IK of one target: the checked entry points on [`Chain`].

// Index loops mirror the matrix formulas (rows × joints) and stay readable.
#![allow(clippy::needless_range_loop)]

use super::analytic;
use super::options::{check_one, IkOptions, Target};
use super::report::IkReport;
use super::solver::IkSolver;
use crate::error::{Error, Result};
use crate::model::Chain;
use crate::watch::Watch;

impl Chain {
    /// Checks a start configuration: one finite value per joint, inside the limits.
    ///
    /// # Errors
    /// Wrong length, a non-finite value, or a value outside `[lower, upper]`.
    pub fn check_start(&self, q0: &[f64], name: &'static str) -> Result<()> {
        self.check_config(q0, name)?;
        for (i, &v) in q0.iter().enumerate() {
            let (lo, hi) = (self.lower()[i], self.upper()[i]);
            if !(lo <= v && v <= hi) {
                return Err(Error::OutOfRange {
                    name,
                    message: format!("{name}[{i}] = {v} is outside the joint limits [{lo}, {hi}]"),
                });
            }
        }
        Ok(())
    }

    /// Bounded inverse kinematics of one target (see the module documentation).
    ///
    /// `q0 = None` starts from the middle of the limits ([`Chain::mid`], the
    /// paper's `q_max/2`). Returns the configuration (always inside the limits) and
    /// the report; not converging is a report, not an error.
    ///
    /// # Errors
    /// Invalid options, a non-finite target, or a bad `q0` (length, finiteness,
    /// outside the limits).
    ///
    /// # Examples
    /// ```
    /// use arm5dof::{ik::{IkOptions, Target}, Chain};
    /// let arm = Chain::paper_arm();
    /// let q_true = [0.3, 120.0, 0.5, 0.2, 0.1];
    /// let p = arm.position(&q_true).unwrap();
    /// let (q, rep) = arm.ik(&Target::Position(p), None, &IkOptions::default()).unwrap();
    /// assert!(rep.success && rep.position_error <= 1e-9);
    /// assert!(arm.within_limits(&q, 0.0));
    /// ```
    pub fn ik(
        &self,
        target: &Target,
        q0: Option<&[f64]>,
        opts: &IkOptions,
    ) -> Result<(Vec<f64>, IkReport)> {
        self.ik_with(target, q0, opts, &mut || false)
    }

    /// [`Chain::ik`] with a cancellation check before every restart and every
    /// [`poll_stride`] iterations (see [`IkSolver::solve_with`]).
    ///
    /// # Errors
    /// As [`Chain::ik`].
    pub fn ik_with(
        &self,
        target: &Target,
        q0: Option<&[f64]>,
        opts: &IkOptions,
        cancelled: &mut dyn FnMut() -> bool,
    ) -> Result<(Vec<f64>, IkReport)> {
        check_one(target, opts)?;
        analytic::check_method(self, target, opts)?;
        let start = self.start_from(q0)?;
        let mut q = vec![0.0; self.dof()];
        let mut tried = false;
        if let Some(rep) = analytic::solve_one(self, target, &start, opts, &mut q, &mut tried) {
            return Ok((q, rep));
        }
        let mut solver = IkSolver::try_new(self)?;
        if tried {
            solver.skip_closed_form();
        }
        let rep = solver.solve_with(target, &start, opts, None, &mut q, cancelled);
        Ok((q, rep))
    }

    /// [`Chain::ik`] watched by the caller (see [`crate::watch`]): one unit of
    /// work; `between` runs every [`crate::watch::POLL`] of the solve, and its
    /// error ends the solve and is returned (outer error).
    ///
    /// # Errors
    /// Outer: the error of `between`; inner: as [`Chain::ik`].
    pub fn ik_watched<E>(
        &self,
        target: &Target,
        q0: Option<&[f64]>,
        opts: &IkOptions,
        mut between: impl FnMut(u64, u64) -> std::result::Result<(), E>,
    ) -> std::result::Result<Result<(Vec<f64>, IkReport)>, E> {
        let mut watch = Watch::new(1, &mut between);
        let out = self.ik_with(target, q0, opts, &mut || watch.stop());
        watch.advance(1);
        watch.finish().map(|()| out)
    }
}
