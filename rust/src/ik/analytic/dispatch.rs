//! Where the IK entry points hand a solve to the closed form ([`IkOptions::method`]).
//!
//! * `ik`, `ik_batch`, `ik_path`, the capability and placement maps (all through
//!   [`IkSolver::solve_with`]): the in-limit branch nearest the start (for a path,
//!   the previous point's solution: the branch continues); with `Auto` the
//!   numeric solver runs only when the chain or the task has no closed form or no
//!   in-limit branch meets the tolerances. A 7-joint arm's closed form holds one
//!   joint at its start value, which is not the solution nearest the start on the
//!   self-motion (a path would jump between its samples): `Auto` leaves those
//!   solves to the numeric solver, and `Analytic` asks for the closed form itself
//!   ([`seeks_nearest`]).
//! * `ik_solutions`: every in-limit branch ([`Analytic::all`]), nearest the start
//!   first; with `Auto` the numeric search runs only where the closed form is not
//!   complete (a 7-joint arm's branches are samples of its self-motion) and found
//!   nothing.

use super::{Analytic, Branch, Method, Task};
use crate::error::{Error, Result};
use crate::ik::report::{errors, errors_of};
use crate::ik::{IkOptions, IkReport, IkSolver, Reason, Target};
use crate::model::Chain;
use std::cell::RefCell;

/// Checks that `method` can be honoured by `chain`: `Analytic` needs a closed
/// form. `arg` names the argument in the error (`"method"`, `"ik_method"`).
///
/// # Errors
/// [`Error::OutOfRange`] naming `arg`, saying why.
pub fn check_arm(chain: &Chain, method: Method, arg: &'static str) -> Result<()> {
    if method != Method::Analytic || with_closed_form(chain, |a| a.is_some()) {
        return Ok(());
    }
    Err(Error::OutOfRange {
        name: arg,
        message: format!(
            "\"analytic\" needs an arm with a closed-form decomposition, and this arm has \
             none (its ik_method is \"numeric\"); use {arg}=\"auto\" or \"numeric\""
        ),
    })
}

/// Checks that `method = Analytic` can be honoured: the chain has a closed form
/// ([`check_arm`]) and `target` is a task it solves.
///
/// # Errors
/// [`Error::OutOfRange`] naming `method`, saying why.
pub fn check_method(chain: &Chain, target: &Target, opts: &IkOptions) -> Result<()> {
    if opts.method != Method::Analytic {
        return Ok(());
    }
    check_arm(chain, opts.method, "method")?;
    if Task::of(target, opts).is_none() {
        return Err(Error::OutOfRange {
            name: "method",
            message: "\"analytic\" solves (4, 4) pose targets (with no mask, or a mask in \
                      the target frame that frees one rotation axis only); this target \
                      needs method=\"auto\" or \"numeric\""
                .into(),
        });
    }
    Ok(())
}

/// The name of `chain`'s closed form ([`Analytic::name`]), `None` without one.
pub fn ik_method(chain: &Chain) -> Option<String> {
    with_closed_form(chain, |a| a.map(|a| a.name()))
}

thread_local! {
    /// The last chain this thread asked about and its closed form with its
    /// scratch: the decomposition is detected once per arm, not once per call.
    static LAST: RefCell<Option<(Chain, Option<Analytic>)>> = const { RefCell::new(None) };
}

/// `f` of `chain`'s closed form ([`Analytic::detect`]), kept for the next call
/// on this thread while the chain it is asked about equals `chain` (`==` on the
/// whole chain: any change of an axis, a limit, the base or the tool detects
/// again).
fn with_closed_form<R>(chain: &Chain, f: impl FnOnce(Option<&mut Analytic>) -> R) -> R {
    LAST.with(|last| match last.try_borrow_mut() {
        Ok(mut last) => {
            if !last.as_ref().is_some_and(|(c, _)| c == chain) {
                *last = Some((chain.clone(), Analytic::detect(chain)));
            }
            f(last.as_mut().and_then(|(_, a)| a.as_mut()))
        }
        // re-entered from inside `f`: detect on the spot
        Err(_) => f(Analytic::detect(chain).as_mut()),
    })
}

/// Whether `method` takes `a`'s branch nearest the start as the answer of a
/// single solve: always for `Analytic`; for `Auto`, only where the closed form
/// has no locked joint (a 6-joint decomposition), since a locked joint's start
/// value is not the nearest point of a 7-joint arm's self-motion (where the
/// start's own branch is singular or out of the limits there, the branch found
/// is another one).
fn seeks_nearest(a: &Analytic, method: Method) -> bool {
    method == Method::Analytic || a.locked_joint().is_none()
}

