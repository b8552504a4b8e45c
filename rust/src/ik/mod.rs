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
//! small-angle cross-product form `½Σ r̂_k × r_k = sin θ · a` is not used: it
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
//!    fraction of its range, which keeps warm-started paths smooth. With three residual rows (position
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
//!   median 6 evaluations). The default `tol` of an arm ([`default_tol`]) is
//!   `1e-9`, or `1e-13` times its length scale for arms larger than 10,000 units,
//!   above the rounding of FK; a `tol` given is applied as given;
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
//! With a collision check ([`IkOptions::collision`]) a configuration is a
//! solution only when it also passes the check, tested once per converged
//! attempt (not per iteration) and per closed-form branch: a converged attempt
//! that collides counts as failed ([`Reason::InCollision`]), so the restarts go
//! on past it; among failed attempts a colliding solution is kept before any
//! other, and when no solution is free the solve reports `InCollision` with the
//! best of them. Without a check nothing changes, bit for bit.
//!
//! Restarts of a target that *provably* cannot converge end early: when the
//! target position lies farther than [`Chain::reach_bound`] `+ tol` from the base
//! (and every position axis counts), once `unreachable_patience` (default 0: off,
//! every restart runs, so the closest configuration is the best of all attempts)
//! attempts have ended at the same lowest cost within a relative `1e-9`. Success
//! cannot change by construction (a reachable target never meets the bound); the
//! price is that some unreachable targets return a farther "closest"
//! configuration than with every restart. The reach certificate is what keeps
//! the rule from ending restarts of reachable targets.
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

pub mod analytic;
mod batch;
mod options;
mod path;
mod report;
mod residual;
mod restarts;
mod single;
mod solutions;
mod solver;
mod step;
#[cfg(test)]
mod tests;

pub use analytic::Method;
pub use batch::batch_bytes;
pub use options::{default_tol, IkOptions, MaskFrame, Target, DEFAULT_TOL, TOL_PER_LENGTH};
pub use path::{path_motion, JumpDetector, PathSteps, MINIMAL_MOTION_SWEEPS, POSTURE_WEIGHT};
pub use report::{IkReport, Reason};
pub use restarts::sample_box;
pub use solver::{poll_stride, IkSolver};
