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

from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from arm5dof._errors import InputError
from arm5dof._progress import ProgressArg
from arm5dof._validate import check_real
from arm5dof.collide import collision_args
from arm5dof.trajectories._knots import (
    joint_bounds,
    knots,
    per_joint,
    points_per_segment,
)
from arm5dof.trajectories._pieces import Pieces, hermite
from arm5dof.trajectories._topp import PATHS, profile
from arm5dof.trajectories.collisions import refuse_collisions
from arm5dof.trajectories.jerk import jerk_limited
from arm5dof.trajectories.limits import TOOL_LIMITS, TimeScaling, constraint_names
from arm5dof.trajectories.trajectory import Trajectory, sampled

if TYPE_CHECKING:
    from arm5dof._core import Scene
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
) -> tuple[np.ndarray, Pieces]:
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
        ``path(s, 1)`` and ``path(s, 2)`` the derivatives in ``s`` (cubic pieces in
        SciPy's ``PPoly`` layout, ``path.to_ppoly()`` for SciPy's object).
    """
    q = knots(q_knots)
    v = per_joint(vmax, q.shape[1], "vmax")
    lo, hi = joint_bounds(arm, lower, upper, q.shape[1])
    prof = profile(q, v, np.ones_like(v), lo, hi, 1, path)
    s = prof["s_knots"]
    return s, hermite(s, q, prof["slopes"])


def _velocity_limits(vmax: npt.ArrayLike | None, arm: Arm | None, n: int) -> tuple[Any, str]:
    """``vmax`` as given, or the arm's own velocity limits (and where they came from)."""
    if vmax is not None:
        return vmax, "argument"
    own = getattr(arm, "velocity_limits", None)
    if own is None:
        raise InputError(
            "vmax: expected per-joint velocity limits (or arm= with velocity limits), got none"
        )
    v = np.asarray(own, dtype=float)
    missing = np.flatnonzero(~np.isfinite(v))
    if missing.size:
        names = list(getattr(arm, "joint_names", [])) or [str(j) for j in range(n)]
        which = ", ".join(names[j] for j in missing)
        raise InputError(
            f"vmax: the arm has no velocity limit for joint(s) {which} (the arm file gives "
            "none); pass vmax="
        )
    return v, "arm.velocity_limits"


def _tool_limits(arm: Arm | None, given: dict[str, float | None]) -> dict[str, float]:
    """The tool limits that were given, checked to be real numbers with an arm."""
    out = {k: check_real(k, v) for k, v in given.items() if v is not None}
    if out and arm is None:
        raise InputError(
            f"arm: {', '.join(out)} limit the tool, whose motion needs the arm's Jacobian; "
            "pass arm="
        )
    return out


