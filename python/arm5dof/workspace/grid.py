"""The workspace at scale: the paper's grid (section 2.2), streaming, voxel maps.

The paper enumerates the workspace with nested loops: every joint from its lower
limit to its upper limit in steps of 10 degrees or 10 mm, the forward kinematics of
every combination, and the origin of every frame drawn in Figure 2.

* :func:`workspace_grid` materialises that grid: tool positions ``(M, 3)`` and, with
  ``frames=True``, every frame origin ``(M, n+1, 3)``; configurations are
  recomputed from an index (:meth:`Workspace.q`), never stored.
* :func:`iter_workspace` streams a grid too large for memory in chunks.
* :func:`reachability_map` counts tool positions per voxel over a grid or over
  uniform random samples of the joint box, in constant memory, optionally with the
  best Yoshikawa manipulability per voxel.

Order: C order over the joints, the last joint fastest, as the paper's loops run.
Units: joint values in radians (revolute) and the arm's length unit (prismatic);
positions in the arm's length unit. The work runs in Rust on every core with the
GIL released, in chunks; Ctrl-C stops it between chunks.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterator, Sequence
from typing import Any, NamedTuple, Union

import numpy as np
import numpy.typing as npt

from arm5dof import _core
from arm5dof._errors import InputError, InputTypeError, MemoryLimitError
from arm5dof._mapfile import MapFile
from arm5dof._memory import memory_budget
from arm5dof._progress import ProgressArg, reporter
from arm5dof._validate import check_bool, check_int, check_real
from arm5dof._voxels import lattice, lattice_index

__all__ = [
    "Workspace",
    "WorkspaceChunk",
    "WorkspaceStream",
    "ReachabilityMap",
    "workspace_grid",
    "paper_grid",
    "iter_workspace",
    "reachability_map",
    "memory_budget",
]

Step = Union[float, Sequence[float], npt.ArrayLike]


def _budget(memory_limit: int | None) -> int:
    if memory_limit is None:
        return memory_budget()
    return min(check_int("memory_limit", memory_limit, 0, note=" (bytes) or None"), 2**64 - 1)


def _gib(b: float) -> str:
    return f"{b / 2**30:.2f} GiB"


def _check_arm(arm: Any) -> None:
    if not isinstance(arm, _core.Arm):
        raise InputTypeError(f"arm: expected an arm5dof.Arm, got {type(arm).__name__}")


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
            of ``joint_points[:, -1]``.
        joint_points: (M, n+1, 3) origins of frames 0..n (frame 0 is the base, the
            last is the tool), or ``None`` when built with ``frames=False``.
        step: the step of every joint, (n,) radians / length units.
    """

    def __init__(
        self,
        arm: _core.Arm,
        grid: _core.Grid,
        points: npt.NDArray[np.float64],
        joint_points: npt.NDArray[np.float64] | None,
        step: npt.NDArray[np.float64],
    ) -> None:
        self.arm = arm
        self.grid = grid
        self.points = points
        self.joint_points = joint_points
        self.step = step

    def __len__(self) -> int:
        return self.count

    def __repr__(self) -> str:
        shape = "x".join(str(s) for s in self.shape)
        frames = ", frames" if self.joint_points is not None else ""
        return f"<Workspace {self.count:,} configurations ({shape}){frames}>"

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


