"""Progress bars on stderr (tqdm), shown only on a terminal and without ``--quiet``."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any


def shown(args: argparse.Namespace) -> bool:
    return not args.quiet and sys.stderr.isatty() and sys.stdout.isatty()


def tqdm_bar(enabled: bool, total: int, **kw: Any) -> Any:
    """A tqdm bar on stderr, or ``None`` when disabled."""
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, file=sys.stderr, leave=False, **kw)


@contextmanager
def bar(enabled: bool, total: int, unit: str) -> Iterator[Callable[[int], None]]:
    """``update(k)``: advances a progress bar of ``total`` ``unit`` by ``k``."""
    bar = tqdm_bar(enabled, total, unit=unit, unit_scale=True)
    try:
        yield (lambda k: None) if bar is None else bar.update
    finally:
        if bar is not None:
            bar.refresh()  # the final count, also when the work beat tqdm's redraw interval
            bar.close()


@contextmanager
def steps(enabled: bool, total: int, desc: str) -> Iterator[Callable[[str], None]]:
    """``advance(name)``: a progress bar of ``total`` named steps."""
    bar = tqdm_bar(enabled, total, desc=desc, unit="step")
    calls = [0]

    def advance(name: str) -> None:
        if bar is not None:
            if calls[0] and bar.n < total:
                bar.update(1)
            calls[0] += 1
            bar.set_postfix_str(name)

    try:
        yield advance
    finally:
        if bar is not None:
            bar.close()


@contextmanager
def map_bar(enabled: bool, unit: str) -> Iterator[Callable[[int, int], None] | None]:
    """The ``progress(done, total)`` argument of the maps: a bar whose total is
    learned from the calls (the map knows it once its box is known), each call
    shown at once (they are seconds apart); ``None`` when disabled."""
    bar = tqdm_bar(enabled, 0, unit=unit, unit_scale=True)

    def progress(done: int, total: int) -> None:
        bar.total = total
        bar.update(done - bar.n)
        bar.refresh()

    try:
        yield None if bar is None else progress
    finally:
        if bar is not None:
            bar.close()
