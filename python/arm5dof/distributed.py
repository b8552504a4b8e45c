"""Reachability maps and batch IK on a Dask cluster, equal to the local results.

The work is split into independent pieces whose results merge exactly: grid
ranges and sample ranges for the reachability maps (counts add, best
manipulability takes the maximum, on the global voxel lattice), blocks of targets
for batch IK (every target is solved on its own from the same start, so a block
gives the same bits as the whole batch). :func:`arm5dof.capability_map` takes
``client=`` for capability maps (bits OR). ``client`` is a
``dask.distributed.Client``; Dask is needed only here (``pip install
"arm5dof[dask]"``). Every worker needs arm5dof installed; arms pickle.

Pieces are pure functions of their inputs, so a lost one is simply run again: a
piece whose worker dies is rescheduled by Dask (up to its
``distributed.scheduler.allowed-failures``), one whose task raises is retried
:data:`RETRIES` times, and what is shared by every piece travels as the result
of a task (which the scheduler recomputes if its worker is lost), never as
scattered data (which it cannot). A piece that still fails stops the call with
one :class:`arm5dof.Arm5dofError` naming it. Pieces are submitted a few at a time
(:func:`run_pieces`), so the client holds a bounded number of futures whatever
the size of the job.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from arm5dof import _core
from arm5dof._errors import Arm5dofError, InputError, MemoryLimitError
from arm5dof._progress import ProgressArg, reporter
from arm5dof._validate import check_int
from arm5dof.workspace.grid import (
    ReachabilityMap,
    _budget,
    _check_arm,
    _check_work,
    _grid,
    _max_configurations,
    _seed,
)

__all__ = ["reachability_map", "ik_batch", "IKBatchParts", "run_pieces"]

#: Configurations per reachability piece.
REACH_PIECE = 1 << 26
#: Targets per batch-IK piece.
IK_PIECE = 1 << 14
#: Extra runs of a piece whose task raised (a worker's death is retried by the
#: scheduler on its own).
RETRIES = 2


def _same(x: Any) -> Any:
    """The task whose result is what every piece shares."""
    return x


def _threads(client: Any) -> int:
    try:
        return max(1, sum(client.nthreads().values()))
    except Exception:  # a client without workers yet, or a stand-in
        return 1


def pieces(count: int, size: int) -> Iterable[tuple[int, int]]:
    """The ranges ``[a, b)`` of at most ``size`` that cover ``[0, count)``, lazily."""
    return ((a, min(a + size, count)) for a in range(0, count, size))


def run_pieces(
    client: Any,
    func: Callable[..., Any],
    shared: Any,
    ranges: Iterable[tuple[int, int]],
    done: Callable[[tuple[int, int], Any], None],
    *,
    caller: str,
    payload: Callable[[int, int], tuple[Any, ...]] | None = None,
) -> None:
    """Runs ``func(shared, a, b, *payload(a, b))`` for every range ``(a, b)`` on
    ``client``'s workers and calls ``done((a, b), result)`` here as each finishes.

    At most twice as many pieces as the cluster has threads are in flight; the
    ranges are taken from the iterable as they are needed. ``shared`` is sent
    once, as the result of a task. A piece that fails after its retries (see the
    module) cancels the others and raises an :class:`Arm5dofError` naming
    ``caller`` and the range; arm5dof's own errors raised on a worker (a
    :class:`MemoryLimitError` there, say) are raised as they are.

    Args:
        client: a ``dask.distributed.Client``.
        func: the piece, ``func(shared, a, b, *extra)``; a pure function of its
            arguments (a lost piece is run again).
        shared: what every piece shares.
        ranges: the ``(a, b)`` ranges, taken lazily.
        done: called here as ``done((a, b), result)`` as each piece finishes.
        caller: the public function's name, for the error message.
        payload: per-range extra arguments, ``payload(a, b)``; ``None``: none.
    """
    from dask.distributed import as_completed

    shared_f = client.submit(_same, shared, pure=False)
    window = max(4, 2 * _threads(client))
    todo = iter(ranges)
    running: dict[Any, tuple[Any, tuple[int, int]]] = {}
    queue = as_completed()

    def submit_next() -> None:
        for a, b in todo:
            extra = payload(a, b) if payload is not None else ()
            f = client.submit(func, shared_f, a, b, *extra, pure=False, retries=RETRIES)
            running[f.key] = (f, (a, b))
            queue.add(f)
            return

    for _ in range(window):
        submit_next()
    try:
        for fut in queue:
            _, piece = running.pop(fut.key)
            try:
                result = fut.result()
            except Arm5dofError:
                raise
            except Exception as e:
                raise Arm5dofError(
                    f"{caller}: piece {piece[0]:,}..{piece[1]:,} failed on the cluster "
                    f"({type(e).__name__}: {e}) after {RETRIES} retries and Dask's "
                    "rescheduling of lost workers; the other pieces were cancelled. "
                    "Check the workers' logs (memory, arm5dof installed), then run again"
                ) from e
            fut.release()
            done(piece, result)
            submit_next()
    finally:
        if running:
            client.cancel([f for f, _ in running.values()])
        shared_f.release()


@dataclass(frozen=True)
class _ReachJob:
    """What every reachability piece shares."""

    arm: Any
    grid: tuple[Any, bool, bool] | None  # (step, include_upper, degrees), or samples
    voxel: float
    opts: dict[str, Any]


def _reach_piece(job: _ReachJob, start: int, stop: int) -> tuple[Any, Any, Any, int]:
    """One piece on a worker: ``(counts, base, best or None, total)``."""
    if job.grid is not None:
        step, include_upper, degrees = job.grid
        grid = _grid(job.arm, step, include_upper, degrees, job.opts["memory_limit"])
        return _core.reach_grid_range(grid, job.voxel, start, stop, **job.opts)
    return _core.reach_samples_range(job.arm, job.voxel, start, stop, **job.opts)


class _ReachSum:
    """The merged counts (added) and best manipulability (maximum) of the pieces,
    over the box every piece lies in."""

    def __init__(self, base: Any, dims: Any, manip: bool, budget: int) -> None:
        self.base = np.asarray(base, dtype=np.int64)
        shape = tuple(int(d) for d in dims)
        needed = int(np.prod(shape)) * (16 if manip else 8)
        if needed > budget:
            raise MemoryLimitError(
                f"reachability_map: merging the pieces over {shape[0]}x{shape[1]}x{shape[2]} "
                f"voxels needs {needed:,} bytes but the memory budget is {budget:,} bytes; "
                "use a larger voxel, or raise memory_limit"
            )
        self.counts = np.zeros(shape, dtype=np.uint64)
        self.best = np.full(shape, np.nan) if manip else None
        self.total = 0

    def add(self, part: tuple[Any, Any, Any, int]) -> None:
        c, b, m, t = part
        c = np.asarray(c)
        at = np.asarray(b, dtype=np.int64) - self.base
        if np.any(at < 0) or np.any(at + c.shape > self.counts.shape):
            raise Arm5dofError(
                f"reachability_map: internal error: a piece's box {b} + {c.shape} is outside "
                f"the map's {self.base.tolist()} + {self.counts.shape} (please report it)"
            )
        sl = tuple(slice(int(at[k]), int(at[k]) + c.shape[k]) for k in range(3))
        self.counts[sl] += c.astype(np.uint64)
        if self.best is not None:
            self.best[sl] = np.fmax(self.best[sl], m)
        self.total += int(t)

    def result(self) -> tuple[Any, Any, Any, int]:
        """``(counts, base, best, total)`` cropped to the occupied voxels, ``uint32``
        counts unless more configurations were counted (as the local map)."""
        occ = self.counts > 0
        counts, best, base = self.counts, self.best, self.base
        if occ.any():
            keep = [
                np.flatnonzero(occ.any(axis=tuple(a for a in range(3) if a != k))) for k in range(3)
            ]
            sl = tuple(slice(int(k[0]), int(k[-1]) + 1) for k in keep)
            counts = counts[sl]
            best = best[sl] if best is not None else None
            base = base + np.array([s.start for s in sl])
        else:
            counts, best = counts[:1, :1, :1], None if best is None else best[:1, :1, :1]
        if self.total <= np.iinfo(np.uint32).max:
            counts = counts.astype(np.uint32)
        return np.ascontiguousarray(counts), base, best, self.total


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
    max_configurations: int | None = 10**11,
    piece: int = REACH_PIECE,
    progress: ProgressArg = None,
) -> ReachabilityMap:
    """:func:`arm5dof.reachability_map` with the counting run on ``client``'s workers.

    Equal to the local map (counts, origin, best manipulability) bit for bit. Every
    other argument is as for :func:`arm5dof.reachability_map`.

    Args:
        client: a ``dask.distributed.Client``.
        memory_limit: budget in bytes, on each worker and for the merge here;
            default :func:`arm5dof.workspace.memory_budget` where the call is made.
        piece: configurations a task (>= 1).
        progress: ``True`` draws a progress bar (tqdm, on stderr) over the
            configurations counted; a callable is called as
            ``progress(done, total)`` as each piece arrives.
    """
    _check_arm(arm)
    if (step is None) == (samples is None):
        raise InputError("reachability_map: expected exactly one of step= or samples=")
    piece = check_int("piece", piece, 1)
    limit = _max_configurations(max_configurations)
    budget = _budget(memory_limit)
    manip = bool(manipulability)
    opts: dict[str, Any] = {"manipulability": manip, "memory_limit": budget}
    if step is not None:
        grid_args: Any = (step, bool(include_upper), bool(degrees))
        grid = _grid(arm, step, bool(include_upper), bool(degrees), budget)
        count = grid.count
        _check_work("reachability_map", count, limit, "the grid has", 3e8, "a coarser step")
        base, dims = _core.grid_frame(grid, float(voxel))
        source = "grid " + "x".join(str(s) for s in grid.shape)
    else:
        grid_args = None
        count = check_int("samples", samples, 1)
        _check_work("reachability_map", count, limit, "samples= asks for", 2e8, "fewer samples")
        opts["seed"] = _seed(seed)
        base, dims = _core.arm_frame(arm, float(voxel))
        source = f"{count:,} samples, seed {opts['seed']}"
    merged = _ReachSum(base, dims, manip, budget)
    job = _ReachJob(arm, grid_args, float(voxel), opts)
    with reporter(progress, desc="reachability_map", unit="cfg") as report:

        def done(r: tuple[int, int], part: Any) -> None:
            merged.add(part)
            if report is not None:
                report(merged.total, count)

        run_pieces(client, _reach_piece, job, pieces(count, piece), done, caller="reachability_map")
    counts, base, best, total = merged.result()
    return ReachabilityMap(
        counts,
        None,
        float(voxel),
        base=base,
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


def _ik_piece(job: tuple[Any, dict[str, Any]], start: int, stop: int, targets: Any) -> Any:
    arm, kw = job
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
    parts: dict[int, Any] = {}
    run_pieces(
        client,
        _ik_piece,
        (arm, kw),
        pieces(len(t), piece),
        lambda r, part: parts.__setitem__(r[0], part),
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
