"""Time-optimal trajectories a controller can run, inside the limits.

* :func:`time_optimal` — the fastest trajectory along a shape-preserving path through
  the knots under per-joint velocity and acceleration limits (TOPP-RA, in Rust), or,
  with ``jmax=``, jerk-limited motion through the knots
  (:func:`arm5dof.jerk_limited`, Ruckig).
* :func:`geometric_path` — the path ``q(s)`` itself: per joint the monotone piecewise
  cubic Hermite interpolant (PCHIP) of the knots over one shared chord-length
  parameter ``s``; it never leaves the box spanned by two consecutive knots, so it
  never leaves the joint limits (unlike the C² :func:`arm5dof.smooth_spline`).

Units: time in seconds; joint values in radians (revolute) and the arm's length unit
(prismatic); limits per second and second squared.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from arm5dof._progress import ProgressArg
from arm5dof.trajectories._knots import (
    joint_bounds,
    knots,
    per_joint,
    points_per_segment,
)
from arm5dof.trajectories._topp import PATHS, profile
from arm5dof.trajectories.jerk import jerk_limited
from arm5dof.trajectories.trajectory import Trajectory, sampled

if TYPE_CHECKING:
    from scipy.interpolate import CubicHermiteSpline

    from arm5dof.arm import Arm

__all__ = ["TIME_OPTIMAL", "PATHS", "geometric_path", "time_optimal"]


#: Kinds of the trajectories built here (``Trajectory.kind``).
TIME_OPTIMAL = "time-optimal ({} path, TOPP-RA)"


def geometric_path(
    q_knots: npt.ArrayLike,
    *,
    vmax: npt.ArrayLike,
    path: str = "spline",
    arm: Arm | None = None,
    lower: npt.ArrayLike | None = None,
    upper: npt.ArrayLike | None = None,
) -> tuple[np.ndarray, CubicHermiteSpline]:
    """The path through the knots that :func:`time_optimal` times, inside the limits.

    All joints share one parameter ``s``, the chord length of the knots in
    velocity-scaled joint space, ``s_{k+1} - s_k = |(q_{k+1} - q_k) / vmax|`` (in
    seconds: the time of a segment at full speed). Each joint is a cubic Hermite
    interpolant over ``s``, C¹ with a bounded second derivative:

    * ``path="pchip"``: the monotone PCHIP of its knots (Fritsch & Carlson 1980, slopes
      of Fritsch & Butland 1984, as SciPy's :class:`~scipy.interpolate.PchipInterpolator`):
      monotone on every segment, so inside the box of the two knots;
    * ``path="spline"`` (default): SciPy's natural C² :class:`~scipy.interpolate.CubicSpline`
      over ``s``, except on the segments where it would leave the joint limits (the
      exact range of every cubic is checked): their two knots get the PCHIP slopes,
      until no segment leaves. C² wherever it did not have to give way; never outside
      ``lower``/``upper`` (or ``arm``'s limits); unbounded without them.

    Args:
        q_knots: ``(N, n)`` knots, N >= 2, no two consecutive equal.
        vmax: per-joint velocity limits (rad/s or length unit/s) that scale the
            chord length; a number or ``(n,)``.
        path: ``"spline"`` or ``"pchip"``.
        arm: the arm whose joint limits the path keeps (or ``lower``/``upper``).
        lower, upper: ``(n,)`` joint limits instead of ``arm``.

    Returns:
        ``(s_knots (N,), path)``: ``path(s)`` gives ``(len(s), n)`` joint values,
        ``path(s, 1)`` and ``path(s, 2)`` the derivatives in ``s``.
    """
    from scipy.interpolate import CubicHermiteSpline

    q = knots(q_knots)
    v = per_joint(vmax, q.shape[1], "vmax")
    lo, hi = joint_bounds(arm, lower, upper, q.shape[1])
    prof = profile(q, v, np.ones_like(v), lo, hi, 1, path)
    s = prof["s_knots"]
    return s, CubicHermiteSpline(s, q, prof["slopes"], axis=0, extrapolate=False)


def time_optimal(
    q_knots: npt.ArrayLike,
    *,
    vmax: npt.ArrayLike,
    amax: npt.ArrayLike,
    jmax: npt.ArrayLike | None = None,
    arm: Arm | None = None,
    lower: npt.ArrayLike | None = None,
    upper: npt.ArrayLike | None = None,
    m: int = 5,
    per_segment: int = 32,
    path: str = "spline",
    progress: ProgressArg = None,
) -> Trajectory:
    """The fastest trajectory through every knot within velocity and acceleration limits.

    The path is :func:`geometric_path` (``path="spline"``: the C² cubic spline over one
    chord-length parameter ``s``, with monotone PCHIP slopes where it would leave the
    joint limits; ``path="pchip"``: PCHIP everywhere), which passes through every knot
    and never leaves the joint limits. Its time parameterisation is TOPP-RA (Pham & Pham,
    "A New Approach to Time-Optimal Path Parameterization Based on Reachability
    Analysis", IEEE Trans. Robotics 34(3), 2018), computed in Rust with the GIL
    released: ``s`` is discretised with every knot on the grid and ``per_segment``
    equal steps per segment, ``s''`` is constant on every step, the limits hold at both
    ends of every step, and a backward pass of controllable sets and a greedy forward
    pass give the time-optimal profile on that grid, at rest at both ends. Between grid
    points the exact peaks of velocity and acceleration are computed in closed form;
    steps where they exceed a limit are tightened and the passes rerun, and any
    remainder is removed by a uniform time stretch, so ``|qd| <= vmax`` and
    ``|qdd| <= amax`` hold everywhere (relative margin 1e-9), not only on the grid.

    ``q(t)`` is exact: a polynomial of degree 6 in time on every grid step (the cubic
    path composed with the quadratic ``s(t)``), in ``trajectory.poly``. The acceleration
    jumps between grid steps (``s''`` does), so the jerk is unbounded there: give
    ``jmax=`` for jerk-limited motion, which is :func:`jerk_limited` with
    ``through=True`` (Ruckig, optional dependency).

    Args:
        q_knots: ``(N, n)`` knots (IK solutions), N >= 2, no two consecutive equal.
        vmax: per-joint velocity limits (rad/s or length unit/s), each in [1e-100,
            1e100]; a number or ``(n,)``.
        amax: per-joint acceleration limits (per s^2), each in [1e-100, 1e100].
        jmax: per-joint jerk limits (per s^3), each in [1e-100, 1e100]; ``None``: no
            jerk limit.
        arm: the arm whose joint limits every knot must respect (or ``lower``/``upper``).
        lower: joint limits instead of ``arm``, a number or ``(n,)`` (-inf: none).
        upper: as ``lower`` (+inf: none), ``upper >= lower``.
        m: samples per segment in ``trajectory.t`` (including both knots).
        per_segment: grid steps per knot segment (finer: closer to the continuous
            optimum, slower to compute).
        path: ``"spline"`` or ``"pchip"``, see :func:`geometric_path`.
        progress: ``True`` shows a tqdm bar on stderr, a callable is called as
            ``progress(done, total)`` (grid steps processed; every repair round adds
            its passes to ``total``) about every 50 ms; ``None``/``False`` (default)
            is silent. The work runs with the GIL released; Ctrl-C stops it within
            about 50 ms.

    Returns:
        A :class:`arm5dof.Trajectory` of kind
        ``"time-optimal (spline path, TOPP-RA)"`` (or ``PCHIP path``), with exact
        ``peak_qd``/``peak_qdd``.

    Raises:
        InputError: bad shapes or limits (out of range, ``lower > upper``), a knot
            outside the joint limits (by more than 1e-9), two equal consecutive knots.
        InputTypeError: a value that is not a real number (strings, booleans).
        MemoryLimitError: the grid (about ``(N - 1) * per_segment`` steps) and its
            trajectory would not fit in memory; checked before allocating.
    """
    from scipy.interpolate import PPoly

    q = knots(q_knots)
    n = q.shape[1]
    m = points_per_segment(m)
    v = per_joint(vmax, n, "vmax")
    a = per_joint(amax, n, "amax")
    lo, hi = joint_bounds(arm, lower, upper, n)
    if jmax is not None:
        return jerk_limited(
            q, vmax=v, amax=a, jmax=jmax, lower=lo, upper=hi, through=True, m=m,
            per_segment=per_segment, path=path, progress=progress,
        )  # fmt: skip
    prof = profile(q, v, a, lo, hi, per_segment, path, progress)
    poly = PPoly(prof["coeffs"], prof["t_grid"], extrapolate=False)
    tk = prof["t_grid"][prof["knot_grid"]]
    kind = TIME_OPTIMAL.format("PCHIP" if path == "pchip" else "spline")
    return sampled(poly, q, tk, m, kind, (prof["peak_qd"], prof["peak_qdd"]))
