"""Jerk-limited trajectories (Ruckig): stop-and-go, or through the knots with the
time-optimal profile's knot velocities.

Ruckig (``pip install "arm5dof[jerk]"``) is optional: only these trajectories need
it. Its community version does not compute motions through intermediate waypoints
(that is Ruckig Pro); here every segment is its own state-to-state problem with the
knot velocities given, which the community version solves time-optimally.

Units: time in seconds; limits per second, second squared and second cubed.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from arm5dof._errors import InputError
from arm5dof._progress import ProgressArg, reporter
from arm5dof._validate import check_bool
from arm5dof.collide import collision_args
from arm5dof.trajectories._knots import (
    joint_bounds,
    knots,
    limit_vector,
    per_joint,
    points_per_segment,
)
from arm5dof.trajectories._topp import profile
from arm5dof.trajectories.collisions import refuse_collisions
from arm5dof.trajectories.splines import cubic_peaks
from arm5dof.trajectories.trajectory import Trajectory, sampled

if TYPE_CHECKING:
    from arm5dof._core import Scene
    from arm5dof.arm import Arm

__all__ = ["JERK_STOP", "JERK_THROUGH", "ruckig_available", "KNOT_SPEED_LEVELS", "jerk_limited"]


JERK_STOP = "jerk-limited stop-and-go (Ruckig)"


JERK_THROUGH = "jerk-limited through knots (Ruckig)"


def ruckig_available() -> bool:
    """Whether the optional ``ruckig`` package (jerk-limited trajectories) imports."""
    try:
        import ruckig  # noqa: F401
    except ImportError:
        return False
    return True


def _ruckig() -> Any:
    try:
        import ruckig
    except ImportError as e:
        raise ImportError(
            "jerk-limited trajectories need the optional package 'ruckig': "
            'pip install "arm5dof[jerk]" (or pip install ruckig)'
        ) from e
    return ruckig


def _segment_pieces(traj: Any, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Exact piecewise cubic of one Ruckig trajectory: breakpoints (P + 1,) from 0 and
    coefficients (4, P, n), highest power first, in the local time of every piece."""
    phases: list[list[tuple[float, float, float, float, float, float]]] = []
    for prof in traj.profiles[0][:n]:
        ph = []
        t0 = 0.0
        parts = []
        if prof.brake.duration > 0:
            b = prof.brake
            parts.append((b.t, b.j, b.a, b.v, b.p))
        parts.append((prof.t, prof.j, prof.a, prof.v, prof.p))
        for ts, js, acc, vel, pos in parts:
            for i, dt in enumerate(ts):
                if dt > 0:
                    ph.append((t0, t0 + dt, js[i], acc[i], vel[i], pos[i]))
                    t0 += dt
        phases.append(ph)
    dur = float(traj.duration)
    cuts = np.unique(np.concatenate([[0.0, dur], [p[1] for ph in phases for p in ph]]))
    cuts = cuts[(cuts >= 0) & (cuts <= dur)]
    keep = np.concatenate([[True], np.diff(cuts) > 1e-12 * max(dur, 1e-300)])
    cuts = cuts[keep]
    cuts[-1] = dur
    c = np.zeros((4, cuts.size - 1, n))
    for j, ph in enumerate(phases):
        starts = np.array([p[0] for p in ph])
        for i, ts in enumerate(cuts[:-1]):
            mid = 0.5 * (ts + cuts[i + 1])
            k = max(int(np.searchsorted(starts, mid, side="right")) - 1, 0)
            t_start, _, jj, a0, v0, p0 = ph[k]
            d = ts - t_start
            c[0, i, j] = jj / 6.0
            c[1, i, j] = (a0 + jj * d) / 2.0
            c[2, i, j] = v0 + a0 * d + jj * d * d / 2.0
            c[3, i, j] = p0 + v0 * d + a0 * d * d / 2.0 + jj * d**3 / 6.0
    return cuts, c


