//! Joint-limit-bounded inverse kinematics: a box-constrained Levenberg–Marquardt
//! solver for single targets, warm-started paths (the paper's eq. 5) and parallel
//! batches.
//!
//! # Problem
//! The paper (section 2.3, eqs. 2–4) minimises the distance `e(q) = ‖p̂ − p(q)‖`
//! subject to `lower ≤ q ≤ upper`. The kinked norm is replaced by the least-squares
//! cost `F(q) = ½‖r(q)‖²` of the residual vector `r(q) = w_p (p(q) − p̂)` — same
//! minimisers, smooth, and Gauss–Newton-friendly. With a full pose target the
//! residual gains nine rotation rows `w_o/√2 (R(q) − R̂)` (column by column, the
//! chordal distance), so `F = ½ w_p²‖Δp‖² + ½ w_o² (2 sin(θ/2))²` with `θ` the
//! rotation angle between `R(q)` and `R̂` (`≈ ½ w_o² θ²` for small angles). Its
//! Jacobian is exact: `∂R[:,k]/∂q_i = ω_i × R[:,k]` with `ω_i` the angular rows
//! of the geometric Jacobian (Siciliano et al. 2009, eq. 3.30).
//!
//! # Task-axis mask
//! [`IkOptions::mask`] `= m = [m_x, m_y, m_z, m_rx, m_ry, m_rz]`, non-negative
//! weights of the six task axes in the base frame (Robotics Toolbox's `mask`
//! semantics: 0 frees an axis, 1 keeps it, other values weigh it). The residual
//! is `r = diag(m) e` with `e = [p(q) − p̂, φ(q)]` and `φ = log(R(q) R̂ᵀ)` the
//! rotation vector of the orientation error, in the base frame (`‖φ‖ = θ`, the
//! rotation angle; RTB's `ik_LM` uses the same vector with the opposite sign).
//! Its Jacobian is exact: `∂φ/∂q_i = J_l⁻¹(φ) ω_i` with the inverse left
//! Jacobian of SO(3) (Barfoot, *State Estimation for Robotics*, 2017, eq. 7.94),
//! bounded for `θ ≤ π`. Rows whose weight is 0 are inert; without a rotation
//! weight (or for a position target, where only `m_x, m_y, m_z` may be non-zero)
//! only the three position rows exist, so `m = [1, 1, 1, 0, 0, 0]` is the
//! position-only problem bit for bit. A masked attempt has **converged** when the
//! unweighted masked components meet the tolerances: `‖(Δp_k)_{m_k>0}‖ ≤ tol`
//! and `‖(φ_k)_{m_k>0}‖ ≤ orientation_tol` (the weights shape the compromise of
//! an infeasible task, not the tolerances' units).
//!
//! Why two orientation residuals: the chordal rows above have no per-axis
//! components (they live in matrix entries), so they cannot be masked; the
//! rotation vector can, but is not smooth at `θ = π`, where `φ` jumps to `−φ`
//! (the masked cost `Σ m_k² φ_k²` stays continuous there, its gradient does not:
//! `θ²` has a ridge at `θ = π`). For the unmasked full pose the chordal cost, smooth
//! everywhere with no branch cut, stays the default; the mask uses the log. The
//! small-angle cross-product form `½Σ r̂_k × r_k = sin θ · a` was rejected: it
//! vanishes again at `θ = π` and would report a half-turn error as converged.
//! `weights` and `mask` are exclusive (`mask = [w_p, w_p, w_p, w_o, w_o, w_o]`
//! expresses both).
//!
//! # Reported errors
//! `position_error` is always the full distance `‖p(q) − p̂‖` and
//! `orientation_error` the full rotation angle `θ` (pose targets), whatever the
//! mask: the truth about the returned `q`. `task_error = ‖r(q)‖ = √(2F)` is the
//! norm of the residual that was minimised. All three are recomputed by FK.
//!
//! # Method: projected Levenberg–Marquardt with an active set
//! Each iteration, at a point `q` that is always inside the box:
//! 1. the *active set* holds the joints sitting on a limit whose gradient
//!    `g = Jᵀr` points outwards (`q_i = lower_i, g_i > 0` or `q_i = upper_i,
//!    g_i < 0`); they are frozen for this step — the binding-set rule of
//!    Bertsekas, "Projected Newton methods for optimization problems with simple
//!    constraints", SIAM J. Control Optim. 20 (1982) 221–246;
//! 2. the free joints take the damped Gauss–Newton step
//!    `(J_FᵀJ_F + μ D_F) h_F = −g_F` with a diagonal scaling `D` that makes the
//!    step independent of units: `D_ii = c / span_i²`, Marquardt's scaling
//!    (Moré, "The Levenberg–Marquardt algorithm: implementation and theory",
//!    LNM 630 (1978)) in the range-normalised coordinates `u_i = q_i / span_i`
//!    (`span_i` = limit range, or 2π / a reach length for unbounded joints,
//!    [`Chain::joint_spans`]), with `c` the mean of `(JᵀJ)_ii span_i²`. For a
//!    redundant arm the step is then the one moving every joint by the least
//!    fraction of its range, which keeps warm-started paths smooth (measured on
//!    the paper's spiral: largest step 0.14 of a joint range, against 0.23 with
//!    `D = diag(JᵀJ)`; cold success was equal). With three residual rows (position
//!    targets) and no posture term the same step is computed in the equivalent
//!    3 × 3 form `h_F = −D_F⁻¹J_Fᵀ (J_F D_F⁻¹J_Fᵀ + μI)⁻¹ r` (`IkSolver::factor_rows`);
//! 3. the trial point is the projection `P(q + h)` onto the box — the projected LM
//!    of Kanzow, Yamashita & Fukushima, J. Comput. Appl. Math. 172 (2004) 375–397 —
//!    so **every iterate satisfies the limits exactly** (projection is a clamp,
//!    nothing is wrapped: prismatic and revolute joints alike);
//! 4. the gain ratio `ρ = (F(q) − F(P(q+h))) / (L(0) − L(h_eff))` against the
//!    linear model with the projected step decides acceptance, and the damping
//!    follows Nielsen's update (Nielsen, "Damping parameter in Marquardt's method",
//!    IMM-REP-1999-05; Madsen, Nielsen & Tingleff, *Methods for non-linear least
//!    squares problems*, 2004, eq. 3.16): on success `μ ← μ·max(1/3, 1−(2ρ−1)³)`,
//!    `ν ← 2`, on failure `μ ← μν`, `ν ← 2ν`.
//!
//! # Stopping
//! * `converged`: position error `≤ tol` (default `1e-9` length units) and, for
//!   pose targets, orientation error `≤ orientation_tol` (rad); with a mask, the
//!   masked components (see above). An attempt stops at
//!   the first iterate within the tolerance; with Gauss–Newton's fast final
//!   convergence that iterate is usually well inside it (10,000 random reachable
//!   targets of the paper arm, cold: median error 8e-11 mm, maximum 1.0e-9 mm,
//!   median 6 evaluations). `tol` is absolute: for an arm described in very large
//!   numbers (reach ≳ 1e6 units) raise it above the rounding of FK (~1e-16 · reach);
//! * a stationary point of the bounded problem: every free joint's gradient is
//!   orthogonal to the residual (`|g_i| ≤ 1e-10 ‖r‖ ‖J_i‖`), the step is below
//!   `step_tol·(1+|q_i|)` for every joint, an accepted step lowers the cost (and
//!   the model predicted it to lower it) by less than `1e-12·F` (MINPACK's `ftol`
//!   test; it ends the linear final convergence of large-residual, i.e.
//!   unreachable, targets), or the damping overflows — reported as
//!   `stalled_at_bound` when a limit blocks at least one joint, else
//!   `local_minimum` (an interior stationary point of the cost);
//! * `iteration_limit`: `max_iter` trial evaluations (accepted or rejected).
//!
//! A revolute joint that a limit holds against an outward gradient, and whose
//! value one turn away lies inside its limits, continues from there (same tool
//! pose, see `IkSolver::wrap_blocked`): a joint of limits `±π` is not stopped by
//! its limit.
//!
//! Then up to `restarts` further attempts (default 100): the first from the end of
//! the first attempt with every joint within 5 % of its span from a limit put on
//! that limit (a corner solution at a singular Jacobian is otherwise approached
//! only linearly, see `IkSolver::snapped_start`), the others from a seeded
//! quasi-random sequence over the joint box (Halton with a Cranley–Patterson shift
//! drawn from `seed`, `RestartDraw`; the same stream for every target, so results
//! depend only on the target, the start and the options). The best attempt is
//! kept: a converged one beats any other, then the lowest cost. Joints with an
//! infinite limit are sampled in a finite box (see [`sample_box`]). An optional
//! wall-clock budget ([`IkOptions::timeout`]) and a caller's cancellation check
//! ([`IkSolver::solve_with`]) are consulted before every restart and every
//! [`poll_stride`] iterations inside an attempt, so that neither waits for a long
//! attempt of a large chain; without them the result does not depend on when they
//! are consulted. The reason a failed solve reports is documented once, on
//! [`Reason`].
//!
//! Restarts of a target that *provably* cannot converge end early: when the
//! target position lies farther than [`Chain::reach_bound`] `+ tol` from the base
//! (and every position axis counts), once `unreachable_patience` (default 0: off,
//! every restart runs, so the closest configuration is the best of all attempts)
//! attempts have ended at the same lowest cost within a relative `1e-9`. Success
//! cannot change by construction (a reachable target never meets the bound).
//! Measured on the paper arm (2,000 targets uniform in a ±400 mm cube, all
//! unreachable, `ik_batch` on 2 cores): 70 → 31 µs a solve, 20 → 4.6 restarts;
//! the price is that 3.9 % of those targets return a farther "closest"
//! configuration (at most +2.2 %, 6.7 mm) than with all 20 restarts (the default
//! then). A
//! same-cost rule *without* the reach certificate was rejected: it lowers
//! success on reachable targets (3 repeats: random 6-joint mixed chains 99.99 %
//! → 99.27 %, cold paper-arm targets 100 % → 99.99 %; still 99.98 % with 8).
//!
//! # Allocation
//! An [`IkSolver`] owns every buffer; a solve, and each of its iterations, allocates
//! nothing. Batches and paths build one solver per worker chunk; [`Chain::ik`]
//! (and the Python `Arm.ik`) one per call. A solver keeps the kinematics of the
//! last start it evaluated for a position problem (the tool position, the joint
//! axes and, without a mask, the Jacobian and scaling), reused when the next
//! attempt starts at the same configuration bit for bit: a batch, whose targets
//! all start at `q0`, evaluates that start once per solver. Results do not change.

