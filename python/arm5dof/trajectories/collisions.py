"""Whether a trajectory collides: its path checked on a dense sampling.

:func:`check_collisions` (also :meth:`arm5dof.Trajectory.check_collisions`)
samples the trajectory's exact polynomial densely enough that no joint moves
more than ``resolution`` between two checked instants, and checks every one
with the core's collision check (:meth:`arm5dof.Arm.in_collision`, a batch on
every core). The resolution is a joint-space distance, not a time: a bound on
how far any joint, and so any link, moves between checks whatever the
trajectory's speed.

Units: time in seconds; joint values and ``resolution`` in radians (revolute)
and the arm's length unit (prismatic).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from arm5dof._errors import InputError
from arm5dof._validate import as_float_array
from arm5dof.collide import collision_args

if TYPE_CHECKING:
    from arm5dof.arm import Arm
    from arm5dof.trajectories.trajectory import Trajectory

__all__ = ["CollisionCheck", "check_collisions", "refuse_collisions", "DEFAULT_RESOLUTION"]

#: Default ``resolution``: the largest change of any joint between two checked
#: instants (0.01 rad, about 0.57 degrees, or 0.01 length units).
DEFAULT_RESOLUTION = 0.01
#: Instants checked per batch (the memory of one batch: this many configurations).
CHECK_CHUNK = 1 << 16


@dataclass(frozen=True)
class CollisionCheck:
    """The result of :func:`check_collisions`.

    Attributes:
        collides: whether some checked instant puts the arm in collision.
        time: the first such instant, s (``None`` when free).
        pair: the closest pair there, ``(part, part)`` (link names, or
            ``"scene[k]"`` for obstacle ``k``); ``None`` when free.
        q: ``(n,)`` the configuration there, or ``None``.
        checked: how many instants were checked (every sample of the
            trajectory's ``t`` and the dense ones).
        resolution: ``(n,)`` the largest change of each joint between two
            checked instants (rad / length units).
    """

    collides: bool
    time: float | None
    pair: tuple[str, str] | None
    q: npt.NDArray[np.float64] | None
    checked: int
    resolution: npt.NDArray[np.float64]

    def __repr__(self) -> str:
        if not self.collides:
            return f"CollisionCheck(free, {self.checked:,} instants checked)"
        pair = " / ".join(self.pair) if self.pair else "?"
        return (
            f"CollisionCheck(collides at t={self.time:.6g} s: {pair}; "
            f"{self.checked:,} instants checked)"
        )


def _resolution(resolution: Any, n: int) -> npt.NDArray[np.float64]:
    r = as_float_array(resolution, "resolution")
    if r.ndim == 0:
        r = np.full(n, float(r))
    if r.shape != (n,):
        raise InputError(
            f"resolution: expected a number or one per joint, shape ({n},), got {r.shape}"
        )
    bad = np.flatnonzero(~(np.isfinite(r) & (r > 0)))
    if bad.size:
        k = int(bad[0])
        raise InputError(
            f"resolution[{k}]: expected a finite joint distance > 0 (rad or length "
            f"units), got {r[k]}"
        )
    return r


def dense_times(traj: Trajectory, resolution: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """The instants checked: every sample time of ``traj`` and a uniform grid of
    step ``min_j resolution_j / peak_qd_j``, so that no joint moves more than its
    resolution between two consecutive instants (``|dq_j| <= peak_qd_j dt``)."""
    t0, t1 = float(traj.t_knots[0]), float(traj.t_knots[-1])
    speed = np.max(np.asarray(traj.peak_qd, dtype=float) / resolution)
    count = 1
    if speed > 0 and t1 > t0:
        count = math.ceil((t1 - t0) * speed) + 1
    grid = np.linspace(t0, t1, max(count, 2))
    return np.union1d(np.asarray(traj.t, dtype=float), grid)


def check_collisions(
    traj: Trajectory,
    arm: Arm,
    scene: Any = None,
    *,
    self_collision: bool = True,
    resolution: Any = DEFAULT_RESOLUTION,
) -> CollisionCheck:
    """Whether the arm collides anywhere along ``traj``; see
    :meth:`arm5dof.Trajectory.check_collisions`."""
    collide = collision_args(scene, self_collision)
    q_knots = np.asarray(traj.q_knots)
    if q_knots.shape[1] != arm.dof:
        raise InputError(f"arm: the trajectory has {q_knots.shape[1]} joints, the arm {arm.dof}")
    res = _resolution(resolution, arm.dof)
    times = dense_times(traj, res)
    for a in range(0, len(times), CHECK_CHUNK):
        t = times[a : a + CHECK_CHUNK]
        q = np.asarray(traj.poly(t), dtype=float)
        hit = np.asarray(arm.in_collision(q, **collide))
        if hit.any():
            k = int(np.argmax(hit))
            _, pair = arm.collision_distance(q[k], **collide)
            return CollisionCheck(True, float(t[k]), pair, q[k].copy(), a + k + 1, res)
    return CollisionCheck(False, None, None, None, len(times), res)


def refuse_collisions(
    traj: Trajectory, arm: Arm | None, scene: Any, self_collision: Any, caller: str
) -> None:
    """Raises :class:`InputError` when the arm, moving along ``traj``, touches an
    obstacle of ``scene`` or (``self_collision``) itself; nothing is checked
    when neither is asked for."""
    collide = collision_args(scene, self_collision)
    if scene is None and not collide["self_collision"]:
        return
    if arm is None:
        raise InputError(
            f"{caller}: scene= and self_collision=True check the path with the arm's "
            "links; pass arm="
        )
    found = check_collisions(traj, arm, **collide)
    if found.collides:
        assert found.q is not None and found.pair is not None
        q = np.array2string(found.q, precision=4, separator=", ")
        raise InputError(
            f"{caller}: the path collides at t = {found.time:.6g} s: {found.pair[0]} "
            f"touches {found.pair[1]} at q = {q}; move the knots (or add one) so "
            "that the path clears them"
        )
