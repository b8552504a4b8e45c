"""The package's exception hierarchy.

Every exception the package raises derives from :class:`Arm5dofError`. Faults in the
caller's input also derive from :class:`ValueError` (wrong shape, range or value) or
:class:`TypeError` (not numeric), so ``except ValueError`` keeps working.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "Arm5dofError",
    "ArmDefinitionError",
    "InputError",
    "InputTypeError",
    "InternalError",
    "MemoryLimitError",
]


class Arm5dofError(Exception):
    """Root of every error raised by arm5dof."""


class InputError(Arm5dofError, ValueError):
    """An argument has the wrong shape, length, range or value (NaN, inf)."""


class InputTypeError(Arm5dofError, TypeError):
    """An argument is not numeric where numbers are expected."""


class ArmDefinitionError(InputError):
    """An arm description is invalid: DH rows, joint kinds, limits or a TOML file."""


class MemoryLimitError(Arm5dofError, MemoryError):
    """A requested output would not fit in memory; raised before allocating."""

    def __new__(cls, *args: Any, **kwargs: Any) -> MemoryLimitError:
        # MemoryError's own constructor refuses `cls.__new__(cls, ...)` for a
        # subclass, which is how Dask (tblib) rebuilds an exception raised on a
        # worker; Exception's builds the same object.
        return Exception.__new__(cls, *args, **kwargs)


class InternalError(Arm5dofError):
    """A broken internal invariant (a bug in arm5dof, never the caller's input):
    please report it with the message."""
