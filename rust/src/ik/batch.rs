//! IK of many targets, each from the same start, in parallel.

// Index loops mirror the matrix formulas (rows × joints) and stay readable.
#![allow(clippy::needless_range_loop)]

use super::analytic;
use super::options::{check_mask, check_target, IkOptions, Target};
use super::report::IkReport;
use super::solver::IkSolver;
use crate::error::{Error, Result};
use crate::model::Chain;
use crate::watch::{watched, Shared, Watch};

impl Chain {
    /// Independent targets solved in parallel, each from the same start (`q0`, or
    /// the middle of the limits). Results equal one-by-one [`Chain::ik`] calls bit
    /// for bit. `q_out` is row-major `(N, n)`.
    ///
    /// # Errors
    /// As [`Chain::ik`], plus `q_out` of the wrong length.
    pub fn ik_batch(
        &self,
        targets: &[Target],
        q0: Option<&[f64]>,
        opts: &IkOptions,
        q_out: &mut [f64],
        reports: &mut [IkReport],
    ) -> Result<()> {
        let start = self.check_many(targets, q0, opts, q_out, reports)?;
        self.ik_batch_unchecked(targets, &start, opts, q_out, reports);
        Ok(())
    }

    /// Validates the arguments of [`Chain::ik_batch`] and [`Chain::ik_path`];
    /// returns the start configuration (`q0`, or the middle of the limits).
    ///
    /// # Errors
    /// As [`Chain::ik_batch`], and [`Error::OutOfMemory`] when a solver's buffers
    /// cannot be allocated ([`IkSolver::try_new`]).
    pub fn check_many(
        &self,
        targets: &[Target],
        q0: Option<&[f64]>,
        opts: &IkOptions,
        q_out: &[f64],
        reports: &[IkReport],
    ) -> Result<Vec<f64>> {
        opts.validate()?;
        check_outputs(targets.len(), self.dof(), q_out, reports)?;
        for (k, t) in targets.iter().enumerate() {
            check_target(t, "targets", Some(k))?;
            check_mask(t, opts, "targets", Some(k))?;
        }
        if let Some(t) = targets.first() {
            analytic::check_method(self, t, opts)?;
        }
        // the `dof × dof` buffers of a solver fit (the work makes a few more)
        IkSolver::try_new(self)?;
        self.start_from(q0)
    }

    /// The first start of a solve: `q0` checked ([`Chain::check_start`]), or the
    /// middle of the limits (the paper's `q_max / 2`) when `None`.
    pub fn start_from(&self, q0: Option<&[f64]>) -> Result<Vec<f64>> {
        match q0 {
            Some(q) => {
                self.check_start(q, "q0")?;
                Ok(q.to_vec())
            }
            None => Ok(self.mid()),
        }
    }

    /// [`Chain::ik_batch`] without validation: `targets` finite, `start` a valid
    /// start, `opts` valid, outputs of the right sizes.
    pub fn ik_batch_unchecked(
        &self,
        targets: &[Target],
        start: &[f64],
        opts: &IkOptions,
        q_out: &mut [f64],
        reports: &mut [IkReport],
    ) {
        self.batch_parallel(targets, start, opts, q_out, reports, &Shared::default());
    }

    /// [`Chain::ik_batch_unchecked`] watched by the caller (see [`crate::watch`]):
    /// `between(done, total)` runs on the calling thread every
    /// [`crate::watch::POLL`] with the targets solved so far, and its error stops
    /// the batch (every solve polls it through [`IkSolver::solve_with`]) and is
    /// returned; `q_out` and `reports` are then partly written.
    ///
    /// # Errors
    /// The error of `between`.
    pub fn ik_batch_watched<E>(
        &self,
        targets: &[Target],
        start: &[f64],
        opts: &IkOptions,
        q_out: &mut [f64],
        reports: &mut [IkReport],
        mut between: impl FnMut(u64, u64) -> std::result::Result<(), E>,
    ) -> std::result::Result<(), E> {
        let total = targets.len() as u64;
        if targets.len() < MIN_PARALLEL_TARGETS {
            // on the calling thread
            let mut watch = Watch::new(total, &mut between);
            let mut solver = IkSolver::new(self);
            let mut stop = || watch.stop();
            let done = solve_each(&mut solver, targets, start, opts, q_out, reports, &mut stop);
            watch.advance(done as u64);
            return watch.finish();
        }
        watched(
            total,
            |shared| self.batch_parallel(targets, start, opts, q_out, reports, shared),
            between,
        )
    }