impl IkSolver<'_> {
    /// The chain's closed form, detected once per solver.
    fn analytic(&mut self) -> Option<&mut Analytic> {
        let chain = self.chain;
        self.analytic
            .get_or_insert_with(|| Analytic::detect(chain).map(Box::new))
            .as_deref_mut()
    }

    /// The closed-form answer of [`IkSolver::solve_with`], or `None` to run the
    /// numeric solver.
    pub(crate) fn closed_form(
        &mut self,
        target: &Target,
        start: &[f64],
        opts: &IkOptions,
        q_out: &mut [f64],
    ) -> Option<IkReport> {
        if opts.method == Method::Numeric {
            return None;
        }
        let task = Task::of(target, opts)?;
        let chain = self.chain;
        let a = self.analytic()?;
        if !seeks_nearest(a, opts.method) {
            return None;
        }
        match a.nearest(chain, &task, start, opts, q_out) {
            Some(b) => Some(report(target, opts, &b)),
            None if opts.method == Method::Analytic => {
                Some(no_solution(chain, &task, target, opts, start, q_out))
            }
            None => None,
        }
    }

    /// The closed-form answer of [`Chain::ik_solutions`], or `None` to run the
    /// numeric search.
    pub(crate) fn closed_form_solutions(
        &mut self,
        target: &Target,
        start: &[f64],
        opts: &IkOptions,
        max_solutions: usize,
        min_distance: f64,
    ) -> Option<Vec<(Vec<f64>, IkReport)>> {
        if opts.method == Method::Numeric {
            return None;
        }
        let Some(Task::Pose(p)) = Task::of(target, opts) else {
            return None;
        };
        let chain = self.chain;
        let a = self.analytic()?;
        let mut found = a.all(chain, &p, start, opts, opts.samples, min_distance);
        let complete = a.complete(&Task::Pose(p));
        if found.is_empty() && !complete && opts.method == Method::Auto {
            return None;
        }
        found.truncate(max_solutions);
        Some(
            found
                .into_iter()
                .map(|b| {
                    let rep = report(target, opts, &b);
                    (b.q, rep)
                })
                .collect(),
        )
    }
}

/// The report of a verified branch (errors from its FK, [`Branch::tool`]).
fn report(target: &Target, opts: &IkOptions, b: &Branch) -> IkReport {
    let (pe, oe, task) = errors_of(target, opts, &b.tool);
    IkReport {
        success: true,
        position_error: pe,
        orientation_error: oe,
        task_error: task,
        iterations: b.newton,
        restarts: 0,
        reason: Reason::Converged,
        method: Method::Analytic,
        singular: b.singular,
    }
}

/// The options of a capability map's closed-form solves (position and approach
/// axis, the roll about tool axis `k` free): `Some` when `opts.method` allows
/// the closed form and it is complete for that task (a 6-joint decomposition
/// whose last joint turns about tool axis `k` through the tool point, so the
/// free roll is that joint): then a pair without an in-limit branch is not
/// reachable, and neither restarts nor the numeric solver can reach it.
pub fn complete_for_roll(chain: &Chain, k: usize, opts: &IkOptions) -> Option<IkOptions> {
    if opts.method == Method::Numeric {
        return None;
    }
    let complete = with_closed_form(chain, |a| {
        a.is_some_and(|a| a.locked_joint().is_none() && a.free_roll_is_last_joint(k))
    });
    complete.then_some(IkOptions {
        method: Method::Analytic,
        restarts: 0,
        ..opts.clone()
    })
}

/// [`Chain::ik`]'s closed form, before any numeric solver is built: the report
/// when the closed form answers (`q_out` written), else `None` and, in
/// `tried`, whether the closed form was tried (and found no branch), so that
/// the numeric solver need not try it again.
pub(crate) fn solve_one(
    chain: &Chain,
    target: &Target,
    start: &[f64],
    opts: &IkOptions,
    q_out: &mut [f64],
    tried: &mut bool,
) -> Option<IkReport> {
    if opts.method == Method::Numeric {
        return None;
    }
    let task = Task::of(target, opts)?;
    let found = with_closed_form(chain, |a| {
        let a = a.filter(|a| seeks_nearest(a, opts.method))?;
        *tried = true;
        Some(a.nearest(chain, &task, start, opts, q_out))
    })?;
    match found {
        Some(b) => Some(report(target, opts, &b)),
        None if opts.method == Method::Analytic => {
            Some(no_solution(chain, &task, target, opts, start, q_out))
        }
        None => None,
    }
}

/// The report of `method = Analytic` without an accepted branch: the nearest
/// branch that collides when that is why ([`Reason::InCollision`]), else the
/// start and its errors.
fn no_solution(
    chain: &Chain,
    task: &Task,
    target: &Target,
    opts: &IkOptions,
    start: &[f64],
    q_out: &mut [f64],
) -> IkReport {
    if opts.collision.is_some() {
        let unchecked = IkOptions {
            collision: None,
            ..opts.clone()
        };
        let b = with_closed_form(chain, |a| a?.nearest(chain, task, start, &unchecked, q_out));
        if let Some(b) = b {
            return IkReport {
                success: false,
                reason: Reason::InCollision,
                ..report(target, opts, &b)
            };
        }
    }
    for (i, q) in q_out.iter_mut().enumerate() {
        *q = start[i].clamp(chain.lower()[i], chain.upper()[i]);
    }
    let (pe, oe, task) = errors(chain, target, opts, q_out);
    IkReport {
        success: false,
        position_error: pe,
        orientation_error: oe,
        task_error: task,
        iterations: 0,
        restarts: 0,
        reason: Reason::NoSolution,
        method: Method::Analytic,
        singular: false,
    }
}

impl IkSolver<'_> {
    /// Marks the closed form as tried for the next solves of this solver (see
    /// [`solve_one`]): they go straight to the numeric solver.
    pub(crate) fn skip_closed_form(&mut self) {
        self.analytic = Some(None);
    }
}
