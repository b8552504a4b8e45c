"""Base placement: where to put the arm so that its tasks are reachable.

The inverse of a capability map (Zacharias et al. 2007; Vahrenkamp et al.,
"Robot placement based on reachability inversion", ICRA 2013): candidate base
poses on a plane (a grid of positions times yaw angles) are scored by looking the
tasks, expressed in each candidate's base frame (``T_base^-1 T_task``), up in the
arm's capability map; the best-scored distinct candidates (no two closer than a
radius in position and yaw) are then checked task by task with the bounded IK,
and only what the IK verifies is claimed. A candidate's ``.base`` is the world
pose of the arm's base frame: the arm placed there (``T_base · fk(q)``) reaches
every task it claims.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from arm5dof import _core
from arm5dof._errors import InputError, InputTypeError
from arm5dof._progress import Progress, ProgressArg, reporter
from arm5dof._validate import check_arm, check_int, check_real
from arm5dof.capability import AXIS_COLUMNS, CapabilityMap, capability_map
from arm5dof.collide import collision_args

__all__ = ["BasePlacement", "base_placement"]

#: Default ``max_bases``: base poses scored (positions x yaws).
DEFAULT_MAX_BASES = 10**6
#: Task lookups (bases x tasks) per chunk of the scoring, which bounds its memory.
LOOKUP_CHUNK = 1 << 20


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
        removed_in_collision: with a collision check (``scene=``,
            ``self_collision=True``), the tasks whose IK solution put the arm,
            mounted at ``base``, in collision (not claimed); 0 otherwise.
        collision_free_fraction: of the tasks the IK solved, the fraction
            that were collision-free (1.0 without a check or without a
            solution).
    """

    base: npt.NDArray[np.float64]
    fraction: float
    reached: npt.NDArray[np.bool_] = field(repr=False)
    q: npt.NDArray[np.float64] = field(repr=False)
    score: float = 0.0
    removed_in_collision: int = 0

    @property
    def collision_free_fraction(self) -> float:
        """Of the tasks the IK solved, the fraction that were collision-free."""
        solved = int(self.reached.sum()) + self.removed_in_collision
        return 1.0 - self.removed_in_collision / solved if solved else 1.0

    def __repr__(self) -> str:
        p = self.base[:3, 3]
        yaw = math.degrees(math.atan2(self.base[1, 0], self.base[0, 0]))
        removed = ""
        if self.removed_in_collision:
            removed = f", {self.removed_in_collision} removed in collision"
        return (
            f"<BasePlacement at ({p[0]:.4g}, {p[1]:.4g}, {p[2]:.4g}) yaw {yaw:.1f} deg: "
            f"{int(self.reached.sum())}/{len(self.reached)} tasks verified{removed} "
            f"(map score {self.score:.2f})>"
        )


def _tasks(tasks: npt.ArrayLike) -> tuple[npt.NDArray[np.float64], bool]:
    """The tasks as float64 and whether they are poses, checked by the core as IK
    targets (each named ``tasks[k]``)."""
    pose = _core.check_tasks(tasks)
    t = np.asarray(tasks, dtype=np.float64)
    if len(t) == 0:
        raise InputError("tasks: expected at least one task, got none")
    return t, pose


def _yaws(yaw: Any) -> npt.NDArray[np.float64]:
    """The yaw angles (radians): ``yaw`` evenly spaced over a turn for an int, else
    the angles given."""
    if isinstance(yaw, (int, np.integer)) and not isinstance(yaw, (bool, np.bool_)):
        k = check_int("yaw", yaw, 1)
        return np.linspace(0.0, 2 * math.pi, k, endpoint=False)
    y = np.asarray(yaw)
    if y.dtype.kind not in "iuf" or isinstance(yaw, (bool, np.bool_)):
        raise InputTypeError(
            f"yaw: expected a number of angles or the angles themselves (radians), got "
            f"{type(yaw).__name__} of {y.dtype}"
        )
    y = np.asarray(yaw, dtype=np.float64).ravel()
    if len(y) == 0:
        raise InputError("yaw: expected at least one angle (radians), got none")
    bad = np.flatnonzero(~np.isfinite(y))
    if len(bad):
        raise InputError(f"yaw[{bad[0]}]: expected a finite angle (radians), got {y[bad[0]]}")
    return y