#: Fractions of the time-optimal knot velocity tried at every knot by
#: :func:`jerk_limited` with ``through=True`` (0: at rest there).
KNOT_SPEED_LEVELS = (0.0, 0.1, 0.2, 0.35, 0.5, 0.75, 1.0)


def jerk_limited(
    q_knots: npt.ArrayLike,
    *,
    vmax: npt.ArrayLike,
    amax: npt.ArrayLike,
    jmax: npt.ArrayLike,
    arm: Arm | None = None,
    lower: npt.ArrayLike | None = None,
    upper: npt.ArrayLike | None = None,
    through: bool = False,
    m: int = 5,
    per_segment: int | None = None,
    path: str = "spline",
    progress: ProgressArg = None,
    scene: Scene | None = None,
    self_collision: bool = False,
) -> Trajectory:
    """Jerk-limited trajectory through the knots, every segment solved by Ruckig.

    Each segment is a state-to-state problem with zero acceleration at both knots,
    which Ruckig (Berscheid & Kröger, "Jerk-limited Real-time Trajectory Generation
    with Arbitrary Target States", RSS 2021) solves time-optimally under
    ``vmax``/``amax``/``jmax``, all joints arriving together. ``through=False``: at rest
    at every knot (stop-and-go); each joint then moves monotonically between its two
    knots, so the limits hold. ``through=True``: the arm passes the knots without
    stopping, with knot velocity ``α_k`` times that of :func:`time_optimal`'s profile
    (``q'(s) s'`` at knot ``k``); the fractions ``α_k`` in ``KNOT_SPEED_LEVELS`` are
    chosen by dynamic programming over the chain of segments for the shortest total
    time, at rest at both ends, excluding every segment that Ruckig cannot solve or on
    which a joint would leave the joint limits (``α = 0`` everywhere is stop-and-go,
    so the result is never slower than it). Ruckig's community version offers no
    time-optimal motion through intermediate waypoints (Ruckig Pro does); this is the
    segment-wise alternative.

    The trajectory (``poly``) is Ruckig's exact piecewise cubic; the jerk is bounded
    everywhere and the acceleration continuous (zero at the knots). Ruckig meets the
    knots to its position precision: exactly at rest (``through=False``), to about
    1e-8 when it arrives with a velocity (``through=True``). Needs the optional
    package ``ruckig`` (``pip install "arm5dof[jerk]"``): ``ImportError`` saying so
    otherwise.

    Every other argument is as for :func:`arm5dof.time_optimal`.

    Args:
        jmax: per-joint jerk limits (per s^3, each in [1e-100, 1e100]); a number or
            ``(n,)``.
        through: pass the knots without stopping (else stop-and-go).
        per_segment: as for :func:`arm5dof.time_optimal`, for the profile that gives the knot
            velocities (``through=True``).
        path: as for :func:`arm5dof.time_optimal`, for that same profile.
        progress: counts Ruckig's segments (each solved for every pair of knot
            speeds, then once more for the chosen ones), as :func:`time_optimal`
            describes it.
        scene, self_collision: refuse a path that collides, as for
            :func:`arm5dof.time_optimal` (Ruckig's path between the knots is
            checked).

    Returns:
        A :class:`arm5dof.Trajectory`.

    Raises:
        InputError: as :func:`time_optimal`, and a segment for which Ruckig finds no
            motion at rest at both knots (limits too far apart in magnitude for its
            precision); the message names the segment.
    """
    collision_args(scene, self_collision)  # the types, before any work
    from scipy.interpolate import PPoly

    ruckig = _ruckig()
    q = knots(q_knots)
    n = q.shape[1]
    m = points_per_segment(m)
    through = check_bool("through", through)
    v = per_joint(vmax, n, "vmax")
    a = per_joint(amax, n, "amax")
    j = limit_vector(jmax, n, "jmax")
    lo, hi = joint_bounds(arm, lower, upper, n)
    prof = profile(q, v, a, lo, hi, per_segment if through else 1, path)  # checks the knots
    # Ruckig rejects a target exactly on the velocity limit: keep a hair inside
    vk = np.clip(prof["slopes"] * prof["sd"][prof["knot_grid"]][:, None], -v, v) * (1 - 1e-9)
    box = (
        np.full(n, -np.inf) if lo is None else lo - 1e-9,
        np.full(n, np.inf) if hi is None else hi + 1e-9,
    )
    otg = ruckig.Ruckig(n)

    def solve(k: int, va: np.ndarray, vb: np.ndarray) -> Any:
        inp = ruckig.InputParameter(n)
        inp.current_position, inp.target_position = q[k].tolist(), q[k + 1].tolist()
        inp.current_velocity, inp.target_velocity = va.tolist(), vb.tolist()
        inp.current_acceleration = inp.target_acceleration = [0.0] * n
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = v.tolist(), a.tolist(), j.tolist()
        tr = ruckig.Trajectory(n)
        try:
            res = otg.calculate(inp, tr)
        except (RuntimeError, ValueError, ruckig.RuckigError):
            # (ValueError: an error code that ruckig's Result enum does not name)
            return None
        if res not in (ruckig.Result.Working, ruckig.Result.Finished):
            return None
        ext = tr.position_extrema
        if any(ext[i].min < box[0][i] or ext[i].max > box[1][i] for i in range(n)):
            return None
        return tr

    levels = np.array(KNOT_SPEED_LEVELS if through else (0.0,))
    nseg = q.shape[0] - 1
    with reporter(progress, desc="jerk_limited", unit="segment") as report:
        alpha = _best_levels(q.shape[0], levels, vk, solve, report)
        segs = []
        for k in range(nseg):
            segs.append(solve(k, alpha[k] * vk[k], alpha[k + 1] * vk[k + 1]))
            if report is not None:
                report(nseg + k + 1, 2 * nseg)
    breaks, coefs = [np.zeros(1)], []
    tk = [0.0]
    for k, tr in enumerate(segs):
        if tr is None:
            raise InputError(
                f"segment {k} (knots {k} and {k + 1}): Ruckig finds no jerk-limited motion "
                "at rest at both knots under these vmax, amax and jmax (limits too far apart "
                "in magnitude for its precision?)"
            )
        cuts, c = _segment_pieces(tr, n)
        breaks.append(tk[-1] + cuts[1:])
        coefs.append(c)
        tk.append(tk[-1] + cuts[-1])
    poly = PPoly(np.concatenate(coefs, axis=1), np.concatenate(breaks), extrapolate=False)
    kind = JERK_THROUGH if through else JERK_STOP
    traj = sampled(poly, q, np.array(tk), m, kind, cubic_peaks(poly))
    refuse_collisions(traj, arm, scene, self_collision, "jerk_limited")
    return traj


