"""The checks the Python layer shares: what only Python can see.

Array values are checked in the Rust core; these cover Python types (an int that is
not a bool, a flag, a choice among strings, an arm), the conversion of array-likes
that the core itself calls (:func:`as_float_array`), and the few scalars that the
Python functions use themselves (memory budgets, seeds, work guards). A value of the
wrong type raises :class:`InputTypeError`, one out of range :class:`InputError`,
both naming the argument.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable
from typing import Any

import numpy as np

from arm5dof import _core
from arm5dof._errors import InputError, InputTypeError
from arm5dof._memory import memory_budget

__all__ = [
    "as_float_array",
    "check_arm",
    "check_bool",
    "check_choice",
    "check_int",
    "check_max_configurations",
    "check_memory_limit",
    "check_real",
    "check_seed",
    "check_work",
    "gib",
]


def check_int(
    name: str, value: Any, minimum: int, *, maximum: int | None = None, note: str = ""
) -> int:
    """``value`` as an int, which must be a Python or numpy integer (not a bool) in
    ``[minimum, maximum]`` (no upper bound when ``maximum`` is None); ``note`` is
    added to the message (what the number means)."""
    bound = f">= {minimum}" if maximum is None else f"in [{minimum}, {maximum}]"
    what = f"{name}: expected an integer {bound}{note}"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise InputTypeError(f"{what}, got {value!r}")
    if value < minimum or (maximum is not None and value > maximum):
        raise InputError(f"{what}, got {value}")
    return int(value)


def check_bool(name: str, value: Any) -> bool:
    """``value``, which must be ``True`` or ``False`` (numpy bools included)."""
    if not isinstance(value, (bool, np.bool_)):
        raise InputTypeError(f"{name}: expected True or False, got {value!r}")
    return bool(value)


def check_real(name: str, value: Any, *, finite: bool = True) -> float:
    """``value`` as a float: a Python or numpy real number (not a bool), finite
    unless ``finite=False`` (when the core checks the value's range)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        raise InputTypeError(f"{name}: expected a number, got {type(value).__name__}")
    x = float(value)
    if finite and not math.isfinite(x):
        raise InputError(f"{name}: expected a finite number, got {x}")
    return x


def check_choice(name: str, value: Any, allowed: Iterable[str]) -> str:
    """``value``, one of the strings ``allowed``."""
    options = tuple(allowed)
    if not isinstance(value, str) or value not in options:
        raise InputError(f"{name}: expected one of {options}, got {value!r}")
    return value


def check_arm(arm: Any) -> None:
    """Refuses anything but an arm (the core's ``Arm`` or a subclass)."""
    if not isinstance(arm, _core.Arm):
        raise InputTypeError(f"arm: expected an arm5dof.Arm, got {type(arm).__name__}")


def check_memory_limit(memory_limit: int | None) -> int:
    """The memory budget in bytes: ``memory_limit`` (an int >= 0), or
    :func:`arm5dof.workspace.memory_budget` when it is None."""
    if memory_limit is None:
        return memory_budget()
    return min(check_int("memory_limit", memory_limit, 0, note=" (bytes) or None"), 2**64 - 1)


def check_seed(seed: Any) -> int:
    """A random stream's seed: an int in [0, 2**64)."""
    return check_int("seed", seed, 0, maximum=2**64 - 1)


def check_max_configurations(limit: int | None) -> int | None:
    """A ``max_configurations`` guard: an int >= 1, or None (no guard)."""
    return None if limit is None else check_int("max_configurations", limit, 1)


def check_work(
    caller: str, count: int, limit: int | None, what: str, rate: float, instead: str
) -> None:
    """Refuses ``count`` units of work above ``limit`` (``max_configurations``),
    before any work, with how long it would take at ``rate`` per second."""
    if limit is not None and count > limit:
        raise InputError(
            f"{caller}: {what} {count:.3g} configurations, more than "
            f"max_configurations={limit:.3g} (about {count / rate / 3600:.3g} h at the "
            f"~{rate:.0e} configurations/s measured on 2 cores); use {instead}, or "
            "raise max_configurations (None removes the guard)"
        )


def gib(b: float) -> str:
    """``b`` bytes in GiB, for messages."""
    return f"{b / 2**30:.2f} GiB"


def as_float_array(obj: Any, name: str) -> np.ndarray:
    """Converts an array-like of real numbers to a float64 array (the core's reader of
    every array argument, and the Python layer's).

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
    if kind not in "iuf" or (isinstance(obj, (list, tuple)) and has_bool(obj, arr.ndim)):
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


def has_bool(obj: Any, ndim: int) -> bool:
    """Whether a (nested, ``ndim`` levels) list or tuple holds a bool, which numpy
    would read as 0 or 1. C-speed iteration: no Python call per element."""
    items: Any = [obj]
    for _ in range(ndim):
        items = itertools.chain.from_iterable(items)
    types = set(map(type, items))
    return bool in types or np.bool_ in types