    /// The batch on every core: chunks of targets, one solver per parallel job;
    /// each solve counted in `shared` and stopped by it.
    fn batch_parallel(
        &self,
        targets: &[Target],
        start: &[f64],
        opts: &IkOptions,
        q_out: &mut [f64],
        reports: &mut [IkReport],
        shared: &Shared,
    ) {
        let n = self.dof();
        let count = targets.len();
        let run =
            |solver: &mut IkSolver<'_>, ts: &[Target], qs: &mut [f64], rs: &mut [IkReport]| {
                let mut stop = || shared.stopped();
                let done = solve_each(solver, ts, start, opts, qs, rs, &mut stop);
                shared.advance(done as u64);
            };
        if count < MIN_PARALLEL_TARGETS {
            run(&mut IkSolver::new(self), targets, q_out, reports);
            return;
        }
        let threads = crate::par::threads().max(1);
        let chunk = (count / (threads * 16)).clamp(4, 1024);
        let parts: Vec<_> = targets
            .chunks(chunk)
            .zip(q_out.chunks_mut(chunk * n))
            .zip(reports.chunks_mut(chunk))
            .collect();
        // One solver per parallel job (`for_each_init`), reused by every chunk the
        // job runs, rather than one per chunk.
        crate::par::for_each_init(
            parts,
            || IkSolver::new(self),
            |solver, ((ts, qs), rs)| run(solver, ts, qs, rs),
        );
    }
}

/// Bytes a batch (`path`: a path) of `count` targets of a chain of `dof` joints
/// holds at once as the bindings run it: the targets, configurations and reports
/// of the core, and the per-target result arrays returned (errors, counts, flags,
/// a reason reference; a path's joint steps too).
pub fn batch_bytes(dof: usize, count: usize, path: bool) -> u64 {
    let f = std::mem::size_of::<f64>() as u64;
    let core = (std::mem::size_of::<Target>() + std::mem::size_of::<IkReport>()) as u64;
    // success, four errors, iterations, restarts, reason
    let arrays = 1 + 4 * f + 2 * f + f;
    let steps = if path { dof as u64 * f + f + 1 } else { 0 };
    (count as u64).saturating_mul(core + dof as u64 * f + arrays + steps)
}

/// Batches with fewer targets than this are solved on the calling thread.
const MIN_PARALLEL_TARGETS: usize = 16;

/// Solves `targets` in order from `start` into `q_out` and `reports`, asking
/// `stop` before each target and inside every solve ([`IkSolver::solve_with`]);
/// returns the number solved (all, unless `stop` said so).
fn solve_each(
    solver: &mut IkSolver<'_>,
    targets: &[Target],
    start: &[f64],
    opts: &IkOptions,
    q_out: &mut [f64],
    reports: &mut [IkReport],
    stop: &mut dyn FnMut() -> bool,
) -> usize {
    let n = solver.chain.dof();
    for (k, ((t, q), r)) in targets
        .iter()
        .zip(q_out.chunks_exact_mut(n))
        .zip(reports.iter_mut())
        .enumerate()
    {
        if stop() {
            return k;
        }
        *r = solver.solve_with(t, start, opts, None, q, stop);
    }
    targets.len()
}

fn check_outputs(count: usize, n: usize, q_out: &[f64], reports: &[IkReport]) -> Result<()> {
    if q_out.len() != count * n || reports.len() != count {
        return Err(Error::OutOfRange {
            name: "q_out",
            message: format!(
                "expected {} joint values and {count} reports, got {} and {}",
                count * n,
                q_out.len(),
                reports.len()
            ),
        });
    }
    Ok(())
}
