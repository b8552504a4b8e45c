"""How far the tool strays from the Cartesian path between knots, and adaptive
insertion of IK knots until it stays within a tolerance."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from arm5dof._errors import InputError
from arm5dof._validate import as_float_array, check_int, check_real
from arm5dof.trajectories.rest_to_rest import stop_and_go
from arm5dof.trajectories.trajectory import Trajectory

if TYPE_CHECKING:
    from arm5dof.arm import Arm

__all__ = ["cartesian_deviation", "PathPlan", "follow_path"]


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
    s = as_float_array(s_knots, "s_knots")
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
    sk = as_float_array(s, "s")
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
