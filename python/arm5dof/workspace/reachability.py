"""Reachability maps: tool positions counted per voxel, in constant memory.

:func:`reachability_map` counts the tool positions of a joint grid
(:func:`arm5dof.workspace_grid`'s) or of uniform random samples of the joint box per
voxel of the shared lattice (:mod:`arm5dof._voxels`), optionally with the best
Yoshikawa manipulability per voxel, here on every core or on a Dask cluster.

Units: positions in the arm's length unit. The work runs in Rust on every core with
the GIL released, in chunks; Ctrl-C stops it between chunks.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from arm5dof import _core
from arm5dof._cluster import pieces, run_pieces
from arm5dof._errors import InputError, MemoryLimitError
from arm5dof._mapfile import MapFile
from arm5dof._progress import Progress, ProgressArg, reporter
from arm5dof._validate import (
    check_arm,
    check_bool,
    check_int,
    check_max_configurations,
    check_memory_limit,
    check_real,
    check_seed,
    check_work,
)
from arm5dof._voxels import VoxelMap, occupied_box, place
from arm5dof.collide import collision_args
from arm5dof.workspace.grid import Step, build_grid

__all__ = [
    "ReachabilityMap",
    "reachability_map",
    "build_reachability_map",
    "DEFAULT_MAX_CONFIGURATIONS",
    "REACH_PIECE",
]

#: Default ``max_configurations`` of :func:`reachability_map`.
DEFAULT_MAX_CONFIGURATIONS = 10**11
#: Configurations per piece on a cluster (``client=``).
REACH_PIECE = 1 << 26


class ReachabilityMap(VoxelMap):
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
        removed_in_collision: configurations left out because the arm collides
            there (with ``scene=`` or ``self_collision=True``; 0 otherwise).
        collision_free_fraction: ``total / (total + removed_in_collision)``,
            the fraction of the configurations enumerated that count (1.0
            without a collision check).
        length_unit: the arm's length unit.
        source: how the map was made, e.g. ``"grid 61x201x61x46x31"``.
    """

    KIND = "ReachabilityMap"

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
        removed_in_collision: int = 0,
    ) -> None:
        counts = np.asarray(counts)
        if counts.ndim != 3 or counts.dtype.kind not in "iu":
            raise InputError(
                f"counts: expected a 3-D integer array, got {counts.ndim}-D {counts.dtype}"
            )
        self._set_box(origin, voxel, base, length_unit, source)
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
        self.removed_in_collision = check_int("removed_in_collision", removed_in_collision, 0)

    @property
    def collision_free_fraction(self) -> float:
        """The fraction of the configurations enumerated that count:
        ``total / (total + removed_in_collision)`` (1.0 without a collision check)."""
        seen = self.total + self.removed_in_collision
        return self.total / seen if seen else 1.0

    def __repr__(self) -> str:
        removed = ""
        if self.removed_in_collision:
            removed = (
                f", {self.removed_in_collision:,} removed in collision "
                f"(collision_free_fraction={self.collision_free_fraction:.4f})"
            )
        return (
            f"<ReachabilityMap {self._box_text()}, {self.occupied:,} occupied, "
            f"{self.total:,} configurations{removed} ({self.source})>"
        )

    def _cells(self) -> npt.NDArray[Any]:
        return self.counts

    def contains(self, points: npt.ArrayLike) -> Any:
        """Whether each point lies in a voxel reached by some configuration.

        ``points`` (3,) gives a bool, (N, 3) a bool array (N,).

        Args:
            points: positions (3,) or (N, 3) in the map's frame, length units.
        """
        idx = self.voxel_index(points)
        flat = idx.reshape(-1, 3)
        inside = self._inside(flat)
        out = np.zeros(len(flat), dtype=bool)
        f = flat[inside]
        out[inside] = self.counts[f[:, 0], f[:, 1], f[:, 2]] > 0
        if idx.ndim == 1:
            return bool(out[0])
        return out.reshape(idx.shape[:-1])

    def _entries(self) -> dict[str, Any]:
        own: dict[str, Any] = {"counts": self.counts}
        if self.manipulability is not None:
            own["manipulability"] = self.manipulability
        if self.removed_in_collision:
            own["removed_in_collision"] = np.int64(self.removed_in_collision)
        return own

    @classmethod
    def _read(cls, f: MapFile) -> dict[str, Any]:
        return {
            "counts": f.array("counts", "iu", 3),
            "manipulability": (
                f.array("manipulability", "f", 3) if f.has("manipulability") else None
            ),
            "removed_in_collision": (
                int(f.array("removed_in_collision", "iu", 0))
                if f.has("removed_in_collision")
                else 0
            ),
        }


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
    scene: _core.Scene | None = None,
    self_collision: bool = False,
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
        step: grid step, as for :func:`arm5dof.workspace_grid`.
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
        scene: an :class:`arm5dof.Scene` of obstacles (in the arm's base frame
            here: the map is in that frame): only the configurations at which
            no link touches an obstacle count (the arm's collision shapes,
            :attr:`arm5dof.Arm.collisions`; meshes as convex hulls). ``None``
            (default): no obstacles.
        self_collision: also leave out the configurations at which two links
            touch (the pairs :meth:`arm5dof.Arm.in_collision` checks). Off by
            default. With either, the map states how many configurations it
            left out (``removed_in_collision``, ``collision_free_fraction``);
            the configurations counted are exactly those at which
            ``arm.in_collision(q, scene, self_collision=...)`` is false.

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
            than ``max_configurations`` (all before any work); ``client=``
            with a collision check (not supported on a cluster yet).
        MemoryLimitError: the voxel counters would exceed the budget.
    """
    return build_reachability_map(
        arm,
        step=step,
        samples=samples,
        voxel=voxel,
        seed=seed,
        manipulability=manipulability,
        degrees=degrees,
        include_upper=include_upper,
        memory_limit=memory_limit,
        max_configurations=max_configurations,
        client=client,
        piece=REACH_PIECE,
        progress=progress,
        scene=scene,
        self_collision=self_collision,
    )


def build_reachability_map(
    arm: _core.Arm,
    *,
    step: Step | None,
    samples: int | None,
    voxel: float,
    seed: int,
    manipulability: bool,
    degrees: bool,
    include_upper: bool,
    memory_limit: int | None,
    max_configurations: int | None,
    client: Any,
    piece: int,
    progress: ProgressArg,
    scene: _core.Scene | None = None,
    self_collision: bool = False,
) -> ReachabilityMap:
    """:func:`reachability_map` with the cluster's piece size ``piece``: the one
    place that checks the arguments and counts, here or on ``client``'s workers
    (:func:`arm5dof.distributed.reachability_map` calls it too)."""
    check_arm(arm)
    if (step is None) == (samples is None):
        raise InputError(
            "reachability_map: expected exactly one of step= (a joint grid) or "
            "samples= (random configurations), got " + ("both" if step is not None else "neither")
        )
    voxel = check_real("voxel", voxel, finite=False)  # its value is checked in the core
    manip = check_bool("manipulability", manipulability)
    budget = check_memory_limit(memory_limit)
    limit = check_max_configurations(max_configurations)
    piece = check_int("piece", piece, 1)
    collide = collision_args(scene, self_collision)
    if client is not None and (scene is not None or collide["self_collision"]):
        raise InputError(
            "reachability_map: scene= and self_collision=True do not run on a cluster "
            "(client=) yet; count here (client=None)"
        )
    if step is not None:
        guard = ("reachability_map", limit, 3e8)
        grid = build_grid(arm, step, include_upper, degrees, budget, guard)
        job = _Job(arm, (step, bool(include_upper), bool(degrees)), voxel, manip, budget, 0)
        count, source = grid.count, "grid " + "x".join(str(s) for s in grid.shape)
    else:
        grid = None
        count = check_int("samples", samples, 1)
        check_work("reachability_map", count, limit, "samples= asks for", 2e8, "fewer samples")
        seed = check_seed(seed)
        job = _Job(arm, None, voxel, manip, budget, seed)
        source = f"{count:,} samples, seed {seed}"
    with reporter(progress, desc="reachability_map", unit="cfg") as report:
        if client is not None:
            counts, base, best, total, removed = _on_cluster(
                client, job, grid, count, piece, report
            )
        elif grid is not None:
            counts, base, best, total, removed = _core.reach_grid(
                grid,
                voxel,
                manipulability=manip,
                memory_limit=budget,
                progress=report,
                arm=arm,
                **collide,
            )
        else:
            counts, base, best, total, removed = _core.reach_samples(
                arm,
                count,
                voxel,
                seed=seed,
                manipulability=manip,
                memory_limit=budget,
                progress=report,
                **collide,
            )
    return ReachabilityMap(
        counts,
        None,
        voxel,
        base=base,
        manipulability=best,
        total=total,
        length_unit=arm.length_unit,
        source=source,
        removed_in_collision=removed,
    )


@dataclass(frozen=True)
class _Job:
    """What every piece of a map on a cluster shares (sent once to the workers)."""

    arm: Any
    grid: tuple[Any, bool, bool] | None  # (step, include_upper, degrees), or samples
    voxel: float
    manipulability: bool
    memory_limit: int
    seed: int

    def opts(self) -> dict[str, Any]:
        opts: dict[str, Any] = {
            "manipulability": self.manipulability,
            "memory_limit": self.memory_limit,
        }
        if self.grid is None:
            opts["seed"] = self.seed
        return opts


def _run_piece(job: _Job, start: int, stop: int) -> tuple[Any, Any, Any, int, int]:
    """One piece on a worker: ``(counts, base, best or None, total, removed)``."""
    if job.grid is not None:
        step, include_upper, degrees = job.grid
        grid = build_grid(job.arm, step, include_upper, degrees, job.memory_limit)
        return _core.reach_grid_range(grid, job.voxel, start, stop, **job.opts())
    return _core.reach_samples_range(job.arm, job.voxel, start, stop, **job.opts())


def _on_cluster(
    client: Any, job: _Job, grid: Any, count: int, piece: int, report: Progress | None
) -> tuple[Any, Any, Any, int, int]:
    """The pieces' counts, merged here over the map's box: ``(counts, base, best,
    total, removed)`` as the core's local counting returns them."""
    if grid is not None:
        base, dims = _core.grid_frame(grid, job.voxel)
    else:
        base, dims = _core.arm_frame(job.arm, job.voxel)
    merged = _Sum(np.asarray(base, dtype=np.int64), tuple(int(d) for d in dims), job)

    def done(r: tuple[int, int], part: Any) -> None:
        merged.add(part)
        if report is not None:
            report(merged.total, count)

    run_pieces(client, _run_piece, job, pieces(count, piece), done, caller="reachability_map")
    return merged.result()


