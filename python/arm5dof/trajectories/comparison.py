"""Trajectories side by side: execution time and smoothness, and the runnable
trajectories through the same knots."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from arm5dof.trajectories.jerk import jerk_limited, ruckig_available
from arm5dof.trajectories.time_scaling import time_optimal
from arm5dof.trajectories.trajectory import Trajectory

if TYPE_CHECKING:
    from arm5dof.arm import Arm

__all__ = ["compare_trajectories", "JERK_PER_ACCEL", "runnable_trajectories"]


def compare_trajectories(*trajectories: Trajectory, per_segment: int = 64) -> list[dict[str, Any]]:
    """Execution time and smoothness of trajectories, one dict per trajectory.

    Keys: ``kind``, ``duration`` (s), ``stops`` (interior knots where every joint is at
    rest), ``peak_qd`` and ``peak_qdd`` (per-joint lists, exact), ``max_accel_jump``
    (largest jump of any joint's acceleration at a knot; 0 for C² curves),
    ``peak_jerk`` (per-joint lists: the largest |jerk| on the ``per_segment`` points
    inside the segments, which misses acceleration jumps at breakpoints),
    ``effort`` (integral of the sum of squared joint accelerations, per s^3, by
    Simpson's rule on ``per_segment`` points per segment) and ``rms_jerk``.

    Args:
        *trajectories: the :class:`Trajectory` objects to compare_trajectories.
        per_segment: evaluation points per segment for the jerk and the integrals.

    Returns:
        One dict per trajectory, in order, with the keys above.
    """
    from scipy.integrate import simpson

    rows = []
    for tr in trajectories:
        u = np.linspace(0.0, 1.0, per_segment + 1)
        tk = tr.t_knots
        tt = (tk[:-1, None] + np.diff(tk)[:, None] * u).ravel()
        p = tr.poly
        acc = p.derivative(2)
        # Evaluate inside each segment (nudge the ends) so knot jumps don't leak.
        eps = 1e-9 * np.diff(tk)[:, None]
        inside = np.clip(
            (tk[:-1, None] + np.diff(tk)[:, None] * u),
            tk[:-1, None] + eps,
            tk[1:, None] - eps,
        )
        a = acc(inside.ravel()).reshape(tk.size - 1, u.size, -1)
        j = p.derivative(3)(inside.ravel()).reshape(tk.size - 1, u.size, -1)
        effort = float(np.sum(simpson(np.sum(a**2, axis=-1), x=tt.reshape(a.shape[:2]), axis=1)))
        jerk2 = float(np.sum(simpson(np.sum(j**2, axis=-1), x=tt.reshape(a.shape[:2]), axis=1)))
        # Exact one-sided accelerations at the knots from the local coefficients.
        ac = acc.c  # (k, P, n), highest power first; the knots are among acc.x
        h = np.diff(acc.x)[:, None]
        a_start = ac[-1]
        a_end = np.zeros_like(a_start)
        for row in ac:
            a_end = a_end * h + row
        kp = np.searchsorted(acc.x, tk[1:-1])  # the piece that starts at each inner knot
        jumps = np.abs(a_start[kp] - a_end[kp - 1]) if tk.size > 2 else np.zeros((1, 1))
        vel_knots = p.derivative(1)(tk[1:-1]) if tk.size > 2 else np.zeros((0, 1))
        scale = np.maximum(tr.peak_qd, 1e-300)
        stops = int(np.sum(np.all(np.abs(vel_knots) <= 1e-9 * scale, axis=1)))
        rows.append(
            {
                "kind": tr.kind,
                "duration": tr.duration,
                "stops": stops,
                "peak_qd": tr.peak_qd.tolist(),
                "peak_qdd": tr.peak_qdd.tolist(),
                "max_accel_jump": float(np.max(jumps)),
                "peak_jerk": np.abs(j).max(axis=(0, 1)).tolist(),
                "effort": effort,
                "rms_jerk": math.sqrt(jerk2 / tr.duration) if tr.duration > 0 else 0.0,
            }
        )
    return rows


#: Jerk limits of :func:`runnable_trajectories` when none are given: this many times
#: the acceleration limits, per s^3 (illustrative, as the paper gives no limits).
JERK_PER_ACCEL = 5.0


def runnable_trajectories(
    q_knots: npt.ArrayLike,
    *,
    vmax: npt.ArrayLike,
    amax: npt.ArrayLike,
    jmax: npt.ArrayLike | None = None,
    arm: Arm | None = None,
    m: int = 5,
) -> list[Trajectory]:
    """The trajectories of this module through the same knots, for comparisons.

    :func:`time_optimal`, and, when Ruckig is installed, :func:`jerk_limited`
    stop-and-go and through the knots. Every other argument is as for
    :func:`time_optimal`.

    Args:
        jmax: jerk limits of the jerk-limited ones (per s^3); default
            ``JERK_PER_ACCEL * amax``.

    Returns:
        The trajectories, in that order.
    """
    tr = [time_optimal(q_knots, vmax=vmax, amax=amax, arm=arm, m=m)]
    if ruckig_available():
        j = JERK_PER_ACCEL * np.asarray(amax, dtype=float) if jmax is None else jmax
        for through in (False, True):
            tr.append(
                jerk_limited(q_knots, vmax=vmax, amax=amax, jmax=j, arm=arm, through=through, m=m)
            )
    return tr
