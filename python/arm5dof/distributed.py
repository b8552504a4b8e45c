"""Reachability maps and batch IK on a Dask cluster, equal to the local results.

The work is split into independent pieces whose results merge exactly: grid
ranges and sample ranges for the reachability maps (counts add, best
manipulability takes the maximum, on the global voxel lattice), blocks of targets
for batch IK (every target is solved on its own from the same start, so a block
gives the same bits as the whole batch). :func:`arm5dof.capability_map` takes
``client=`` for capability maps (bits OR). ``client`` is a
``dask.distributed.Client``; Dask is needed only here (``pip install
"arm5dof[dask]"``). Every worker needs arm5dof installed; arms pickle.

Pieces are pure functions of their inputs, so a lost one is simply run again (a
worker's death is rescheduled by Dask, a raising task retried :data:`RETRIES`
times); a piece that still fails stops the call with one
:class:`arm5dof.Arm5dofError` naming it (:func:`run_pieces`, in
``arm5dof._cluster``, which every cluster path uses).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from arm5dof import _core
from arm5dof._cluster import RETRIES, pieces, run_pieces
from arm5dof._errors import InputError
from arm5dof._progress import ProgressArg, reporter
from arm5dof._validate import as_float_array, check_arm, check_int
from arm5dof.workspace.reachability import (
    DEFAULT_MAX_CONFIGURATIONS,
    REACH_PIECE,
    ReachabilityMap,
    build_reachability_map,
)

__all__ = ["reachability_map", "ik_batch", "IKBatchParts", "run_pieces", "RETRIES", "REACH_PIECE"]

#: Targets per batch-IK piece.
IK_PIECE = 1 << 14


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
    max_configurations: int | None = DEFAULT_MAX_CONFIGURATIONS,
    piece: int = REACH_PIECE,
    progress: ProgressArg = None,
) -> ReachabilityMap:
    """:func:`arm5dof.reachability_map` with the counting run on ``client``'s workers.

    Equal to the local map (counts, origin, best manipulability) bit for bit. Every
    other argument is as for :func:`arm5dof.reachability_map`, and checked the same
    way (``max_configurations`` included).

    Args:
        client: a ``dask.distributed.Client``.
        memory_limit: budget in bytes, on each worker and for the merge here;
            default :func:`arm5dof.workspace.memory_budget` where the call is made.
        piece: configurations a task (>= 1).
        progress: ``True`` draws a progress bar (tqdm, on stderr) over the
            configurations counted; a callable is called as
            ``progress(done, total)`` as each piece arrives.
    """
    if client is None:
        raise InputError("client: expected a dask.distributed.Client, got None")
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
        piece=piece,
        progress=progress,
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


def _fields(r: Any) -> dict[str, Any]:
    """The arrays of an :class:`arm5dof.IKBatchResult`, which pickle."""
    out = {f: getattr(r, f) for f in _FIELDS}
    out["reason"] = tuple(r.reason)
    return out


def _ik_piece(job: tuple[Any, dict[str, Any]], start: int, stop: int, targets: Any) -> Any:
    arm, kw = job
    return _fields(arm.ik_batch(targets, **kw))


def ik_batch(
    arm: _core.Arm,
    targets: npt.ArrayLike,
    client: Any,
    *,
    piece: int = IK_PIECE,
    progress: ProgressArg = None,
    **kw: Any,
) -> IKBatchParts:
    """:meth:`arm5dof.Arm.ik_batch` run on ``client``'s workers.

    Equal to the local call bit for bit (targets are solved independently), and
    checked as the local call checks, here, before any piece is sent.

    Args:
        arm: the arm.
        targets: (N, 3) positions or (N, 4, 4) poses.
        client: a ``dask.distributed.Client``.
        piece: targets a task (>= 1).
        progress: ``True`` draws a progress bar (tqdm, on stderr) over the targets
            solved; a callable is called as ``progress(done, total)`` as each piece
            arrives; ``None`` (default) is silent.
        **kw: the options of :meth:`arm5dof.Arm.ik_batch` (``q0``, ``tol``,
            ``restarts``, ...).
    """
    check_arm(arm)
    piece = check_int("piece", piece, 1)
    t = _checked_targets(arm, targets, kw)
    if len(t) == 0:
        return IKBatchParts(**_fields(arm.ik_batch(t, **kw)))
    parts: dict[int, Any] = {}
    with reporter(progress, desc="ik_batch", unit="target") as report:

        def done(r: tuple[int, int], part: Any) -> None:
            parts[r[0]] = part
            if report is not None:
                report(sum(len(p["success"]) for p in parts.values()), len(t))

        run_pieces(
            client,
            _ik_piece,
            (arm, kw),
            pieces(len(t), piece),
            done,
            caller="ik_batch",
            payload=lambda a, b: (t[a:b],),
        )
    ordered = [parts[a] for a in sorted(parts)]
    cat: dict[str, Any] = {}
    for f in _FIELDS:
        vals = [p[f] for p in ordered]
        cat[f] = None if vals[0] is None else np.concatenate(vals)
    cat["reason"] = tuple(r for p in ordered for r in p["reason"])
    return IKBatchParts(**cat)


def _checked_targets(arm: _core.Arm, targets: npt.ArrayLike, kw: dict[str, Any]) -> Any:
    """``targets`` as float64, refused here as :meth:`Arm.ik_batch` refuses them:
    the core parses the options and the targets' shape (on no targets: nothing is
    solved), then every value must be finite (the core's rule, for the whole batch,
    so that the message names the target's index in the batch, not in a piece)."""
    if "progress" in kw:
        raise InputError("progress: give it once, as a keyword of distributed.ik_batch")
    t = as_float_array(targets, "targets")
    shaped = t.ndim == 2 and t.shape[1:] == (3,) or t.ndim == 3 and t.shape[1:] == (4, 4)
    arm.ik_batch(t[:0] if shaped else t, **kw)
    bad = np.argwhere(~np.isfinite(t))
    if bad.size:
        at = ", ".join(str(int(i)) for i in bad[0])
        v = float(t[tuple(bad[0])])
        got = "NaN" if v != v else str(v)  # as Rust writes it
        raise InputError(f"targets[{at}]: expected a finite number, got {got}")
    return t
