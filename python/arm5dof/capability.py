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

import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from arm5dof import _core
from arm5dof._checks import check_int
from arm5dof._errors import InputError, InputTypeError
from arm5dof.workspace import _budget, _check_arm, _grid, lattice_index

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

Progress = Callable[[int, int], None]
#: Tool frame approach axes: name -> (column of the rotation, sign).
AXIS_COLUMNS = {
    "x": (0, 1.0),
    "y": (1, 1.0),
    "z": (2, 1.0),
    "-x": (0, -1.0),
    "-y": (1, -1.0),
    "-z": (2, -1.0),
}
_POPCOUNT = np.array([bin(i).count("1") for i in range(256)], dtype=np.uint8)


def fibonacci_directions(n: int) -> npt.NDArray[np.float64]:
    """``n`` near-uniform unit directions (n, 3) of the Fibonacci lattice:
    ``z_i = 1 - (2i+1)/n``, azimuth ``i`` times the golden angle."""
    return np.asarray(_core.fibonacci_directions(check_int("directions", n, 1)))


def _directions(directions: int | npt.ArrayLike) -> npt.NDArray[np.float64]:
    if isinstance(directions, (int, np.integer)) and not isinstance(directions, bool):
        return fibonacci_directions(int(directions))
    if isinstance(directions, bool):
        raise InputTypeError("directions: expected an int or a (D, 3) array, got a bool")
    d = np.array(directions, dtype=np.float64)
    if d.ndim != 2 or d.shape[1] != 3 or len(d) == 0:
        raise InputError(f"directions: expected an int or shape (D, 3), got shape {d.shape}")
    n = np.linalg.norm(d, axis=1)
    if not np.all(np.isfinite(n)) or np.any(np.abs(n - 1.0) > 1e-6):
        raise InputError("directions: expected unit vectors (norm 1 within 1e-6)")
    return d / n[:, None]


def _bits_count(bits: npt.NDArray[np.uint64]) -> npt.NDArray[np.int64]:
    """Number of set bits of every voxel of ``bits`` (..., W)."""
    lead = tuple(bits.shape)[:-1]
    by = bits.view(np.uint8).reshape(lead + (-1,))
    out = np.zeros(lead, dtype=np.int64)
    for k in range(by.shape[-1]):
        out += _POPCOUNT[by[..., k]]
    return out


