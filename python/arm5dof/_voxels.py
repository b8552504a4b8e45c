"""The voxel lattice that every map (reachability, capability) shares, and the map
base class: box, queries, cropping, merging, files.

A point ``p`` lies in lattice voxel ``floor(p * (1 / voxel))`` (componentwise), the
expression of the Rust counters. A map is a box of lattice voxels: its voxel
``(i, j, k)`` is lattice voxel ``base + (i, j, k)``, an integer ``base`` computed
once by the core and carried as integers; its lower corner ``origin`` is
``base * voxel``, for display and plotting only.
"""

from __future__ import annotations

import math
import os
from typing import Any, ClassVar, TypeVar

import numpy as np
import numpy.typing as npt

from arm5dof._errors import Arm5dofError, InputError, InputTypeError
from arm5dof._mapfile import MapFile

__all__ = ["VoxelMap", "lattice", "lattice_index", "occupied_box", "place"]

#: How far ``origin / voxel`` may be from an integer for ``origin`` to name a
#: lattice point (``base * voxel`` rounds by far less).
ORIGIN_TOL = 1e-6


def _voxel(voxel: Any) -> float:
    if isinstance(voxel, (bool, np.bool_)) or not isinstance(voxel, (int, float, np.number)):
        raise InputTypeError(f"voxel: expected a number > 0, got {type(voxel).__name__}")
    v = float(voxel)
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"voxel: expected a finite number > 0, got {v}")
    return v


def lattice(
    origin: npt.ArrayLike | None, voxel: Any, base: npt.ArrayLike | None
) -> tuple[npt.NDArray[np.float64], float, npt.NDArray[np.int64]]:
    """``(origin (3,), voxel, base (3,) int64)`` of a map's box, from its integer
    ``base`` (what the core returns) or else from ``origin``, which must then be
    a lattice point (a multiple of ``voxel``, to rounding)."""
    v = _voxel(voxel)
    if base is not None:
        b = np.asarray(base)
        if b.shape != (3,) or b.dtype.kind not in "iu":
            raise InputError(f"base: expected 3 integers (lattice indices), got {b!r}")
        b = b.astype(np.int64)
        if origin is not None and not np.allclose(origin, b * v, rtol=0, atol=ORIGIN_TOL * v):
            raise InputError(f"origin, base: origin {origin!r} is not base * voxel = {b * v!r}")
        return b * v, v, b
    if origin is None:
        raise InputError("origin: expected the lower corner of voxel (0, 0, 0) or a base")
    o = np.asarray(origin, dtype=np.float64)
    if o.shape != (3,) or not np.all(np.isfinite(o)):
        raise InputError(f"origin: expected 3 finite numbers, got {origin!r}")
    k = o / v
    b = np.round(k)
    if np.any(np.abs(k - b) > ORIGIN_TOL) or np.any(np.abs(b) > 1e15):
        raise InputError(
            f"origin: expected a lattice point (each coordinate a multiple of voxel {v:g}), "
            f"got {o.tolist()}"
        )
    b = b.astype(np.int64)
    return b * v, v, b