// Index loops mirror the matrix formulas (rows × joints) and stay readable.
#![allow(clippy::needless_range_loop)]

use crate::alloc::{try_filled, try_with_capacity};
use crate::dh::{Chain, JointKind, Model};
use crate::error::{Error, Result};
use crate::fk::{step_any, Pose, DH_STANDARD};
use crate::geometry::{axis_column, cross, dot, SplitMix64};
use crate::trig::sincos_lanes;
use crate::watch::{watched, Shared, Watch};
use std::time::{Duration, Instant};

pub mod analytic;
pub use analytic::Method;

/// Maximum number of residual rows (3 position + 9 rotation).
const MAX_ROWS: usize = 12;
/// Stationarity threshold: cosine between the residual and a free Jacobian column.
const GTOL: f64 = 1e-10;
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
const FACTOR_POLL_ROWS: usize = 64;

/// What the solver should reach.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// A tool position (length units): the paper's problem.
    Position([f64; 3]),
    /// A full tool pose: rotation columns and translation.
    Pose(Pose),
}

impl Target {
    /// A pose target from a row-major homogeneous 4×4 matrix.
    ///
    /// # Errors
    /// A non-finite entry, a last row other than `[0, 0, 0, 1]`, or a rotation part
    /// that is not a proper rotation (`‖RᵀR − I‖_max > 1e-6` or `det R < 0`).
    /// `name` and `row` (for batches) appear in the message.
    ///
    /// # Examples
    /// ```
    /// use arm5dof::ik::Target;
    /// let m = [1.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 2.0, 0.0, 0.0, 1.0, 3.0, 0.0, 0.0, 0.0, 1.0];
    /// let t = Target::from_matrix(&m, "target", None).unwrap();
    /// assert!(matches!(t, Target::Pose(p) if p.translation == [1.0, 2.0, 3.0]));
    /// ```
    pub fn from_matrix(m: &[f64], name: &'static str, row: Option<usize>) -> Result<Self> {
        let at = || match row {
            Some(r) => format!("{name}[{r}]"),
            None => name.to_string(),
        };
        if m.len() != 16 {
            return Err(Error::BadTarget {
                at: at(),
                message: format!("expected 16 values of a 4x4 matrix, got {}", m.len()),
            });
        }
        if let Some(k) = m.iter().position(|x| !x.is_finite()) {
            let idx = match row {
                Some(r) => format!("{name}[{r}, {}, {}]", k / 4, k % 4),
                None => format!("{name}[{}, {}]", k / 4, k % 4),
            };
            return Err(Error::BadTarget {
                at: idx,
                message: format!("expected a finite number, got {}", m[k]),
            });
        }
        let bottom = [m[12], m[13], m[14], m[15]];
        if bottom != [0.0, 0.0, 0.0, 1.0] {
            return Err(Error::BadTarget {
                at: at(),
                message: format!(
                    "expected a homogeneous transform with last row [0, 0, 0, 1], got {bottom:?}"
                ),
            });
        }
        let col = |c: usize| [m[c], m[4 + c], m[8 + c]];
        let (x, y, z) = (col(0), col(1), col(2));
        let cols = [x, y, z];
        let mut dev: f64 = 0.0;
        for a in 0..3 {
            for b in 0..3 {
                let d = dot(&cols[a], &cols[b]) - if a == b { 1.0 } else { 0.0 };
                dev = dev.max(d.abs());
            }
        }
        let det = dot(&cross(&x, &y), &z);
        if dev > 1e-6 || det < 0.0 {
            return Err(Error::BadTarget {
                at: at(),
                message: format!(
                    "the upper-left 3x3 block is not a rotation matrix (max |R^T R - I| = {dev:.3e}, det = {det:.6})"
                ),
            });
        }
        Ok(Target::Pose(Pose {
            x,
            y,
            z,
            translation: col(3),
        }))
    }

    /// The target position.
    pub fn position(&self) -> [f64; 3] {
        match self {
            Target::Position(p) => *p,
            Target::Pose(p) => p.translation,
        }
    }
}

/// Why a solve stopped: the one list of reasons (Python's `IKResult.reason` uses
/// [`Reason::as_str`]).
///
/// A failed solve reports, in this order of precedence: `Unreachable` when the
/// target is proven out of reach; `Timeout` or `Cancelled` when the budget or the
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
    /// Proven by the closed form ([`analytic`], `method = Analytic`): no branch
    /// inside the limits reaches the target.
    NoSolution,
}

impl Reason {
    /// The name used in Python: `"converged"`, `"unreachable"`,
    /// `"stalled_at_bound"`, `"local_minimum"`, `"iteration_limit"`,
    /// `"restarts_exhausted"`, `"timeout"`, `"cancelled"`, `"no_solution"`.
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
        }
    }
}

/// Tuning of the solver; [`IkOptions::default`] holds the documented defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Position tolerance, length units (> 0). Default `1e-9`.
    pub tol: f64,
    /// Orientation tolerance for pose targets, radians (> 0). Default `1e-9`.
    pub orientation_tol: f64,
    /// Relative step tolerance (> 0): stop when `|h_i| ≤ step_tol (1 + |q_i|)` for
    /// every joint. Default `1e-12`.
    pub step_tol: f64,
    /// Trial evaluations per attempt (≥ 1). Default 100.
    pub max_iter: usize,
    /// Restarts after a failed first attempt (see the module documentation).
    /// Default 100: with fewer, 0.05-0.07 % of random reachable poses of Puma560,
    /// Panda and LWR4 stayed unsolved (20 restarts, tolerances 1e-5).
    pub restarts: usize,
    /// Seed of the restart configurations. Default 0.
    pub seed: u64,
    /// `[w_p, w_o]`: weights of position (per length unit) and orientation (per
    /// radian) in the pose cost, each 0 or in `[1e-100, 1e100]`, not both 0.
    /// Default `[1, 1]`; must stay `[1, 1]` for position targets and when `mask`
    /// is set (the mask holds per-axis weights).
    pub weights: [f64; 2],
    /// Per-axis weights of the task `[x, y, z, rx, ry, rz]` (in the axes of
    /// `mask_frame`), each 0 or in `[1e-100, 1e100]`, not all zero; `0` frees an
    /// axis. `None` (default): the
    /// position-only cost for position targets, the chordal `weights` cost for
    /// poses. The rotation axes need a pose target. See the module documentation.
    pub mask: Option<[f64; 6]>,
    /// End the restarts of a provably unreachable target (beyond
    /// [`Chain::reach_bound`], see the module documentation) once this many
    /// attempts have ended at the same lowest cost (relative `1e-9`); `0` runs
    /// every restart. Default 0.
    pub unreachable_patience: usize,
    /// The frame whose axes `mask` weighs: [`MaskFrame::Base`] (default) or
    /// [`MaskFrame::Target`]. Without a mask every axis counts alike and the frame
    /// changes nothing.
    pub mask_frame: MaskFrame,
    /// Wall-clock budget of one solve, seconds (> 0), checked before every restart
    /// and every [`poll_stride`] iterations of an attempt: when it has run out the
    /// solve ends with the best configuration found so far (reason
    /// [`Reason::Timeout`]). A budget too long for the clock to represent (`inf`,
    /// `1e300`) never ends a solve. `None` (default): only `restarts` bounds the
    /// work, and the result is deterministic.
    pub timeout: Option<f64>,
    /// Which solver answers ([`Method`]): the closed form where the arm and the
    /// task have one, else the numeric solver (`Auto`, default).
    pub method: Method,
    /// Values of the locked joint of a 7-joint arm at which
    /// [`Chain::ik_solutions`] takes every closed-form branch (≥ 1). Default 8.
    pub samples: usize,
}

/// The frame of the task axes that [`IkOptions::mask`] weighs.
///
/// With `R̂` the target rotation, the error `e = [p(q) − p̂, φ]`, `φ = log(R(q) R̂ᵀ)`,
/// is read in the base frame (`Base`) or in the target frame (`Target`):
/// `e_T = [R̂ᵀ(p(q) − p̂), R̂ᵀ φ]`, where `R̂ᵀ φ = log(R̂ᵀ R(q))` is the rotation
/// vector of the tool relative to the target, in target axes. So with `Target`,
/// `mask = [1, 1, 1, 1, 1, 0]` holds the position and the tool's z (approach) axis
/// on the target's and leaves the roll about it free: `R̂ᵀR = Rot_z(γ)` exactly
/// when the z axes agree, and then `R̂ᵀφ = [0, 0, γ]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum MaskFrame {
    /// Axes of the base frame (Robotics Toolbox's `mask`).
    #[default]
    Base,
    /// Axes of the target pose's frame; needs a pose target.
    Target,
}

impl MaskFrame {
    /// `"base"` or `"target"`, the names used in Python.
    pub fn as_str(self) -> &'static str {
        match self {
            MaskFrame::Base => "base",
            MaskFrame::Target => "target",
        }
    }

    /// The frame named `name` (`"base"` or `"target"`).
    ///
    /// # Errors
    /// Any other name.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "base" => Ok(MaskFrame::Base),
            "target" => Ok(MaskFrame::Target),
            other => Err(Error::OutOfRange {
                name: "mask_frame",
                message: format!("expected \"base\" or \"target\", got {other:?}"),
            }),
        }
    }
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            tol: 1e-9,
            orientation_tol: 1e-9,
            step_tol: 1e-12,
            max_iter: 100,
            restarts: 100,
            seed: 0,
            weights: [1.0, 1.0],
            mask: None,
            unreachable_patience: 0,
            mask_frame: MaskFrame::Base,
            timeout: None,
            method: Method::Auto,
            samples: 8,
        }
    }
}

