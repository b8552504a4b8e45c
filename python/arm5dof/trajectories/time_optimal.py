"""Trajectories a controller can run: time-optimal and jerk-limited, inside the limits.

* :func:`time_optimal` — the fastest trajectory along a shape-preserving path through
  the knots under per-joint velocity and acceleration limits (TOPP-RA, in Rust), or,
  with ``jmax=``, jerk-limited motion through the knots (Ruckig).
* :func:`jerk_limited` — Ruckig's time-optimal jerk-limited state-to-state motion per
  segment: at rest at every knot (stop-and-go), or through the knots with the knot
  velocities of the time-optimal profile.
* :func:`geometric_path` — the path ``q(s)`` itself: per joint the monotone piecewise
  cubic Hermite interpolant (PCHIP) of the knots over one shared chord-length
  parameter ``s``; it never leaves the box spanned by two consecutive knots, so it
  never leaves the joint limits (unlike the C² :func:`~arm5dof.interpolate.smooth_spline`).

Ruckig (``pip install "arm5dof[jerk]"``) is optional: only the jerk-limited
trajectories need it. Its community version does not compute motions through
intermediate waypoints (that is Ruckig Pro); here every segment is its own
state-to-state problem with the knot velocities given, which the community
version solves time-optimally.

Units: time in seconds; joint values in radians (revolute) and the arm's length unit
(prismatic); limits per second, second squared and second cubed.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from arm5dof import _core
from arm5dof._errors import InputError, MemoryLimitError, _as_float_array
from arm5dof._progress import ProgressArg, reporter
from arm5dof._validate import check_bool, check_int
from arm5dof.trajectories.stop_and_go import Trajectory, _cubic_peaks, _knots, _m, _sample_times

if TYPE_CHECKING:
    from scipy.interpolate import CubicHermiteSpline, PPoly

    from arm5dof.arm import Arm

__all__ = [
    "time_optimal",
    "jerk_limited",
    "geometric_path",
    "ruckig_available",
    "runnable_trajectories",
]

#: Kinds of the trajectories built here (``Trajectory.kind``).
TIME_OPTIMAL = "time-optimal ({} path, TOPP-RA)"
JERK_STOP = "jerk-limited stop-and-go (Ruckig)"
JERK_THROUGH = "jerk-limited through knots (Ruckig)"


def _per_joint(value: Any, n: int, name: str) -> np.ndarray:
    """``value`` (a number or ``(n,)`` of them) as ``(n,)`` real numbers; the ranges
    are checked by the core."""
    v = _as_float_array(value, name)
    if v.ndim == 0:
        return np.full(n, float(v))
    if v.shape != (n,):
        raise InputError(
            f"{name}: expected a number or shape ({n},) (one per joint), got shape {v.shape}"
        )
    return v


def _limit_vector(value: Any, n: int, name: str) -> np.ndarray:
    """A velocity, acceleration or jerk limit per joint: :func:`_per_joint`, each
    value in ``_core.TRAJECTORY_LIMIT_RANGE`` (for the jerk, which only Ruckig reads;
    the core checks the others against the same range)."""
    v = _per_joint(value, n, name)
    lo, hi = _core.TRAJECTORY_LIMIT_RANGE
    bad = np.flatnonzero(~((v >= lo) & (v <= hi)))
    if bad.size:
        j = int(bad[0])
        raise InputError(
            f"{name}: expected positive limits in [{lo:g}, {hi:g}], got {name}[{j}] = {v[j]}"
        )
    return v


def _bounds(
    arm: Arm | None, lower: npt.ArrayLike | None, upper: npt.ArrayLike | None, n: int
) -> tuple[np.ndarray | None, np.ndarray | None]:
    if arm is not None:
        if lower is not None or upper is not None:
            raise InputError("give either arm= or lower=/upper=, not both")
        if arm.dof != n:
            raise InputError(f"arm: has {arm.dof} joints, q_knots has {n} columns")
        return np.asarray(arm.lower, dtype=float), np.asarray(arm.upper, dtype=float)
    lo = None if lower is None else _per_joint(lower, n, "lower")
    hi = None if upper is None else _per_joint(upper, n, "upper")
    return lo, hi


def _profile(
    q: np.ndarray,
    vmax: np.ndarray,
    amax: np.ndarray,
    lo: np.ndarray | None,
    hi: np.ndarray | None,
    per_segment: int,
    path: str,
    progress: ProgressArg = None,
) -> dict[str, Any]:
    # (the core refuses a grid beyond its size limit; beyond 64 bits is beyond it)
    per_segment = min(check_int("per_segment", per_segment, 1), 2**63 - 1)
    if not isinstance(path, str) or path not in PATHS:
        raise InputError(f"path: expected one of {', '.join(map(repr, PATHS))}, got {path!r}")
    with reporter(progress, desc="time_optimal", unit="step") as report:
        return _core.time_optimal(
            q, vmax, amax, lo, hi, per_segment=per_segment, shape=path, progress=report
        )


#: The geometric paths of :func:`geometric_path`.
PATHS = ("spline", "pchip")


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

    q = _knots(q_knots)
    v = _per_joint(vmax, q.shape[1], "vmax")
    lo, hi = _bounds(arm, lower, upper, q.shape[1])
    prof = _profile(q, v, np.ones_like(v), lo, hi, 1, path)
    s = prof["s_knots"]
    return s, CubicHermiteSpline(s, q, prof["slopes"], axis=0, extrapolate=False)


def t_size(tk: np.ndarray, m: int) -> int:
    """Samples of a trajectory of knot times ``tk`` and ``m`` per segment."""
    return (tk.size - 1) * (m - 1) + 1


def _trajectory(
    poly: PPoly,
    q: np.ndarray,
    tk: np.ndarray,
    m: int,
    kind: str,
    peaks: tuple[np.ndarray, np.ndarray],
) -> Trajectory:
    try:
        t = _sample_times(tk, m)
        knot_index = np.arange(q.shape[0]) * (m - 1)
        qs = poly(t)
        qs[knot_index] = q
        # derivatives evaluated in place: no second copy of the pieces
        qd, qdd = poly(t, 1), poly(t, 2)
    except MemoryError:
        raise MemoryLimitError(
            f"{kind}: {t_size(tk, m)} samples of {q.shape[1]} joints do not fit in memory; lower m"
        ) from None
    return Trajectory(
        t=t,
        q=qs,
        qd=qd,
        qdd=qdd,
        knot_index=knot_index,
        t_knots=tk,
        q_knots=q.copy(),
        m=m,
        kind=kind,
        peak_qd=peaks[0],
        peak_qdd=peaks[1],
        poly=poly,
    )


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
        A :class:`~arm5dof.interpolate.Trajectory` of kind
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

    q = _knots(q_knots)
    n = q.shape[1]
    m = _m(m)
    v = _per_joint(vmax, n, "vmax")
    a = _per_joint(amax, n, "amax")
    lo, hi = _bounds(arm, lower, upper, n)
    if jmax is not None:
        return jerk_limited(
            q, vmax=v, amax=a, jmax=jmax, lower=lo, upper=hi, through=True, m=m,
            per_segment=per_segment, path=path, progress=progress,
        )  # fmt: skip
    prof = _profile(q, v, a, lo, hi, per_segment, path, progress)
    poly = PPoly(prof["coeffs"], prof["t_grid"], extrapolate=False)
    tk = prof["t_grid"][prof["knot_grid"]]
    kind = TIME_OPTIMAL.format("PCHIP" if path == "pchip" else "spline")
    return _trajectory(poly, q, tk, m, kind, (prof["peak_qd"], prof["peak_qdd"]))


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
    per_segment: int = 32,
    path: str = "spline",
    progress: ProgressArg = None,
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

    Every other argument is as for :func:`time_optimal`.

    Args:
        jmax: per-joint jerk limits (per s^3, each in [1e-100, 1e100]); a number or
            ``(n,)``.
        through: pass the knots without stopping (else stop-and-go).
        per_segment: as for :func:`time_optimal`, for the profile that gives the knot
            velocities (``through=True``).
        path: as for :func:`time_optimal`, for that same profile.
        progress: counts Ruckig's segments (each solved for every pair of knot
            speeds, then once more for the chosen ones), as :func:`time_optimal`
            describes it.

    Returns:
        A :class:`~arm5dof.interpolate.Trajectory`.

    Raises:
        InputError: as :func:`time_optimal`, and a segment for which Ruckig finds no
            motion at rest at both knots (limits too far apart in magnitude for its
            precision); the message names the segment.
    """
    from scipy.interpolate import PPoly

    ruckig = _ruckig()
    q = _knots(q_knots)
    n = q.shape[1]
    m = _m(m)
    through = check_bool("through", through)
    v = _per_joint(vmax, n, "vmax")
    a = _per_joint(amax, n, "amax")
    j = _limit_vector(jmax, n, "jmax")
    lo, hi = _bounds(arm, lower, upper, n)
    prof = _profile(q, v, a, lo, hi, per_segment if through else 1, path)  # checks the knots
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
    return _trajectory(poly, q, np.array(tk), m, kind, _cubic_peaks(poly))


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