def time_optimal(
    q_knots: npt.ArrayLike,
    *,
    vmax: npt.ArrayLike | None = None,
    amax: npt.ArrayLike,
    jmax: npt.ArrayLike | None = None,
    arm: Arm | None = None,
    lower: npt.ArrayLike | None = None,
    upper: npt.ArrayLike | None = None,
    m: int = 5,
    per_segment: int | None = None,
    path: str = "spline",
    progress: ProgressArg = None,
    tool_speed: float | None = None,
    tool_acceleration: float | None = None,
    tool_angular_speed: float | None = None,
    scene: Scene | None = None,
    self_collision: bool = False,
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

    **Tool limits.** With ``arm=``, ``tool_speed``, ``tool_acceleration`` and
    ``tool_angular_speed`` bound the tool point's linear speed and acceleration and the
    tool's angular speed along the same path, through the arm's Jacobian ``J(q(s))
    q'(s)`` on the grid (TOPP-RA's Cartesian constraints; the acceleration's norm
    bound as an inscribed 16-gon in the plane of its two terms, so at most 2 % below
    the limit where it binds). They hold at every grid point and at the middle of
    every interval (checked after the passes, tightened and stretched like the joint
    limits); between those, the tool speed is a smooth function of time on a short
    step. ``trajectory.scaling`` names every limit applied, where it came from and
    which one binds on every grid interval (:class:`arm5dof.TimeScaling`).

    ``q(t)`` is exact: a polynomial of degree 6 in time on every grid step (the cubic
    path composed with the quadratic ``s(t)``), in ``trajectory.poly``. The acceleration
    jumps between grid steps (``s''`` does), so the jerk is unbounded there: give
    ``jmax=`` for jerk-limited motion, which is :func:`jerk_limited` with
    ``through=True`` (Ruckig, optional dependency).

    Args:
        q_knots: ``(N, n)`` knots (IK solutions), N >= 2, no two consecutive equal.
        vmax: per-joint velocity limits (rad/s or length unit/s), each in [1e-100,
            1e100]; a number or ``(n,)``. ``None`` (default): the arm's own
            ``arm.velocity_limits`` (from the URDF's ``<limit velocity=...>``), which
            must then be given for every joint.
        amax: per-joint acceleration limits (per s^2), each in [1e-100, 1e100].
        jmax: per-joint jerk limits (per s^3), each in [1e-100, 1e100]; ``None``: no
            jerk limit.
        arm: the arm whose joint limits every knot must respect (or ``lower``/``upper``);
            its velocity limits are the default ``vmax``, its Jacobian carries the
            tool limits.
        lower: joint limits instead of ``arm``, a number or ``(n,)`` (-inf: none).
        upper: as ``lower`` (+inf: none), ``upper >= lower``.
        m: samples per segment in ``trajectory.t`` (including both knots).
        per_segment: grid steps per knot segment (finer: closer to the continuous
            optimum, slower to compute); ``None`` (default): 32, fewer on many knots
            (``ceil(4096 / segments)``, at least 1), since dense knots (a sampled
            Cartesian path) need no finer grid.
        path: ``"spline"`` or ``"pchip"``, see :func:`geometric_path`.
        progress: ``True`` shows a tqdm bar on stderr, a callable is called as
            ``progress(done, total)`` (grid steps processed; every repair round adds
            its passes to ``total``) about every 50 ms; ``None``/``False`` (default)
            is silent. The work runs with the GIL released; Ctrl-C stops it within
            about 50 ms.
        tool_speed: largest linear speed of the tool point, length unit/s (needs
            ``arm``); ``None``: no limit.
        tool_acceleration: largest linear acceleration of the tool point, length
            unit/s² (needs ``arm``).
        tool_angular_speed: largest angular speed of the tool, rad/s (needs ``arm``).
            Jerk-limited motion (``jmax=``) takes no tool limit: Ruckig limits joints
            only, so tool limits with ``jmax`` raise :class:`InputError`.
        scene: an :class:`arm5dof.Scene` of obstacles (needs ``arm``): a path
            along which a link touches one is refused. The finished trajectory
            is checked as :meth:`arm5dof.Trajectory.check_collisions` does (no
            joint moves more than 0.01 between checked instants); the time
            scaling does not change the path, so the knots are what to change.
            ``None`` (default): not checked.
        self_collision: refuse a path along which two links touch, too
            (needs ``arm``). Off by default.

    Returns:
        A :class:`arm5dof.Trajectory` of kind
        ``"time-optimal (spline path, TOPP-RA)"`` (or ``PCHIP path``), with exact
        ``peak_qd``/``peak_qdd`` and its ``scaling``.

    Raises:
        InputError: bad shapes or limits (out of range, ``lower > upper``), a knot
            outside the joint limits (by more than 1e-9), two equal consecutive knots.
        InputTypeError: a value that is not a real number (strings, booleans).
        MemoryLimitError: the grid (about ``(N - 1) * per_segment`` steps) and its
            trajectory would not fit in memory; checked before allocating.

    A path that collides raises :class:`InputError` (naming the time, the
    pair and the configuration), as a knot outside the joint limits does: the
    trajectory API refuses a path that cannot be run rather than return one
    with a flag, and the fix is the caller's (other knots, a via point).
    """
    collision_args(scene, self_collision)  # the types, before any work
    q = knots(q_knots)
    n = q.shape[1]
    m = points_per_segment(m)
    lo, hi = joint_bounds(arm, lower, upper, n)
    vmax, v_from = _velocity_limits(vmax, arm, n)
    v = per_joint(vmax, n, "vmax")
    a = per_joint(amax, n, "amax")
    tool = _tool_limits(
        arm,
        {
            "tool_speed": tool_speed,
            "tool_acceleration": tool_acceleration,
            "tool_angular_speed": tool_angular_speed,
        },
    )
    if jmax is not None:
        if tool:
            raise InputError(
                f"{', '.join(tool)}: jerk-limited motion (jmax=) limits the joints only "
                "(Ruckig is joint-space); drop jmax for a tool limit, or lower vmax/amax"
            )
        traj = jerk_limited(
            q, vmax=v, amax=a, jmax=jmax, lower=lo, upper=hi, through=True, m=m,
            per_segment=per_segment, path=path, progress=progress,
        )  # fmt: skip
        refuse_collisions(traj, arm, scene, self_collision, "time_optimal")
        return traj
    core_tool = {"arm": arm, **tool} if tool else None
    prof = profile(q, v, a, lo, hi, per_segment, path, progress, core_tool)
    poly = Pieces(prof["coeffs"], prof["t_grid"])
    tk = prof["t_grid"][prof["knot_grid"]]
    kind = TIME_OPTIMAL.format("PCHIP" if path == "pchip" else "spline")
    limits: dict[str, np.ndarray | float] = {"vmax": v, "amax": a, **tool}
    sources = {name: "argument" for name in limits} | {"vmax": v_from}
    scaling = TimeScaling(
        limits=limits,
        sources=sources,
        t_grid=prof["t_grid"],
        active=constraint_names(n)[prof["active"]],
        active_ratio=prof["active_ratio"],
        peak_tool={k: float(p) for k, p in zip(TOOL_LIMITS, prof["peak_tool"]) if k in tool},
    )
    peaks = (prof["peak_qd"], prof["peak_qdd"])
    traj = sampled(poly, q, tk, m, kind, peaks, scaling)
    refuse_collisions(traj, arm, scene, self_collision, "time_optimal")
    return traj