impl IkOptions {
    /// Checks every field.
    ///
    /// # Errors
    /// A tolerance that is not finite and positive, `max_iter == 0`, weights
    /// that are negative, non-finite or both zero, a mask entry that is negative or
    /// non-finite, an all-zero mask, a mask with weights other than `[1, 1]`, or a
    /// timeout that is NaN or not positive.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("tol", self.tol),
            ("orientation_tol", self.orientation_tol),
            ("step_tol", self.step_tol),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::OutOfRange {
                    name,
                    message: format!("expected a finite number > 0, got {v}"),
                });
            }
        }
        if self.max_iter == 0 {
            return Err(Error::OutOfRange {
                name: "max_iter",
                message: "expected an integer >= 1, got 0".into(),
            });
        }
        let [wp, wo] = self.weights;
        if !(wp.is_finite() && wo.is_finite() && wp >= 0.0 && wo >= 0.0 && wp + wo > 0.0) {
            return Err(Error::OutOfRange {
                name: "weights",
                message: format!(
                    "expected (position, orientation) weights, finite, >= 0 and not both 0, got ({wp}, {wo})"
                ),
            });
        }
        for (k, w) in self.weights.iter().enumerate() {
            check_weight("weights", k, *w)?;
        }
        if self.samples == 0 {
            return Err(Error::OutOfRange {
                name: "samples",
                message: "expected an integer >= 1, got 0".into(),
            });
        }
        if let Some(t) = self.timeout {
            if t.is_nan() || t <= 0.0 {
                return Err(Error::OutOfRange {
                    name: "timeout",
                    message: format!("expected a number of seconds > 0 (or None), got {t}"),
                });
            }
        }
        if let Some(mask) = &self.mask {
            if let Some(i) = mask.iter().position(|m| !m.is_finite()) {
                return Err(Error::NonFinite {
                    name: "mask",
                    index: i,
                    value: mask[i],
                });
            }
            if let Some(i) = mask.iter().position(|m| *m < 0.0) {
                return Err(Error::OutOfRange {
                    name: "mask",
                    message: format!(
                        "mask[{i}]: expected a weight >= 0 (0 frees the axis), got {}",
                        mask[i]
                    ),
                });
            }
            for (k, w) in mask.iter().enumerate() {
                check_weight("mask", k, *w)?;
            }
            if mask.iter().all(|m| *m == 0.0) {
                return Err(Error::OutOfRange {
                    name: "mask",
                    message: "expected at least one non-zero weight, got all zeros".into(),
                });
            }
            if self.weights != [1.0, 1.0] {
                return Err(Error::OutOfRange {
                    name: "weights",
                    message: "weights and mask are exclusive (the mask holds per-axis weights: \
                              give (w_p, w_p, w_p, w_o, w_o, w_o))"
                        .into(),
                });
            }
        }
        Ok(())
    }

    /// The instant [`IkOptions::timeout`] ends a solve started now; `None` without
    /// a timeout or when the instant is beyond what the clock represents
    /// (saturated: such a budget never runs out).
    fn deadline(&self) -> Option<Instant> {
        let t = Duration::try_from_secs_f64(self.timeout?).ok()?;
        Instant::now().checked_add(t)
    }

    /// Whether a mask asks for any rotation axis.
    fn masks_rotation(&self) -> bool {
        matches!(&self.mask, Some(m) if m[3..].iter().any(|w| *w != 0.0))
    }
}

/// The range of a non-zero weight: the squares of weighted residuals must neither
/// overflow nor underflow for errors between `1e-50` and `1e50`.
const WEIGHT_RANGE: (f64, f64) = (1e-100, 1e100);

/// A weight is 0 or inside [`WEIGHT_RANGE`] (negative and non-finite weights are
/// reported by the callers' own checks first).
fn check_weight(name: &'static str, k: usize, w: f64) -> Result<()> {
    let (lo, hi) = WEIGHT_RANGE;
    if w.is_finite() && w > 0.0 && !(lo..=hi).contains(&w) {
        return Err(Error::OutOfRange {
            name,
            message: format!(
                "{name}[{k}]: expected 0 or a weight in [{lo:e}, {hi:e}], got {w:e} \
                 (scale the others instead)"
            ),
        });
    }
    Ok(())
}

/// Number of residual rows of `target` under `opts`.
fn residual_rows(target: &Target, opts: &IkOptions) -> usize {
    match (target, &opts.mask) {
        (Target::Position(_), _) => 3,
        (Target::Pose(_), None) => MAX_ROWS,
        (Target::Pose(_), Some(_)) => {
            if opts.masks_rotation() {
                6
            } else {
                3
            }
        }
    }
}

/// The change of axes from the base frame to the mask's frame: identity, or `R̂ᵀ`
/// of a pose target (rows = the target's columns).
#[derive(Clone, Copy)]
enum Axes<'t> {
    Base,
    Target(&'t Pose),
}

impl Axes<'_> {
    #[inline(always)]
    fn apply(&self, v: &[f64; 3]) -> [f64; 3] {
        match self {
            Axes::Base => *v,
            Axes::Target(pt) => [dot(&pt.x, v), dot(&pt.y, v), dot(&pt.z, v)],
        }
    }
}

/// The axes `opts.mask` weighs for `target` ([`IkOptions::mask_frame`]).
#[inline]
fn mask_axes<'t>(target: &'t Target, opts: &IkOptions) -> Axes<'t> {
    match (target, opts.mask_frame) {
        (Target::Pose(pt), MaskFrame::Target) => Axes::Target(pt),
        _ => Axes::Base,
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
    /// continuum of solutions (see [`analytic`]).
    pub singular: bool,
}

/// The finite box restarts sample joint `i` from.
///
/// Finite limits: the limits themselves. A revolute joint with one infinite limit
/// takes one turn (2π) from its finite limit, with both infinite `[−π, π]`. A
/// prismatic joint takes the length `reach` (see [`Chain::sample_length`]) from its
/// finite limit, or `[−reach, reach]`.
pub fn sample_box(kind: JointKind, lo: f64, hi: f64, reach: f64) -> (f64, f64) {
    let span = match kind {
        JointKind::Revolute => 2.0 * std::f64::consts::PI,
        JointKind::Prismatic => reach,
    };
    match (lo.is_finite(), hi.is_finite()) {
        (true, true) => (lo, hi),
        (true, false) => (lo, lo + span),
        (false, true) => (hi - span, hi),
        (false, false) => (-0.5 * span, 0.5 * span),
    }
}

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
    tol: f64,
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

/// Weights, a mask with rotation axes, or a mask in the target frame need a pose
/// target.
fn check_mask(t: &Target, opts: &IkOptions, name: &'static str, row: Option<usize>) -> Result<()> {
    if matches!(t, Target::Position(_)) && opts.weights != [1.0, 1.0] {
        return Err(Error::OutOfRange {
            name: "weights",
            message: "only used with (4, 4) pose targets; a position target needs none".into(),
        });
    }
    if let (Target::Position(_), Some(mask)) = (t, &opts.mask) {
        let at = match row {
            Some(r) => format!("{name}[{r}]"),
            None => name.to_string(),
        };
        if opts.mask_frame == MaskFrame::Target {
            return Err(Error::OutOfRange {
                name: "mask_frame",
                message: format!(
                    "mask_frame=\"target\" needs a (4, 4) pose target (its axes are the \
                     target's); {at} is a position"
                ),
            });
        }
        if let Some(i) = (3..6).find(|&i| mask[i] != 0.0) {
            return Err(Error::OutOfRange {
                name: "mask",
                message: format!(
                    "the rotation axes mask[3:6] need a (4, 4) pose target; {at} is a position, \
                     so only mask[0:3] may be non-zero, got mask[{i}] = {}",
                    mask[i]
                ),
            });
        }
    }
    Ok(())
}

/// The checks of a single-target call: options, the target, the mask against it.
fn check_one(target: &Target, opts: &IkOptions) -> Result<()> {
    opts.validate()?;
    check_target(target, "target", None)?;
    check_mask(target, opts, "target", None)
}

fn check_target(t: &Target, name: &'static str, row: Option<usize>) -> Result<()> {
    let vals: &[f64] = match t {
        Target::Position(p) => p,
        Target::Pose(p) => {
            for v in [p.x, p.y, p.z, p.translation].iter().flatten() {
                if !v.is_finite() {
                    return Err(Error::OutOfRange {
                        name,
                        message: format!("expected finite pose entries, got {v}"),
                    });
                }
            }
            return Ok(());
        }
    };
    if let Some(i) = vals.iter().position(|x| !x.is_finite()) {
        return Err(match row {
            Some(r) => Error::NonFiniteBatch {
                name,
                row: r,
                col: i,
                value: vals[i],
            },
            None => Error::NonFinite {
                name,
                index: i,
                value: vals[i],
            },
        });
    }
    Ok(())
}

/// Rotation angle between two rotation matrices given by columns, from
/// `M = R̂ᵀR`: `cos θ = (tr M − 1)/2`, `sin θ = ‖vee(M − Mᵀ)‖/2`, `θ = atan2`.
fn rotation_angle(a: &Pose, b: &Pose) -> f64 {
    let ca = [a.x, a.y, a.z];
    let cb = [b.x, b.y, b.z];
    let m = |i: usize, j: usize| dot(&ca[i], &cb[j]);
    let tr = m(0, 0) + m(1, 1) + m(2, 2);
    let v = [m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1)];
    let s = 0.5 * dot(&v, &v).sqrt();
    let c = 0.5 * (tr - 1.0);
    s.atan2(c)
}