def _grid(
    arm: Any,
    step: Step,
    include_upper: bool,
    degrees: bool,
    budget: int,
    check: Callable[[int], None] | None = None,
) -> _core.Grid:
    """The grid, after ``check(count)`` and with its tables checked against ``budget``,
    both before anything is allocated."""
    _check_arm(arm)
    check_bool("include_upper", include_upper)
    check_bool("degrees", degrees)
    opts = {"include_upper": bool(include_upper), "degrees": bool(degrees)}
    if check is not None:
        check(math.prod(_core.grid_shape(arm, step, **opts)))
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

    Returns:
        A :class:`Workspace`, C order (the last joint fastest).

    Raises:
        InputError: a step that is not a finite number > 0, of the wrong length, or
            a joint with an infinite limit (before any work).
        MemoryLimitError: the output would exceed the budget; raised before
            allocating. Use :func:`iter_workspace` or :func:`reachability_map`.
    """
    check_bool("frames", frames)
    budget = _budget(memory_limit)
    grid = _grid(arm, step, include_upper, degrees, budget)
    n = grid.dof
    width = 3 * (n + 1) if frames else 3
    needed = grid.count * width * 8
    if needed > budget:
        what = f"frame origins (M, {n + 1}, 3)" if frames else "tool positions (M, 3)"
        raise MemoryLimitError(
            f"workspace_grid: {grid.count:,} configurations; their {what} need "
            f"{needed:,} bytes ({_gib(needed)}) but the memory budget is {budget:,} bytes "
            f"({_gib(budget)}"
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
    return Workspace(arm, grid, pts, jp, _steps(grid))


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
    _check_arm(arm)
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
    budget = _budget(memory_limit)
    grid = _grid(arm, step, include_upper, degrees, budget)
    width = 3 * (grid.dof + 1) if frames else 3
    needed = min(chunk, grid.count) * width * 8
    if needed > budget:
        raise MemoryLimitError(
            f"iter_workspace: one chunk of {chunk:,} configurations needs {needed:,} bytes "
            f"({_gib(needed)}) but the memory budget is {budget:,} bytes ({_gib(budget)}); "
            "use a smaller chunk"
        )
    return WorkspaceStream(arm, grid, chunk, bool(frames), progress)


class ReachabilityMap:
    """Counts of tool positions per voxel; see :func:`reachability_map`.

    Voxels lie on the lattice of multiples of ``voxel``: a point ``p`` is in the
    lattice voxel ``floor(p * (1 / voxel))`` (componentwise), and voxel
    ``(i, j, k)`` of the map is lattice voxel ``base + (i, j, k)``, the box
    ``origin + [i, i+1) * voxel`` (likewise j, k). Maps of the same voxel size
    align, and the Rust counting and :meth:`contains` use the same expression. The
    box is cropped to the occupied voxels.

    Build one from ``base`` (integers, as the core returns them) or from
    ``origin``, which must then be a lattice point.

    Attributes:
        counts: (nx, ny, nz) unsigned ints, configurations per voxel.
        base: (3,) int64 lattice index of voxel (0, 0, 0).
        origin: (3,) lower corner of voxel (0, 0, 0), ``base * voxel``, length units.
        voxel: edge length, length units.
        manipulability: (nx, ny, nz) best Yoshikawa manipulability
            ``sqrt(det(Jv Jv^T))`` of the configurations in each voxel (NaN where
            none), or ``None``. Units: length^3 per (joint unit)^3 mixed as the
            joints are (mm^3/rad^k for the paper's arm).
        total: number of configurations counted (``counts.sum()``).
        length_unit: the arm's length unit.
        source: how the map was made, e.g. ``"grid 61x201x61x46x31"``.
    """

    def __init__(
        self,
        counts: npt.NDArray[np.unsignedinteger[Any]],
        origin: npt.ArrayLike | None,
        voxel: float,
        *,
        base: npt.ArrayLike | None = None,
        manipulability: npt.NDArray[np.float64] | None = None,
        total: int | None = None,
        length_unit: str = "",
        source: str = "",
    ) -> None:
        counts = np.asarray(counts)
        if counts.ndim != 3 or counts.dtype.kind not in "iu":
            raise InputError(
                f"counts: expected a 3-D integer array, got {counts.ndim}-D {counts.dtype}"
            )
        self.origin, self.voxel, self.base = lattice(origin, voxel, base)
        if manipulability is not None:
            manipulability = np.asarray(manipulability)
            if manipulability.shape != counts.shape or manipulability.dtype.kind != "f":
                raise InputError(
                    f"manipulability: expected floats of shape {counts.shape}, got "
                    f"{manipulability.shape} {manipulability.dtype}"
                )
        self.counts = counts
        self.manipulability = manipulability
        self.total = int(counts.sum()) if total is None else check_int("total", total, 0)
        self.length_unit = str(length_unit)
        self.source = str(source)

    def __repr__(self) -> str:
        nx, ny, nz = self.counts.shape
        u = f" {self.length_unit}" if self.length_unit else ""
        return (
            f"<ReachabilityMap {nx}x{ny}x{nz} voxels of {self.voxel:g}{u}, "
            f"{self.occupied:,} occupied, {self.total:,} configurations ({self.source})>"
        )

    @property
    def shape(self) -> tuple[int, int, int]:
        """Number of voxels along x, y, z."""
        nx, ny, nz = self.counts.shape
        return nx, ny, nz

    @property
    def occupied(self) -> int:
        """Number of voxels reached by at least one configuration."""
        return int(np.count_nonzero(self.counts))

    def volume(self) -> float:
        """Volume of the occupied voxels, ``occupied * voxel**3`` (length units^3)."""
        return self.occupied * self.voxel**3

    def bounds(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """The box spanned by the map's voxels: ``(lower (3,), upper (3,))``."""
        return self.origin.copy(), (self.base + np.array(self.counts.shape)) * self.voxel

    def centers(self, axis: int) -> npt.NDArray[np.float64]:
        """Voxel centres along ``axis``, length units.

        Args:
            axis: 0 = x, 1 = y, 2 = z.
        """
        n = self.counts.shape[axis]
        return (self.base[axis] + np.arange(n) + 0.5) * self.voxel

    def voxel_index(self, points: npt.ArrayLike) -> npt.NDArray[np.int64]:
        """Integer voxel indices (..., 3) of ``points``; may be outside the box.

        Args:
            points: positions (..., 3) in the map's frame, length units.
        """
        return lattice_index(self.base, self.voxel, points)

    def contains(self, points: npt.ArrayLike) -> Any:
        """Whether each point lies in a voxel reached by some configuration.

        ``points`` (3,) gives a bool, (N, 3) a bool array (N,).

        Args:
            points: positions (3,) or (N, 3) in the map's frame, length units.
        """
        idx = self.voxel_index(points)
        flat = idx.reshape(-1, 3)
        dims = np.array(self.counts.shape)
        inside = np.all((flat >= 0) & (flat < dims), axis=1)
        out = np.zeros(len(flat), dtype=bool)
        f = flat[inside]
        out[inside] = self.counts[f[:, 0], f[:, 1], f[:, 2]] > 0
        if idx.ndim == 1:
            return bool(out[0])
        return out.reshape(idx.shape[:-1])

    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes the map to a ``.npz`` file (numpy's format, no pickles).

        Args:
            path: the file to write.
        """
        arrays: dict[str, Any] = {
            "counts": self.counts,
            "base": self.base,
            "origin": self.origin,
            "voxel": np.float64(self.voxel),
            "total": np.uint64(self.total),
            "length_unit": np.str_(self.length_unit),
            "source": np.str_(self.source),
            "format": np.str_("arm5dof.ReachabilityMap/1"),
        }
        if self.manipulability is not None:
            arrays["manipulability"] = self.manipulability
        np.savez_compressed(path, **arrays)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> ReachabilityMap:
        """Reads a map written by :meth:`save`.

        Args:
            path: the ``.npz`` file.

        Raises:
            InputError: the file is not a map written by :meth:`save`, or is
                damaged (the message names the file and what is wrong).
        """
        with MapFile(path, "ReachabilityMap") as f:
            manip = f.array("manipulability", "f", 3) if f.has("manipulability") else None
            return f.build(
                cls,
                f.array("counts", "iu", 3),
                f.array("origin", "f", 1),
                f.number("voxel", "f"),
                base=f.array("base", "iu", 1) if f.has("base") else None,
                manipulability=manip,
                total=f.number("total", "iu"),
                length_unit=f.text("length_unit"),
                source=f.text("source"),
            )


#: Default ``max_configurations`` of :func:`reachability_map`.
DEFAULT_MAX_CONFIGURATIONS = 10**11


def _check_work(
    caller: str, count: int, limit: int | None, what: str, rate: float, instead: str
) -> None:
    """Refuses ``count`` units of work above ``limit`` (``max_configurations``),
    before any work, with how long it would take at ``rate`` per second."""
    if limit is not None and count > limit:
        raise InputError(
            f"{caller}: {what} {count:.3g} configurations, more than "
            f"max_configurations={limit:.3g} (about {count / rate / 3600:.3g} h at the "
            f"~{rate:.0e} configurations/s measured on 2 cores); use {instead}, or "
            "raise max_configurations (None removes the guard)"
        )


def _max_configurations(limit: int | None) -> int | None:
    return None if limit is None else check_int("max_configurations", limit, 1)


def reachability_map(
    arm: _core.Arm,
    *,
    step: Step | None = None,
    samples: int | None = None,
    voxel: float,
    seed: int = 0,
    manipulability: bool = False,
    degrees: bool = False,
    include_upper: bool = False,
    memory_limit: int | None = None,
    max_configurations: int | None = DEFAULT_MAX_CONFIGURATIONS,
    client: Any = None,
    progress: ProgressArg = None,
) -> ReachabilityMap:
    """Counts the tool positions per voxel without storing them (constant memory).

    Give exactly one of ``step`` (every configuration of the grid of
    :func:`workspace_grid`) or ``samples`` (that many configurations drawn
    uniformly from the joint box ``[lower, upper]``, reproducible from ``seed``
    and independent of the number of threads).

    Samples come in tails of 32: the 32 configurations of a tail share joints
    2..n (drawn uniformly) and take joint 1 once in each of 32 equal strata of its
    range (in increasing order, jittered by one uniform draw per tail), so each
    sample is uniform over the joint box; ``arm5dof._core.sample_configs`` returns
    exactly the configurations counted. Joint 1 moves the rest of the arm rigidly,
    so a tail's tool point and manipulability are computed once and each sample
    costs one rigid transform: several times the speed of independent samples,
    with as many occupied voxels at the same budget (within 0.5 %, measured at
    10**7 and 10**8 samples on the paper arm, a Panda-like and a DH arm).

    Args:
        arm: the arm; joints need finite limits.
        step: grid step, as for :func:`workspace_grid`.
        samples: number of random configurations (int >= 1).
        voxel: voxel edge, length units (> 0).
        seed: random stream for ``samples`` (int >= 0).
        degrees: ``step`` in degrees for revolute joints, as for
            :func:`workspace_grid`.
        include_upper: with ``step``: also the upper limits, as for
            :func:`workspace_grid`.
        manipulability: also record the best Yoshikawa manipulability
            ``sqrt(det(Jv Jv^T))`` of the position Jacobian per voxel (slower).
        memory_limit: budget in bytes for the per-thread voxel counters; default
            :func:`memory_budget`.
        max_configurations: refuse, before any work, a grid or sample count above
            this (default 10**11: about five minutes of grid enumeration at the
            ~3e8 configurations/s measured on 2 cores, about as long for
            samples), since a slightly too fine step asks for years of
            work; ``None`` removes the guard. Ctrl-C stops a running map.
        client: a ``dask.distributed.Client``: count on its workers in pieces
            (:func:`arm5dof.distributed.reachability_map`); the map equals the
            local one bit for bit.
        progress: ``True`` draws a progress bar (tqdm, on stderr) over the
            configurations counted; a callable is called as
            ``progress(done, total)`` between chunks of the work (about 0.1 s
            each here, one piece on a cluster; ``total`` grows when ``samples``
            need a second, exact bounding pass); ``None`` (default) is silent.

    The voxel box comes from a cheap bound before counting: for a grid, the exact
    range of ``R v + t`` over the box of the tabulated tail points for every
    prefix transform (a pass over the outer joints only); for samples, the bound of
    a grid of the joint box (about ``samples`` points, 2**20 to 2**28) widened by how
    far the tool can move to the nearest grid point (per revolute joint, half a step
    times the length of the chain from that joint to the tool), or,
    when that box's counters would not fit ``memory_limit``, an exact first pass
    over the same samples. The result is cropped to the occupied voxels either
    way, so it does not depend on which bound was used.

    Raises:
        InputError: both or neither of ``step``/``samples``, ``voxel`` <= 0, NaN,
            ``samples`` < 1, bad steps or infinite limits, more configurations
            than ``max_configurations`` (all before any work).
        MemoryLimitError: the voxel counters would exceed the budget.
    """
    _check_arm(arm)
    if (step is None) == (samples is None):
        raise InputError(
            "reachability_map: expected exactly one of step= (a joint grid) or "
            "samples= (random configurations), got " + ("both" if step is not None else "neither")
        )
    voxel = check_real(
        "voxel", voxel, finite=False
    )  # its value is checked in the core (reach_grid, ...)
    check_bool("manipulability", manipulability)
    budget = _budget(memory_limit)
    limit = _max_configurations(max_configurations)
    if client is not None:
        from arm5dof.distributed import reachability_map as on_cluster

        return on_cluster(
            arm,
            client,
            voxel=voxel,
            step=step,
            samples=samples,
            seed=seed,
            manipulability=bool(manipulability),
            degrees=degrees,
            include_upper=include_upper,
            memory_limit=budget,
            max_configurations=limit,
            progress=progress,
        )
    with reporter(progress, desc="reachability_map", unit="cfg") as report:
        if step is not None:
            grid = _grid(
                arm,
                step,
                include_upper,
                degrees,
                budget,
                lambda count: _check_work(
                    "reachability_map",
                    count,
                    limit,
                    "the grid has",
                    3e8,
                    "a coarser step or samples=",
                ),
            )
            counts, base, best, total = _core.reach_grid(
                grid,
                voxel,
                manipulability=bool(manipulability),
                memory_limit=budget,
                progress=report,
            )
            source = "grid " + "x".join(str(s) for s in grid.shape)
        else:
            samples = check_int("samples", samples, 1)
            _check_work(
                "reachability_map", samples, limit, "samples= asks for", 2e8, "fewer samples"
            )
            seed = _seed(seed)
            counts, base, best, total = _core.reach_samples(
                arm,
                samples,
                voxel,
                seed=seed,
                manipulability=bool(manipulability),
                memory_limit=budget,
                progress=report,
            )
            source = f"{samples:,} samples, seed {seed}"
    return ReachabilityMap(
        counts,
        None,
        voxel,
        base=base,
        manipulability=best,
        total=total,
        length_unit=arm.length_unit,
        source=source,
    )


def _seed(seed: Any) -> int:
    """A random stream's seed: an int in [0, 2**64)."""
    return check_int("seed", seed, 0, maximum=2**64 - 1)
