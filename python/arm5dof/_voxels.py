"""The voxel lattice that every map (reachability, capability) shares.

A point ``p`` lies in lattice voxel ``floor(p * (1 / voxel))`` (componentwise), the
expression of the Rust counters. A map is a box of lattice voxels: its voxel
``(i, j, k)`` is lattice voxel ``base + (i, j, k)``, an integer ``base`` computed
once by the core and carried as integers; its lower corner ``origin`` is
``base * voxel``, for display and plotting only.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from arm5dof._errors import InputError, InputTypeError

__all__ = ["lattice", "lattice_index"]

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