class _Sum:
    """The merged counts (added) and best manipulability (maximum) of the pieces,
    over the box every piece lies in."""

    def __init__(self, base: npt.NDArray[np.int64], shape: tuple[int, ...], job: _Job) -> None:
        needed = int(np.prod(shape)) * (16 if job.manipulability else 8)
        if needed > job.memory_limit:
            raise MemoryLimitError(
                f"reachability_map: merging the pieces over {shape[0]}x{shape[1]}x{shape[2]} "
                f"voxels needs {needed:,} bytes but the memory budget is "
                f"{job.memory_limit:,} bytes; use a larger voxel, or raise memory_limit"
            )
        self.base = base
        self.counts = np.zeros(shape, dtype=np.uint64)
        self.best = np.full(shape, np.nan) if job.manipulability else None
        self.total = 0

    def add(self, part: tuple[Any, Any, Any, int, int]) -> None:
        c, b, m, t, _ = part
        c = np.asarray(c)
        sl = place(self.base, self.counts.shape, b, c.shape, "reachability_map")
        self.counts[sl] += c.astype(np.uint64)
        if self.best is not None:
            self.best[sl] = np.fmax(self.best[sl], m)
        self.total += int(t)

    def result(self) -> tuple[Any, Any, Any, int, int]:
        """``(counts, base, best, total, removed)`` cropped to the occupied voxels,
        ``uint32`` counts unless more configurations were counted (as the local
        map); nothing is removed on a cluster."""
        sl, corner = occupied_box(self.counts > 0)
        counts = self.counts[sl]
        best = None if self.best is None else self.best[sl]
        if self.total <= np.iinfo(np.uint32).max:
            counts = counts.astype(np.uint32)
        return np.ascontiguousarray(counts), self.base + corner, best, self.total, 0
