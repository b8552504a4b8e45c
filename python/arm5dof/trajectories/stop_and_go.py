"""Joint-space interpolation between IK solutions (the paper's section 2.5, and more).

* :func:`stop_and_go` — the paper's eqs. (7)–(12): one cubic per segment with zero
  velocity at both knots, so the arm stops at every IK solution; or a quintic with zero
  velocity and acceleration at both knots (``profile="quintic"``).
* :func:`smooth_spline` — a continuous (non-stop) C² cubic spline through the same
  knots (SciPy's :class:`~scipy.interpolate.CubicSpline`), at rest at both ends.
* :func:`segment_durations` — the shortest segment times that keep every joint within
  per-joint velocity and acceleration limits (both functions take ``vmax=``/``amax=``).
* :func:`compare` — execution time and smoothness of several trajectories side by side.
* :func:`cartesian_deviation` and :func:`follow_path` — how far the tool strays from
  the desired Cartesian path between knots, and adaptive insertion of IK knots until
  it stays within a tolerance.

Units: time in seconds; joint values in radians (revolute) and the arm's length unit
(prismatic); velocities per second, accelerations per second squared.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from arm5dof._errors import InputError, _as_float_array
from arm5dof._validate import check_int, check_real

if TYPE_CHECKING:
    from scipy.interpolate import PPoly

    from arm5dof.arm import Arm

__all__ = [
    "Trajectory",
    "stop_and_go",
    "smooth_spline",
    "segment_durations",
    "compare",
    "cartesian_deviation",
    "PathPlan",
    "follow_path",
]

#: Peak |velocity| * T / |dq| and peak |acceleration| * T^2 / |dq| of the rest-to-rest
#: profiles: cubic 3u^2 - 2u^3 (1.5, 6) and quintic 10u^3 - 15u^4 + 6u^5 (15/8, 10/sqrt(3)).
_PEAK_FACTORS = {"cubic": (1.5, 6.0), "quintic": (15.0 / 8.0, 10.0 / math.sqrt(3.0))}


@dataclass(frozen=True, eq=False, repr=False)
class Trajectory:
    """A sampled joint trajectory with its exact piecewise-polynomial form.

    Immutable: the arrays are read-only (copy them to modify).

    Attributes:
        t: ``(M,)`` sample times, s; ``M = (N - 1) * (m - 1) + 1`` for ``N`` knots.
        q: ``(M, n)`` joint values at ``t`` (rad / length unit).
        qd: ``(M, n)`` joint velocities at ``t`` (per s).
        qdd: ``(M, n)`` joint accelerations at ``t`` (per s^2); at a knot of a
            stop-and-go cubic, where the acceleration jumps, the value of the
            segment that starts there (the last knot: of the segment that ends there).
        knot_index: ``(N,)`` index into ``t`` of every knot, ``k * (m - 1)``.
        t_knots: ``(N,)`` knot times, s.
        q_knots: ``(N, n)`` knots (the IK solutions).
        m: samples per segment including both knots.
        kind: ``"stop-and-go cubic"``, ``"stop-and-go quintic"``, ``"C2 cubic spline"``
            or one of :mod:`arm5dof.timing`'s (time-optimal, jerk-limited).
        peak_qd: ``(n,)`` exact peak |velocity| per joint over the whole trajectory.
        peak_qdd: ``(n,)`` exact peak |acceleration| per joint.
        poly: ``q(t)`` as a SciPy :class:`~scipy.interpolate.PPoly` (vector valued);
            ``poly.derivative()`` gives the velocity.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    knot_index: np.ndarray
    t_knots: np.ndarray
    q_knots: np.ndarray
    m: int
    kind: str
    peak_qd: np.ndarray
    peak_qdd: np.ndarray
    poly: PPoly = field(repr=False)

    def __post_init__(self) -> None:
        for name in (
            "t",
            "q",
            "qd",
            "qdd",
            "knot_index",
            "t_knots",
            "q_knots",
            "peak_qd",
            "peak_qdd",
        ):
            getattr(self, name).flags.writeable = False

    def __repr__(self) -> str:
        return (
            f"Trajectory(kind={self.kind!r}, knots={self.t_knots.size}, m={self.m}, "
            f"samples={self.t.size}, dof={self.q.shape[1]}, duration={self.duration:.4g} s)"
        )

    @property
    def duration(self) -> float:
        """Total execution time, s."""
        return float(self.t_knots[-1] - self.t_knots[0])

    @property
    def n_segments(self) -> int:
        """Number of segments (knots - 1)."""
        return int(self.t_knots.size - 1)

    def at(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint values, velocities and accelerations at the times ``t``.

        NaN outside ``[t_knots[0], t_knots[-1]]`` (no extrapolation).

        Args:
            t: times, s: a number or an array (M,).
        """
        tt = np.asarray(t, dtype=float)
        return (
            self.poly(tt),
            self.poly.derivative(1)(tt),
            self.poly.derivative(2)(tt),
        )

    def jerk(self, t: npt.ArrayLike) -> np.ndarray:
        """Joint jerks (per s^3) at the times ``t``, from the polynomial; NaN outside.

        At a breakpoint where the acceleration jumps (stop-and-go cubic knots, the grid
        of :func:`~arm5dof.timing.time_optimal`) the jerk is unbounded; this is the value
        of the piece that starts there.

        Args:
            t: times, s: a number or an array (M,).
        """
        return self.poly.derivative(3)(np.asarray(t, dtype=float))


def _real_array(value: Any, name: str) -> np.ndarray:
    """``value`` as a float64 array: real numbers only (booleans, strings and objects
    are an :class:`InputTypeError` naming ``name``, as in the Rust core)."""
    return _as_float_array(value, name)


def _finite(a: np.ndarray, name: str) -> np.ndarray:
    """``a``, or an :class:`InputError` naming its first NaN or infinity."""
    bad = np.argwhere(~np.isfinite(a))
    if bad.size:
        at = ", ".join(str(int(i)) for i in bad[0])
        raise InputError(f"{name}[{at}]: expected a finite number, got {a[tuple(bad[0])]}")
    return a


def _knots(q_knots: npt.ArrayLike) -> np.ndarray:
    q = _real_array(q_knots, "q_knots")
    if q.ndim == 1:
        q = q[:, None]
    if q.ndim != 2 or q.shape[0] < 2 or q.shape[1] < 1:
        raise InputError(
            f"q_knots: expected shape (N, n) with N >= 2 knots, got shape {np.shape(q_knots)}"
        )
    return _finite(q, "q_knots")


def _times(t_knots: npt.ArrayLike, n_knots: int) -> np.ndarray:
    t = _real_array(t_knots, "t_knots")
    if t.shape != (n_knots,):
        raise InputError(f"t_knots: expected shape ({n_knots},), got shape {t.shape}")
    _finite(t, "t_knots")
    if np.any(np.diff(t) <= 0):
        raise InputError("t_knots: expected strictly increasing times")
    return t


#: Largest ``m`` (points per segment): far more than any plot or controller needs.
_M_MAX = 10**7


def _m(m: int) -> int:
    return check_int("m", m, 2, maximum=_M_MAX, note=" (points per segment incl. knots)")


def _limit(value: Any, n: int, name: str) -> np.ndarray:
    v = _real_array(value, name)
    if v.ndim == 0:
        v = np.full(n, float(v))
    if v.shape != (n,):
        raise InputError(f"{name}: expected a number or shape ({n},), got shape {v.shape}")
    if np.any(np.isnan(v)) or np.any(v <= 0):
        raise InputError(f"{name}: expected positive limits (inf = unlimited), got {v.tolist()}")
    return v


def segment_durations(
    q_knots: npt.ArrayLike,
    *,
    vmax: npt.ArrayLike,
    amax: npt.ArrayLike,
    profile: str = "cubic",
    min_duration: float = 1e-3,
) -> np.ndarray:
    """Shortest rest-to-rest segment times within velocity and acceleration limits.

    For a rest-to-rest cubic over ``T`` seconds moving joint ``j`` by ``dq``, the peak
    velocity is ``1.5 |dq| / T`` (at mid-segment) and the peak acceleration
    ``6 |dq| / T^2`` (at both ends), so ``T >= max(1.5 |dq| / vmax, sqrt(6 |dq| / amax))``
    for every joint; the quintic's factors are 15/8 and 10/sqrt(3). The slowest joint
    decides each segment.

    Args:
        q_knots: ``(N, n)`` knots.
        vmax: per-joint velocity limits (rad/s or length unit/s), a number or ``(n,)``;
            ``inf`` means unlimited.
        amax: per-joint acceleration limits (per s^2), a number or ``(n,)``.
        profile: ``"cubic"`` (the paper's) or ``"quintic"``.
        min_duration: lower bound of every segment time, s (segments without motion).

    Returns:
        ``(N - 1,)`` segment durations, s.
    """
    q = _knots(q_knots)
    if profile not in _PEAK_FACTORS:
        raise InputError(f"profile: expected 'cubic' or 'quintic', got {profile!r}")
    kv, ka = _PEAK_FACTORS[profile]
    v = _limit(vmax, q.shape[1], "vmax")
    a = _limit(amax, q.shape[1], "amax")
    if not (min_duration > 0 and math.isfinite(min_duration)):
        raise InputError(f"min_duration: expected a positive time, got {min_duration!r}")
    dq = np.abs(np.diff(q, axis=0))
    with np.errstate(over="ignore"):
        t_v = kv * dq / v
        t_a = np.sqrt(ka * dq / a)
    for t, name, lim in ((t_v, "vmax", v), (t_a, "amax", a)):
        if not np.all(np.isfinite(t)):
            raise InputError(
                f"{name}: {np.min(lim):.3g} is too small for these joint steps: the segment "
                "durations overflow (inf); expected limits whose durations are finite"
            )
    return np.maximum(np.max(np.maximum(t_v, t_a), axis=1), min_duration)


def _resolve_times(
    q: np.ndarray,
    t_knots: npt.ArrayLike | None,
    vmax: npt.ArrayLike | None,
    amax: npt.ArrayLike | None,
    profile: str,
) -> np.ndarray:
    limits = vmax is not None or amax is not None
    if limits and t_knots is not None:
        raise InputError("give either t_knots= or the limits vmax=/amax=, not both")
    if limits:
        vv = np.inf if vmax is None else vmax
        aa = np.inf if amax is None else amax
        dur = segment_durations(q, vmax=vv, amax=aa, profile=profile)
        return np.concatenate([[0.0], np.cumsum(dur)])
    if t_knots is None:
        return np.arange(q.shape[0], dtype=float)
    return _times(t_knots, q.shape[0])


def _sample_times(t_knots: np.ndarray, m: int) -> np.ndarray:
    u = np.linspace(0.0, 1.0, m)[:-1]
    t0 = t_knots[:-1, None]
    h = np.diff(t_knots)[:, None]
    return np.concatenate([(t0 + h * u).ravel(), t_knots[-1:]])


def stop_and_go(
    q_knots: npt.ArrayLike,
    t_knots: npt.ArrayLike | None = None,
    *,
    m: int = 5,
    vmax: npt.ArrayLike | None = None,
    amax: npt.ArrayLike | None = None,
    profile: str = "cubic",
) -> Trajectory:
    """Stop-and-go interpolation: the arm comes to rest at every knot.

    ``profile="cubic"`` is the paper's eqs. (7)–(12): on segment ``[t0, tf]`` each joint
    follows ``q(t) = a0 + a1 t + a2 t^2 + a3 t^3`` with ``q(t0) = q0``, ``q(tf) = qf``,
    ``qd(t0) = qd(tf) = 0``, i.e. ``a = M^-1 [q0, 0, qf, 0]`` (eq. 12). Here it is
    evaluated in the equivalent, well-conditioned local form
    ``q0 + (qf - q0) (3 u^2 - 2 u^3)``, ``u = (t - t0) / (tf - t0)``, for all segments
    and joints at once. ``profile="quintic"`` uses ``10 u^3 - 15 u^4 + 6 u^5``, which
    also has zero acceleration at every knot (no acceleration jumps).

    Each segment is sampled at ``m`` equally spaced times including both knots; the
    knot shared by consecutive segments appears once, so there are
    ``(N - 1) * (m - 1) + 1`` samples. The paper's ``m = 5`` adds 3 points between
    consecutive IK solutions (145 knots -> 577 samples).

    Times: ``t_knots`` if given; else, with ``vmax=``/``amax=``, the shortest segment
    times within the limits (:func:`segment_durations`); else one second per segment.

    Args:
        q_knots: ``(N, n)`` knots (IK solutions), N >= 2.
        t_knots: ``(N,)`` strictly increasing knot times, s.
        m: samples per segment including both knots (>= 2).
        vmax, amax: per-joint velocity / acceleration limits (number or ``(n,)``).
        profile: ``"cubic"`` or ``"quintic"``.

    Returns:
        A :class:`Trajectory`.
    """
    from scipy.interpolate import PPoly

    q = _knots(q_knots)
    m = _m(m)
    if profile not in _PEAK_FACTORS:
        raise InputError(f"profile: expected 'cubic' or 'quintic', got {profile!r}")
    tk = _resolve_times(q, t_knots, vmax, amax, profile)
    h = np.diff(tk)  # (S,)
    dq = np.diff(q, axis=0)  # (S, n)
    s_count, n = dq.shape
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        finite = all(
            np.all(np.isfinite(15.0 * dq / h[:, None] ** k))
            for k in ((2, 3) if profile == "cubic" else (3, 4, 5))
        )
    if not finite:
        raise InputError(
            f"t_knots: a knot spacing of {np.min(h):.3g} s is too small for these joint steps: "
            "the velocities and accelerations overflow (inf)"
        )
    # Local PPoly coefficients, highest power first: c[k, seg, joint].
    if profile == "cubic":
        c = np.zeros((4, s_count, n))
        c[0] = -2.0 * dq / h[:, None] ** 3
        c[1] = 3.0 * dq / h[:, None] ** 2
        c[3] = q[:-1]
        kind = "stop-and-go cubic"
    else:
        c = np.zeros((6, s_count, n))
        c[0] = 6.0 * dq / h[:, None] ** 5
        c[1] = -15.0 * dq / h[:, None] ** 4
        c[2] = 10.0 * dq / h[:, None] ** 3
        c[5] = q[:-1]
        kind = "stop-and-go quintic"
    poly = PPoly(c, tk, extrapolate=False)

    # Samples, vectorised over segments and joints (u shared by all segments).
    u = np.linspace(0.0, 1.0, m)
    if profile == "cubic":
        s, sd, sdd = 3 * u**2 - 2 * u**3, 6 * u - 6 * u**2, 6 - 12 * u
    else:
        s = 10 * u**3 - 15 * u**4 + 6 * u**5
        sd = 30 * u**2 - 60 * u**3 + 30 * u**4
        sdd = 60 * u - 180 * u**2 + 120 * u**3
    hh = h[:, None, None]
    qs = q[:-1, None, :] + dq[:, None, :] * s[None, :, None]  # (S, m, n)
    qds = dq[:, None, :] * sd[None, :, None] / hh
    qdds = dq[:, None, :] * sdd[None, :, None] / hh**2

    def flat(a: np.ndarray) -> np.ndarray:
        return np.concatenate([a[:, :-1, :].reshape(-1, n), a[-1, -1:, :]], axis=0)

    qs_f = flat(qs)
    qs_f[(np.arange(s_count + 1) * (m - 1))] = q  # knots exactly, no rounding
    kv, ka = _PEAK_FACTORS[profile]
    adq = np.abs(dq)
    return Trajectory(
        t=_sample_times(tk, m),
        q=qs_f,
        qd=flat(qds),
        qdd=flat(qdds),
        knot_index=np.arange(s_count + 1) * (m - 1),
        t_knots=tk,
        q_knots=q.copy(),
        m=m,
        kind=kind,
        peak_qd=np.max(kv * adq / h[:, None], axis=0),
        peak_qdd=np.max(ka * adq / h[:, None] ** 2, axis=0),
        poly=poly,
    )


def _cubic_peaks(cs: PPoly) -> tuple[np.ndarray, np.ndarray]:
    """Exact peak |q'| and |q''| per joint of a piecewise cubic (shape (4, S, n))."""
    v, a = _cubic_segment_peaks(cs)
    return v.max(axis=0), a.max(axis=0)


def _cubic_segment_peaks(cs: PPoly) -> tuple[np.ndarray, np.ndarray]:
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
        pv, pa = _cubic_segment_peaks(CubicSpline(tk, q, axis=0, bc_type=bc_type))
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

    Every other argument is as for :func:`stop_and_go`.

    Args:
        bc_type: the boundary conditions, passed to ``CubicSpline``.

    Returns:
        A :class:`Trajectory`.
    """
    from scipy.interpolate import CubicSpline

    q = _knots(q_knots)
    m = _m(m)
    limits = vmax is not None or amax is not None
    if limits:
        if t_knots is not None:
            raise InputError("give either t_knots= or the limits vmax=/amax=, not both")
        v = _limit(np.inf if vmax is None else vmax, q.shape[1], "vmax")
        a = _limit(np.inf if amax is None else amax, q.shape[1], "amax")
        tk = _spline_times(q, v, a, bc_type)
    else:
        tk = _resolve_times(q, t_knots, None, None, "cubic")
    cs = CubicSpline(tk, q, axis=0, bc_type=bc_type, extrapolate=False)
    peak_v, peak_a = _cubic_peaks(cs)
    t = _sample_times(tk, m)
    qs = cs(t)
    knot_index = np.arange(q.shape[0]) * (m - 1)
    qs[knot_index] = q
    return Trajectory(
        t=t,
        q=qs,
        qd=cs(t, 1),
        qdd=cs(t, 2),
        knot_index=knot_index,
        t_knots=tk,
        q_knots=q.copy(),
        m=m,
        kind="C2 cubic spline",
        peak_qd=peak_v,
        peak_qdd=peak_a,
        poly=cs,
    )


def compare(*trajectories: Trajectory, per_segment: int = 64) -> list[dict[str, Any]]:
    """Execution time and smoothness of trajectories, one dict per trajectory.

    Keys: ``kind``, ``duration`` (s), ``stops`` (interior knots where every joint is at
    rest), ``peak_qd`` and ``peak_qdd`` (per-joint lists, exact), ``max_accel_jump``
    (largest jump of any joint's acceleration at a knot; 0 for C² curves),
    ``peak_jerk`` (per-joint lists: the largest |jerk| on the ``per_segment`` points
    inside the segments, which misses acceleration jumps at breakpoints),
    ``effort`` (integral of the sum of squared joint accelerations, per s^3, by
    Simpson's rule on ``per_segment`` points per segment) and ``rms_jerk``.

    Args:
        *trajectories: the :class:`Trajectory` objects to compare.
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


def _as_path(path: Callable[[np.ndarray], Any]) -> Callable[[np.ndarray], np.ndarray]:
    from arm5dof.paths import sample_path

    if not callable(path):
        raise InputError(
            "path: expected a callable s -> (len(s), 3) positions "
            "(see arm5dof.paths.polyline for an array of points)"
        )
    return lambda s: sample_path(path, s)


def cartesian_deviation(
    arm: Arm,
    trajectory: Trajectory,
    path: Callable[[np.ndarray], Any],
    s_knots: npt.ArrayLike,
    *,
    resolution: int = 32,
) -> np.ndarray:
    """Distance of the tool from the desired path at every sample, length units.

    Sample ``i`` of segment ``k`` (between knots ``k`` and ``k + 1``) is compared with
    the piece of the desired path between ``path(s_knots[k])`` and
    ``path(s_knots[k + 1])`` (a polyline of ``resolution`` points on it): the deviation
    is the distance from ``arm.position(q_i)`` to the nearest point of that piece. A
    knot takes the smaller of its two segments' values. Comparing per segment keeps
    nearby parts of the path (the paper's spiral turns are 0.63 mm apart) apart.

    Args:
        arm: the arm (its FK gives the tool positions).
        trajectory: from :func:`stop_and_go` or :func:`smooth_spline`.
        path: path function ``s -> (len(s), 3)`` (e.g. :func:`arm5dof.paths.spiral_curve`).
        s_knots: ``(N,)`` path parameter of every knot.
        resolution: points of the polyline on each piece of the path (>= 2).

    Returns:
        ``(M,)`` deviations, one per sample of ``trajectory``.
    """
    f = _as_path(path)
    s = _real_array(s_knots, "s_knots")
    nk = trajectory.t_knots.size
    if s.shape != (nk,) or not np.all(np.isfinite(s)):
        raise InputError(f"s_knots: expected shape ({nk},) of finite numbers, got {s.shape}")
    resolution = check_int("resolution", resolution, 2)
    m = trajectory.m
    pos = np.asarray(arm.position(trajectory.q))
    seg = nk - 1
    idx = np.arange(seg)[:, None] * (m - 1) + np.arange(m)[None, :]  # (S, m)
    p = pos[idx]  # (S, m, 3)
    v = np.linspace(0.0, 1.0, resolution)
    ss = s[:-1, None] + (s[1:] - s[:-1])[:, None] * v  # (S, R)
    curve = f(ss.ravel()).reshape(seg, resolution, 3)
    a = curve[:, None, :-1, :]
    b = curve[:, None, 1:, :]
    ab = b - a
    ap = p[:, :, None, :] - a
    den = np.sum(ab * ab, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        w = np.where(den > 0, np.sum(ap * ab, axis=-1) / den, 0.0)
    w = np.clip(w, 0.0, 1.0)
    d = np.linalg.norm(ap - w[..., None] * ab, axis=-1).min(axis=-1)  # (S, m)
    out = np.empty(pos.shape[0])
    out[idx[:, 1:].ravel()] = d[:, 1:].ravel()
    out[0] = d[0, 0]
    inner = idx[1:, 0]
    out[inner] = np.minimum(d[1:, 0], d[:-1, -1])
    return out


@dataclass(frozen=True, eq=False, repr=False)
class PathPlan:
    """Result of :func:`follow_path`.

    Attributes:
        trajectory: the final stop-and-go :class:`Trajectory`.
        s_knots: ``(N,)`` path parameter of every knot (inserted ones included).
        targets: ``(N, 3)`` desired positions at the knots, length units.
        q_knots: ``(N, n)`` IK solutions at the knots.
        success: ``(N,)`` IK success flag per knot.
        position_error: ``(N,)`` IK position error per knot, length units.
        deviation: ``(M,)`` Cartesian deviation per sample of ``trajectory``.
        deviation_before: ``(M0,)`` deviation per sample before any insertion.
        max_deviation_before, max_deviation_after: their maxima, length units.
        inserted: number of knots inserted to meet ``tolerance``.
        rounds: refinement rounds run.
        ik: the raw result of ``arm.ik_path`` on the original targets.
    """

    trajectory: Trajectory
    s_knots: np.ndarray
    targets: np.ndarray
    q_knots: np.ndarray
    success: np.ndarray
    position_error: np.ndarray
    deviation: np.ndarray
    deviation_before: np.ndarray
    max_deviation_before: float
    max_deviation_after: float
    inserted: int
    rounds: int
    ik: Any = field(repr=False)

    def __repr__(self) -> str:
        return (
            f"PathPlan(knots={self.s_knots.size}, inserted={self.inserted}, "
            f"rounds={self.rounds}, success={int(np.count_nonzero(self.success))}"
            f"/{self.success.size}, max_deviation_before={self.max_deviation_before:.4g}, "
            f"max_deviation_after={self.max_deviation_after:.4g}, "
            f"trajectory={self.trajectory!r})"
        )


def follow_path(
    arm: Arm,
    path: Callable[[np.ndarray], Any],
    s: npt.ArrayLike,
    *,
    m: int = 5,
    q0: npt.ArrayLike | None = None,
    tolerance: float | None = None,
    max_rounds: int = 8,
    max_knots: int = 100_000,
    ik_options: dict[str, Any] | None = None,
    profile: str = "cubic",
    ik: Any = None,
) -> PathPlan:
    """IK along a path, stop-and-go interpolation, and the Cartesian check.

    Solves ``arm.ik_path(path(s), q0=q0)`` (the paper's eqs. (4)–(5): each solution
    seeds the next), interpolates with :func:`stop_and_go` (one second per segment)
    and measures :func:`cartesian_deviation`. With ``tolerance=``, every segment whose
    deviation exceeds it gets a new knot at its middle path parameter, solved by
    ``arm.ik`` seeded with the mean of the two neighbouring knots (segments next to a
    knot whose IK failed are left alone); this repeats until every segment is within
    the tolerance, ``max_rounds`` rounds have run, or there
    would be more than ``max_knots`` knots. The deviation before and after is reported.

    Args:
        arm: the arm.
        path: path function ``s -> (len(s), 3)`` positions, length units.
        s: ``(N,)`` path parameters of the initial knots (N >= 2), increasing.
        m: samples per segment including both knots.
        q0: initial guess of the first IK solution; ``None``: ``arm.ik_path``'s default.
        tolerance: largest acceptable deviation, length units; ``None``: no insertion.
        max_rounds, max_knots: bounds of the refinement.
        ik_options: keyword arguments passed to ``arm.ik_path`` and ``arm.ik``.
        profile: ``"cubic"`` (the paper's) or ``"quintic"``.
        ik: a result of ``arm.ik_path(path(s), ...)`` already computed; skips that call.
    """
    f = _as_path(path)
    sk = _real_array(s, "s")
    if sk.ndim != 1 or sk.size < 2 or not np.all(np.isfinite(sk)) or np.any(np.diff(sk) <= 0):
        raise InputError(
            f"s: expected a strictly increasing 1-D array of >= 2 numbers, got shape {sk.shape}"
        )
    if tolerance is not None and not check_real("tolerance", tolerance) > 0:
        raise InputError(f"tolerance: expected a positive length, got {tolerance!r}")
    max_rounds = check_int("max_rounds", max_rounds, 0)
    max_knots = check_int("max_knots", max_knots, 2)
    opts = dict(ik_options or {})
    targets = f(sk)
    kw = dict(opts)
    if q0 is not None:
        kw["q0"] = q0
    if ik is None:
        ik = arm.ik_path(targets, **kw)
    q = np.array(ik.q, dtype=float)
    success = np.array(ik.success, dtype=bool)
    err = np.array(ik.position_error, dtype=float)
    traj = stop_and_go(q, m=m, profile=profile)
    dev = cartesian_deviation(arm, traj, path, sk)
    dev0 = dev
    inserted = 0
    rounds = 0
    if tolerance is not None:
        while rounds < max_rounds:
            seg = sk.size - 1
            per_seg = dev[np.arange(seg)[:, None] * (m - 1) + np.arange(m)[None, :]].max(axis=1)
            # Only segments between two solved knots: an unreachable target stays so.
            bad = np.flatnonzero((per_seg > tolerance) & success[:-1] & success[1:])
            if bad.size == 0 or sk.size + bad.size > max_knots:
                break
            rounds += 1
            s_new = 0.5 * (sk[bad] + sk[bad + 1])
            t_new = f(s_new)
            q_new = np.empty((bad.size, q.shape[1]))
            ok_new = np.empty(bad.size, dtype=bool)
            e_new = np.empty(bad.size)
            for i, k in enumerate(bad):
                r = arm.ik(t_new[i], q0=0.5 * (q[k] + q[k + 1]), **opts)
                q_new[i] = r.q
                ok_new[i] = bool(r.success)
                e_new[i] = float(r.position_error)
            order = np.argsort(np.concatenate([sk, s_new]), kind="stable")
            sk = np.concatenate([sk, s_new])[order]
            targets = np.concatenate([targets, t_new])[order]
            q = np.concatenate([q, q_new])[order]
            success = np.concatenate([success, ok_new])[order]
            err = np.concatenate([err, e_new])[order]
            inserted += bad.size
            traj = stop_and_go(q, m=m, profile=profile)
            dev = cartesian_deviation(arm, traj, path, sk)
    return PathPlan(
        trajectory=traj,
        s_knots=sk,
        targets=targets,
        q_knots=q,
        success=success,
        position_error=err,
        deviation=dev,
        deviation_before=dev0,
        max_deviation_before=float(dev0.max()),
        max_deviation_after=float(dev.max()),
        inserted=inserted,
        rounds=rounds,
        ik=ik,
    )