/// The rotation vector `φ = log(R_a R_bᵀ)` in the base frame (`R_a = exp([φ]×) R_b`),
/// `‖φ‖ = θ ∈ [0, π]` the rotation angle of [`rotation_angle`].
///
/// With `E = R_a R_bᵀ`, `v = vee(E − Eᵀ) = 2 sin θ · a` and `cos θ = (tr E − 1)/2`:
/// `φ = θ/(2 sin θ) · v` (series `½(1 + θ²/6)` for `θ < 1e-4`). Near `π`
/// (`cos θ < −0.9`), where `v` loses its digits, the axis comes from the symmetric
/// part `(E + Eᵀ)/2 − cos θ·I = (1 − cos θ) a aᵀ` (largest diagonal column), its
/// sign from `v` (Murray, Li & Sastry 1994, §2.2; Barfoot 2017, §7.1.2).
fn rotation_log(a: &Pose, b: &Pose) -> [f64; 3] {
    let ca = [a.x, a.y, a.z];
    let cb = [b.x, b.y, b.z];
    let mut e = [[0.0; 3]; 3];
    for (i, row) in e.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = ca[0][i] * cb[0][j] + ca[1][i] * cb[1][j] + ca[2][i] * cb[2][j];
        }
    }
    let v = [e[2][1] - e[1][2], e[0][2] - e[2][0], e[1][0] - e[0][1]];
    let s = 0.5 * norm3(&v);
    let c = 0.5 * (e[0][0] + e[1][1] + e[2][2] - 1.0);
    let theta = s.atan2(c);
    if c > -0.9 {
        let f = if theta < 1e-4 {
            0.5 * (1.0 + theta * theta / 6.0)
        } else {
            0.5 * theta / s
        };
        return [f * v[0], f * v[1], f * v[2]];
    }
    let b = |i: usize, j: usize| 0.5 * (e[i][j] + e[j][i]) - if i == j { c } else { 0.0 };
    let j = (0..3)
        .max_by(|&x, &y| b(x, x).total_cmp(&b(y, y)))
        .unwrap_or(0);
    let col = [b(0, j), b(1, j), b(2, j)];
    let len = norm3(&col);
    if len == 0.0 {
        return [0.0; 3];
    }
    let sign = if dot(&col, &v) < 0.0 { -1.0 } else { 1.0 };
    let f = sign * theta / len;
    [f * col[0], f * col[1], f * col[2]]
}

/// `J_l⁻¹(φ) w` with the inverse left Jacobian of SO(3),
/// `J_l⁻¹(φ) = I − ½[φ]× + (1/θ² − cot(θ/2)/(2θ)) [φ]×²`, `θ = ‖φ‖`
/// (Barfoot, *State Estimation for Robotics*, 2017, eq. 7.94; series
/// `1/12 + θ²/720` for `θ < 1e-2`). It maps the angular velocity `ω` of `R_a` to
/// `φ̇` for `φ = log(R_a R_bᵀ)`, `R_b` fixed; bounded for `θ ≤ π`.
fn left_jacobian_inv_mul(phi: &[f64; 3], w: &[f64; 3]) -> [f64; 3] {
    let t2 = dot(phi, phi);
    let theta = t2.sqrt();
    let k = if theta < 1e-2 {
        1.0 / 12.0 + t2 / 720.0
    } else {
        1.0 / t2 - 1.0 / (2.0 * theta * (0.5 * theta).tan())
    };
    let pw = cross(phi, w);
    let ppw = cross(phi, &pw);
    [
        w[0] - 0.5 * pw[0] + k * ppw[0],
        w[1] - 0.5 * pw[1] + k * ppw[1],
        w[2] - 0.5 * pw[2] + k * ppw[2],
    ]
}

/// Primes of the Halton sequence's coordinates, one per joint.
const PRIMES: [u64; 24] = [
    2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53, 59, 61, 67, 71, 73, 79, 83, 89,
];

/// The radical inverse of `k` in base `b` (van der Corput), in `[0, 1)`.
fn radical_inverse(mut k: u64, b: u64) -> f64 {
    let inv = 1.0 / b as f64;
    let (mut f, mut x) = (inv, 0.0);
    while k > 0 {
        x += f * (k % b) as f64;
        k /= b;
        f *= inv;
    }
    x
}

/// The restart configurations: a Halton sequence over the joint box (one prime base
/// per joint, Halton 1960), shifted modulo 1 by a seeded random vector
/// (Cranley–Patterson rotation, 1976), so points cover the box evenly, a seed picks
/// one of infinitely many such sequences, and the same stream serves every target.
/// Joints beyond the prime table take SplitMix64 numbers. In the box of
/// [`sample_box`].
#[derive(Debug, Clone)]
struct RestartDraw {
    rng: SplitMix64,
    shift: [f64; PRIMES.len()],
    k: u64,
}

impl RestartDraw {
    fn new(seed: u64) -> Self {
        let mut rng = SplitMix64(seed);
        let mut shift = [0.0; PRIMES.len()];
        for s in shift.iter_mut() {
            *s = rng.next_f64();
        }
        RestartDraw { rng, shift, k: 0 }
    }

    /// The next configuration into `out`.
    fn next_into(
        &mut self,
        chain: &Chain,
        lower: &[f64],
        upper: &[f64],
        reach: f64,
        out: &mut [f64],
    ) {
        self.k += 1;
        for (i, (t, kind)) in out.iter_mut().zip(chain.joint_kinds()).enumerate() {
            let u = match (PRIMES.get(i), self.shift.get(i)) {
                (Some(&b), Some(&sh)) => (radical_inverse(self.k, b) + sh).fract(),
                _ => self.rng.next_f64(),
            };
            let (lo, hi) = sample_box(*kind, lower[i], upper[i], reach);
            *t = lo + (hi - lo) * u;
        }
    }
}

/// The outcome of one LM attempt (the configuration is in the solver's `q`).
#[derive(Debug, Clone, Copy)]
struct Attempt {
    cost: f64,
    iterations: usize,
    reason: Reason,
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
struct Budget<'c> {
    deadline: Option<Instant>,
    cancelled: &'c mut dyn FnMut() -> bool,
    /// Why the budget ended, once it has.
    ended: Option<Reason>,
    /// [`poll_stride`].
    stride: usize,
}

impl<'c> Budget<'c> {
    fn new(opts: &IkOptions, dof: usize, cancelled: &'c mut dyn FnMut() -> bool) -> Self {
        Budget {
            deadline: opts.deadline(),
            cancelled,
            ended: None,
            stride: poll_stride(dof),
        }
    }

