"""Pieces of work on a Dask cluster: the one runner every cluster path uses.

Pieces are pure functions of their inputs, so a lost one is simply run again: a
piece whose worker dies is rescheduled by Dask (up to its
``distributed.scheduler.allowed-failures``), one whose task raises is retried
:data:`RETRIES` times, and what is shared by every piece travels as the result of a
task (which the scheduler recomputes if its worker is lost), never as scattered data
(which it cannot). A piece that still fails stops the call with one
:class:`arm5dof.Arm5dofError` naming it. Pieces are submitted a few at a time, so the
client holds a bounded number of futures whatever the size of the job. Dask is
imported only when a piece runs.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

from arm5dof._errors import Arm5dofError

__all__ = ["RETRIES", "pieces", "run_pieces"]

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
