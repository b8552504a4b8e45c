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


def moved_names(
    old_module: str, new_homes: Mapping[str, str], *, renamed: Mapping[str, str] | None = None
) -> Callable[[str], Any]:
    """A module ``__getattr__`` for ``old_module`` whose names moved: ``new_homes``
    maps a name to the module it now lives in, ``renamed`` an old name to the new
    one's full path (``"arm5dof.module.new_name"``). Each access warns and returns
    the object from its new place."""
    targets = {name: f"{home}.{name}" for name, home in new_homes.items()}
    targets.update(renamed or {})

    def __getattr__(name: str) -> Any:
        target = targets.get(name)
        if target is None:
            raise AttributeError(f"module {old_module!r} has no attribute {name!r}")
        warn(f"{old_module}.{name}", target)
        home, _, new = target.rpartition(".")
        return getattr(importlib.import_module(home), new)

    __getattr__.names = tuple(targets)  # type: ignore[attr-defined]
    return __getattr__
