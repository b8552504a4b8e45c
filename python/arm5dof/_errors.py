"""The package's exception hierarchy, and the array conversion the Rust core uses.

Every exception the package raises derives from :class:`Arm5dofError`. Faults in the
caller's input also derive from :class:`ValueError` (wrong shape, range or value) or
:class:`TypeError` (not numeric), so ``except ValueError`` keeps working.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np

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


def _as_float_array(obj: Any, name: str) -> np.ndarray:
    """Converts an array-like of real numbers to a float64 array (called from Rust).

    The result is C-contiguous, aligned and native-endian, whatever the layout of
    ``obj`` (Fortran order, any strides, packed-record fields, misaligned or
    big-endian data): numpy reads every layout right and copies it. Booleans (also
    inside lists), complex numbers, strings and objects are refused with an
    :class:`InputTypeError` naming the argument: ``np.asarray(["1"], float)`` would
    silently parse strings, which hides bugs.
    """
    try:
        arr = np.asarray(obj)
    except (TypeError, ValueError) as exc:  # ragged nested lists, ...
        raise InputError(f"{name}: expected an array of numbers, {exc}") from None
    kind = arr.dtype.kind
    if kind not in "iuf" or (isinstance(obj, (list, tuple)) and _has_bool(obj, arr.ndim)):
        what = {
            "b": "booleans",
            "c": "complex numbers",
            "U": "strings",
            "S": "bytes",
            "O": "Python objects",
            "M": "datetimes",
            "m": "timedeltas",
        }.get(kind, f"dtype {arr.dtype}")
        if kind in "iuf":
            what = "numbers and booleans"
        raise InputTypeError(f"{name}: expected real numbers, got an array of {what}")
    out = np.asarray(arr, dtype=np.float64, order="C")
    return out if out.flags.aligned else out.copy()


def _has_bool(obj: Any, ndim: int) -> bool:
    """Whether a (nested, ``ndim`` levels) list or tuple holds a bool, which numpy
    would read as 0 or 1. C-speed iteration: no Python call per element."""
    items: Any = [obj]
    for _ in range(ndim):
        items = itertools.chain.from_iterable(items)
    types = set(map(type, items))
    return bool in types or np.bool_ in types