def lattice_index(
    base: npt.NDArray[np.int64], voxel: float, points: npt.ArrayLike
) -> npt.NDArray[np.int64]:
    """Voxel indices (..., 3) of ``points`` (..., 3) in the box whose voxel
    (0, 0, 0) is lattice voxel ``base``: ``floor(p * (1 / voxel)) - base``; they
    may lie outside the box."""
    p = np.asarray(points, dtype=np.float64)
    if p.shape[-1:] != (3,):
        raise InputError(f"points: expected shape (3,) or (N, 3), got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise InputError("points: expected finite numbers, got NaN or inf")
    return np.floor(p * (1.0 / voxel)).astype(np.int64) - base


def occupied_box(occupied: npt.NDArray[np.bool_]) -> tuple[tuple[slice, slice, slice], Any]:
    """The smallest box holding every ``True`` voxel of ``occupied`` (nx, ny, nz):
    its slices and its lower corner (3,) in the array; the voxel (0, 0, 0) alone
    when none is."""
    if not occupied.any():
        return (slice(0, 1), slice(0, 1), slice(0, 1)), np.zeros(3, dtype=np.int64)
    ranges = []
    for k in range(3):
        hit = np.flatnonzero(occupied.any(axis=tuple(a for a in range(3) if a != k)))
        ranges.append(slice(int(hit[0]), int(hit[-1]) + 1))
    sl = (ranges[0], ranges[1], ranges[2])
    return sl, np.array([s.start for s in sl], dtype=np.int64)


def place(
    box_base: npt.NDArray[np.int64],
    box_shape: tuple[int, ...],
    part_base: npt.ArrayLike,
    part_shape: tuple[int, ...],
    caller: str,
) -> tuple[slice, slice, slice]:
    """The slices of a box (lattice voxel ``box_base``, ``box_shape``) that hold a
    part (``part_base``, ``part_shape``), which must lie inside it (else an internal
    error: the core computed both boxes)."""
    at = np.asarray(part_base, dtype=np.int64) - box_base
    if np.any(at < 0) or np.any(at + part_shape[:3] > np.asarray(box_shape[:3])):
        raise Arm5dofError(
            f"{caller}: internal error: a piece's box {np.asarray(part_base).tolist()} + "
            f"{part_shape[:3]} is outside the map's {box_base.tolist()} + {box_shape[:3]} "
            "(please report it)"
        )
    return (
        slice(int(at[0]), int(at[0]) + part_shape[0]),
        slice(int(at[1]), int(at[1]) + part_shape[1]),
        slice(int(at[2]), int(at[2]) + part_shape[2]),
    )


#: A map class (for the return type of :meth:`VoxelMap.load`).
Map = TypeVar("Map", bound="VoxelMap")


class VoxelMap:
    """What every map on the voxel lattice shares: the box, its queries, its file.

    A subclass holds a per-voxel array (``_cells()``, shape (nx, ny, nz, ...)),
    may say which voxels are occupied (``_occupancy()``, (nx, ny, nz), non-zero there)
    and names its own file entries (``_entries()``, ``_read()``).

    Attributes:
        base: (3,) int64 lattice index of voxel (0, 0, 0).
        origin: (3,) lower corner of voxel (0, 0, 0), ``base * voxel``, length units.
        voxel: edge length, length units.
        total: the work the map counts (configurations, or checks).
        length_unit: the arm's length unit.
        source: how the map was made.
    """

    #: The map's name in its file's ``format`` entry.
    KIND: ClassVar[str] = "VoxelMap"

    base: npt.NDArray[np.int64]
    origin: npt.NDArray[np.float64]
    voxel: float
    total: int
    length_unit: str
    source: str

    def _set_box(
        self,
        origin: npt.ArrayLike | None,
        voxel: Any,
        base: npt.ArrayLike | None,
        length_unit: str,
        source: str,
    ) -> None:
        self.origin, self.voxel, self.base = lattice(origin, voxel, base)
        self.length_unit = str(length_unit)
        self.source = str(source)

    def _cells(self) -> npt.NDArray[Any]:
        """The per-voxel array, (nx, ny, nz, ...)."""
        raise NotImplementedError

    def _occupancy(self) -> npt.NDArray[Any]:
        """(nx, ny, nz): non-zero where a voxel is occupied (the cells themselves,
        unless a subclass says otherwise)."""
        return self._cells()

    def _box_text(self) -> str:
        """``"nx x ny x nz voxels of <voxel> <unit>"``, for the reprs."""
        nx, ny, nz = self.shape
        u = f" {self.length_unit}" if self.length_unit else ""
        return f"{nx}x{ny}x{nz} voxels of {self.voxel:g}{u}"

    @property
    def shape(self) -> tuple[int, int, int]:
        """Number of voxels along x, y, z."""
        nx, ny, nz = self._cells().shape[:3]
        return nx, ny, nz

    @property
    def occupied(self) -> int:
        """Number of occupied voxels."""
        return int(np.count_nonzero(self._occupancy()))

    def volume(self) -> float:
        """Volume of the occupied voxels, ``occupied * voxel**3`` (length units^3)."""
        return self.occupied * self.voxel**3

    def bounds(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """The box spanned by the map's voxels: ``(lower (3,), upper (3,))``."""
        return self.origin.copy(), (self.base + np.array(self.shape)) * self.voxel

    def centers(self, axis: int) -> npt.NDArray[np.float64]:
        """Voxel centres along ``axis``, length units.

        Args:
            axis: 0 = x, 1 = y, 2 = z.
        """
        return (self.base[axis] + np.arange(self.shape[axis]) + 0.5) * self.voxel

    def voxel_index(self, points: npt.ArrayLike) -> npt.NDArray[np.int64]:
        """Integer voxel indices (..., 3) of ``points``; may be outside the box.

        Args:
            points: positions (..., 3) in the map's frame, length units.
        """
        return lattice_index(self.base, self.voxel, points)

    def _inside(self, idx: npt.NDArray[np.int64]) -> npt.NDArray[np.bool_]:
        """Whether each voxel index (N, 3) lies in the box."""
        return np.all((idx >= 0) & (idx < np.array(self.shape)), axis=1)

    def _entries(self) -> dict[str, Any]:
        """The file entries of the subclass's own fields."""
        raise NotImplementedError

    @classmethod
    def _read(cls, f: MapFile) -> dict[str, Any]:
        """The constructor's arguments of the subclass's own fields, from ``f``."""
        raise NotImplementedError

    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes the map to a ``.npz`` file (numpy's format, no pickles).

        Args:
            path: the file to write.
        """
        np.savez_compressed(
            path,
            **self._entries(),
            base=self.base,
            origin=self.origin,
            voxel=np.float64(self.voxel),
            total=np.uint64(self.total),
            length_unit=np.str_(self.length_unit),
            source=np.str_(self.source),
            format=np.str_(f"arm5dof.{self.KIND}/1"),
        )

    @classmethod
    def load(cls: type[Map], path: str | os.PathLike[str]) -> Map:
        """Reads a map written by :meth:`save`.

        Args:
            path: the ``.npz`` file.

        Raises:
            InputError: the file is not a map written by :meth:`save`, or is
                damaged (the message names the file and what is wrong).
        """
        with MapFile(path, cls.KIND) as f:
            own = cls._read(f)
            built: Map = f.build(
                cls,
                **own,
                origin=f.array("origin", "f", 1),
                voxel=f.number("voxel", "f"),
                base=f.array("base", "iu", 1) if f.has("base") else None,
                total=f.number("total", "iu"),
                length_unit=f.text("length_unit"),
                source=f.text("source"),
            )
            return built
