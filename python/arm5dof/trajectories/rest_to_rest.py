"""Rest-to-rest interpolation between IK solutions (the paper's section 2.5).

* :func:`stop_and_go` — the paper's eqs. (7)–(12): one cubic per segment with zero
  velocity at both knots, so the arm stops at every IK solution; or a quintic with zero
  velocity and acceleration at both knots (``profile="quintic"``).
* :func:`segment_durations` — the shortest segment times that keep every joint within
  per-joint velocity and acceleration limits.

Units: time in seconds; joint values in radians (revolute) and the arm's length unit
(prismatic); velocities per second, accelerations per second squared.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from arm5dof._errors import InputError
from arm5dof.trajectories._knots import knot_times, knots, points_per_segment, positive_limits
from arm5dof.trajectories.trajectory import Trajectory, sample_times

__all__ = ["PEAK_FACTORS", "segment_durations", "resolve_times", "stop_and_go"]


#: Peak |velocity| * T / |dq| and peak |acceleration| * T^2 / |dq| of the rest-to-rest
#: profiles: cubic 3u^2 - 2u^3 (1.5, 6) and quintic 10u^3 - 15u^4 + 6u^5 (15/8, 10/sqrt(3)).
PEAK_FACTORS = {"cubic": (1.5, 6.0), "quintic": (15.0 / 8.0, 10.0 / math.sqrt(3.0))}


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
    q = knots(q_knots)
    if profile not in PEAK_FACTORS:
        raise InputError(f"profile: expected 'cubic' or 'quintic', got {profile!r}")
    kv, ka = PEAK_FACTORS[profile]
    v = positive_limits(vmax, q.shape[1], "vmax")
    a = positive_limits(amax, q.shape[1], "amax")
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


def resolve_times(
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
    return knot_times(t_knots, q.shape[0])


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

    q = knots(q_knots)
    m = points_per_segment(m)
    if profile not in PEAK_FACTORS:
        raise InputError(f"profile: expected 'cubic' or 'quintic', got {profile!r}")
    tk = resolve_times(q, t_knots, vmax, amax, profile)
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
    kv, ka = PEAK_FACTORS[profile]
    adq = np.abs(dq)
    return Trajectory(
        t=sample_times(tk, m),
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