    /// Whether the budget has ended (reading the clock and asking the caller until
    /// it does).
    fn over(&mut self) -> bool {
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
    chain: &'a Chain,
    lower: &'a [f64],
    upper: &'a [f64],
    spans: Vec<f64>,
    /// [`Chain::reach_bound`].
    reach: f64,
    /// Evaluates the frames of a configuration.
    eval: FrameEval,
    /// Whether the problem has only the three position rows: an evaluation then
    /// gives only the tool position and the joint axes ([`FrameEval::axes_into`]),
    /// not the frames.
    position_rows: bool,
    frames: Vec<Pose>,
    frames_new: Vec<Pose>,
    /// Per joint, the unit axis and a point on it in the base frame (problems of
    /// three position rows), at `q` and at the trial point.
    axes: Vec<[[f64; 3]; 2]>,
    axes_new: Vec<[[f64; 3]; 2]>,
    /// The tool position at `q` and at the trial point (problems of three position
    /// rows).
    tool: [f64; 3],
    tool_new: [f64; 3],
    /// The start of the last attempt at a problem of three position rows, with its
    /// axes and tool position (`start_valid`: evaluated): a batch starts every
    /// target at the same configuration, whose kinematics do not depend on the
    /// target.
    start_q: Vec<f64>,
    start_axes: Vec<[[f64; 3]; 2]>,
    start_tool: [f64; 3],
    start_valid: bool,
    /// At that start, for the three-row step without a mask (`start_lin_valid`:
    /// computed): the residual Jacobian, the diagonal of `JᵀJ`, the scaling `D`
    /// and `1 / D_ii`, none of which depends on the target.
    start_jac: Vec<f64>,
    start_jtj_diag: Vec<f64>,
    start_diag: Vec<f64>,
    start_inv_diag: Vec<f64>,
    start_lin_valid: bool,
    jac6: Vec<f64>,
    /// Residual Jacobian, row-major `MAX_ROWS × n`.
    jac: Vec<f64>,
    r: [f64; MAX_ROWS],
    r_new: [f64; MAX_ROWS],
    g: Vec<f64>,
    /// `JᵀJ`, row-major `n × n`.
    jtj: Vec<f64>,
    diag: Vec<f64>,
    /// `1 / D_ii`, for the three-row step.
    inv_diag: Vec<f64>,
    /// Whether the attempt takes the three-row step ([`IkSolver::factor_rows`]):
    /// three residual rows and no posture term. `JᵀJ` then holds only its diagonal.
    three_rows: bool,
    /// Cholesky factor of the free block, row-major `n × n`.
    chol: Vec<f64>,
    /// Inverse of the three-row step's `J_F D_F⁻¹ J_Fᵀ + μI`, packed lower triangle
    /// `[i00, i10, i11, i20, i21, i22]`.
    inv3: [f64; 6],
    h: Vec<f64>,
    free: Vec<usize>,
    q: Vec<f64>,
    q_new: Vec<f64>,
    best: Vec<f64>,
    trial: Vec<f64>,
    /// The posture term's reference configuration and weight `κ` (0: off).
    posture_ref: Vec<f64>,
    posture: f64,
    /// The chain's closed form, detected at the first solve that may use it
    /// (`Some(None)`: it has none).
    analytic: Option<Option<Box<analytic::Analytic>>>,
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
            frames: vec![Pose::IDENTITY; n + 1],
            frames_new: vec![Pose::IDENTITY; n + 1],
            axes: vec![[[0.0; 3]; 2]; n],
            axes_new: vec![[[0.0; 3]; 2]; n],
            tool: [0.0; 3],
            tool_new: [0.0; 3],
            start_q: vec![0.0; n],
            start_axes: vec![[[0.0; 3]; 2]; n],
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
            let reach = self.chain.sample_length() + norm3(&target.position());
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

    /// Makes attempt `a` (its configuration in `self.q`) the best one when it is
    /// better: converged beats not converged; between converged attempts of a path
    /// (`near = Some(q_prev)`) the one nearer `q_prev` ([`IkSolver::scaled_dist`],
    /// tracked in `best_dist`), else (no path) the first; between failed ones the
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
            Some(_) => best.reason != Reason::Converged && a.cost < best.cost,
            None => ok || a.cost < best.cost,
        };
        if better {
            *best = a;
            self.best.copy_from_slice(&self.q);
        }
    }

    /// The minimal-motion solve of one path point (see
    /// [`Chain::minimal_motion_sweep`]): from `start`, the task plus the posture
    /// term toward `reference` until stationary, then the task alone. `None` when
    /// the second phase does not converge.
    fn nearest_solution(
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
    fn solutions(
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
        let reach = self.chain.sample_length() + norm3(&target.position());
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
            if a.reason != Reason::Converged {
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

    /// Whether no configuration can meet the position tolerance: the target lies
    /// beyond [`Chain::reach_bound`] by more than `tol` and every position axis
    /// counts (no mask, or a mask with all three position weights non-zero).
    fn provably_unreachable(&self, target: &Target, opts: &IkOptions) -> bool {
        let all_axes = match &opts.mask {
            None => true,
            Some(m) => m[..3].iter().all(|w| *w != 0.0),
        };
        all_axes && norm3(&target.position()) - self.reach > opts.tol
    }

    fn scaled_dist(&self, prev: &[f64]) -> f64 {
        self.q
            .iter()
            .zip(prev)
            .zip(&self.spans)
            .map(|((a, b), s)| ((a - b) / s).powi(2))
            .sum()
    }

    /// Residual of the tool frame `t` into `r`; returns the cost `½‖r‖²` and
    /// whether the tolerances hold.
    #[inline]
    fn residual(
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
            let ok = norm3(&pe) <= opts.tol && norm3(&oe) <= opts.orientation_tol;
            return (0.5 * c, ok);
        }
        match target {
            Target::Position(pt) => {
                let d = [p[0] - pt[0], p[1] - pt[1], p[2] - pt[2]];
                r[..3].copy_from_slice(&d);
                (0.5 * dot(&d, &d), norm3(&d) <= opts.tol)
            }
            Target::Pose(pt) => {
                let [wp, wo] = opts.weights;
                let tp = &pt.translation;
                let d = [p[0] - tp[0], p[1] - tp[1], p[2] - tp[2]];
                let pe = norm3(&d);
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
    fn evaluate(&mut self, target: &Target, opts: &IkOptions, trial: bool) -> (f64, bool) {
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
            Self::residual(target, opts, &frames[s.chain.dof()], r)
        }
    }

    /// [`IkSolver::evaluate`] of the start `q` of an attempt at a problem of three
    /// position rows: the kinematics of the previous attempt's start when `q` is
    /// the same bit for bit (then the same values, without evaluating them again).
    fn evaluate_start(&mut self, target: &Target, opts: &IkOptions) -> (f64, bool) {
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
    fn linearise(&mut self, target: &Target, opts: &IkOptions) {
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
    fn position_jacobian(&mut self, target: &Target, opts: &IkOptions) {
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
                    let phi = rotation_log(&self.frames[n], pt);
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
            (Target::Position(_), None) => unreachable!("position_jacobian"),
            (Target::Pose(_), None) => {
                let [wp, wo] = opts.weights;
                let ws = wo * std::f64::consts::FRAC_1_SQRT_2;
                for k in 0..3 * n {
                    self.jac[k] = wp * self.jac6[k];
                }
                let t = &self.frames[n];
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

    /// The best point so far with every joint within `SNAP_FRACTION` of its span
    /// from a limit put exactly on that limit, into `out`; false if no joint is near
    /// a limit (then `out` is untouched and a random restart is drawn instead).
    ///
    /// Projected LM converges only linearly to a solution on a corner of the box at
    /// which the Jacobian is singular: the damping swamps the vanishing curvature
    /// along the bound. Measured on the paper arm, the target of
    /// `q = (0, 0, 0, 22.5°, 0)`, where the columns of joints 1, 3 and 5 are
    /// parallel, took 223 iterations from `q = (0, 0, 0, 0, 30°)` and failed with
    /// the default 100 and 20 random restarts (1.95e-6 mm); restarted from the
    /// snapped end of the first attempt it converges in a few iterations.
    fn snapped_start(&self, out: &mut [f64]) -> bool {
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
    fn attempt(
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
    fn begin(&mut self, target: &Target, start: &[f64], opts: &IkOptions) -> (f64, bool) {
        let n = self.chain.dof();
        for i in 0..n {
            self.q[i] = start[i].clamp(self.lower[i], self.upper[i]);
        }
        self.position_rows = residual_rows(target, opts) == 3;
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
    fn wrap_blocked(&mut self) -> bool {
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

    /// The free joints into `self.free` (those not held on a limit by an outward
    /// gradient); true when every free joint is stationary.
    fn active_set(&mut self, m: usize) -> bool {
        let n = self.chain.dof();
        self.free.clear();
        let rn = norm(&self.r[..m]);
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
    fn factor(&mut self, mu: f64, budget: &mut Budget<'_>) -> Option<bool> {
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
    fn factor_rows(&mut self, mu: f64) -> bool {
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
    fn back_substitute(&mut self) {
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
    fn trial_point(&mut self, opts: &IkOptions) -> bool {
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
    fn predicted_decrease(&self, m: usize) -> f64 {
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
    fn accept(&mut self) {
        std::mem::swap(&mut self.q, &mut self.q_new);
        std::mem::swap(&mut self.frames, &mut self.frames_new);
        std::mem::swap(&mut self.axes, &mut self.axes_new);
        std::mem::swap(&mut self.tool, &mut self.tool_new);
        std::mem::swap(&mut self.r, &mut self.r_new);
    }

    /// A stationary point: at a bound if a limit blocks any joint.
    fn stall(&self, cost: f64, it: usize) -> Attempt {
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

/// The frames of a configuration, [`Chain::frames_into`] bit for bit, with the
/// sines and cosines of the revolute joints evaluated four at a time in vector
/// lanes ([`sincos_lanes`], whose every lane equals the single-angle `sincos`).
#[derive(Debug, Clone)]
struct FrameEval {
    /// The revolute joints: index, offset `θ`, `d`.
    revolute: Vec<(usize, f64, f64)>,
    /// The prismatic joints: index, `sin θ`, `cos θ`, offset `d`.
    prismatic: Vec<(usize, f64, f64, f64)>,
    /// Per joint `(sin θ, cos θ, d)`, as `fk::joint_trig`.
    trig: Vec<(f64, f64, f64)>,
}

impl FrameEval {
    fn new(chain: &Chain) -> Self {
        let joints = chain.consts.iter().enumerate();
        FrameEval {
            revolute: (joints.clone())
                .filter(|(_, j)| j.kind == JointKind::Revolute)
                .map(|(i, j)| (i, j.theta, j.d))
                .collect(),
            prismatic: joints
                .filter(|(_, j)| j.kind == JointKind::Prismatic)
                .map(|(i, j)| (i, j.st, j.ct, j.d))
                .collect(),
            trig: vec![(0.0, 1.0, 0.0); chain.dof()],
        }
    }

    /// Every joint's `(sin θ, cos θ, d)` at `q` into `self.trig`.
    #[inline(always)]
    fn trig_into(&mut self, chain: &Chain, q: &[f64]) {
        let n = chain.dof();
        let (q, trig) = (&q[..n], &mut self.trig[..n]);
        for &(i, st, ct, d) in &self.prismatic {
            trig[i] = (st, ct, d + q[i]);
        }
        for chunk in self.revolute.chunks(TRIG_LANES) {
            let mut x = [0.0; TRIG_LANES];
            for (l, &(i, theta, _)) in chunk.iter().enumerate() {
                x[l] = theta + q[i];
            }
            let (s, c) = sincos_lanes(&x);
            for (l, &(i, _, d)) in chunk.iter().enumerate() {
                trig[i] = (s[l], c[l], d);
            }
        }
    }

    /// Every frame of `q` into `frames` (length `n + 1`), as [`Chain::frames_into`].
    fn frames_into(&mut self, chain: &Chain, q: &[f64], frames: &mut [Pose]) {
        self.trig_into(chain, q);
        let n = chain.dof();
        let (frames, trig) = (&mut frames[..n + 1], &self.trig[..n]);
        let mut f = chain.base();
        frames[0] = f;
        for i in 0..n {
            f = chain.step_trig(i, &f, trig[i]);
            frames[i + 1] = chain.reported(i, &f);
        }
    }
}

impl FrameEval {
    /// The tool position of `q`; per joint its unit axis and a point on it (the z
    /// axis and origin of its evaluation frame, [`Chain::eval_column`]) into `axes`.
    #[inline(always)]
    fn axes_into(&mut self, chain: &Chain, q: &[f64], axes: &mut [[[f64; 3]; 2]]) -> [f64; 3] {
        self.trig_into(chain, q);
        let n = chain.dof();
        let (axes, trig) = (&mut axes[..n], &self.trig[..n]);
        // standard DH: joint i turns about z_{i-1}; modified DH and general
        // chains: about the z axis of the frame the joint produces
        if chain.model == Model::DhStandard {
            return axes_dh_standard(chain, trig, axes);
        }
        let before = false;
        let mut f = chain.base();
        for i in 0..n {
            if before {
                axes[i] = [f.z, f.translation];
            }
            f = chain.step_trig(i, &f, trig[i]);
            if !before {
                axes[i] = [f.z, f.translation];
            }
        }
        match &chain.post {
            Some(t) => f.apply(&t.translation),
            None => f.translation,
        }
    }
}

/// [`FrameEval::axes_into`] of a standard DH chain: the steps of `fk::step_any`,
/// the tool point after the last.
fn axes_dh_standard(
    chain: &Chain,
    trig: &[(f64, f64, f64)],
    axes: &mut [[[f64; 3]; 2]],
) -> [f64; 3] {
    let n = axes.len();
    let (consts, trig) = (&chain.consts[..n], &trig[..n]);
    let mut f = chain.base();
    for i in 0..n {
        axes[i] = [f.z, f.translation];
        f = step_any::<DH_STANDARD, f64>(&f, &consts[i], trig[i]);
    }
    match &chain.post {
        Some(tool) => f.apply(&tool.translation),
        None => f.translation,
    }
}

/// Revolute joints whose sines and cosines [`FrameEval`] evaluates together.
const TRIG_LANES: usize = 4;

/// Inverse of the symmetric 3 × 3 matrix `a` given by its packed lower triangle
/// `[a00, a10, a11, a20, a21, a22]`, packed the same way: its adjugate (the
/// cofactors) over its determinant. `None` unless `a` is positive definite by its
/// leading principal minors (Sylvester's criterion) with a finite determinant.
fn spd_inverse3(a: &[f64; 6]) -> Option<[f64; 6]> {
    let [a00, a10, a11, a20, a21, a22] = *a;
    let c00 = a11 * a22 - a21 * a21;
    let c10 = a21 * a20 - a10 * a22;
    let c20 = a10 * a21 - a11 * a20;
    let c11 = a00 * a22 - a20 * a20;
    let c21 = a10 * a20 - a00 * a21;
    let c22 = a00 * a11 - a10 * a10;
    let det = a00 * c00 + a10 * c10 + a20 * c20;
    // (`0 < x ≤ f64::MAX`: positive and finite; NaN fails)
    let positive = |x: f64| x > 0.0 && x <= f64::MAX;
    if !(positive(a00) && positive(c22) && positive(det)) {
        return None;
    }
    let s = 1.0 / det;
    Some([c00 * s, c10 * s, c11 * s, c20 * s, c21 * s, c22 * s])
}

/// The three rows (each `n` long) at the start of the row-major `jac`.
#[inline(always)]
fn rows3(jac: &[f64], n: usize) -> [&[f64]; 3] {
    let (j0, rest) = jac[..3 * n].split_at(n);
    let (j1, j2) = rest.split_at(n);
    [j0, j1, j2]
}

fn norm3(v: &[f64; 3]) -> f64 {
    norm(v)
}

/// Euclidean norm whose squares neither overflow nor underflow (hypot-style): the
/// plain `√Σx²` while the largest magnitude lies in `[1e-150, 1e150]`, else the
/// sum of squares of `x / max|x|`, times `max|x|`.
fn norm(v: &[f64]) -> f64 {
    let m = v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    if (1e-150..=1e150).contains(&m) {
        v.iter().map(|x| x * x).sum::<f64>().sqrt()
    } else if m == 0.0 || !m.is_finite() {
        m
    } else {
        m * v.iter().map(|x| (x / m) * (x / m)).sum::<f64>().sqrt()
    }
}

/// Honest errors at `q`: position distance, (pose targets) rotation angle and the
/// norm of the minimised residual, recomputed from a fresh forward kinematics. A
/// problem of three position rows takes its position from
/// [`Chain::position_unchecked`] (so a position-masked pose target reports the
/// errors of the position target bit for bit), and only a pose target evaluates
/// the rotation ([`Chain::fk_unchecked`]): 0.9k → 0.6k instructions for a
/// paper-arm position target (callgrind, fat LTO).
fn errors(chain: &Chain, target: &Target, opts: &IkOptions, q: &[f64]) -> (f64, f64, f64) {
    let m = residual_rows(target, opts);
    let t = match target {
        Target::Position(_) => Pose::IDENTITY,
        Target::Pose(_) => chain.fk_unchecked(q),
    };
    let t = match m {
        3 => Pose {
            translation: chain.position_unchecked(q),
            ..t
        },
        _ => t,
    };
    let mut r = [0.0; MAX_ROWS];
    IkSolver::residual(target, opts, &t, &mut r);
    let task = norm(&r[..m]);
    let p = target.position();
    let d = [
        t.translation[0] - p[0],
        t.translation[1] - p[1],
        t.translation[2] - p[2],
    ];
    let pe = norm3(&d);
    let oe = match target {
        Target::Position(_) => f64::NAN,
        Target::Pose(pt) => rotation_angle(&t, pt),
    };
    (pe, oe, task)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dh::{Convention, DhRow};
    use proptest::prelude::*;

    fn paper_q(u: [f64; 5]) -> Vec<f64> {
        let arm = Chain::paper_arm();
        (0..5)
            .map(|i| arm.lower()[i] + u[i] * (arm.upper()[i] - arm.lower()[i]))
            .collect()
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 300, rng_seed: proptest::test_runner::RngSeed::Fixed(42), ..ProptestConfig::default() })]

        /// FK round trip on the paper arm: converged, within limits, honest error.
        #[test]
        fn paper_round_trip(u in proptest::array::uniform5(0.0f64..=1.0)) {
            let arm = Chain::paper_arm();
            let q_true = paper_q(u);
            let p = arm.position(&q_true).unwrap();
            let (q, rep) = arm.ik(&Target::Position(p), None, &IkOptions::default()).unwrap();
            prop_assert!(arm.within_limits(&q, 0.0));
            let got = arm.position(&q).unwrap();
            let err = ((got[0]-p[0]).powi(2) + (got[1]-p[1]).powi(2) + (got[2]-p[2]).powi(2)).sqrt();
            prop_assert!((err - rep.position_error).abs() <= 1e-12 * (1.0 + err));
            prop_assert!(rep.success, "{:?}", rep);
            prop_assert!(err <= 1e-9);
        }

        /// Arbitrary targets (mostly unreachable): q inside the limits, error honest.
        #[test]
        fn any_target_stays_in_limits(x in -500.0f64..500.0, y in -500.0f64..500.0, z in -500.0f64..500.0) {
            let arm = Chain::paper_arm();
            let opts = IkOptions { restarts: 3, ..IkOptions::default() };
            let (q, rep) = arm.ik(&Target::Position([x, y, z]), None, &opts).unwrap();
            prop_assert!(arm.within_limits(&q, 0.0));
            let got = arm.position(&q).unwrap();
            let err = ((got[0]-x).powi(2) + (got[1]-y).powi(2) + (got[2]-z).powi(2)).sqrt();
            prop_assert!((err - rep.position_error).abs() <= 1e-12 * (1.0 + err));
            prop_assert_eq!(rep.success, rep.position_error <= opts.tol);
        }
    }

    #[test]
    fn prismatic_not_wrapped_and_single_joint() {
        let row = DhRow {
            kind: JointKind::Prismatic,
            theta: 0.0,
            d: 0.0,
            a: 0.0,
            alpha: 0.0,
        };
        let arm = Chain::new(vec![row], vec![0.0], vec![50.0], Convention::Standard).unwrap();
        let (q, rep) = arm
            .ik(
                &Target::Position([0.0, 0.0, 13.0]),
                None,
                &IkOptions::default(),
            )
            .unwrap();
        assert!(rep.success);
        assert!((q[0] - 13.0).abs() < 1e-9);
        // beyond the limit: stays on it; beyond the reach bound (50): proven
        let (q, rep) = arm
            .ik(
                &Target::Position([0.0, 0.0, 80.0]),
                None,
                &IkOptions::default(),
            )
            .unwrap();
        assert_eq!(q[0], 50.0);
        assert_eq!(rep.reason, Reason::Unreachable);
        let once = IkOptions {
            restarts: 0,
            ..IkOptions::default()
        };
        let (_, rep) = arm
            .ik(&Target::Position([0.0, 0.0, 80.0]), None, &once)
            .unwrap();
        assert_eq!(rep.reason, Reason::Unreachable);
        assert!((rep.position_error - 30.0).abs() < 1e-12);
    }

    #[test]
    fn pose_target_modified_convention() {
        let arm = six_joint_chain(0.0, Convention::Modified);
        let q_true = [0.4, -0.5, 0.6, 1.0, 0.2, -1.3];
        let t = arm.fk(&q_true).unwrap();
        let (q, rep) = arm
            .ik(&Target::Pose(t), None, &IkOptions::default())
            .unwrap();
        assert!(rep.success, "{rep:?}");
        assert!(rep.orientation_error <= 1e-9 && rep.position_error <= 1e-9);
        let got = arm.fk(&q).unwrap();
        assert!(rotation_angle(&got, &t) <= 1e-9);
    }

    #[test]
    fn batch_equals_single_and_validation() {
        let arm = Chain::paper_arm();
        let targets: Vec<Target> = (0..100)
            .map(|k| {
                let u = (k as f64 * 0.618_034).fract();
                let q = paper_q([u, 1.0 - u, 0.5 * u, u * u, 0.3]);
                Target::Position(arm.position(&q).unwrap())
            })
            .collect();
        let opts = IkOptions::default();
        let mut qs = vec![0.0; 500];
        let empty = IkReport {
            success: false,
            position_error: 0.0,
            orientation_error: 0.0,
            task_error: 0.0,
            iterations: 0,
            restarts: 0,
            reason: Reason::IterationLimit,
            method: Method::Numeric,
            singular: false,
        };
        let mut reps = vec![empty; 100];
        arm.ik_batch(&targets, None, &opts, &mut qs, &mut reps)
            .unwrap();
        for (k, t) in targets.iter().enumerate() {
            let (q, rep) = arm.ik(t, None, &opts).unwrap();
            assert_eq!(&qs[5 * k..5 * k + 5], &q[..]);
            assert_eq!(
                (
                    reps[k].success,
                    reps[k].iterations,
                    reps[k].restarts,
                    reps[k].reason
                ),
                (rep.success, rep.iterations, rep.restarts, rep.reason)
            );
            assert_eq!(reps[k].position_error, rep.position_error);
        }
        let bad = IkOptions { tol: 0.0, ..opts };
        assert!(arm.ik(&targets[0], None, &bad).is_err());
        let err = arm
            .ik(&targets[0], Some(&[0.0, 0.0, 0.0, 0.0, 1.0]), &opts)
            .unwrap_err();
        assert!(err
            .to_string()
            .contains("q0[4] = 1 is outside the joint limits"));
        assert!(arm
            .ik(&Target::Position([f64::NAN, 0.0, 0.0]), None, &opts)
            .is_err());
    }

    fn six_joint() -> Chain {
        six_joint_chain(1.1, Convention::Standard)
    }

    /// A 6-joint R/P test chain; `alpha0` is the first row's twist.
    fn six_joint_chain(alpha0: f64, convention: Convention) -> Chain {
        let r = |kind, a: f64, alpha: f64| DhRow::new(kind, 0.3, 0.1, a, alpha);
        use JointKind::{Prismatic as P, Revolute as R};
        let rows = vec![
            r(R, 0.0, alpha0),
            r(R, 0.4, 1.2),
            r(P, 0.2, -0.7),
            r(R, 0.3, 1.5),
            r(R, 0.0, -1.1),
            r(R, 0.1, 0.9),
        ];
        let lo = vec![-3.0, -3.0, 0.0, -3.0, -3.0, -3.0];
        let hi = vec![3.0, 3.0, 1.0, 3.0, 3.0, 3.0];
        Chain::new(rows, lo, hi, convention).unwrap()
    }

    /// A solver reused across starts, masks, target kinds and posture solves gives
    /// what a fresh solver gives, bit for bit: what it keeps of the last start
    /// (`start_q`, `start_jac`) never leaks into a different problem.
    #[test]
    fn reused_solver_equals_fresh_solvers() {
        for arm in [Chain::paper_arm(), six_joint()] {
            let n = arm.dof();
            let mid = arm.mid();
            let other: Vec<f64> = (0..n)
                .map(|i| arm.lower()[i] + 0.3 * (arm.upper()[i] - arm.lower()[i]))
                .collect();
            let plain = IkOptions::default();
            let masked = IkOptions {
                mask: Some([1.0, 0.5, 2.0, 0.0, 0.0, 0.0]),
                ..plain
            };
            let frame = IkOptions {
                mask_frame: MaskFrame::Target,
                ..masked
            };
            let mut solver = IkSolver::new(&arm);
            for k in 0..60 {
                let u: Vec<f64> = (0..n)
                    .map(|i| ((k * 7 + i * 3) % 11) as f64 / 10.0)
                    .collect();
                let q: Vec<f64> = (0..n)
                    .map(|i| arm.lower()[i] + u[i] * (arm.upper()[i] - arm.lower()[i]))
                    .collect();
                let pose = arm.fk(&q).unwrap();
                let (target, opts) = match k % 5 {
                    0 | 1 => (Target::Position(pose.translation), &plain),
                    2 => (Target::Pose(pose), &masked),
                    3 => (Target::Pose(pose), &frame),
                    _ => (Target::Pose(pose), &plain),
                };
                let start = if k % 7 == 6 { &other } else { &mid };
                let mut q_reused = vec![0.0; n];
                let mut q_fresh = vec![0.0; n];
                let a = solver.solve(&target, start, opts, None, &mut q_reused);
                let b = IkSolver::new(&arm).solve(&target, start, opts, None, &mut q_fresh);
                assert_eq!(q_reused, q_fresh, "target {k}");
                // (Debug: round-trip float digits, and NaN equals NaN)
                assert_eq!(format!("{a:?}"), format!("{b:?}"), "target {k}");
                if k % 9 == 8 {
                    // a posture solve in between (the minimal-motion sweep's)
                    let mut out = vec![0.0; n];
                    let mut never = || false;
                    let mut budget = Budget::new(opts, n, &mut never);
                    solver.nearest_solution(&target, start, &other, opts, &mut out, &mut budget);
                }
            }
        }
    }

    /// `spd_inverse3` against the identity `A A⁻¹ = I` on damped Gram matrices of
    /// every condition the three-row step meets, and `None` for matrices that are
    /// not positive definite or not finite.
    #[test]
    fn spd_inverse3_inverts_and_rejects() {
        let mut rng = SplitMix64(7);
        for k in 0..2000 {
            // J D⁻¹ Jᵀ + μI of a random 3 × 5 J, μ from 1e-12 to 1
            let j: Vec<f64> = (0..15).map(|_| rng.next_f64() * 2.0 - 1.0).collect();
            let mu = 10f64.powi(-(k % 13));
            let mut a = [mu, 0.0, mu, 0.0, 0.0, mu];
            let idx = [(0, 0), (1, 0), (1, 1), (2, 0), (2, 1), (2, 2)];
            for (e, &(r, c)) in idx.iter().enumerate() {
                a[e] += (0..5).map(|i| j[r * 5 + i] * j[c * 5 + i]).sum::<f64>();
            }
            let inv = spd_inverse3(&a).expect("positive definite");
            let full = |m: &[f64; 6], r: usize, c: usize| {
                let (r, c) = if r >= c { (r, c) } else { (c, r) };
                m[r * (r + 1) / 2 + c]
            };
            for r in 0..3 {
                for c in 0..3 {
                    let v: f64 = (0..3).map(|t| full(&a, r, t) * full(&inv, t, c)).sum();
                    let want = if r == c { 1.0 } else { 0.0 };
                    assert!((v - want).abs() <= 1e-6, "{k}: {v} at ({r}, {c})");
                }
            }
        }
        let nan = f64::NAN;
        for bad in [
            [1.0, 0.0, 1.0, 0.0, 0.0, -1.0],
            [1.0, 2.0, 1.0, 0.0, 0.0, 1.0],
            [0.0, 0.0, 1.0, 0.0, 0.0, 1.0],
            [1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
            [1.0, 0.0, 1.0, 0.0, 0.0, nan],
            [f64::INFINITY, 0.0, 1.0, 0.0, 0.0, 1.0],
        ] {
            assert_eq!(spd_inverse3(&bad), None, "{bad:?}");
        }
    }

    /// `FrameEval` gives `Chain::frames_into` bit for bit, and axes through the
    /// joints' evaluation frames whose position columns match the geometric
    /// Jacobian: standard and modified DH with a base and a tool, a general chain
    /// (prismatic, skew axes, more than four revolute joints).
    #[test]
    fn frame_eval_matches_the_chain() {
        let tool = Pose::from_xyz_rpy([0.1, -0.2, 0.3], [0.4, 0.1, -0.2]);
        let base = Pose::from_xyz_rpy([1.0, 2.0, -0.5], [0.2, -0.3, 0.7]);
        let placed = |c: Chain| c.with_base(base).unwrap().with_tool(tool).unwrap();
        let j = |kind, x: f64, axis: [f64; 3]| crate::Joint {
            kind,
            origin: Pose::from_xyz_rpy([x, 0.1, 0.2], [0.3, -0.2, 0.1]),
            axis,
        };
        use JointKind::{Prismatic as P, Revolute as R};
        let general = Chain::general(
            vec![
                j(R, 0.0, [0.0, 0.0, 1.0]),
                j(P, 1.0, [0.0, 1.0, 0.0]),
                j(R, 0.5, [0.3, 0.4, 0.5]),
                j(R, 0.2, [1.0, 0.0, 0.0]),
                j(R, 0.1, [0.0, -1.0, 0.2]),
                j(R, 0.3, [0.5, 0.5, 0.0]),
            ],
            Pose::from_xyz_rpy([0.2, 0.0, 0.0], [0.1, 0.0, 0.0]),
            vec![-3.0; 6],
            vec![3.0; 6],
        )
        .unwrap();
        let arms = [
            Chain::paper_arm(),
            placed(six_joint()),
            placed(six_joint_chain(0.4, Convention::Modified)),
            placed(general),
        ];
        for arm in &arms {
            let n = arm.dof();
            let mut eval = FrameEval::new(arm);
            let mut frames = vec![Pose::IDENTITY; n + 1];
            let mut axes = vec![[[0.0; 3]; 2]; n];
            for k in 0..50 {
                let q: Vec<f64> = (0..n)
                    .map(|i| ((k * 31 + i * 17) % 23) as f64 * 0.27 - 3.0)
                    .collect();
                eval.frames_into(arm, &q, &mut frames);
                assert_eq!(frames, arm.fk_frames(&q).unwrap());
                let p = eval.axes_into(arm, &q, &mut axes);
                let t = arm.fk(&q).unwrap().translation;
                let jac = arm.jacobian(&q).unwrap();
                for c in 0..3 {
                    assert!((p[c] - t[c]).abs() <= 1e-12, "{p:?} {t:?}");
                }
                for (i, [z, o]) in axes.iter().enumerate() {
                    let (lin, _) = axis_column(arm.joint_kinds()[i], z, o, &p);
                    for c in 0..3 {
                        assert!((lin[c] - jac[c * n + i]).abs() <= 1e-12, "joint {i}");
                    }
                }
            }
        }
    }

    /// The masked residual's Jacobian (log map, `J_l⁻¹ ω`) against central
    /// differences of the residual, at small, medium and near-π rotation errors.
    #[test]
    fn masked_jacobian_matches_finite_differences() {
        let arm = six_joint();
        let q_ref = [0.2, -0.4, 0.5, 0.9, 0.3, -1.0];
        let target = Target::Pose(arm.fk(&q_ref).unwrap());
        let mut solver = IkSolver::new(&arm);
        let mut thetas = Vec::new();
        let frames = [MaskFrame::Base, MaskFrame::Target];
        for (dq, frame) in [1e-3, 0.3, 1.0, 2.2]
            .into_iter()
            .flat_map(|dq| frames.map(|f| (dq, f)))
        {
            let opts = IkOptions {
                mask: Some([1.0, 0.5, 2.0, 1.0, 3.0, 0.7]),
                mask_frame: frame,
                ..IkOptions::default()
            };
            let q: Vec<f64> = q_ref
                .iter()
                .enumerate()
                .map(|(i, v)| if i == 2 { v + 0.1 * dq } else { v + dq })
                .collect();
            solver.q.copy_from_slice(&q);
            arm.frames_into(&q, &mut solver.frames);
            IkSolver::residual(&target, &opts, &solver.frames[6], &mut solver.r);
            solver.linearise(&target, &opts);
            let theta = rotation_angle(
                &arm.fk(&q).unwrap(),
                match &target {
                    Target::Pose(p) => p,
                    Target::Position(_) => unreachable!(),
                },
            );
            thetas.push(theta);
            for i in 0..6 {
                let h = 1e-6;
                let mut qp = q.clone();
                let mut qm = q.clone();
                qp[i] += h;
                qm[i] -= h;
                let mut rp = [0.0; MAX_ROWS];
                let mut rm = [0.0; MAX_ROWS];
                IkSolver::residual(&target, &opts, &arm.fk(&qp).unwrap(), &mut rp);
                IkSolver::residual(&target, &opts, &arm.fk(&qm).unwrap(), &mut rm);
                for row in 0..6 {
                    let fd = (rp[row] - rm[row]) / (2.0 * h);
                    let an = solver.jac[row * 6 + i];
                    assert!(
                        (fd - an).abs() <= 1e-6 * (1.0 + an.abs()),
                        "{frame:?} dq {dq} row {row} joint {i}: fd {fd} analytic {an}"
                    );
                }
            }
        }
        // both series branches (θ < 1e-2) and the near-π log branch were hit
        assert!(thetas.iter().any(|t| *t < 1e-2), "{thetas:?}");
        assert!(thetas.iter().any(|t| *t > 2.7), "{thetas:?}");
    }

    /// `rotation_log` has the angle of `rotation_angle` and rebuilds the rotation.
    #[test]
    fn rotation_log_round_trip() {
        let rot = |w: [f64; 3]| {
            // Rodrigues: columns of exp([w]x)
            let th = norm3(&w);
            let a = [w[0] / th, w[1] / th, w[2] / th];
            let (s, c) = th.sin_cos();
            let col = |e: [f64; 3]| {
                let axe = cross(&a, &e);
                let ad = dot(&a, &e);
                [
                    c * e[0] + s * axe[0] + (1.0 - c) * ad * a[0],
                    c * e[1] + s * axe[1] + (1.0 - c) * ad * a[1],
                    c * e[2] + s * axe[2] + (1.0 - c) * ad * a[2],
                ]
            };
            Pose {
                x: col([1.0, 0.0, 0.0]),
                y: col([0.0, 1.0, 0.0]),
                z: col([0.0, 0.0, 1.0]),
                translation: [0.0; 3],
            }
        };
        for w in [
            [1e-7, -2e-7, 3e-7],
            [0.3, -0.2, 0.1],
            [1.0, 2.0, -0.5],
            [0.0, 0.0, 3.1],
            [-2.0, 1.5, 1.2],
            [0.0, std::f64::consts::PI - 1e-9, 0.0],
        ] {
            let r = rot(w);
            let phi = rotation_log(&r, &Pose::IDENTITY);
            let th = norm3(&w);
            for k in 0..3 {
                assert!(
                    (phi[k] - w[k]).abs() <= 1e-9 * (1.0 + th),
                    "{w:?} -> {phi:?}"
                );
            }
            assert!((norm3(&phi) - rotation_angle(&r, &Pose::IDENTITY)).abs() <= 1e-9);
        }
    }

    /// A position-only mask on a pose target is the position-only problem.
    #[test]
    fn position_mask_equals_position_target() {
        let arm = Chain::paper_arm();
        let q_true = paper_q([0.3, 0.6, 0.2, 0.8, 0.5]);
        let t = arm.fk(&q_true).unwrap();
        let opts = IkOptions::default();
        let (qa, ra) = arm
            .ik(&Target::Position(t.translation), None, &opts)
            .unwrap();
        let masked = IkOptions {
            mask: Some([1.0, 1.0, 1.0, 0.0, 0.0, 0.0]),
            ..opts
        };
        let (qb, rb) = arm.ik(&Target::Pose(t), None, &masked).unwrap();
        assert_eq!(qa, qb);
        assert_eq!(ra.iterations, rb.iterations);
        assert_eq!(ra.position_error, rb.position_error);
        assert_eq!(ra.task_error, rb.task_error);
        // rotation axes on a position target, weights with a mask: errors
        let rot = IkOptions {
            mask: Some([1.0, 1.0, 1.0, 0.0, 0.0, 1.0]),
            ..opts
        };
        let e = arm
            .ik(&Target::Position(t.translation), None, &rot)
            .unwrap_err();
        assert!(e.to_string().contains("need a (4, 4) pose target"), "{e}");
        let both = IkOptions {
            weights: [1.0, 2.0],
            ..masked
        };
        assert!(arm.ik(&Target::Pose(t), None, &both).is_err());
    }

    #[test]
    fn rotation_angle_matches_axis_angle() {
        let arm = Chain::paper_arm();
        let a = arm.fk(&[0.1, 10.0, 0.2, 0.3, 0.4]).unwrap();
        let mut b = a;
        // rotate b about its own z axis by 0.7 rad
        let (s, c) = 0.7f64.sin_cos();
        b.x = [
            c * a.x[0] + s * a.y[0],
            c * a.x[1] + s * a.y[1],
            c * a.x[2] + s * a.y[2],
        ];
        b.y = [
            -s * a.x[0] + c * a.y[0],
            -s * a.x[1] + c * a.y[1],
            -s * a.x[2] + c * a.y[2],
        ];
        assert!((rotation_angle(&a, &b) - 0.7).abs() < 1e-12);
        assert_eq!(rotation_angle(&a, &a), 0.0);
    }

    /// A cancellation check that fires ends the solve with its reason; a timeout
    /// likewise; both leave q inside the limits. Huge timeouts saturate.
    #[test]
    fn cancelled_and_timed_out_solves() {
        let arm = Chain::paper_arm();
        let target = Target::Position([100.0, 0.0, 120.0]);
        let opts = IkOptions {
            tol: 1e-300,
            restarts: 1_000_000,
            ..IkOptions::default()
        };
        let mut calls = 0;
        let (q, rep) = arm
            .ik_with(&target, None, &opts, &mut || {
                calls += 1;
                calls > 3
            })
            .unwrap();
        assert_eq!(rep.reason, Reason::Cancelled);
        assert!(rep.restarts <= 3 && arm.within_limits(&q, 0.0));
        let timed = IkOptions {
            timeout: Some(0.02),
            ..opts
        };
        let (_, rep) = arm.ik(&target, None, &timed).unwrap();
        assert_eq!(rep.reason, Reason::Timeout);
        assert!(rep.restarts > 0 && rep.restarts < 1_000_000);
        for bad in [f64::NAN, 0.0, -1.0] {
            let bad = IkOptions {
                timeout: Some(bad),
                ..opts
            };
            assert!(arm.ik(&target, None, &bad).is_err());
        }
        // beyond what an Instant holds: no deadline, the same result as none
        let few = IkOptions {
            restarts: 3,
            ..opts
        };
        let (q_none, r_none) = arm.ik(&target, None, &few).unwrap();
        for huge in [1e19, 1e300, f64::INFINITY, f64::MAX] {
            let o = IkOptions {
                timeout: Some(huge),
                ..few
            };
            // (Debug: NaN equals NaN)
            let got = arm.ik(&target, None, &o).unwrap();
            assert_eq!(format!("{got:?}"), format!("{:?}", (&q_none, r_none)));
        }
    }

    /// The timeout and a cancellation are polled inside an attempt, not only
    /// between restarts: a chain of 64 joints is polled every iteration, so the
    /// only attempt (no restarts) stops at its first iteration.
    #[test]
    fn an_attempt_is_polled_between_iterations() {
        let n = 64;
        assert_eq!(poll_stride(n), 1);
        let rows = (0..n)
            .map(|k| DhRow::new(JointKind::Revolute, 0.0, 0.0, 0.1, 0.3 * (k % 3) as f64))
            .collect();
        let arm = Chain::new(rows, vec![-3.0; n], vec![3.0; n], Convention::Standard).unwrap();
        let target = Target::Position([1.0, 2.0, 0.5]);
        let opts = IkOptions {
            restarts: 0,
            ..IkOptions::default()
        };
        let mut calls = 0;
        let (q, rep) = arm
            .ik_with(&target, None, &opts, &mut || {
                calls += 1;
                true
            })
            .unwrap();
        assert_eq!(
            (rep.reason, rep.iterations, calls),
            (Reason::Cancelled, 1, 1)
        );
        assert!(arm.within_limits(&q, 0.0));
        let (_, free) = arm.ik(&target, None, &opts).unwrap();
        assert!(free.iterations > 1, "{free:?}");
    }

    /// The Halton restarts are the same for a seed, differ between seeds, and lie
    /// inside the sampling box.
    #[test]
    fn restart_draws_cover_the_box_deterministically() {
        let arm = six_joint();
        let (lo, hi) = (arm.lower().to_vec(), arm.upper().to_vec());
        let draw = |seed| {
            let mut d = RestartDraw::new(seed);
            let mut out = vec![0.0; 6];
            (0..64)
                .map(|_| {
                    d.next_into(&arm, &lo, &hi, 1.0, &mut out);
                    out.clone()
                })
                .collect::<Vec<_>>()
        };
        let (a, b, c) = (draw(1), draw(1), draw(2));
        assert_eq!(a, b);
        assert_ne!(a, c);
        for q in &a {
            assert!(arm.within_limits(q, 0.0));
        }
        // low discrepancy: each half of joint 0's range holds 32 +- 1 of 64 points
        let below = a.iter().filter(|q| q[0] < 0.0).count();
        assert!((31..=33).contains(&below), "{below}");
    }
}
