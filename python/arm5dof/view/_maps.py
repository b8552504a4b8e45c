"""Maps and point sets as coloured clouds the page can take: pure numpy.

What is sent: only the occupied voxels of a map (a million-voxel box is mostly
empty), one point per voxel at its centre, drawn as a square of the voxel's edge.
Above ``max_voxels`` occupied voxels the map is merged onto the lattice of twice the
edge (then four times, ...) until it fits: each coarse voxel holds the exact value
of the voxels it merges (configurations summed, the best manipulability, the union
of the reached directions for the reachability index), so the picture stays
truthful and hole-free; the cost is resolution: the legend says the edge drawn.
Point sets (a workspace's tool positions) above ``max_points`` are a seeded uniform
random subset (the legend says how many of how many).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from arm5dof import CapabilityMap, InputError, ReachabilityMap, Workspace

#: Most voxels of one map sent to the page. A voxel costs 9 bytes on the wire
#: (3 float16 + 3 colour bytes); 200,000 are 1.8 MB, which a laptop's browser
#: draws at full frame rate and a software renderer still turns smoothly.
MAX_VOXELS = 200_000
#: Most points of one point set sent to the page (same cost per point).
MAX_POINTS = 200_000

_COLOR_BY = {
    "ReachabilityMap": ("count", "manipulability"),
    "CapabilityMap": ("index", "count"),
}
_LABELS = {
    "count": "configurations per voxel",
    "manipulability": "best manipulability per voxel",
    "index": "reachability index (fraction of directions)",
    "directions": "directions reached per voxel",
}


@dataclass(frozen=True)
class Cloud:
    """Points to draw with a value each, in the arm's length units.

    Attributes:
        points: (M, 3) centres (voxels) or positions (point sets).
        values: (M,) the value coloured, or ``None`` for one colour.
        size: voxel edge drawn (after merging), or ``None`` for a point set.
        label: what the value is, for the legend.
        lo, hi: the value range of the colour map.
        note: what was left out or merged, for the legend ("" when nothing).
    """

    points: npt.NDArray[np.float64]
    values: npt.NDArray[np.float64] | None
    size: float | None
    label: str
    lo: float
    hi: float
    note: str


def cloud_of(item: Any, *, color_by: str | None = None, max_voxels: int = MAX_VOXELS) -> Cloud:
    """The cloud of a :class:`~arm5dof.ReachabilityMap`, a :class:`~arm5dof.CapabilityMap`,
    a :class:`~arm5dof.Workspace` or an (M, 3) array of positions.

    Args:
        item: the map or points.
        color_by: ``"count"`` or ``"manipulability"`` (reachability maps; default
            count), ``"index"`` or ``"count"`` (capability maps; default index).
        max_voxels: the budget of voxels or points sent (>= 1); see the module doc.
    """
    if isinstance(item, (ReachabilityMap, CapabilityMap)):
        return _map_cloud(item, _color_by(item, color_by), max_voxels)
    if color_by is not None:
        raise InputError(f"color_by: only for maps, got {color_by!r} for {type(item).__name__}")
    points = item.points if isinstance(item, Workspace) else item
    return point_cloud(points, max_points=max_voxels)


def _color_by(m: Any, color_by: str | None) -> str:
    allowed = _COLOR_BY[type(m).__name__]
    choice = allowed[0] if color_by is None else color_by
    if choice not in allowed:
        raise InputError(
            f"color_by: expected one of {', '.join(map(repr, allowed))} for a "
            f"{type(m).__name__}, got {choice!r}"
        )
    if choice == "manipulability" and m.manipulability is None:
        raise InputError("color_by: 'manipulability' needs a map built with manipulability=True")
    return choice


def point_cloud(points: npt.ArrayLike, *, max_points: int = MAX_POINTS, seed: int = 0) -> Cloud:
    """Positions (M, 3) as a one-colour cloud, a seeded random subset above ``max_points``."""
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise InputError(f"points: expected an (M, 3) array of positions, got shape {p.shape}")
    p = p[np.isfinite(p).all(axis=1)]
    note = ""
    if len(p) > max_points:
        keep = np.random.default_rng(seed).choice(len(p), size=max_points, replace=False)
        note = f"{max_points:,} of {len(p):,} points shown (random subset)"
        p = p[np.sort(keep)]
    return Cloud(p, None, None, "positions", 0.0, 1.0, note)


def _map_cloud(m: Any, color_by: str, max_voxels: int) -> Cloud:
    counts = np.asarray(m.counts)
    idx = np.argwhere(counts > 0)
    cells = np.asarray(m.base, dtype=np.int64) + idx  # lattice indices
    data = _voxel_data(m, color_by, idx)
    factor = 1
    while len(cells) > max_voxels:
        cells, data = _merge(cells // 2, data, color_by)
        factor *= 2
    edge = m.voxel * factor
    values = _values(data, color_by, m)
    note = ""
    if factor > 1:
        note = (
            f"{len(idx):,} occupied voxels merged {factor}x{factor}x{factor} into "
            f"{len(cells):,} of edge {edge:g} {m.length_unit}".rstrip()
        )
    lo, hi = _range(values, color_by)
    capability_count = isinstance(m, CapabilityMap) and color_by == "count"
    label = _LABELS["directions" if capability_count else color_by]
    return Cloud((cells + 0.5) * edge, values, edge, label, lo, hi, note)


def _voxel_data(m: Any, color_by: str, idx: npt.NDArray[np.int64]) -> npt.NDArray[Any]:
    """Per occupied voxel, what merging needs: counts, manipulability or direction bits."""
    i, j, k = idx.T
    if isinstance(m, CapabilityMap):
        return np.asarray(m.bits)[i, j, k]  # (K, W) uint64
    if color_by == "manipulability":
        return np.asarray(m.manipulability)[i, j, k].astype(float)
    return np.asarray(m.counts)[i, j, k].astype(np.int64)


def _merge(
    cells: npt.NDArray[np.int64], data: npt.NDArray[Any], color_by: str
) -> tuple[npt.NDArray[np.int64], npt.NDArray[Any]]:
    """Voxels with equal ``cells`` merged into one (see the module doc for the values)."""
    order = np.lexsort(cells.T[::-1])
    cells, data = cells[order], data[order]
    new = np.ones(len(cells), dtype=bool)
    new[1:] = (cells[1:] != cells[:-1]).any(axis=1)
    starts = np.flatnonzero(new)
    if data.ndim == 2:  # direction bits
        merged = np.bitwise_or.reduceat(data, starts, axis=0)
    elif color_by == "manipulability":
        merged = np.fmax.reduceat(data, starts)
    else:
        merged = np.add.reduceat(data, starts)
    return cells[starts], merged


def _values(data: npt.NDArray[Any], color_by: str, m: Any) -> npt.NDArray[np.float64]:
    if data.ndim == 1:
        return np.asarray(data, dtype=float)
    reached = np.unpackbits(np.ascontiguousarray(data).view(np.uint8), axis=1).sum(axis=1)
    return reached / len(m.directions) if color_by == "index" else reached.astype(float)


def _range(values: npt.NDArray[np.float64], color_by: str) -> tuple[float, float]:
    if color_by == "index":
        return 0.0, 1.0
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return 0.0, 1.0
    return float(finite.min()), float(finite.max())
