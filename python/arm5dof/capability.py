"""Capability maps: from which directions the tool can approach every voxel.

A reachability map says *where* the tool can be; a capability map (Zacharias,
Borst & Hirzinger, IROS 2007) says *how*: for every voxel, which of a near-uniform
set of unit directions (the Fibonacci lattice, :attr:`CapabilityMap.directions`)
the tool's approach axis (the tool frame's z axis by default) reaches there. The
reachability index of a voxel is the fraction of directions reached.

* ``method="sample"`` bins the tool position and approach axis of grid
  configurations (``step=``) or random samples of the joint box (``samples=``): fast,
  a lower bound (every set bit is reached by a configuration inside the limits).
* ``method="ik"`` checks every voxel centre x direction with the bounded IK, the
  position and the approach axis constrained and the roll about it free (the
  per-pose method of Zacharias et al. and ROS's Reuleaux).

The map is one bit per voxel x direction, in memory independent of the number of
samples; the work is split into pieces (grid ranges, sample ranges, voxel blocks)
whose bits merge by OR, run here on every core or on a Dask cluster
(``client=``) with the same result bit for bit. Units: lengths in the arm's unit.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from arm5dof import _core
from arm5dof._cluster import pieces, run_pieces
from arm5dof._errors import InputError, InputTypeError
from arm5dof._mapfile import MapFile
from arm5dof._progress import Progress, ProgressArg, reporter
from arm5dof._validate import (
    as_float_array,
    check_arm,
    check_bool,
    check_choice,
    check_int,
    check_max_configurations,
    check_memory_limit,
    check_real,
    check_seed,
    check_work,
)
from arm5dof._voxels import VoxelMap
from arm5dof.collide import collision_args
from arm5dof.workspace.grid import build_grid

__all__ = ["CapabilityMap", "capability_map", "fibonacci_directions"]

#: Default number of directions (Reuleaux stores ~50 per sphere).
DEFAULT_DIRECTIONS = 200
#: Default number of random samples of ``method="sample"``.
DEFAULT_SAMPLES = 10**7
#: Random samples per piece (about 0.2 s of work on 2 cores).
SAMPLE_PIECE = 1 << 21
#: Grid configurations per piece (about 0.2 s of work on 2 cores).
GRID_PIECE = 1 << 24
#: IK checks (voxels x directions) per piece, a few seconds on 2 cores; pieces
#: are whole rows of voxels along z (the IK method's unit of work), at least
#: :data:`IK_PIECE_ROWS`.
IK_PIECE = 1 << 18
IK_PIECE_ROWS = 4
#: Default ``max_configurations``: about a quarter of an hour of binning at the
#: ~1e7 samples/s of 2 cores (grids bin faster).
DEFAULT_MAX_CONFIGURATIONS = 10**10
#: Default ``max_pairs`` of ``method="ik"``: about a quarter of an hour at the
#: ~1e5 voxel-direction checks/s of 2 cores.
DEFAULT_MAX_PAIRS = 10**8

#: Tool frame approach axes: name -> (column of the rotation, sign).
AXIS_COLUMNS = {
    "x": (0, 1.0),
    "y": (1, 1.0),
    "z": (2, 1.0),
    "-x": (0, -1.0),
    "-y": (1, -1.0),
    "-z": (2, -1.0),
}
METHODS = ("sample", "ik")
_POPCOUNT = np.array([bin(i).count("1") for i in range(256)], dtype=np.uint8)


def approach_axis_name(axis: Any) -> str:
    """The tool axis ``axis`` by its name in :data:`AXIS_COLUMNS`: ``"+x"`` is ``"x"``
    (the core reads both), ``"-x"`` stays; anything else is an :class:`InputError`."""
    plus = isinstance(axis, str) and axis in ("+x", "+y", "+z")
    return check_choice("approach_axis", axis[1:] if plus else axis, AXIS_COLUMNS)


def fibonacci_directions(n: int) -> npt.NDArray[np.float64]:
    """``n`` near-uniform unit directions (n, 3) of the Fibonacci lattice:
    ``z_i = 1 - (2i+1)/n``, azimuth ``i`` times the golden angle (1 <= n <= 20000)."""
    return np.asarray(_core.fibonacci_directions(n))


def _directions(
    directions: int | npt.ArrayLike, *, normalize: bool = True
) -> npt.NDArray[np.float64]:
    """``directions`` Fibonacci directions for an int, else the (D, 3) unit vectors
    given (norm 1 within 1e-6), rescaled to norm 1 when ``normalize``."""
    if isinstance(directions, (int, np.integer)) and not isinstance(directions, bool):
        return fibonacci_directions(int(directions))
    if isinstance(directions, (bool, np.bool_)):
        raise InputTypeError("directions: expected an int or a (D, 3) array, got a bool")
    d = as_float_array(directions, "directions")  # refuses bools and strings, as the core
    if d.ndim != 2 or d.shape[1] != 3 or len(d) == 0:
        raise InputError(f"directions: expected an int or shape (D, 3), got shape {d.shape}")
    n = np.linalg.norm(d, axis=1)
    if not np.all(np.isfinite(n)) or np.any(np.abs(n - 1.0) > 1e-6):
        raise InputError("directions: expected finite unit vectors (norm 1 within 1e-6)")
    return d / n[:, None] if normalize else d


def _bits_count(bits: npt.NDArray[np.uint64]) -> npt.NDArray[np.int64]:
    """Number of set bits of every voxel of ``bits`` (..., W)."""
    lead = tuple(bits.shape)[:-1]
    by = bits.view(np.uint8).reshape(lead + (-1,))
    out = np.zeros(lead, dtype=np.int64)
    for k in range(by.shape[-1]):
        out += _POPCOUNT[by[..., k]]
    return out


class CapabilityMap(VoxelMap):
    """Which approach directions reach every voxel; see :func:`capability_map`.

    Voxels lie on the lattice of multiples of ``voxel``, as for
    :class:`arm5dof.ReachabilityMap` (maps of the same voxel size align): voxel
    ``(i, j, k)`` is lattice voxel ``base + (i, j, k)`` and spans
    ``origin + [i, i+1) * voxel`` (likewise j, k). The box is cropped to the
    voxels with at least one direction, so it also holds voxels with none
    (around and between the reached ones).

    Build one from ``base`` (integers, as :func:`capability_map` does) or from
    ``origin``, which must then be a lattice point.

    Attributes:
        bits: (nx, ny, nz, W) uint64; direction ``j`` of a voxel is bit ``j % 64``
            of word ``j // 64``.
        directions: (D, 3) unit directions, in the arm's base frame.
        base: (3,) int64 lattice index of voxel (0, 0, 0).
        origin: (3,) lower corner of voxel (0, 0, 0), ``base * voxel``, length units.
        voxel: edge length, length units.
        approach_axis: the tool frame axis binned, ``"z"`` (default), ``"-x"``, ...
        method: ``"sample"`` or ``"ik"``.
        total: configurations binned (sample) or voxel-direction pairs checked (ik).
        removed_in_collision: with a collision check (``scene=``,
            ``self_collision=True``), the configurations left out because the
            arm collides there: grid points or samples, or for the IK method
            the colliding solutions found (their pairs stay unclaimed unless a
            collision-free solution is found too); 0 otherwise.
        collision_free_fraction: the fraction of the configurations considered
            that count: ``1 - removed_in_collision / total`` for the sample
            method; for the IK method, of the solutions found (claimed pairs
            and colliding solutions). 1.0 without a collision check.
        length_unit: the arm's length unit.
        source: how the map was made.
    """

    KIND = "CapabilityMap"

    def __init__(
        self,
        bits: npt.NDArray[np.uint64],
        directions: npt.ArrayLike,
        origin: npt.ArrayLike | None,
        voxel: float,
        *,
        base: npt.ArrayLike | None = None,
        approach_axis: str = "z",
        method: str = "sample",
        total: int = 0,
        length_unit: str = "",
        source: str = "",
        removed_in_collision: int = 0,
    ) -> None:
        d = _directions(directions, normalize=False)
        bits = np.ascontiguousarray(bits)
        words = -(-len(d) // 64)
        if bits.ndim != 4 or bits.dtype != np.uint64 or bits.shape[3] != words:
            raise InputError(
                f"bits: expected a (nx, ny, nz, {words}) uint64 array, got "
                f"{bits.shape} {bits.dtype}"
            )
        self._set_box(origin, voxel, base, length_unit, source)
        self.bits = bits
        self.directions = d
        self.approach_axis = approach_axis_name(approach_axis)
        self.method = check_choice("method", method, METHODS)
        self.total = check_int("total", total, 0)
        self.removed_in_collision = check_int("removed_in_collision", removed_in_collision, 0)
        self._count: npt.NDArray[np.int64] | None = None

    @property
    def collision_free_fraction(self) -> float:
        """The fraction of the configurations considered that count (see the
        class's attributes; 1.0 without a collision check)."""
        removed = self.removed_in_collision
        seen = int(self.counts.sum()) + removed if self.method == "ik" else self.total
        return 1.0 - removed / seen if seen else 1.0

    @property
    def counts(self) -> npt.NDArray[np.int64]:
        """(nx, ny, nz) number of directions reached per voxel."""
        if self._count is None:
            self._count = _bits_count(self.bits)
        return self._count

    @property
    def index(self) -> npt.NDArray[np.float64]:
        """(nx, ny, nz) reachability index in [0, 1]: the fraction of directions
        reached in each voxel of the box, 0 in the box's empty voxels (so
        ``index.mean()`` averages over the whole box; :attr:`mean_index` over the
        occupied voxels only)."""
        return self.counts / len(self.directions)

    @property
    def mean_index(self) -> float:
        """The mean reachability index over the occupied voxels (those with at
        least one direction; 0 for a map without any): the figure the repr
        shows."""
        occ = self.counts > 0
        return float(self.index[occ].mean()) if occ.any() else 0.0

    def __repr__(self) -> str:
        removed = ""
        if self.removed_in_collision:
            removed = (
                f", {self.removed_in_collision:,} removed in collision "
                f"(collision_free_fraction={self.collision_free_fraction:.4f})"
            )
        return (
            f"<CapabilityMap {self._box_text()} x {len(self.directions)} directions "
            f"({self.approach_axis} axis), {self.occupied:,} occupied, mean index "
            f"{self.mean_index:.3f} over the occupied voxels{removed} "
            f"({self.method}: {self.source})>"
        )

    def _cells(self) -> npt.NDArray[Any]:
        return self.bits

    def _occupancy(self) -> npt.NDArray[Any]:
        return self.counts

    def nearest_direction(self, approach: npt.ArrayLike) -> npt.NDArray[np.int64]:
        """Index of the nearest direction (largest dot product) of every approach
        vector, shape (...).

        Args:
            approach: approach vectors (..., 3), non-zero; need not be unit length.
        """
        a = np.asarray(approach, dtype=np.float64)
        if a.shape[-1:] != (3,):
            raise InputError(f"approach: expected shape (3,) or (N, 3), got shape {a.shape}")
        idx = _core.nearest_directions(self.directions, a.reshape(-1, 3))
        return np.asarray(idx).reshape(a.shape[:-1])

    def reachable(self, points: npt.ArrayLike, approach: npt.ArrayLike) -> Any:
        """Whether the map holds the voxel of each point with the direction nearest
        its approach vector.

        ``points`` (3,) and ``approach`` (3,) give a bool; (N, 3) and (N, 3) (or
        one of them (3,), broadcast) a bool array (N,). Points outside the box are
        not reachable.

        Args:
            points: positions (3,) or (N, 3) in the map's frame, length units.
            approach: approach vectors (3,) or (N, 3), non-zero.
        """
        p = np.asarray(points, dtype=np.float64)
        a = np.asarray(approach, dtype=np.float64)
        single = p.ndim == 1 and a.ndim == 1
        try:
            p, a = np.broadcast_arrays(np.atleast_2d(p), np.atleast_2d(a))
        except ValueError:
            raise InputError(
                f"points, approach: expected matching shapes (N, 3), got {np.shape(points)} "
                f"and {np.shape(approach)}"
            ) from None
        idx = self.voxel_index(p)
        j = self.nearest_direction(a)
        inside = self._inside(idx)
        out = np.zeros(len(idx), dtype=bool)
        f = idx[inside]
        jj = j[inside]
        words = self.bits[f[:, 0], f[:, 1], f[:, 2], jj // 64]
        out[inside] = (words >> (jj % 64).astype(np.uint64)) & np.uint64(1) != 0
        return bool(out[0]) if single else out

    def directions_at(self, point: npt.ArrayLike) -> npt.NDArray[np.bool_]:
        """(D,) whether each direction is reached in the voxel of ``point``.

        Args:
            point: a position (3,) in the map's frame, length units.
        """
        i, j, k = (int(v) for v in self.voxel_index(point))
        out = np.zeros(len(self.directions), dtype=bool)
        if all(0 <= v < n for v, n in zip((i, j, k), self.shape)):
            w = self.bits[i, j, k]
            d = np.arange(len(self.directions))
            out = (w[d // 64] >> (d % 64).astype(np.uint64)) & np.uint64(1) != 0
        return out

    def _entries(self) -> dict[str, Any]:
        return {
            "bits": self.bits,
            "directions": self.directions,
            "approach_axis": np.str_(self.approach_axis),
            "method": np.str_(self.method),
            **(
                {"removed_in_collision": np.int64(self.removed_in_collision)}
                if self.removed_in_collision
                else {}
            ),
        }

    @classmethod
    def _read(cls, f: MapFile) -> dict[str, Any]:
        return {
            "bits": f.array("bits", "u", 4),
            "directions": f.array("directions", "f", 2),
            "approach_axis": f.text("approach_axis"),
            "method": f.text("method"),
            "removed_in_collision": (
                int(f.array("removed_in_collision", "iu", 0))
                if f.has("removed_in_collision")
                else 0
            ),
        }


@dataclass(frozen=True)
class _Job:
    """What every piece of one map shares (sent once to each Dask worker)."""

    arm: Any
    kind: str  # "grid", "samples" or "ik"
    base: tuple[int, ...]
    dims: tuple[int, ...]
    voxel: float
    directions: npt.NDArray[np.float64]
    approach_axis: str
    memory_limit: int
    seed: int = 0
    grid: tuple[Any, bool, bool] | None = None  # (step, include_upper, degrees)
    ik: tuple[tuple[str, Any], ...] = ()
    scene: Any = None
    self_collision: bool = False

    def accumulator(self, per_thread: bool) -> Any:
        """Empty bits over the map's box (the core checks the memory first),
        with the map's collision filter."""
        acc = _core.CapabilityAccumulator(
            list(self.base),
            list(self.dims),
            self.voxel,
            self.directions,
            approach_axis=self.approach_axis,
            per_thread=per_thread,
            memory_limit=self.memory_limit,
        )
        if self.scene is not None or self.self_collision:
            acc.set_filter(self.arm, self.scene, self_collision=self.self_collision)
        return acc

    def add(self, acc: Any, start: int, stop: int, grid: Any = None) -> None:
        if self.kind == "grid":
            acc.add_grid(grid if grid is not None else self.make_grid(), start, stop)
        elif self.kind == "samples":
            acc.add_samples(self.arm, start, stop, seed=self.seed)
        else:
            acc.add_ik(self.arm, start, stop, **dict(self.ik))

    def make_grid(self) -> Any:
        assert self.grid is not None
        step, include_upper, degrees = self.grid
        return build_grid(self.arm, step, include_upper, degrees, self.memory_limit)


def _run_piece(job: _Job, start: int, stop: int) -> npt.NDArray[np.uint64]:
    """One piece on a (Dask) worker: fresh bits over the shared box."""
    acc = job.accumulator(per_thread=job.kind != "ik")
    job.add(acc, start, stop)
    return np.asarray(acc.finish())


def _run(
    job: _Job,
    ranges: Iterable[tuple[int, int]],
    total: int,
    client: Any,
    report: Progress | None,
    grid: Any,
    weight: int,
) -> tuple[npt.NDArray[np.uint64], Any, int]:
    """The merged bits of every piece of ``ranges`` (``total`` units of work in all), locally
    or on ``client``'s workers, cropped to the voxels with a direction, the
    cropped box's lattice base and the configurations removed in collision."""
    # Locally the sampling methods keep a bit array per thread; a cluster's
    # pieces are merged into one. Either way the core checks the memory here,
    # before any piece runs.
    acc = job.accumulator(per_thread=client is None and job.kind != "ik")
    done = 0

    def merged(piece: tuple[int, int], bits: Any = None) -> None:
        nonlocal done
        a, b = piece
        if bits is not None:
            # Dask may hand back an unaligned view of its receive buffer.
            bits = np.require(bits, np.uint64, ["C_CONTIGUOUS", "ALIGNED"])
            acc.or_bits(bits, (b - a) * weight)
        done += (b - a) * weight
        if report is not None:
            report(done, total)

    if client is None:
        for a, b in ranges:
            job.add(acc, a, b, grid)
            merged((a, b))
    else:
        run_pieces(client, _run_piece, job, ranges, merged, caller="capability_map")
    removed = acc.removed
    bits, base = acc.finish_cropped()
    return np.asarray(bits), base, removed


def capability_map(
    arm: _core.Arm,
    *,
    voxel: float,
    directions: int | npt.ArrayLike = DEFAULT_DIRECTIONS,
    samples: int | None = None,
    step: Any = None,
    method: str = "sample",
    seed: int = 0,
    client: Any = None,
    approach_axis: str = "z",
    degrees: bool = False,
    include_upper: bool = False,
    restarts: int = 10,
    tol: float = 1e-6,
    orientation_tol: float = 1e-6,
    max_iter: int = 100,
    ik_method: Literal["numeric", "analytic", "auto"] = "auto",
    memory_limit: int | None = None,
    max_configurations: int | None = DEFAULT_MAX_CONFIGURATIONS,
    max_pairs: int | None = DEFAULT_MAX_PAIRS,
    progress: ProgressArg = None,
    scene: _core.Scene | None = None,
    self_collision: bool = False,
) -> CapabilityMap:
    """Which approach directions the tool reaches in every voxel.

    Args:
        arm: the arm; joints need finite limits.
        voxel: voxel edge, length units (> 0). Any size works: the voxels are
            those of the lattice of multiples of ``voxel``.
        directions: the number of Fibonacci-lattice directions (default 200,
            at most 20000), or explicit unit directions (D, 3) in the base frame.
        samples: ``method="sample"``: this many random configurations of the joint
            box (stream ``seed``, as :func:`arm5dof.reachability_map`). Default
            10**7 when ``step`` is not given either.
        step: ``method="sample"``: every configuration of this joint grid instead
            (as :func:`arm5dof.workspace_grid`, with ``degrees`` and ``include_upper``).
        method: ``"sample"`` (bin configurations; a lower bound) or ``"ik"``
            (check every voxel centre x direction with the bounded IK; exact per
            pose up to the solver: position within ``tol``, approach axis within
            ``orientation_tol`` radians, roll free). Rows of voxels along z are
            solved in parallel, each voxel from its row neighbour's solutions
            and each direction from its solved neighbour directions (flood
            fill); what that does not reach is solved from the centre's
            position solution with ``restarts`` random restarts where the pair
            borders reached ones (fewer, or none, inside unreached regions; see
            the capability guide).
        seed: random stream of ``samples`` and of the IK restarts (int >= 0).
        client: a ``dask.distributed.Client``: run the pieces on its workers
            (the result equals the local one bit for bit); ``None`` runs here on
            every core. A piece lost with a worker is run again; one that keeps
            failing stops the call with an :class:`arm5dof.Arm5dofError`.
        approach_axis: the tool frame axis that approaches: ``"z"`` (default),
            ``"x"``, ``"y"``, ``"-x"``, ``"-y"``, ``"-z"`` (``"+x"`` is ``"x"``).
        degrees: ``step`` of revolute joints in degrees.
        include_upper: the grid of ``step`` also takes every upper limit.
        restarts: ``method="ik"``: random restarts of a pair at the boundary of
            what was reached (int >= 0).
        tol: ``method="ik"``: position tolerance, length units (> 0).
        orientation_tol: ``method="ik"``: approach-axis tolerance, radians (> 0).
        max_iter: ``method="ik"``: iterations per attempt (int >= 1).
        ik_method: ``method="ik"``: the IK solver, as ``Arm.ik``'s ``method``:
            ``"auto"`` (default) solves every pair in closed form when the arm
            has a decomposition whose last joint turns about the approach axis
            (see ``Arm.ik_method``): every branch is enumerated, so a pair with
            no in-limit branch is unreachable and needs no restarts; otherwise
            the flood fill above runs, closed form first where the arm has one.
            ``"numeric"``: the bounded solver only; ``"analytic"``: the closed
            form only.
        memory_limit: budget in bytes for the bits (one array per thread for the
            sample method, on each worker); default
            :func:`arm5dof.workspace.memory_budget`. Checked before allocating.
        max_configurations: ``method="sample"``: refuse, before any work, more
            configurations than this (default 10**10, about a quarter of an hour
            on 2 cores); ``None`` removes the guard.
        max_pairs: ``method="ik"``: refuse, before any work, more voxel x
            direction checks than this (each an IK solve; default 10**8, about a
            quarter of an hour on 2 cores); ``None`` removes the guard.
        progress: ``True`` draws a progress bar (tqdm, on stderr); a callable is
            called as ``progress(done, total)`` after every piece (units:
            configurations, or voxel-direction checks; a piece is about 0.2 s of
            work, a few seconds for the IK method); ``None`` (default) is
            silent. Ctrl-C stops a running map.
        scene: an :class:`arm5dof.Scene` of obstacles (in the arm's base
            frame): only collision-free configurations count (the arm's
            collision shapes, meshes as convex hulls): grid points and samples
            at which a link touches an obstacle set no bit, and an IK solution
            that collides claims no pair (another start of the flood may still
            find a collision-free one; the IK's own restarts stop at the first
            solution, colliding or not). ``None`` (default): no obstacles.
        self_collision: also leave out configurations at which two links
            touch. With either, the map states what it removed
            (``removed_in_collision``, ``collision_free_fraction``). Not on a
            cluster (``client=``) yet.

    Returns:
        A :class:`CapabilityMap`, cropped to the voxels with a direction.

    Raises:
        InputError: bad arguments, or more work than ``max_configurations`` /
            ``max_pairs`` (before any work).
        InputTypeError: an argument of the wrong type (a bool or a string for a
            number, say).
        MemoryLimitError: the bits (or the IK method's scratch) would exceed the
            budget (before allocating).
        Arm5dofError: a piece failed on the cluster (``client=``) after its
            retries.
    """
    check_arm(arm)
    method = check_choice("method", method, METHODS)
    approach_axis = approach_axis_name(approach_axis)
    voxel = check_real(
        "voxel", voxel, finite=False
    )  # its value is checked in the core (arm_frame, grid_frame)
    seed = check_seed(seed)
    degrees, include_upper = (
        check_bool("degrees", degrees),
        check_bool("include_upper", include_upper),
    )
    d = _directions(directions)
    budget = check_memory_limit(memory_limit)
    collide = collision_args(scene, self_collision)
    if client is not None and (scene is not None or collide["self_collision"]):
        raise InputError(
            "capability_map: scene= and self_collision=True do not run on a cluster "
            "(client=) yet; build the map here (client=None)"
        )

    def make(kind: str, frame: Any, **extra: Any) -> _Job:
        base, dims = frame
        common = (voxel, d, approach_axis, budget, seed)
        job = _Job(arm, kind, tuple(base), tuple(dims), *common, **extra)
        return dataclasses.replace(
            job, scene=collide["scene"], self_collision=collide["self_collision"]
        )

    grid = None
    if method == "ik":
        if step is not None or samples is not None:
            raise InputError("method='ik' checks voxel centres; step= and samples= do not apply")
        opts = (
            ("restarts", restarts),
            ("max_iter", max_iter),
            ("tol", tol),
            ("orientation_tol", orientation_tol),
            ("seed", seed),
            ("ik_method", ik_method),
        )
        _core.check_ik_options(
            restarts=restarts,
            max_iter=max_iter,
            tol=tol,
            orientation_tol=orientation_tol,
            ik_method=ik_method,
            arm=arm,
        )
        limit = None if max_pairs is None else check_int("max_pairs", max_pairs, 1)
        job = make("ik", _core.arm_frame(arm, voxel), ik=opts)
        nvox = math.prod(job.dims)
        if limit is not None and nvox * len(d) > limit:
            raise InputError(
                f"capability_map: method='ik' would check {nvox:,} voxels x {len(d)} "
                f"directions = {nvox * len(d):.3g} pairs (each an IK solve), more than "
                f"max_pairs={limit:.3g} (about {nvox * len(d) / 1e5 / 3600:.3g} h at the ~1e5 "
                "pairs/s of 2 cores); use a larger voxel or fewer directions, or raise "
                "max_pairs (None removes the guard)"
            )
        nz = job.dims[2]
        count, size = nvox, nz * max(IK_PIECE_ROWS, IK_PIECE // (len(d) * nz))
        weight = len(d)
        source = f"ik ({ik_method}), {restarts} restarts"
    else:
        limit = check_max_configurations(max_configurations)
        if step is not None:
            if samples is not None:
                raise InputError("capability_map: expected one of step= or samples=, got both")
            guard = ("capability_map", limit, 8e7)
            grid = build_grid(arm, step, include_upper, degrees, budget, guard)
            job = make("grid", _core.grid_frame(grid, voxel), grid=(step, include_upper, degrees))
            count, size = grid.count, GRID_PIECE
            source = "grid " + "x".join(str(s) for s in grid.shape)
        else:
            n = DEFAULT_SAMPLES if samples is None else check_int("samples", samples, 1)
            check_work("capability_map", n, limit, "samples= asks for", 1e7, "fewer samples")
            job = make("samples", _core.arm_frame(arm, voxel))
            count, size = n, SAMPLE_PIECE
            source = f"{n:,} samples, seed {seed}"
        weight = 1
    unit = "pair" if method == "ik" else "cfg"
    with reporter(progress, desc="capability_map", unit=unit) as report:
        bits, new_base, removed = _run(
            job, pieces(count, size), count * weight, client, report, grid, weight
        )
    return CapabilityMap(
        bits,
        d,
        None,
        voxel,
        base=new_base,
        approach_axis=approach_axis,
        method=method,
        total=count * weight,
        length_unit=arm.length_unit,
        source=source,
        removed_in_collision=removed,
    )