class CapabilityMap:
    """Which approach directions reach every voxel; see :func:`capability_map`.

    Voxels lie on the lattice of multiples of ``voxel``, as for
    :class:`arm5dof.ReachabilityMap` (maps of the same voxel size align): voxel
    ``(i, j, k)`` spans ``origin + [i, i+1) * voxel`` (likewise j, k). The box is
    cropped to the voxels with at least one direction.

    Attributes:
        bits: (nx, ny, nz, W) uint64; direction ``j`` of a voxel is bit ``j % 64``
            of word ``j // 64``.
        directions: (D, 3) unit directions, in the arm's base frame.
        origin: (3,) lower corner of voxel (0, 0, 0), length units.
        voxel: edge length, length units.
        approach_axis: the tool frame axis binned, ``"z"`` (default), ``"-x"``, ...
        method: ``"sample"`` or ``"ik"``.
        total: configurations binned (sample) or voxel-direction pairs checked (ik).
        length_unit: the arm's length unit.
        source: how the map was made.
    """

    def __init__(
        self,
        bits: npt.NDArray[np.uint64],
        directions: npt.ArrayLike,
        origin: npt.ArrayLike,
        voxel: float,
        *,
        approach_axis: str = "z",
        method: str = "sample",
        total: int = 0,
        length_unit: str = "",
        source: str = "",
    ) -> None:
        bits = np.asarray(bits)
        d = np.asarray(directions, dtype=np.float64)
        if d.ndim != 2 or d.shape[1] != 3 or len(d) == 0:
            raise InputError(f"directions: expected shape (D, 3), got shape {d.shape}")
        words = -(-len(d) // 64)
        if bits.ndim != 4 or bits.dtype != np.uint64 or bits.shape[3] != words:
            raise InputError(
                f"bits: expected a (nx, ny, nz, {words}) uint64 array, got "
                f"{bits.shape} {bits.dtype}"
            )
        origin = np.asarray(origin, dtype=np.float64)
        if origin.shape != (3,) or not np.all(np.isfinite(origin)):
            raise InputError(f"origin: expected 3 finite numbers, got {origin!r}")
        if not (math.isfinite(voxel) and voxel > 0):
            raise InputError(f"voxel: expected a finite number > 0, got {voxel}")
        self.bits = bits
        self.directions = d
        self.origin = origin
        self.voxel = float(voxel)
        self.approach_axis = approach_axis
        self.method = method
        self.total = int(total)
        self.length_unit = length_unit
        self.source = source
        self._count: npt.NDArray[np.int64] | None = None

    @property
    def counts(self) -> npt.NDArray[np.int64]:
        """(nx, ny, nz) number of directions reached per voxel."""
        if self._count is None:
            self._count = _bits_count(self.bits)
        return self._count

    @property
    def index(self) -> npt.NDArray[np.float64]:
        """(nx, ny, nz) reachability index in [0, 1]: the fraction of directions
        reached in each voxel."""
        return self.counts / len(self.directions)

    @property
    def shape(self) -> tuple[int, int, int]:
        """Number of voxels along x, y, z."""
        nx, ny, nz = self.bits.shape[:3]
        return nx, ny, nz

    @property
    def occupied(self) -> int:
        """Number of voxels with at least one direction."""
        return int(np.count_nonzero(self.counts))

    def __repr__(self) -> str:
        nx, ny, nz = self.shape
        u = f" {self.length_unit}" if self.length_unit else ""
        occ = self.counts > 0
        mean = float(self.index[occ].mean()) if occ.any() else 0.0
        return (
            f"<CapabilityMap {nx}x{ny}x{nz} voxels of {self.voxel:g}{u} x "
            f"{len(self.directions)} directions ({self.approach_axis} axis), "
            f"{self.occupied:,} occupied, mean index {mean:.3f} ({self.method}: {self.source})>"
        )

    def volume(self) -> float:
        """Volume of the occupied voxels, ``occupied * voxel**3`` (length units^3)."""
        return self.occupied * self.voxel**3

    def bounds(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """The box spanned by the map's voxels: ``(lower (3,), upper (3,))``."""
        return self.origin.copy(), self.origin + self.voxel * np.array(self.shape)

    def centers(self, axis: int) -> npt.NDArray[np.float64]:
        """Voxel centres along ``axis``, length units.

        Args:
            axis: 0 = x, 1 = y, 2 = z.
        """
        return self.origin[axis] + self.voxel * (np.arange(self.shape[axis]) + 0.5)

    def voxel_index(self, points: npt.ArrayLike) -> npt.NDArray[np.int64]:
        """Integer voxel indices (..., 3) of ``points``; may be outside the box.

        Args:
            points: positions (..., 3) in the map's frame, length units.
        """
        return lattice_index(self.origin, self.voxel, points)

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
        dims = np.array(self.shape)
        inside = np.all((idx >= 0) & (idx < dims), axis=1)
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

    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes the map to a ``.npz`` file (numpy's format, no pickles).

        Args:
            path: the file to write.
        """
        np.savez_compressed(
            path,
            bits=self.bits,
            directions=self.directions,
            origin=self.origin,
            voxel=np.float64(self.voxel),
            approach_axis=np.str_(self.approach_axis),
            method=np.str_(self.method),
            total=np.uint64(self.total),
            length_unit=np.str_(self.length_unit),
            source=np.str_(self.source),
            format=np.str_("arm5dof.CapabilityMap/1"),
        )

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> CapabilityMap:
        """Reads a map written by :meth:`save`.

        Args:
            path: the ``.npz`` file.
        """
        with np.load(path, allow_pickle=False) as z:
            if "format" not in z or not str(z["format"]).startswith("arm5dof.CapabilityMap"):
                raise InputError(f"{os.fspath(path)}: not a CapabilityMap file")
            return cls(
                z["bits"],
                z["directions"],
                z["origin"],
                float(z["voxel"]),
                approach_axis=str(z["approach_axis"]),
                method=str(z["method"]),
                total=int(z["total"]),
                length_unit=str(z["length_unit"]),
                source=str(z["source"]),
            )


@dataclass(frozen=True)
class _Job:
    """What every piece of one map shares (pickled once per piece for Dask)."""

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

    def accumulator(self) -> Any:
        return _core.CapabilityAccumulator(
            list(self.base),
            list(self.dims),
            self.voxel,
            self.directions,
            approach_axis=self.approach_axis,
            per_thread=self.kind != "ik",
            memory_limit=self.memory_limit,
        )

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
        return _grid(self.arm, step, include_upper, degrees, self.memory_limit)


def _run_piece(job: _Job, start: int, stop: int) -> npt.NDArray[np.uint64]:
    """One piece on a (Dask) worker: fresh bits over the shared box."""
    acc = job.accumulator()
    job.add(acc, start, stop)
    return np.asarray(acc.finish())


def _pieces(count: int, size: int) -> list[tuple[int, int]]:
    return [(a, min(a + size, count)) for a in range(0, count, size)]


def _run(
    job: _Job,
    pieces: list[tuple[int, int]],
    client: Any,
    progress: Progress | None,
    grid: Any,
    weight: int,
) -> npt.NDArray[np.uint64]:
    """The merged bits of every piece, locally or on ``client``'s workers."""
    total = sum(b - a for a, b in pieces) * weight
    done = 0
    if client is None:
        acc = job.accumulator()
        for a, b in pieces:
            job.add(acc, a, b, grid)
            done += (b - a) * weight
            if progress is not None:
                progress(done, total)
        return np.asarray(acc.finish())
    from dask.distributed import as_completed

    shared = client.scatter(job, broadcast=True)
    futures = [client.submit(_run_piece, shared, a, b, pure=False) for a, b in pieces]
    size = {f.key: (b - a) * weight for f, (a, b) in zip(futures, pieces)}
    bits: npt.NDArray[np.uint64] | None = None
    for fut in as_completed(futures):
        part = fut.result()
        if bits is None:
            bits = part.copy()
        else:
            np.bitwise_or(bits, part, out=bits)
        done += size[fut.key]
        fut.release()
        if progress is not None:
            progress(done, total)
    assert bits is not None
    return bits


def _crop(
    bits: npt.NDArray[np.uint64], base: Sequence[int]
) -> tuple[npt.NDArray[np.uint64], npt.NDArray[np.int64]]:
    """``bits`` cropped to the voxels with a bit set, and the new lattice base."""
    occ = bits.any(axis=3)
    b = np.asarray(base, dtype=np.int64)
    if not occ.any():
        return bits[:1, :1, :1].copy(), b
    lo, hi = [], []
    for ax in range(3):
        others: Any = tuple(a for a in range(3) if a != ax)
        nz = np.flatnonzero(occ.any(axis=others))
        lo.append(int(nz[0]))
        hi.append(int(nz[-1]) + 1)
    out = np.ascontiguousarray(bits[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]])
    return out, b + np.array(lo)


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
    memory_limit: int | None = None,
    progress: Progress | None = None,
) -> CapabilityMap:
    """Which approach directions the tool reaches in every voxel.

    Args:
        arm: the arm; joints need finite limits.
        voxel: voxel edge, length units (> 0).
        directions: the number of Fibonacci-lattice directions (default 200), or
            explicit unit directions (D, 3) in the base frame.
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
            every core.
        approach_axis: the tool frame axis that approaches: ``"z"`` (default),
            ``"x"``, ``"y"``, ``"-x"``, ``"-y"``, ``"-z"``.
        degrees: ``step`` in degrees for revolute joints (as
            :func:`arm5dof.workspace_grid`).
        include_upper: with ``step``: also the upper limits (as
            :func:`arm5dof.workspace_grid`).
        restarts, tol, orientation_tol, max_iter: IK options of ``method="ik"``.
        memory_limit: budget in bytes for the bits (one array per thread for the
            sample method, on each worker); default 80 % of the available memory.
            Checked before allocating.
        progress: called as ``progress(done, total)`` after every piece (units:
            configurations, or voxel-direction checks).

    Returns:
        A :class:`CapabilityMap`, cropped to the voxels with a direction.

    Raises:
        InputError: bad arguments (before any work).
        MemoryLimitError: the bits would exceed the budget (before allocating).
    """
    _check_arm(arm)
    if method not in ("sample", "ik"):
        raise InputError(f"method: expected 'sample' or 'ik', got {method!r}")
    if approach_axis not in AXIS_COLUMNS:
        raise InputError(
            f"approach_axis: expected one of {tuple(AXIS_COLUMNS)}, got {approach_axis!r}"
        )
    if isinstance(voxel, (bool, np.bool_)) or not isinstance(voxel, (int, float, np.number)):
        raise InputTypeError(f"voxel: expected a number > 0, got {voxel!r}")
    voxel = float(voxel)
    if not (math.isfinite(voxel) and voxel > 0):
        raise InputError(f"voxel: expected a finite number > 0, got {voxel}")
    seed = check_int("seed", seed, 0)
    if seed >= 2**64:
        raise InputError(f"seed: expected an int below 2**64, got {seed}")
    d = _directions(directions)
    budget = _budget(memory_limit)

    def make(kind: str, frame: Any, **extra: Any) -> _Job:
        base, dims = frame
        common = (voxel, d, approach_axis, budget, seed)
        return _Job(arm, kind, tuple(base), tuple(dims), *common, **extra)

    grid = None
    if method == "ik":
        if step is not None or samples is not None:
            raise InputError("method='ik' checks voxel centres; step= and samples= do not apply")
        opts = (
            ("restarts", check_int("restarts", restarts, 0)),
            ("max_iter", check_int("max_iter", max_iter, 1)),
            ("tol", float(tol)),
            ("orientation_tol", float(orientation_tol)),
            ("seed", seed),
        )
        job = make("ik", _core.arm_frame(arm, voxel), ik=opts)
        nvox = int(np.prod(job.dims))
        nz = job.dims[2]
        pieces = _pieces(nvox, nz * max(IK_PIECE_ROWS, IK_PIECE // (len(d) * nz)))
        weight = len(d)
        source = f"ik, {restarts} restarts"
    elif step is not None:
        if samples is not None:
            raise InputError("capability_map: expected one of step= or samples=, got both")
        grid = _grid(arm, step, include_upper, degrees, budget)
        grid_args = (step, bool(include_upper), bool(degrees))
        job = make("grid", _core.grid_frame(grid, voxel), grid=grid_args)
        pieces = _pieces(grid.count, GRID_PIECE)
        weight = 1
        source = "grid " + "x".join(str(s) for s in grid.shape)
    else:
        n = DEFAULT_SAMPLES if samples is None else check_int("samples", samples, 1)
        job = make("samples", _core.arm_frame(arm, voxel))
        pieces = _pieces(n, SAMPLE_PIECE)
        weight = 1
        source = f"{n:,} samples, seed {seed}"
    bits = _run(job, pieces, client, progress, grid, weight)
    bits, new_base = _crop(bits.reshape(job.dims + (-1,)), job.base)
    return CapabilityMap(
        bits,
        d,
        new_base * voxel,
        voxel,
        approach_axis=approach_axis,
        method=method,
        total=sum(b - a for a, b in pieces) * weight,
        length_unit=arm.length_unit,
        source=source,
    )
