"""Smooth splines through the knots: SciPy's C² cubic spline, timed to the limits,
and the exact peaks of a piecewise cubic."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from arm5dof._errors import InputError
from arm5dof.trajectories._knots import knots, points_per_segment, positive_limits
from arm5dof.trajectories.rest_to_rest import resolve_times
from arm5dof.trajectories.trajectory import Trajectory, sampled

if TYPE_CHECKING:
    from scipy.interpolate import PPoly


__all__ = ["cubic_peaks", "cubic_segment_peaks", "smooth_spline"]


def cubic_peaks(cs: PPoly) -> tuple[np.ndarray, np.ndarray]:
    """Exact peak |q'| and |q''| per joint of a piecewise cubic (shape (4, S, n))."""
    v, a = cubic_segment_peaks(cs)
    return v.max(axis=0), a.max(axis=0)


def cubic_segment_peaks(cs: PPoly) -> tuple[np.ndarray, np.ndarray]:
    """Exact peak |q'| and |q''| per segment and joint, shapes (S, n)."""
    c = cs.c
    h = np.diff(cs.x)[:, None]
    # Local: q' = 3 c0 u^2 + 2 c1 u + c2, q'' = 6 c0 u + 2 c1 (u in [0, h]).
    acc_ends = np.abs(np.stack([2 * c[1], 6 * c[0] * h + 2 * c[1]], axis=0))
    vel_start = c[2]
    vel_end = 3 * c[0] * h**2 + 2 * c[1] * h + c[2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u_star = np.where(c[0] != 0, -c[1] / (3 * c[0]), 0.0)
    u_star = np.clip(u_star, 0.0, np.broadcast_to(h, u_star.shape))
    vel_mid = 3 * c[0] * u_star**2 + 2 * c[1] * u_star + c[2]
    peak_v = np.max(np.abs(np.stack([vel_start, vel_end, vel_mid], axis=0)), axis=0)
    return peak_v, np.max(acc_ends, axis=0)


def _spline_times(
    q: np.ndarray, v: np.ndarray, a: np.ndarray, bc_type: Any, rounds: int = 30
) -> np.ndarray:
    """Knot times of a C² spline within the limits (heuristic spacing, exact scaling).

    Start from segment times proportional to the slowest joint's travel at its
    velocity limit (or by the acceleration limit where velocity is unlimited); then
    ``rounds`` rounds stretch or shrink each segment by the fourth root of its own
    exceedance ratio relative to the worst one. After each round all times are scaled
    by one factor so that the exact peak of the tightest joint equals its limit, and
    the shortest result is kept. A heuristic: not time-optimal, always within limits.
    """
    from scipy.interpolate import CubicSpline

    dq = np.abs(np.diff(q, axis=0))
    h = np.max(np.maximum(dq / v, np.sqrt(dq / a)), axis=1)
    pos = h[h > 0]
    h = np.maximum(h, 1e-3 * (pos.mean() if pos.size else 1.0))
    if not pos.size:
        return np.concatenate([[0.0], np.cumsum(np.maximum(h, 1e-3))])

    def ratios(h: np.ndarray) -> np.ndarray:
        tk = np.concatenate([[0.0], np.cumsum(h)])
        pv, pa = cubic_segment_peaks(CubicSpline(tk, q, axis=0, bc_type=bc_type))
        return np.maximum(np.max(pv / v, axis=1), np.sqrt(np.max(pa / a, axis=1)))

    # Each round moves every segment towards the common ratio; the scaled-to-limit
    # total of every round is a valid answer, keep the shortest one.
    best_h, best_total = h * float(ratios(h).max()), math.inf
    for _ in range(rounds):
        r = ratios(h)
        lam = float(r.max())
        if lam > 0 and lam * h.sum() < best_total:
            best_h, best_total = h * lam, lam * h.sum()
        r = np.where(r > 0, r, 1.0)
        h = h * (r / r.max()) ** 0.25
    h = best_h
    # Exactness guard (uniform scaling is exact: peaks scale as 1/lam and 1/lam^2).
    r = ratios(h)
    if r.max() > 1.0:
        h = h * float(r.max())
    return np.concatenate([[0.0], np.cumsum(h)])


def smooth_spline(
    q_knots: npt.ArrayLike,
    t_knots: npt.ArrayLike | None = None,
    *,
    m: int = 5,
    vmax: npt.ArrayLike | None = None,
    amax: npt.ArrayLike | None = None,
    bc_type: Any = "clamped",
) -> Trajectory:
    """A continuous C² cubic spline through the knots (no stops in between).

    SciPy's :class:`~scipy.interpolate.CubicSpline`; with the default
    ``bc_type="clamped"`` the arm starts and ends at rest, and velocity and
    acceleration are continuous at every interior knot.

    Times: ``t_knots`` if given; with ``vmax=``/``amax=`` the knots are first spaced by
    the stop-and-go cubic's :func:`segment_durations` and then all times are scaled by
    one factor so that the tightest joint just reaches its velocity or acceleration
    limit (exact peaks of the piecewise cubic, not samples); else one second per
    segment. Unlike the stop-and-go profiles, a spline may overshoot between knots,
    so check joint limits on ``q`` (:meth:`Arm.within_limits`); the smooth trajectory
    that provably stays inside the joint limits, and is time-optimal, is
    :func:`arm5dof.time_optimal` (shape-preserving PCHIP path).

    Every other argument is as for :func:`arm5dof.stop_and_go`.

    Args:
        bc_type: the boundary conditions, passed to ``CubicSpline``.

    Returns:
        A :class:`Trajectory`.
    """
    from scipy.interpolate import CubicSpline

    q = knots(q_knots)
    m = points_per_segment(m)
    limits = vmax is not None or amax is not None
    if limits:
        if t_knots is not None:
            raise InputError("give either t_knots= or the limits vmax=/amax=, not both")
        v = positive_limits(np.inf if vmax is None else vmax, q.shape[1], "vmax")
        a = positive_limits(np.inf if amax is None else amax, q.shape[1], "amax")
        tk = _spline_times(q, v, a, bc_type)
    else:
        tk = resolve_times(q, t_knots, None, None, "cubic")
    cs = CubicSpline(tk, q, axis=0, bc_type=bc_type, extrapolate=False)
    return sampled(cs, q, tk, m, "C2 cubic spline", cubic_peaks(cs))
