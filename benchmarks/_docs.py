"""Writes a benchmark's printout into its own block of docs/performance.md.

docs/performance.md holds every benchmark table; each script owns the block between
``<!-- bench:NAME start ... -->`` and ``<!-- bench:NAME end -->`` and, run with
``--write-docs``, replaces it with what it printed, under a line that says when and
on what machine (cores, CPU model, load) it was measured.
"""

from __future__ import annotations

import contextlib
import datetime
import io
import os
import platform
import sys
from collections.abc import Iterator
from pathlib import Path

PAGE = Path(__file__).resolve().parent.parent / "docs" / "performance.md"


def machine() -> str:
    """``"2 cores, <CPU model>, load 1.05"``: what the figures were measured on."""
    model = platform.processor() or "unknown CPU"
    with contextlib.suppress(OSError):
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            names = [ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name")]
        model = names[0] if names else model
    return f"{os.cpu_count()} cores, {model}, load {os.getloadavg()[0]:.2f}"


def replace_block(text: str, name: str, body: str) -> str:
    """``text`` with the block ``name`` holding ``body``; the markers stay."""
    start, end = f"<!-- bench:{name} start", f"<!-- bench:{name} end -->"
    i, j = text.find(start), text.find(end)
    if i < 0 or j < i:
        raise SystemExit(f"{PAGE}: no block {name!r}: add its markers {start} --> and {end}")
    opened = text.index("-->", i) + 3
    return text[:opened] + "\n\n" + body.strip() + "\n\n" + text[j:]


def as_markdown(printed: str) -> str:
    """``printed`` with each run of plain text lines (not a table row, heading or
    blank line) in a ``text`` code block, so that aligned columns stay aligned."""
    out: list[str] = []
    plain = False
    for line in printed.splitlines():
        markdown = not line.strip() or line.lstrip().startswith(("|", "#"))
        if plain and markdown:
            out.append("```")
        elif not plain and not markdown:
            out.append("```text")
        plain = not markdown
        out.append(line)
    if plain:
        out.append("```")
    return "\n".join(out) + "\n"


class _Tee(io.TextIOBase):
    def __init__(self, *streams: io.TextIOBase) -> None:
        self.streams = streams

    def write(self, s: str) -> int:
        for stream in self.streams:
            stream.write(s)
        return len(s)

    def flush(self) -> None:
        for stream in self.streams:
            stream.flush()


@contextlib.contextmanager
def section(name: str, command: str) -> Iterator[None]:
    """Prints as usual; with ``--write-docs`` on the command line, also writes what
    was printed to the block ``name``, dated, with the machine and ``command``."""
    if "--write-docs" not in sys.argv:
        yield
        return
    printed = io.StringIO()
    with contextlib.redirect_stdout(_Tee(sys.stdout, printed)):  # type: ignore[type-var]
        yield
    now = datetime.datetime.now(datetime.timezone.utc)
    stamp = f"Measured {now:%Y-%m-%d %H:%M} UTC on {machine()}, by `{command}`."
    PAGE.write_text(
        replace_block(
            PAGE.read_text(encoding="utf-8"), name, stamp + "\n\n" + as_markdown(printed.getvalue())
        ),
        encoding="utf-8",
    )
