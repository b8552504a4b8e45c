"""Reachability maps and batch IK on a Dask cluster, equal to the local results.

The work is split into independent pieces whose results merge exactly: grid
ranges and sample ranges for the reachability maps (counts add, best
manipulability takes the maximum, on the global voxel lattice), blocks of targets
for batch IK (every target is solved on its own from the same start, so a block
gives the same bits as the whole batch). :func:`arm5dof.capability_map` takes
``client=`` for capability maps (bits OR). ``client`` is a
``dask.distributed.Client``; Dask is needed only here (``pip install
"arm5dof[dask]"``). Every worker needs arm5dof installed; arms pickle.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from arm5dof import _core
from arm5dof._checks import check_int
from arm5dof._errors import InputError
from arm5dof.workspace import (
    ReachabilityMap,
    _budget,
    _check_arm,
    _grid,
)

__all__ = ["reachability_map", "ik_batch", "IKBatchParts"]

#: Configurations per reachability piece.
REACH_PIECE = 1 << 26
#: Targets per batch-IK piece.
IK_PIECE = 1 << 14


def _reach_piece(
    arm: Any, grid_args: Any, voxel: float, start: int, stop: int, opts: dict[str, Any]
) -> tuple[Any, Any, Any, int]:
    """One piece on a worker: ``(counts, origin, best or None, total)``."""
    if grid_args is not None:
        step, include_upper, degrees = grid_args
        grid = _grid(arm, step, include_upper, degrees, opts["memory_limit"])
        return _core.reach_grid_range(grid, voxel, start, stop, **opts)
    return _core.reach_samples_range(arm, voxel, start, stop, **opts)


def _merge(parts: list[tuple[Any, Any, Any, int]], voxel: float) -> tuple[Any, Any, Any, int]:
    """Counts added and best manipulability maxed on the lattice, cropped."""
    parts = [p for p in parts if int(np.asarray(p[0]).sum()) > 0] or parts[:1]
    bases = [np.round(np.asarray(o) / voxel).astype(np.int64) for _, o, _, _ in parts]
    lo = np.min(bases, axis=0)
    hi = np.max([b + np.array(np.shape(c)) for b, (c, _, _, _) in zip(bases, parts)], axis=0)
    total = sum(int(t) for _, _, _, t in parts)
    counts = np.zeros(tuple(hi - lo), dtype=np.uint64)
    manip = parts[0][2] is not None
    best = np.full(tuple(hi - lo), np.nan) if manip else None
    for b, (c, _, m, _) in zip(bases, parts):
        sl = tuple(slice(int(b[k] - lo[k]), int(b[k] - lo[k]) + np.shape(c)[k]) for k in range(3))
        counts[sl] += np.asarray(c, dtype=np.uint64)
        if best is not None:
            best[sl] = np.fmax(best[sl], m)
    occ = counts > 0
    if occ.any():
        keep = [
            np.flatnonzero(occ.any(axis=tuple(a for a in range(3) if a != k))) for k in range(3)
        ]
        sl = tuple(slice(int(k[0]), int(k[-1]) + 1) for k in keep)
        counts = counts[sl]
        best = best[sl] if best is not None else None
        lo = lo + np.array([s.start for s in sl])
    if total <= np.iinfo(np.uint32).max:
        counts = counts.astype(np.uint32)
    return counts, lo * voxel, best, total


def reachability_map(
    arm: _core.Arm,
    client: Any,
    *,
    voxel: float,
    step: Any = None,
    samples: int | None = None,
    seed: int = 0,
    manipulability: bool = False,
    degrees: bool = False,
    include_upper: bool = False,
    memory_limit: int | None = None,
    piece: int = REACH_PIECE,
) -> ReachabilityMap:
    """:func:`arm5dof.reachability_map` with the counting run on ``client``'s workers.

    Equal to the local map (counts, origin, best manipulability) bit for bit. Every
    other argument is as for :func:`arm5dof.reachability_map`.

    Args:
        client: a ``dask.distributed.Client``.
        memory_limit: budget in bytes, on each worker; default 80 % of the
            available memory where the call is made.
        piece: configurations a task (>= 1).
    """
    _check_arm(arm)
    if (step is None) == (samples is None):
        raise InputError("reachability_map: expected exactly one of step= or samples=")
    piece = check_int("piece", piece, 1)
    opts = {"manipulability": bool(manipulability), "memory_limit": _budget(memory_limit)}
    if step is not None:
        grid_args: Any = (step, bool(include_upper), bool(degrees))
        grid = _grid(arm, step, bool(include_upper), bool(degrees), opts["memory_limit"])
        count = grid.count
        source = "grid " + "x".join(str(s) for s in grid.shape)
    else:
        grid_args = None
        count = check_int("samples", samples, 1)
        opts["seed"] = check_int("seed", seed, 0)
        source = f"{count:,} samples, seed {seed}"
    futures = [
        client.submit(_reach_piece, arm, grid_args, float(voxel), a, min(a + piece, count), opts)
        for a in range(0, count, piece)
    ]
    counts, origin, best, total = _merge(client.gather(futures), float(voxel))
    return ReachabilityMap(
        counts,
        origin,
        float(voxel),
        manipulability=best,
        total=total,
        length_unit=arm.length_unit,
        source=source,
    )


@dataclass(frozen=True)
class IKBatchParts:
    """The arrays of :meth:`arm5dof.Arm.ik_batch`, concatenated from the pieces."""

    q: npt.NDArray[np.float64]
    success: npt.NDArray[np.bool_]
    position_error: npt.NDArray[np.float64]
    orientation_error: npt.NDArray[np.float64] | None
    task_error: npt.NDArray[np.float64]
    iterations: npt.NDArray[np.int64]
    restarts: npt.NDArray[np.int64]
    reason: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.success)

    def __repr__(self) -> str:
        return f"<IKBatchParts {len(self):,} targets, {int(self.success.sum()):,} converged>"


_FIELDS = (
    "q",
    "success",
    "position_error",
    "orientation_error",
    "task_error",
    "iterations",
    "restarts",
)


def _ik_piece(arm: Any, targets: Any, kw: dict[str, Any]) -> dict[str, Any]:
    r = arm.ik_batch(targets, **kw)
    out = {f: getattr(r, f) for f in _FIELDS}
    out["reason"] = tuple(r.reason)
    return out


def ik_batch(
    arm: _core.Arm, targets: npt.ArrayLike, client: Any, *, piece: int = IK_PIECE, **kw: Any
) -> IKBatchParts:
    """:meth:`arm5dof.Arm.ik_batch` run on ``client``'s workers.

    Equal to the local call bit for bit (targets are solved independently).

    Args:
        arm: the arm.
        targets: (N, 3) positions or (N, 4, 4) poses.
        client: a ``dask.distributed.Client``.
        piece: targets a task (>= 1).
        **kw: the options of :meth:`arm5dof.Arm.ik_batch` (``q0``, ``tol``,
            ``restarts``, ...).
    """
    _check_arm(arm)
    piece = check_int("piece", piece, 1)
    t = np.asarray(targets, dtype=np.float64)
    if t.ndim not in (2, 3) or len(t) == 0:
        raise InputError(f"targets: expected shape (N, 3) or (N, 4, 4), got {t.shape}")
    futures = [client.submit(_ik_piece, arm, t[a : a + piece], kw) for a in range(0, len(t), piece)]
    parts = client.gather(futures)
    cat: dict[str, Any] = {}
    for f in _FIELDS:
        vals = [p[f] for p in parts]
        cat[f] = None if vals[0] is None else np.concatenate(vals)
    cat["reason"] = tuple(r for p in parts for r in p["reason"])
    return IKBatchParts(**cat)
