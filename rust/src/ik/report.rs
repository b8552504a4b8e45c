//! What an IK call returns: the reason it stopped and the honest errors, recomputed by FK.

// Index loops mirror the matrix formulas (rows × joints) and stay readable.
#![allow(clippy::needless_range_loop)]

use super::analytic::Method;
use super::options::{residual_rows, IkOptions, Target};
use super::solver::{IkSolver, MAX_ROWS};
use crate::kin::Pose;
use crate::math::norm_n;
use crate::math::rotation_angle;
use crate::model::Chain;

/// Why a solve stopped: the one list of reasons (Python's `IKResult.reason` uses
/// [`Reason::as_str`]).
///
/// A failed solve reports, in this order of precedence: `Unreachable` when the
/// target is proven out of reach; `InCollision` when every configuration found
/// that meets the tolerances collides (the best of them is returned);
/// `Timeout` or `Cancelled` when the budget or the
/// caller ended the restarts; `RestartsExhausted` when every restart ran; else
/// (no restart ran) how its only attempt ended: `StalledAtBound`, `LocalMinimum`
/// or `IterationLimit`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Reason {
    /// Position (and orientation) errors within tolerance.
    Converged,
    /// Proven: the target position lies farther from the base than
    /// [`Chain::reach_bound`] (by more than `tol`, every position axis counted).
    Unreachable,
    /// The attempt ended at a stationary point of the bounded problem with a joint
    /// held at a limit: the limits keep the tool from the target there.
    StalledAtBound,
    /// The attempt ended at a stationary point with no limit active: a local
    /// minimum of the cost (the target may still be reachable from elsewhere).
    LocalMinimum,
    /// The attempt used `max_iter` trial evaluations while still making progress.
    IterationLimit,
    /// Every restart ran and none converged (the target may still be reachable).
    RestartsExhausted,
    /// The wall-clock budget [`IkOptions::timeout`] ended the solve.
    Timeout,
    /// The caller's cancellation check ended the solve ([`IkSolver::solve_with`]).
    Cancelled,
    /// Proven by the closed form ([`super::analytic`], `method = Analytic`): no
    /// branch inside the limits reaches the target.
    NoSolution,
    /// Configurations meeting the tolerances were found, and every one collides
    /// ([`IkOptions::collision`]); the returned one is the best of them.
    InCollision,
}

impl Reason {
    /// The name used in Python: `"converged"`, `"unreachable"`,
    /// `"stalled_at_bound"`, `"local_minimum"`, `"iteration_limit"`,
    /// `"restarts_exhausted"`, `"timeout"`, `"cancelled"`, `"no_solution"`,
    /// `"in_collision"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Reason::Converged => "converged",
            Reason::Unreachable => "unreachable",
            Reason::StalledAtBound => "stalled_at_bound",
            Reason::LocalMinimum => "local_minimum",
            Reason::IterationLimit => "iteration_limit",
            Reason::RestartsExhausted => "restarts_exhausted",
            Reason::Timeout => "timeout",
            Reason::Cancelled => "cancelled",
            Reason::NoSolution => "no_solution",
            Reason::InCollision => "in_collision",
        }
    }
}

/// The outcome of one solve (the configuration is written separately).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkReport {
    /// Whether the tolerances were met.
    pub success: bool,
    /// `‖p(q) − p̂‖` at the returned `q`, length units (recomputed by FK).
    pub position_error: f64,
    /// Rotation angle between `R(q)` and `R̂`, radians; NaN for position targets.
    pub orientation_error: f64,
    /// Norm of the residual the solver minimised, `√(2F(q))`, at the returned `q`
    /// (recomputed by FK): `position_error` for unmasked position targets,
    /// `√(w_p²‖Δp‖² + w_o²(2 sin(θ/2))²)` for unmasked poses, `‖diag(mask) e‖`
    /// with a mask.
    pub task_error: f64,
    /// Trial evaluations summed over all attempts.
    pub iterations: usize,
    /// Restarts used (0 when the first attempt converged).
    pub restarts: usize,
    /// Why the solve stopped (the precedence is documented on [`Reason`]).
    pub reason: Reason,
    /// Which solver answered: [`Method::Numeric`] or [`Method::Analytic`].
    pub method: Method,
    /// A closed-form branch at a singular pose: one representative of a
    /// continuum of solutions (see [`super::analytic`]).
    pub singular: bool,
}

/// Honest errors at `q`: position distance, (pose targets) rotation angle and the
/// norm of the minimised residual, recomputed from a fresh forward kinematics. A
/// problem of three position rows takes its position from
/// [`Chain::position_unchecked`] (so a position-masked pose target reports the
/// errors of the position target bit for bit), and only a pose target evaluates
/// the rotation ([`Chain::fk_unchecked`]).
pub(super) fn errors(
    chain: &Chain,
    target: &Target,
    opts: &IkOptions,
    q: &[f64],
) -> (f64, f64, f64) {
    let t = match target {
        Target::Position(_) => Pose::IDENTITY,
        Target::Pose(_) => chain.fk_unchecked(q),
    };
    let t = match residual_rows(target, opts) {
        3 => Pose {
            translation: chain.position_unchecked(q),
            ..t
        },
        _ => t,
    };
    errors_of(target, opts, &t)
}

/// [`errors`] of a configuration whose tool pose by forward kinematics is `t`
/// (of a problem of more than three rows: a pose target).
pub(super) fn errors_of(target: &Target, opts: &IkOptions, t: &Pose) -> (f64, f64, f64) {
    let m = residual_rows(target, opts);
    let mut r = [0.0; MAX_ROWS];
    IkSolver::residual(target, opts, t, &mut r);
    let task = norm_n(&r[..m]);
    let p = target.position();
    let d = [
        t.translation[0] - p[0],
        t.translation[1] - p[1],
        t.translation[2] - p[2],
    ];
    let pe = norm_n(&d);
    let oe = match target {
        Target::Position(_) => f64::NAN,
        Target::Pose(pt) => rotation_angle(t, pt),
    };
    (pe, oe, task)
}
