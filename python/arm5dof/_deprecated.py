"""Old names that keep working with a :class:`DeprecationWarning`.

A name that moved or changed meaning stays importable from its old place for a
while: the old module's ``__getattr__`` (PEP 562) warns on every access, naming the
new place, then returns the object from there. Nothing breaks silently.
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["moved_names", "warn"]


def warn(old: str, new: str, *, stacklevel: int = 3) -> None:
    """Warns that ``old`` is deprecated in favour of ``new`` (both as users write
    them), attributed to the caller's caller."""
    warnings.warn(
        f"{old} is deprecated: use {new} (the old name will be removed in a future release)",
        DeprecationWarning,
        stacklevel=stacklevel,
    )


def moved_names(old_module: str, new_homes: Mapping[str, str]) -> Callable[[str], Any]:
    """A module ``__getattr__`` for ``old_module`` whose names ``new_homes``
    (name -> module it now lives in) moved: each access warns and returns the
    object from its new module."""

    def __getattr__(name: str) -> Any:
        home = new_homes.get(name)
        if home is None:
            raise AttributeError(f"module {old_module!r} has no attribute {name!r}")
        warn(f"{old_module}.{name}", f"{home}.{name}")
        return getattr(importlib.import_module(home), name)

    return __getattr__
