"""The ``progress=`` argument of long calls: ``None``/``False``, ``True`` or a callable.

Every call that can take more than a second takes ``progress``:

- ``None`` or ``False``: silent;
- ``True``: a tqdm bar on stderr, closed when the call returns or raises;
- a callable: called as ``progress(done, total)`` between pieces of the work, in the
  call's own units (configurations, targets, pieces), from the calling thread.

``with reporter(progress, desc="...", unit="cfg") as report:`` turns any of these into
one ``report(done, total)`` callable (or ``None`` when silent), so the work passes a
single callback down to the core.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, Union

import numpy as np

from arm5dof._errors import InputTypeError

__all__ = ["Progress", "ProgressArg", "reporter"]

#: A progress callback: ``progress(done, total)``.
Progress = Callable[[int, int], object]
#: What ``progress=`` accepts.
ProgressArg = Union[bool, Progress, None]


@contextmanager
def reporter(
    progress: ProgressArg, *, desc: str | None = None, unit: str = "it"
) -> Iterator[Progress | None]:
    """``report(done, total)`` for ``progress``: ``None`` when silent, tqdm's bar for
    ``True`` (drawn on stderr, closed on exit), the callable itself otherwise."""
    if progress is None or progress is False or progress is np.False_:
        yield None
        return
    if progress is True or progress is np.True_:
        from tqdm import tqdm

        bar = tqdm(total=0, desc=desc, unit=unit, unit_scale=True, file=sys.stderr, leave=False)

        def report(done: int, total: int) -> None:
            if bar.total != total:
                bar.total = total
            bar.update(done - bar.n)

        try:
            yield report
        finally:
            bar.refresh()
            bar.close()
        return
    if not callable(progress):
        raise InputTypeError(
            f"progress: expected True, False, None or a callable progress(done, total), "
            f"got {_kind(progress)}"
        )
    yield progress


def _kind(value: Any) -> str:
    return repr(value) if isinstance(value, (int, float, str)) else type(value).__name__
