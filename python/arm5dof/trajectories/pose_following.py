"""IK along a pose path, how far the tool strays from it between knots in position
and in angle, and knots inserted until both deviations are within tolerances.

The joint motion between knots is the path that :func:`arm5dof.time_optimal` times
(:func:`arm5dof.geometric_path` of the knots, for the same ``vmax`` and ``path``):
the deviation is measured on the motion the arm will run, by the FK of that path at
``resolution`` points of every segment. The desired motion between two consecutive
samples of the pose path is the straight line between their positions and the SLERP
between their rotations (SO(3)×R³, as :func:`arm5dof.pose_path` interpolates), so a
new knot is the pose halfway along both.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from arm5dof._errors import InputError
from arm5dof._rotations import matrix_from_quat, quat_from_matrix
from arm5dof._validate import as_float_array, check_int, check_real
from arm5dof.trajectories.time_scaling import geometric_path

if TYPE_CHECKING:
    from arm5dof.arm import Arm
    from arm5dof.paths import PosePath

__all__ = ["PosePlan", "follow_pose_path", "pose_deviation", "shape_vmax"]

#: The rotation flags of an IK task mask (x, y, z, rx, ry, rz).
_ROT = slice(3, 6)


def shape_vmax(arm: Arm, vmax: npt.ArrayLike | None) -> np.ndarray:
    """The velocity scale of the joint path: ``vmax``, else the arm's own velocity
    limits where they are all given, else 1 per joint (the path's shape depends only
    on the ratios)."""
    if vmax is not None:
        v = as_float_array(vmax, "vmax")
        v = np.full(arm.dof, float(v)) if v.ndim == 0 else v
        if v.shape != (arm.dof,) or not np.all((v > 0) & np.isfinite(v)):
            raise InputError(
                f"vmax: expected a positive number or {arm.dof} of them, got {np.asarray(vmax)!r}"
            )
        return v
    own = np.asarray(getattr(arm, "velocity_limits", np.full(arm.dof, np.nan)), dtype=float)
    return own if np.all(np.isfinite(own) & (own > 0)) else np.ones(arm.dof)


def _path_poses(path: PosePath | npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """The ``(N, 4, 4)`` poses and ``(N,)`` path parameter of a pose path or array."""
    poses = getattr(path, "poses", None)
    if poses is not None:
        return np.asarray(poses, dtype=float), np.asarray(path.s, dtype=float)  # type: ignore[union-attr]
    p = as_float_array(path, "path")
    if p.ndim != 3 or p.shape[1:] != (4, 4) or p.shape[0] < 2:
        raise InputError(
            f"path: expected a PosePath or (N, 4, 4) poses with N >= 2, got shape {p.shape}"
        )
    if not np.all(np.isfinite(p)):
        raise InputError("path: expected finite poses")
    return p, np.arange(p.shape[0], dtype=float)


def _rotation_mask(mask: npt.ArrayLike | None) -> np.ndarray:
    """The three rotation flags of an IK ``mask`` (all on without one)."""
    if mask is None:
        return np.ones(3, dtype=bool)
    m = np.asarray(mask)
    if m.shape != (6,):
        raise InputError(f"mask: expected 6 flags (x, y, z, rx, ry, rz), got shape {m.shape}")
    rot = m[_ROT].astype(bool)
    if np.count_nonzero(rot) == 1:
        raise InputError(
            "mask: a single rotation axis kept (two free) has no angle deviation defined; "
            f"keep all three, two or none, got {m.tolist()}"
        )
    return rot


def _pair_slerp(r0: np.ndarray, r1: np.ndarray, u: np.ndarray) -> np.ndarray:
    """``(S, R, 3, 3)``: SLERP from ``r0[k]`` to ``r1[k]`` (``(S, 3, 3)``) at every ``u``."""
    q0, q1 = quat_from_matrix(r0), quat_from_matrix(r1)
    c = np.sum(q0 * q1, axis=-1)
    q1 = np.where(c[:, None] < 0, -q1, q1)  # the shorter arc
    theta = np.arccos(np.minimum(np.abs(c), 1.0))[:, None]
    uu = u[None, :]
    small = theta < 1e-9
    sin = np.where(small, 1.0, np.sin(theta))
    a = np.where(small, 1.0 - uu, np.sin((1.0 - uu) * theta) / sin)
    b = np.where(small, uu, np.sin(uu * theta) / sin)
    q = a[..., None] * q0[:, None, :] + b[..., None] * q1[:, None, :]
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    return matrix_from_quat(q)


def _angle(got: np.ndarray, want: np.ndarray, rot: np.ndarray, frame: str) -> np.ndarray:
    """``(S, R, R)``: angle between rotation ``got[k, i]`` and ``want[k, j]`` (both
    ``(S, R, 3, 3)``) on the rotation axes ``rot`` keeps: the geodesic angle with all
    three; with one free (axis ``a``), the angle between the directions the task fixes
    (the tool's axis ``a`` in the target frame; the base axis ``a`` seen from the tool
    in the base frame); zero with none kept."""
    if rot.all():
        qg, qw = quat_from_matrix(got), quat_from_matrix(want)
        c = np.abs(np.einsum("sil,sjl->sij", qg, qw))
        return 2.0 * np.arccos(np.minimum(c, 1.0))
    if not rot.any():
        return np.zeros(got.shape[:2] + want.shape[1:2])
    a = int(np.flatnonzero(~rot)[0])
    if frame == "target":
        u, v = got[..., :, a], want[..., :, a]
    else:
        u, v = got[..., a, :], want[..., a, :]
    return np.arccos(np.clip(np.einsum("sil,sjl->sij", u, v), -1.0, 1.0))


def pose_deviation(
    arm: Arm,
    q_knots: npt.ArrayLike,
    poses: npt.ArrayLike,
    *,
    vmax: npt.ArrayLike | None = None,
    path: str = "spline",
    resolution: int = 16,
    mask: npt.ArrayLike | None = None,
    mask_frame: str = "base",
) -> tuple[np.ndarray, np.ndarray]:
    """Largest deviation of the tool from the pose path on every segment between knots.

    The arm runs :func:`arm5dof.geometric_path` of ``q_knots`` (what
    :func:`arm5dof.time_optimal` times with the same ``vmax`` and ``path``); on segment
    ``k`` its FK at ``resolution`` points (both knots included) is compared with the
    desired motion from ``poses[k]`` to ``poses[k + 1]``: the straight line between
    their positions and the SLERP between their rotations.

    * Position: the distance from the tool point to that line segment.
    * Angle: the smallest angle to a rotation on the SLERP (sampled at ``resolution``
      points, so never below the true smallest), on the rotation axes ``mask`` keeps.

    Args:
        arm: the arm.
        q_knots: ``(N, n)`` joint values at the knots.
        poses: ``(N, 4, 4)`` desired tool poses at the knots, length units.
        vmax: per-joint velocity scale of the path (rad/s or length unit/s); ``None``:
            the arm's ``velocity_limits`` when all are given, else 1 per joint.
        path: ``"spline"`` or ``"pchip"``, as :func:`arm5dof.geometric_path`.
        resolution: points per segment (>= 2).
        mask: the IK task mask (x, y, z, rx, ry, rz); its rotation flags decide which
            angle counts (one rotation free, e.g. the roll about the tool's approach
            axis: the angle between the approach axes).
        mask_frame: ``"base"`` or ``"target"``, as in ``arm.ik``.

    Returns:
        ``(position (N - 1,), angle (N - 1,))``: length units and radians.
    """
    q = as_float_array(q_knots, "q_knots")
    p = as_float_array(poses, "poses")
    if q.ndim != 2 or p.shape != (q.shape[0], 4, 4):
        raise InputError(
            f"poses: expected shape ({q.shape[0] if q.ndim else 'N'}, 4, 4) (one per knot), "
            f"got {p.shape}"
        )
    resolution = check_int("resolution", resolution, 2)
    rot = _rotation_mask(mask)
    v = shape_vmax(arm, vmax)
    s, curve = geometric_path(q, vmax=v, path=path, arm=arm)
    w = np.linspace(0.0, 1.0, resolution)
    ss = s[:-1, None] + np.diff(s)[:, None] * w  # (S, R)
    ss[:, -1] = s[1:]  # the knot itself, not a rounding of it
    got = np.asarray(arm.fk(curve(ss.ravel()))).reshape(ss.shape + (4, 4))
    a, b = p[:-1, None, :3, 3], p[1:, None, :3, 3]
    ab = b - a
    ap = got[..., :3, 3] - a
    den = np.sum(ab * ab, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.clip(np.where(den > 0, np.sum(ap * ab, axis=-1) / den, 0.0), 0.0, 1.0)
    pos = np.linalg.norm(ap - f[..., None] * ab, axis=-1).max(axis=1)
    want = _pair_slerp(p[:-1, :3, :3], p[1:, :3, :3], w)  # (S, R, 3, 3)
    ang = _angle(got[..., :3, :3], want, rot, mask_frame)  # (S, R, R)
    return pos, ang.min(axis=2).max(axis=1)


@dataclass(frozen=True, eq=False, repr=False)
class PosePlan:
    """Result of :func:`follow_pose_path`.

    Attributes:
        q_knots: ``(N, n)`` IK solutions at the knots (inserted ones included); time
            them with ``arm5dof.time_optimal(plan.q_knots, vmax=plan.vmax,
            path=plan.path, arm=arm, ...)`` to run the measured motion.
        s_knots: ``(N,)`` path parameter of every knot (the pose path's ``s``).
        poses: ``(N, 4, 4)`` desired tool poses at the knots.
        success: ``(N,)`` IK success per knot.
        position_error: ``(N,)`` IK position error per knot, length units.
        position_deviation: ``(N - 1,)`` largest distance from the path per segment.
        angle_deviation: ``(N - 1,)`` largest angle from the path per segment, rad.
        max_position_deviation_before, max_angle_deviation_before: before insertion.
        max_position_deviation, max_angle_deviation: after.
        inserted: knots inserted; rounds: refinement rounds run.
        vmax: the velocity scale of the measured joint path; path: its kind.
        ik: the raw ``arm.ik_path`` result on the original poses.
    """

    q_knots: np.ndarray
    s_knots: np.ndarray
    poses: np.ndarray
    success: np.ndarray
    position_error: np.ndarray
    position_deviation: np.ndarray
    angle_deviation: np.ndarray
    max_position_deviation_before: float
    max_angle_deviation_before: float
    max_position_deviation: float
    max_angle_deviation: float
    inserted: int
    rounds: int
    vmax: np.ndarray
    path: str
    ik: Any = field(repr=False)

    def __repr__(self) -> str:
        return (
            f"PosePlan(knots={self.s_knots.size}, inserted={self.inserted}, "
            f"rounds={self.rounds}, success={int(np.count_nonzero(self.success))}"
            f"/{self.success.size}, max_position_deviation={self.max_position_deviation:.3g}, "
            f"max_angle_deviation={self.max_angle_deviation:.3g} rad)"
        )


def _midposes(p: np.ndarray, k: np.ndarray) -> np.ndarray:
    """The poses halfway from ``p[k]`` to ``p[k + 1]`` (line and SLERP)."""
    out = np.zeros((k.size, 4, 4))
    out[:, :3, 3] = 0.5 * (p[k, :3, 3] + p[k + 1, :3, 3])
    out[:, :3, :3] = _pair_slerp(p[k, :3, :3], p[k + 1, :3, :3], np.array([0.5]))[:, 0]
    out[:, 3, 3] = 1.0
    return out


def _tolerance(value: float | None, name: str, unit: str) -> float | None:
    if value is not None and not check_real(name, value) > 0:
        raise InputError(f"{name}: expected a positive {unit}, got {value!r}")
    return value


def follow_pose_path(
    arm: Arm,
    path: PosePath | npt.ArrayLike,
    *,
    q0: npt.ArrayLike | None = None,
    mask: npt.ArrayLike | None = None,
    mask_frame: str = "base",
    position_tolerance: float | None = None,
    angle_tolerance: float | None = None,
    vmax: npt.ArrayLike | None = None,
    interpolation: str = "spline",
    resolution: int = 16,
    max_rounds: int = 12,
    max_knots: int = 100_000,
    ik_options: dict[str, Any] | None = None,
) -> PosePlan:
    """IK along a pose path, the deviation between knots, and knots until it is small.

    Solves ``arm.ik_path(poses, mask=mask, ...)`` (each solution seeds the next, so
    the joints stay on one branch; ``ik.jump`` flags where they cannot) and measures
    :func:`pose_deviation`. With a tolerance, every segment between two solved knots
    whose position or angle deviation exceeds it gets a knot at the pose halfway (line
    and SLERP), solved by ``arm.ik`` seeded with the mean of its neighbours; rounds
    repeat until every segment is within both tolerances, ``max_rounds`` have run, or
    there would be more than ``max_knots`` knots.

    Args:
        arm: the arm.
        path: a :class:`arm5dof.PosePath` (from :func:`arm5dof.pose_path`,
            :func:`arm5dof.arc_path`) or ``(N, 4, 4)`` poses, length units.
        q0: initial guess of the first IK solution (``None``: ``ik_path``'s default).
        mask: the IK task axes (x, y, z, rx, ry, rz); e.g. ``[1, 1, 1, 1, 1, 0]`` with
            ``mask_frame="target"`` leaves the roll about the tool's z axis free (the
            paper arm's natural task: position and approach axis).
        mask_frame: ``"base"`` or ``"target"``, as in ``arm.ik``.
        position_tolerance: largest acceptable position deviation, length units.
        angle_tolerance: largest acceptable angle deviation, rad.
        vmax: velocity scale of the joint path (see :func:`pose_deviation`).
        interpolation: ``"spline"`` or ``"pchip"``, the ``path=`` of
            :func:`arm5dof.time_optimal`.
        resolution: FK points per segment for the deviation (>= 2).
        max_rounds, max_knots: bounds of the refinement.
        ik_options: further keyword arguments of ``arm.ik_path`` and ``arm.ik``.

    Returns:
        A :class:`PosePlan`.
    """
    poses, s = _path_poses(path)
    pos_tol = _tolerance(position_tolerance, "position_tolerance", "length")
    ang_tol = _tolerance(angle_tolerance, "angle_tolerance", "angle in radians")
    max_rounds = check_int("max_rounds", max_rounds, 0)
    max_knots = check_int("max_knots", max_knots, 2)
    _rotation_mask(mask)
    v = shape_vmax(arm, vmax)
    opts: dict[str, Any] = dict(ik_options or {})
    if mask is not None:
        opts["mask"] = mask
    opts["mask_frame"] = mask_frame
    first: dict[str, Any] = dict(opts) if q0 is None else {**opts, "q0": q0}
    ik = arm.ik_path(poses, **first)
    q = np.array(ik.q, dtype=float)
    ok = np.array(ik.success, dtype=bool)
    err = np.array(ik.position_error, dtype=float)

    def measure() -> tuple[np.ndarray, np.ndarray]:
        return pose_deviation(
            arm, q, poses, vmax=v, path=interpolation, resolution=resolution,
            mask=mask, mask_frame=mask_frame,
        )  # fmt: skip

    dp, da = measure()
    before = (float(dp.max()), float(da.max()))
    inserted = rounds = 0
    while (pos_tol is not None or ang_tol is not None) and rounds < max_rounds:
        over = np.zeros(dp.size, dtype=bool)
        if pos_tol is not None:
            over |= dp > pos_tol
        if ang_tol is not None:
            over |= da > ang_tol
        # only between two solved knots: an unreachable pose stays so
        bad = np.flatnonzero(over & ok[:-1] & ok[1:])
        if bad.size == 0 or s.size + bad.size > max_knots:
            break
        rounds += 1
        mid = _midposes(poses, bad)
        new = [arm.ik(t, q0=0.5 * (q[k] + q[k + 1]), **opts) for t, k in zip(mid, bad)]
        order = np.argsort(np.concatenate([s, 0.5 * (s[bad] + s[bad + 1])]), kind="stable")
        s = np.concatenate([s, 0.5 * (s[bad] + s[bad + 1])])[order]
        poses = np.concatenate([poses, mid])[order]
        q = np.concatenate([q, [r.q for r in new]])[order]
        ok = np.concatenate([ok, [bool(r.success) for r in new]])[order]
        err = np.concatenate([err, [float(r.position_error) for r in new]])[order]
        inserted += bad.size
        dp, da = measure()
    return PosePlan(
        q_knots=q,
        s_knots=s,
        poses=poses,
        success=ok,
        position_error=err,
        position_deviation=dp,
        angle_deviation=da,
        max_position_deviation_before=before[0],
        max_angle_deviation_before=before[1],
        max_position_deviation=float(dp.max()),
        max_angle_deviation=float(da.max()),
        inserted=inserted,
        rounds=rounds,
        vmax=v,
        path=interpolation,
        ik=ik,
    )
