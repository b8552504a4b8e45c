"""Base placement: where to put the arm so that its tasks are reachable.

The inverse of a capability map (Zacharias et al. 2007; Vahrenkamp et al.,
"Robot placement based on reachability inversion", ICRA 2013): candidate base
poses on a plane (a grid of positions times yaw angles) are scored by looking the
tasks, expressed in each candidate's base frame (``T_base^-1 T_task``), up in the
arm's capability map; the best-scored candidates are then checked task by task
with the bounded IK, and only what the IK verifies is claimed. A candidate's
``.base`` is the world pose of the arm's base frame: the arm placed there
(``T_base · fk(q)``) reaches every task it claims.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from arm5dof import _core
from arm5dof._checks import check_int
from arm5dof._errors import InputError
from arm5dof.capability import AXIS_COLUMNS, CapabilityMap, capability_map
from arm5dof.workspace import _check_arm

__all__ = ["BasePlacement", "base_placement"]


@dataclass(frozen=True)
class BasePlacement:
    """One candidate base pose of :func:`base_placement`.

    Attributes:
        base: (4, 4) world pose of the arm's base frame (position on the plane, yaw).
        fraction: fraction of the tasks the IK verified from this base.
        reached: (N,) which tasks were verified.
        q: (N, n) the verified configurations (inside the limits); NaN rows where a
            task was not reached.
        score: the capability map's estimate of ``fraction`` (before the IK).
    """

    base: npt.NDArray[np.float64]
    fraction: float
    reached: npt.NDArray[np.bool_] = field(repr=False)
    q: npt.NDArray[np.float64] = field(repr=False)
    score: float = 0.0

    def __repr__(self) -> str:
        p = self.base[:3, 3]
        yaw = math.degrees(math.atan2(self.base[1, 0], self.base[0, 0]))
        return (
            f"<BasePlacement at ({p[0]:.4g}, {p[1]:.4g}, {p[2]:.4g}) yaw {yaw:.1f} deg: "
            f"{int(self.reached.sum())}/{len(self.reached)} tasks verified "
            f"(map score {self.score:.2f})>"
        )


def _tasks(tasks: npt.ArrayLike) -> tuple[npt.NDArray[np.float64], bool]:
    t = np.asarray(tasks, dtype=np.float64)
    if t.ndim == 2 and t.shape[1] == 3:
        pose = False
    elif t.ndim == 3 and t.shape[1:] == (4, 4):
        pose = True
    else:
        raise InputError(f"tasks: expected shape (N, 4, 4) poses or (N, 3) points, got {t.shape}")
    if len(t) == 0:
        raise InputError("tasks: expected at least one task, got none")
    if not np.all(np.isfinite(t)):
        raise InputError("tasks: expected finite numbers, got NaN or inf")
    return t, pose


def _base_pose(x: float, y: float, z: float, yaw: float) -> npt.NDArray[np.float64]:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0, x], [s, c, 0.0, y], [0.0, 0.0, 1.0, z], [0.0, 0.0, 0.0, 1.0]])


def _in_base(base: npt.NDArray[np.float64], tasks: npt.NDArray[np.float64], pose: bool) -> Any:
    """The tasks in the frame of ``base``: ``T_base^-1 T_task`` (or points)."""
    r, p = base[:3, :3], base[:3, 3]
    if not pose:
        return (tasks - p) @ r
    out = np.empty_like(tasks)
    out[:, :3, :3] = np.einsum("ji,njk->nik", r, tasks[:, :3, :3])
    out[:, :3, 3] = (tasks[:, :3, 3] - p) @ r
    out[:, 3] = [0.0, 0.0, 0.0, 1.0]
    return out


def _verify(
    arm: _core.Arm,
    local: npt.NDArray[np.float64],
    pose: bool,
    axis: str,
    tol: float,
    orientation_tol: float,
    restarts: int,
) -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.float64]]:
    """IK of every task (in the base frame), each claim rechecked by FK."""
    if pose:
        c, sign = AXIS_COLUMNS[axis]
        mask = [1.0] * 6
        mask[3 + c] = 0.0
        res = arm.ik_batch(
            local,
            mask=mask,
            mask_frame="target",
            tol=tol,
            orientation_tol=orientation_tol,
            restarts=restarts,
        )
    else:
        res = arm.ik_batch(local, tol=tol, restarts=restarts)
    q = np.asarray(res.q)
    t = arm.fk(q)
    want = local[:, :3, 3] if pose else local
    ok = np.asarray(res.success) & (np.linalg.norm(t[:, :3, 3] - want, axis=1) <= tol)
    ok &= np.array([arm.within_limits(qi) for qi in q], dtype=bool)
    if pose:
        got = sign * t[:, :3, c]
        aim = sign * local[:, :3, c]
        cosang = np.clip(np.sum(got * aim, axis=1), -1.0, 1.0)
        ok &= np.arccos(cosang) <= max(orientation_tol, 1e-7) * 10
    q = np.where(ok[:, None], q, np.nan)
    return ok, q


def base_placement(
    arm: _core.Arm,
    tasks: npt.ArrayLike,
    *,
    capability: CapabilityMap | None = None,
    region: tuple[tuple[float, float], tuple[float, float]] | None = None,
    step: float | None = None,
    z: float = 0.0,
    yaw: int | npt.ArrayLike = 12,
    candidates: int = 5,
    restarts: int = 20,
    tol: float = 1e-6,
    orientation_tol: float = 1e-6,
) -> list[BasePlacement]:
    """Base poses on the plane ``z`` from which the arm reaches the most tasks.

    Args:
        arm: the arm.
        tasks: task poses (N, 4, 4) (the tool position and its approach axis are
            required, the roll about that axis is free) or task points (N, 3), in
            the world frame.
        capability: the arm's :class:`arm5dof.CapabilityMap` (in its base frame);
            default a sampled map (10**6 samples, 200 directions, voxel 1/40 of the
            arm's reach bound, approach axis z).
        region: ``((xmin, xmax), (ymin, ymax))`` of base positions, world frame;
            default the tasks' bounding box widened by the map's reach.
        step: spacing of the base positions, length units; default 1/20 of the
            region's larger side.
        z: height of the base plane.
        yaw: number of yaw angles evenly spaced over a turn (default 12), or the
            yaw angles themselves (radians).
        candidates: how many of the best-scored bases are verified by IK.
        restarts, tol, orientation_tol: IK options of the verification (position
            within ``tol``, approach axis within ``orientation_tol`` radians).

    Returns:
        The verified candidates, best first (by verified fraction, then score).
        Every task a candidate claims (``reached``) has a configuration ``q``
        inside the limits whose forward kinematics from ``base`` meets it.

    Raises:
        InputError: bad tasks, region, step or yaw.
    """
    _check_arm(arm)
    t, pose = _tasks(tasks)
    candidates = check_int("candidates", candidates, 1)
    restarts = check_int("restarts", restarts, 0)
    if capability is None:
        base, dims = _core.arm_frame(arm, 1.0)
        capability = capability_map(arm, voxel=max(dims) / 40.0, samples=10**6)
    elif not isinstance(capability, CapabilityMap):
        raise InputError(f"capability: expected a CapabilityMap, got {type(capability).__name__}")
    pts = t[:, :3, 3] if pose else t
    lo, hi = capability.bounds()
    radius = float(np.max(np.abs(np.concatenate([lo[:2], hi[:2]]))))
    if region is None:
        region = (
            (float(pts[:, 0].min()) - radius, float(pts[:, 0].max()) + radius),
            (float(pts[:, 1].min()) - radius, float(pts[:, 1].max()) + radius),
        )
    (x0, x1), (y0, y1) = region
    if not (x0 <= x1 and y0 <= y1 and all(map(math.isfinite, (x0, x1, y0, y1)))):
        raise InputError(f"region: expected ((xmin, xmax), (ymin, ymax)), got {region!r}")
    if step is None:
        step = max(x1 - x0, y1 - y0) / 20.0 or 1.0
    if not (math.isfinite(step) and step > 0):
        raise InputError(f"step: expected a finite number > 0, got {step}")
    yaws = (
        np.arange(check_int("yaw", yaw, 1)) * (2 * math.pi / int(yaw))
        if isinstance(yaw, (int, np.integer))
        else np.asarray(yaw, dtype=np.float64).ravel()
    )
    xs = x0 + step * np.arange(int(math.floor((x1 - x0) / step + 1e-9)) + 1)
    ys = y0 + step * np.arange(int(math.floor((y1 - y0) / step + 1e-9)) + 1)
    bases = [_base_pose(x, y, z, w) for x in xs for y in ys for w in yaws]
    local_all = np.concatenate([_in_base(b, t, pose) for b in bases])
    scores = _hits(capability, local_all, pose).reshape(len(bases), len(t)).mean(axis=1)
    order = np.argsort(-scores, kind="stable")[:candidates]
    out = []
    for k in order:
        local = _in_base(bases[k], t, pose)
        ok, q = _verify(arm, local, pose, capability.approach_axis, tol, orientation_tol, restarts)
        out.append(BasePlacement(bases[k], float(ok.mean()), ok, q, float(scores[k])))
    out.sort(key=lambda c: (-c.fraction, -c.score))
    return out


def _hits(cmap: CapabilityMap, local: Any, pose: bool) -> npt.NDArray[np.bool_]:
    """Which tasks (base frame) the map holds: the voxel and approach direction
    for poses, the voxel for points."""
    if pose:
        c, sign = AXIS_COLUMNS[cmap.approach_axis]
        return np.asarray(cmap.reachable(local[:, :3, 3], sign * local[:, :3, c]))
    idx = cmap.voxel_index(local)
    dims = np.array(cmap.shape)
    inside = np.all((idx >= 0) & (idx < dims), axis=1)
    hit = np.zeros(len(idx), dtype=bool)
    f = idx[inside]
    hit[inside] = cmap.counts[f[:, 0], f[:, 1], f[:, 2]] > 0
    return hit