def _best_levels(
    nk: int, levels: np.ndarray, vk: np.ndarray, solve: Any, report: Any = None
) -> np.ndarray:
    """Knot speed fractions with the shortest total time (Viterbi over the segments),
    zero at both ends; ``solve(k, va, vb)`` is a Ruckig trajectory or ``None``;
    ``report(done, total)`` after each segment (of ``2 (nk - 1)``)."""
    nl = levels.size
    cost = np.full(nl, np.inf)
    cost[0] = 0.0  # at rest at the first knot
    back = np.zeros((nk, nl), dtype=int)
    for k in range(nk - 1):
        last = k + 1 == nk - 1
        new = np.full(nl, np.inf)
        for lb in range(1 if last else nl):
            for la in range(nl):
                if not np.isfinite(cost[la]):
                    continue
                tr = solve(k, levels[la] * vk[k], levels[lb] * vk[k + 1])
                if tr is not None and cost[la] + tr.duration < new[lb]:
                    new[lb] = cost[la] + tr.duration
                    back[k + 1, lb] = la
        cost = new
        if report is not None:
            report(k + 1, 2 * (nk - 1))
    idx = np.zeros(nk, dtype=int)
    for k in range(nk - 1, 0, -1):
        idx[k - 1] = back[k, idx[k]]
    return levels[idx]
