"""Checks of plain Python arguments (ints, flags) shared by the Python layer.

Array arguments are checked in the Rust core; these cover the few scalars that the
Python functions use themselves. A value of the wrong type raises
:class:`InputTypeError`, one out of range :class:`InputError`, both naming the
argument.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from arm5dof._errors import InputError, InputTypeError

__all__ = ["check_int", "check_bool", "check_real"]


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
