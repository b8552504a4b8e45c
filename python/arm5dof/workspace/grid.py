"""Joint grids: the paper's workspace enumeration (section 2.2), whole or streamed.

The paper enumerates the workspace with nested loops: every joint from its lower
limit to its upper limit in steps of 10 degrees or 10 mm, the forward kinematics of
every combination, and the origin of every frame drawn in Figure 2.

* :func:`workspace_grid` materialises that grid: tool positions ``(M, 3)`` and, with
  ``frames=True``, every frame origin ``(M, n+1, 3)``; configurations are
  recomputed from an index (:meth:`Workspace.q`), never stored.
* :func:`iter_workspace` streams a grid too large for memory in chunks.
* :func:`build_grid` is the grid the maps (:mod:`arm5dof.workspace.reachability`,
  :mod:`arm5dof.capability`) count over.

Order: C order over the joints, the last joint fastest, as the paper's loops run.
Units: joint values in radians (revolute) and the arm's length unit (prismatic);
positions in the arm's length unit. The work runs in Rust on every core with the
GIL released, in chunks; Ctrl-C stops it between chunks.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from typing import Any, NamedTuple, Union

import numpy as np
import numpy.typing as npt

from arm5dof import _core
from arm5dof._errors import InputError, InputTypeError, MemoryLimitError
from arm5dof._progress import ProgressArg, reporter
from arm5dof._validate import (
    check_arm,
    check_bool,
    check_int,
    check_memory_limit,
    check_work,
    gib,
)
from arm5dof.collide import collision_args

__all__ = [
    "Workspace",
    "WorkspaceChunk",
    "WorkspaceStream",
    "workspace_grid",
    "paper_grid",
    "iter_workspace",
    "build_grid",
]

Step = Union[float, Sequence[float], npt.ArrayLike]


class _GridIndex:
    """What :class:`Workspace` and :class:`WorkspaceStream` share: the grid."""

    arm: _core.Arm
    grid: _core.Grid

    @property
    def count(self) -> int:
        """Number of configurations M."""
        return self.grid.count

    @property
    def shape(self) -> tuple[int, ...]:
        """Number of values of every joint; ``count == prod(shape)``."""
        return tuple(self.grid.shape)

    @property
    def axes(self) -> tuple[npt.NDArray[np.float64], ...]:
        """The grid values of every joint (radians / length units)."""
        return tuple(self.grid.axes)

    def q(self, index: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """The configuration(s) of point(s) ``index``: (n,) for an int, (..., n) for
        an array of ints.

        Args:
            index: point indices, an int or an array of ints (negative indices count
                from the end).
        """
        idx = np.asarray(index)
        if idx.dtype.kind not in "iu":
            raise InputTypeError(f"index: expected integers, got an array of dtype {idx.dtype}")
        m = self.count
        if idx.size and (idx.min() < -m or idx.max() >= m):
            raise InputError(f"index: expected values in [-{m}, {m}), got {idx.min()}..{idx.max()}")
        multi = np.unravel_index(np.where(idx < 0, idx + m, idx), self.shape)
        return np.stack([ax[k] for ax, k in zip(self.axes, multi)], axis=-1)


class Workspace(_GridIndex):
    """The tool positions (and frame origins) of every configuration of a joint grid.

    Built by :func:`workspace_grid` or :func:`paper_grid`.

    Attributes:
        arm: the arm.
        grid: the underlying :class:`arm5dof._core.Grid`.
        points: (M, 3) tool positions, length units. With ``frames=True`` a view
            of ``joint_points[:, -1]``. With a collision check (``scene=``,
            ``self_collision=True``) only the K collision-free configurations'
            (K, 3).
        joint_points: (M, n+1, 3) origins of frames 0..n (frame 0 is the base, the
            last is the tool), or ``None`` when built with ``frames=False``.
        step: the step of every joint, (n,) radians / length units.
        index: (K,) the grid index of every row of ``points`` (``q(index)``
            gives their configurations), or ``None`` without a collision check
            (row ``i`` is grid index ``i``).
        removed_in_collision: configurations left out because the arm collides
            there (0 without a collision check).
        collision_free_fraction: the fraction of the grid's configurations kept,
            ``1 - removed_in_collision / count``.
    """

    def __init__(
        self,
        arm: _core.Arm,
        grid: _core.Grid,
        points: npt.NDArray[np.float64],
        joint_points: npt.NDArray[np.float64] | None,
        step: npt.NDArray[np.float64],
        index: npt.NDArray[np.int64] | None = None,
    ) -> None:
        self.arm = arm
        self.grid = grid
        self.points = points
        self.joint_points = joint_points
        self.step = step
        self.index = index

    @property
    def removed_in_collision(self) -> int:
        """Configurations left out because the arm collides there."""
        return 0 if self.index is None else self.count - len(self.index)

    @property
    def collision_free_fraction(self) -> float:
        """The fraction of the grid's configurations kept (1.0 without a check)."""
        return 1.0 - self.removed_in_collision / self.count if self.count else 1.0

    def __len__(self) -> int:
        return self.count

    def __repr__(self) -> str:
        shape = "x".join(str(s) for s in self.shape)
        frames = ", frames" if self.joint_points is not None else ""
        removed = ""
        if self.index is not None:
            removed = (
                f", {self.removed_in_collision:,} removed in collision "
                f"(collision_free_fraction={self.collision_free_fraction:.4f})"
            )
        return f"<Workspace {self.count:,} configurations ({shape}){frames}{removed}>"

    def bounds(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """The axis-aligned box of the tool positions: ``(lower (3,), upper (3,))``."""
        return self.points.min(axis=0), self.points.max(axis=0)


class WorkspaceChunk(NamedTuple):
    """One chunk of :func:`iter_workspace`: configurations ``start .. stop - 1``.

    Unpacks as ``start, points, joint_points``.
    """

    #: Index of the first configuration of the chunk in the grid.
    start: int
    #: (K, 3) tool positions.
    points: npt.NDArray[np.float64]
    #: (K, n+1, 3) frame origins, or ``None`` unless ``frames=True``.
    joint_points: npt.NDArray[np.float64] | None

    @property
    def stop(self) -> int:
        """One past the index of the chunk's last configuration."""
        return self.start + len(self.points)

    def __repr__(self) -> str:
        frames = "" if self.joint_points is None else ", frames"
        return f"WorkspaceChunk(start={self.start:,}, stop={self.stop:,}{frames})"


class WorkspaceStream(_GridIndex):
    """An iterable over the chunks of a grid; see :func:`iter_workspace`.

    Iterating again starts from the beginning. ``len()`` is the number of chunks.
    """

    def __init__(
        self,
        arm: _core.Arm,
        grid: _core.Grid,
        chunk: int,
        frames: bool,
        progress: ProgressArg = None,
    ) -> None:
        self.arm = arm
        self.grid = grid
        self.chunk = chunk
        self.frames = frames
        self.progress = progress

    def __len__(self) -> int:
        return -(-self.count // self.chunk)

    def __repr__(self) -> str:
        shape = "x".join(str(s) for s in self.shape)
        frames = ", frames" if self.frames else ""
        return (
            f"<WorkspaceStream {self.count:,} configurations ({shape}) in {len(self):,} "
            f"chunks of {self.chunk:,}{frames}>"
        )

    def __iter__(self) -> Iterator[WorkspaceChunk]:
        with reporter(self.progress, desc="iter_workspace", unit="cfg") as report:
            for a in range(0, self.count, self.chunk):
                b = min(a + self.chunk, self.count)
                if self.frames:
                    jp = self.grid.positions(a, b, frames=True)
                    part = WorkspaceChunk(a, jp[:, -1], jp)
                else:
                    part = WorkspaceChunk(a, self.grid.positions(a, b), None)
                if report is not None:
                    report(b, self.count)
                yield part


def build_grid(
    arm: Any,
    step: Step,
    include_upper: bool,
    degrees: bool,
    budget: int,
    guard: tuple[str, int | None, float] | None = None,
) -> _core.Grid:
    """The grid, with its tables checked against ``budget`` before anything is
    allocated; ``guard = (caller, max_configurations, rate)`` first refuses a grid
    of more configurations (see :func:`arm5dof._validate.check_work`)."""
    check_arm(arm)
    check_bool("include_upper", include_upper)
    check_bool("degrees", degrees)
    opts = {"include_upper": bool(include_upper), "degrees": bool(degrees)}
    if guard is not None:
        caller, limit, rate = guard
        count = math.prod(_core.grid_shape(arm, step, **opts))
        check_work(caller, count, limit, "the grid has", rate, "a coarser step or samples=")
    return _core.Grid(arm, step, **opts, memory_limit=budget)


def _steps(grid: _core.Grid) -> npt.NDArray[np.float64]:
    return np.array([ax[1] - ax[0] if len(ax) > 1 else 0.0 for ax in grid.axes])


def workspace_grid(
    arm: _core.Arm,
    step: Step,
    *,
    include_upper: bool = False,
    frames: bool = False,
    degrees: bool = False,
    memory_limit: int | None = None,
    progress: ProgressArg = None,
    scene: _core.Scene | None = None,
    self_collision: bool = False,
) -> Workspace:
    """Forward kinematics of every configuration of a regular joint grid.

    Joint ``i`` takes ``lower_i, lower_i + step_i, ...`` up to ``upper_i``; with
    ``include_upper`` also ``upper_i`` itself when the steps miss it. The paper's
    grid (10 deg, 10 mm) has ``7 * 21 * 7 * 5 * 4`` = 20,580 configurations, 24,696 with
    ``include_upper=True`` (see :func:`paper_grid`).

    Args:
        arm: the arm; every joint needs finite limits.
        step: one number for every joint or one per joint, shape (n,): radians for
            revolute joints (degrees with ``degrees=True``), length units for
            prismatic ones (never converted).
        include_upper: add the upper limit to joints whose steps miss it.
        frames: also compute the origin of every frame, ``joint_points``
            (M, n+1, 3), as drawn in the paper's Figure 2.
        degrees: revolute steps are given in degrees.
        memory_limit: budget in bytes for the output; default
            :func:`memory_budget` (80 % of the memory the process can still get).
        progress: ``True`` draws a progress bar (tqdm, on stderr) over the
            configurations computed; a callable is called as
            ``progress(done, total)`` between chunks of about 4 million
            configurations (a fraction of a second each); ``None`` (default) is
            silent.
        scene: an :class:`arm5dof.Scene` of obstacles (in the arm's base
            frame): keep only the configurations at which no link touches one
            (the arm's collision shapes, meshes as convex hulls). ``None``
            (default): no obstacles.
        self_collision: also leave out the configurations at which two links
            touch. With either, ``points`` (and ``joint_points``) hold the
            collision-free configurations only, ``index`` their grid indices:
            exactly those at which ``arm.in_collision(q, scene,
            self_collision=...)`` is false.

    Returns:
        A :class:`Workspace`, C order (the last joint fastest).

    Raises:
        InputError: a step that is not a finite number > 0, of the wrong length, or
            a joint with an infinite limit (before any work).
        MemoryLimitError: the output would exceed the budget; raised before
            allocating. Use :func:`iter_workspace` or :func:`reachability_map`.
    """
    check_bool("frames", frames)
    collide = collision_args(scene, self_collision)
    checked = scene is not None or collide["self_collision"]
    budget = check_memory_limit(memory_limit)
    grid = build_grid(arm, step, include_upper, degrees, budget)
    n = grid.dof
    width = 3 * (n + 1) if frames else 3
    # with a check: also the mask, the kept indices and the kept rows
    needed = grid.count * (width * 8 + (1 + 8 + width * 8 if checked else 0))
    if needed > budget:
        what = f"frame origins (M, {n + 1}, 3)" if frames else "tool positions (M, 3)"
        raise MemoryLimitError(
            f"workspace_grid: {grid.count:,} configurations; their {what} need "
            f"{needed:,} bytes ({gib(needed)}) but the memory budget is {budget:,} bytes "
            f"({gib(budget)}"
            + (", memory_budget())" if memory_limit is None else ", memory_limit)")
            + "; stream the grid in chunks with arm5dof.iter_workspace(arm, step, chunk=...), "
            "count voxels with arm5dof.reachability_map(arm, step=..., voxel=...), "
            "use a coarser step, or pass memory_limit=<bytes>"
        )
    with reporter(progress, desc="workspace_grid", unit="cfg") as report:
        if frames:
            jp = grid.positions(frames=True, progress=report)
            pts = jp[:, -1]
        else:
            jp = None
            pts = grid.positions(progress=report)
    if not checked:
        return Workspace(arm, grid, pts, jp, _steps(grid))
    with reporter(progress, desc="workspace_grid collisions", unit="cfg") as report:
        free = grid.collision_free(arm, **collide, progress=report)
    index = np.flatnonzero(free)
    if jp is not None:
        jp = jp[index]
        pts = jp[:, -1]
    else:
        pts = pts[index]
    return Workspace(arm, grid, pts, jp, _steps(grid), index)


def paper_grid(
    arm: _core.Arm | None = None,
    *,
    step_deg: float = 10.0,
    step_length: float = 10.0,
    include_upper: bool = False,
    frames: bool = False,
) -> Workspace:
    """The paper's workspace (section 2.2, Figure 2): steps of 10 deg and 10 mm.

    20,580 configurations (24,696 with ``include_upper=True``).

    Args:
        arm: the arm; default :func:`arm5dof.paper_arm`.
        step_deg: the step of every revolute joint, degrees.
        step_length: the step of every prismatic joint, length units.
        include_upper: as for :func:`workspace_grid`.
        frames: as for :func:`workspace_grid`.

    Returns:
        A :class:`Workspace`.
    """
    if arm is None:
        from arm5dof.arm import paper_arm

        arm = paper_arm()
    check_arm(arm)
    step = [step_deg if k == "R" else step_length for k in arm.kinds]
    return workspace_grid(arm, step, include_upper=include_upper, frames=frames, degrees=True)


def iter_workspace(
    arm: _core.Arm,
    step: Step,
    *,
    chunk: int = 1 << 20,
    include_upper: bool = False,
    frames: bool = False,
    degrees: bool = False,
    memory_limit: int | None = None,
    progress: ProgressArg = None,
) -> WorkspaceStream:
    """Streams a grid in chunks, for grids too large to hold in memory.

    Every other argument is as for :func:`workspace_grid`; all are checked here,
    before anything is computed. Iterating the result yields
    :class:`WorkspaceChunk` tuples ``(start, points, joint_points)``: ``points``
    (K, 3) are the tool positions of configurations ``start .. start + K - 1``
    (K = ``chunk`` except for the last chunk), ``joint_points`` (K, n+1, 3) or
    ``None``. Concatenated, the chunks equal :func:`workspace_grid`'s arrays.
    Each chunk is a fresh array, so memory stays at one chunk if you drop them::

        for start, pts, _ in arm5dof.iter_workspace(arm, 1, degrees=True, chunk=10**7):
            np.save(f"ws_{start}.npy", pts)

    Args:
        chunk: configurations per chunk (>= 1).
        memory_limit: budget in bytes for one chunk; default :func:`memory_budget`.
        progress: ``True`` draws a progress bar (tqdm, on stderr) that advances
            as the chunks are taken (each pass over the stream has its own bar); a
            callable is called as ``progress(stop, count)`` after each chunk is
            computed; ``None`` (default) is silent.

    Returns:
        A :class:`WorkspaceStream`.

    Raises:
        InputError: as :func:`workspace_grid`, or ``chunk`` < 1.
        MemoryLimitError: one chunk would exceed ``memory_limit`` (default
            :func:`memory_budget`).
    """
    chunk = check_int("chunk", chunk, 1)
    check_bool("frames", frames)
    if not isinstance(progress, (bool, np.bool_)):
        with reporter(progress):  # checks the argument now, not at the first chunk
            pass
    budget = check_memory_limit(memory_limit)
    grid = build_grid(arm, step, include_upper, degrees, budget)
    width = 3 * (grid.dof + 1) if frames else 3
    needed = min(chunk, grid.count) * width * 8
    if needed > budget:
        raise MemoryLimitError(
            f"iter_workspace: one chunk of {chunk:,} configurations needs {needed:,} bytes "
            f"({gib(needed)}) but the memory budget is {budget:,} bytes ({gib(budget)}); "
            "use a smaller chunk"
        )
    return WorkspaceStream(arm, grid, chunk, bool(frames), progress)