def _region(region: Any) -> tuple[float, float, float, float]:
    """``((xmin, xmax), (ymin, ymax))`` as four finite numbers in order."""
    try:
        (x0, x1), (y0, y1) = region
    except (TypeError, ValueError):
        raise InputError(f"region: expected ((xmin, xmax), (ymin, ymax)), got {region!r}") from None
    x0, x1, y0, y1 = (check_real("region", v) for v in (x0, x1, y0, y1))
    if not (x0 <= x1 and y0 <= y1):
        raise InputError(f"region: expected xmin <= xmax and ymin <= ymax, got {region!r}")
    return x0, x1, y0, y1


def _axis_values(lo: float, hi: float, step: float) -> npt.NDArray[np.float64]:
    return lo + step * np.arange(int(math.floor((hi - lo) / step + 1e-9)) + 1)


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


class _Bases:
    """The candidate base poses, ``positions x yaws`` of them, by flat index
    ``(ix * ny + iy) * nyaw + iw``, without materialising them."""

    def __init__(self, xs: Any, ys: Any, z: float, yaws: Any) -> None:
        self.xs, self.ys, self.z, self.yaws = xs, ys, z, yaws
        self.count = len(xs) * len(ys) * len(yaws)

    def parts(self, k: Any) -> tuple[Any, Any, Any]:
        """``(x, y, yaw)`` of the bases ``k`` (an int array)."""
        ny, nw = len(self.ys), len(self.yaws)
        return self.xs[k // (ny * nw)], self.ys[(k // nw) % ny], self.yaws[k % nw]

    def pose(self, k: int) -> npt.NDArray[np.float64]:
        x, y, w = self.parts(np.array([k]))
        return _base_pose(float(x[0]), float(y[0]), self.z, float(w[0]))


def _scores(
    cmap: CapabilityMap,
    bases: _Bases,
    tasks: npt.NDArray[np.float64],
    pose: bool,
    report: Progress | None,
    total: int,
) -> npt.NDArray[np.float64]:
    """The map's fraction of the tasks reached from every base, in chunks of
    :data:`LOOKUP_CHUNK` lookups."""
    pts = tasks[:, :3, 3] if pose else tasks
    col, sign = AXIS_COLUMNS[cmap.approach_axis]
    aim = sign * tasks[:, :3, col] if pose else None
    out = np.empty(bases.count)
    per = max(1, LOOKUP_CHUNK // len(tasks))
    for a in range(0, bases.count, per):
        k = np.arange(a, min(a + per, bases.count))
        x, y, w = bases.parts(k)
        c, s = np.cos(w)[:, None], np.sin(w)[:, None]
        # R(yaw)^T (p - base) for every base and task, (B, N, 3).
        dx, dy = pts[None, :, 0] - x[:, None], pts[None, :, 1] - y[:, None]
        dz = np.broadcast_to(pts[None, :, 2] - bases.z, dx.shape)
        local = np.stack([c * dx + s * dy, c * dy - s * dx, dz], -1)
        if aim is not None:
            ax, ay = aim[None, :, 0], aim[None, :, 1]
            az = np.broadcast_to(aim[None, :, 2], dx.shape)
            turned = np.stack([c * ax + s * ay, c * ay - s * ax, az], -1)
            hit = np.asarray(cmap.reachable(local.reshape(-1, 3), turned.reshape(-1, 3)))
        else:
            hit = _occupied(cmap, local.reshape(-1, 3))
        out[k] = hit.reshape(len(k), len(tasks)).mean(axis=1)
        if report is not None:
            report(int(k[-1]) + 1, total)
    return out


def _occupied(cmap: CapabilityMap, points: Any) -> npt.NDArray[np.bool_]:
    """Which points lie in a voxel of the map with a direction."""
    idx = cmap.voxel_index(points)
    inside = np.all((idx >= 0) & (idx < np.array(cmap.shape)), axis=1)
    hit = np.zeros(len(idx), dtype=bool)
    f = idx[inside]
    hit[inside] = cmap.counts[f[:, 0], f[:, 1], f[:, 2]] > 0
    return hit


def _distinct(
    bases: _Bases, scores: npt.NDArray[np.float64], count: int, radius: float, angle: float
) -> list[int]:
    """Up to ``count`` bases, best score first (the lower index on ties), each
    skipping the bases within ``radius`` in position and ``angle`` in yaw of one
    already chosen."""
    order = np.argsort(-scores, kind="stable")
    alive = np.ones(bases.count, dtype=bool)
    all_k = np.arange(bases.count)
    x, y, w = bases.parts(all_k)
    chosen: list[int] = []
    for k in order:
        if len(chosen) == count:
            break
        if not alive[k]:
            continue
        chosen.append(int(k))
        turn = np.abs((w - w[k] + math.pi) % (2 * math.pi) - math.pi)
        near = np.hypot(x - x[k], y - y[k]) < radius
        alive &= ~(near & (turn <= angle))
    return chosen


def _verify(
    arm: _core.Arm,
    local: npt.NDArray[np.float64],
    pose: bool,
    axis: str,
    tol: float,
    orientation_tol: float,
    restarts: int,
    ik_method: Literal["numeric", "analytic", "auto"],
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
            method=ik_method,
        )
    else:
        res = arm.ik_batch(local, tol=tol, restarts=restarts, method=ik_method)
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


def _collision_free(
    arm: Any, base: npt.NDArray[np.float64], q: npt.NDArray[np.float64], collide: Any
) -> npt.NDArray[np.bool_]:
    """Whether the arm mounted at ``base`` (world <- the arm's own base frame)
    is collision-free at each row of ``q`` (NaN rows: not solved, False): its
    links placed with the candidate base, the obstacles in the world."""
    free = np.zeros(len(q), dtype=bool)
    rows = np.flatnonzero(~np.isnan(q).any(axis=1))
    if len(rows):
        placed = arm.with_base(base @ np.asarray(arm.base))
        free[rows] = ~np.asarray(placed.in_collision(q[rows], **collide))
    return free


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
    min_distance: float | None = None,
    min_yaw: float = math.pi,
    restarts: int = 20,
    tol: float = 1e-6,
    orientation_tol: float = 1e-6,
    ik_method: Literal["numeric", "analytic", "auto"] = "auto",
    max_bases: int | None = DEFAULT_MAX_BASES,
    progress: ProgressArg = None,
    scene: _core.Scene | None = None,
    self_collision: bool = False,
) -> list[BasePlacement]:
    """Base poses on the plane ``z`` from which the arm reaches the most tasks.

    Args:
        arm: the arm.
        tasks: task poses (N, 4, 4) (the tool position and its approach axis are
            required, the roll about that axis is free) or task points (N, 3), in
            the world frame.
        capability: the arm's :class:`arm5dof.CapabilityMap` (in its base frame);
            default a sampled map (10**6 samples, 200 directions, voxel 1/40 of the
            arm's reach box, approach axis z).
        region: ``((xmin, xmax), (ymin, ymax))`` of base positions, world frame;
            default the tasks' bounding box widened by the map's reach.
        step: spacing of the base positions, length units; default 1/20 of the
            region's larger side.
        z: height of the base plane, length units.
        yaw: number of yaw angles evenly spaced over a turn (default 12), or the
            yaw angles themselves (radians).
        candidates: how many of the best-scored distinct bases are verified by IK.
        min_distance: candidates are distinct places: a base closer than this
            (length units) to a better-scored candidate, with a yaw within
            ``min_yaw`` of it, is a near duplicate and skipped. Default the
            capability map's voxel (bases closer than that look alike to the
            map); 0 keeps every base.
        min_yaw: the yaw radius of that test (radians, 0 to pi). Default pi:
            every yaw at one place is the same candidate, so the list offers
            different places; 0 offers every yaw of one place.
        restarts, tol, orientation_tol: IK options of the verification (position
            within ``tol``, approach axis within ``orientation_tol`` radians).
        ik_method: the verification's IK solver, as ``Arm.ik``'s ``method``
            (``"auto"``, default: the closed form where the arm has one).
        max_bases: refuse, before any work, more base poses (positions x yaws)
            than this (default 10**6); ``None`` removes the guard. The scoring
            runs in chunks of about a million task lookups; beyond them it keeps
            a score (8 bytes) per base pose.
        progress: ``True`` draws a progress bar (tqdm, on stderr); a callable is
            called as ``progress(done, total)`` as base poses are scored and
            candidates verified (``total`` = bases + candidates), after the
            default capability map's own progress when ``capability`` is None;
            ``None`` (default) is silent.
        scene: an :class:`arm5dof.Scene` of obstacles in the world frame:
            a task counts as reached only when the arm, mounted at the
            candidate base, is collision-free at its IK solution (the links
            are placed with each candidate base; the obstacles stay). ``None``
            (default): no obstacles.
        self_collision: also refuse solutions at which two links touch; the
            default capability map then leaves out self-colliding
            configurations too. With either, each candidate states how many
            solved tasks it lost (``removed_in_collision``).

    Returns:
        The verified candidates, best first (by verified fraction, then score),
        no two of them near duplicates. Every task a candidate claims
        (``reached``) has a configuration ``q`` inside the limits whose forward
        kinematics from ``base`` meets it.

    Raises:
        InputError: bad tasks (each named ``tasks[k]``: not finite, a pose that is
            not a rigid transform), region, step, yaw, radii, or more bases than
            ``max_bases`` (before any work).
        InputTypeError: an argument of the wrong type.
    """
    check_arm(arm)
    t, pose = _tasks(tasks)
    collide = collision_args(scene, self_collision)
    checked = scene is not None or collide["self_collision"]
    candidates = check_int("candidates", candidates, 1)
    restarts = check_int("restarts", restarts, 0)
    _core.check_ik_options(
        restarts=restarts, tol=tol, orientation_tol=orientation_tol, ik_method=ik_method, arm=arm
    )
    z = check_real("z", z)
    yaws = _yaws(yaw)
    min_yaw = check_real("min_yaw", min_yaw)
    if not 0 <= min_yaw <= math.pi:
        raise InputError(f"min_yaw: expected an angle in [0, pi] (radians), got {min_yaw}")
    limit = None if max_bases is None else check_int("max_bases", max_bases, 1)
    region_given = None if region is None else _region(region)
    if step is not None:
        step = check_real("step", step)
        if step <= 0:
            raise InputError(f"step: expected a finite number > 0, got {step}")
    if capability is None:
        _, dims = _core.arm_frame(arm, 1.0)
        capability = capability_map(
            arm,
            voxel=max(dims) / 40.0,
            samples=10**6,
            progress=progress,
            self_collision=collide["self_collision"],
        )
    elif not isinstance(capability, CapabilityMap):
        raise InputTypeError(
            f"capability: expected a CapabilityMap, got {type(capability).__name__}"
        )
    pts = t[:, :3, 3] if pose else t
    if region_given is None:
        lo, hi = capability.bounds()
        radius = float(np.max(np.abs(np.concatenate([lo[:2], hi[:2]]))))
        x0, x1 = float(pts[:, 0].min()) - radius, float(pts[:, 0].max()) + radius
        y0, y1 = float(pts[:, 1].min()) - radius, float(pts[:, 1].max()) + radius
    else:
        x0, x1, y0, y1 = region_given
    if step is None:
        step = max(x1 - x0, y1 - y0) / 20.0 or 1.0
    if min_distance is None:
        radius = capability.voxel
    else:
        radius = check_real("min_distance", min_distance)
    if radius < 0:
        raise InputError(f"min_distance: expected a length >= 0, got {radius}")
    # How many bases, before anything of that size is allocated.
    nx = math.floor((x1 - x0) / step + 1e-9) + 1
    ny = math.floor((y1 - y0) / step + 1e-9) + 1
    count = nx * ny * len(yaws)
    if limit is not None and count > limit:
        raise InputError(
            f"base_placement: region and step give {nx:,} x {ny:,} positions x {len(yaws)} "
            f"yaws = {count:.3g} base poses, more than max_bases={limit:.3g}; use a larger "
            "step or a smaller region, or raise max_bases (None removes the guard)"
        )
    bases = _Bases(_axis_values(x0, x1, step), _axis_values(y0, y1, step), z, yaws)
    total = bases.count + candidates
    with reporter(progress, desc="base_placement", unit="base") as report:
        scores = _scores(capability, bases, t, pose, report, total)
        out = []
        for rank, k in enumerate(_distinct(bases, scores, candidates, radius, min_yaw)):
            b = bases.pose(k)
            local = _in_base(b, t, pose)
            axis = capability.approach_axis
            ok, q = _verify(arm, local, pose, axis, tol, orientation_tol, restarts, ik_method)
            removed = 0
            if checked:
                free = _collision_free(arm, b, q, collide)
                removed = int((ok & ~free).sum())
                ok &= free
                q = np.where(ok[:, None], q, np.nan)
            out.append(BasePlacement(b, float(ok.mean()), ok, q, float(scores[k]), removed))
            if report is not None:
                report(bases.count + rank + 1, total)
    out.sort(key=lambda c: (-c.fraction, -c.score))
    return out
