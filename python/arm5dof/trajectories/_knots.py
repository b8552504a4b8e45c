"""Checks of the trajectory inputs: knots, knot times, samples per segment, limits.

Shared by the interpolation and time-scaling modules; each names the argument
and the element at fault, as the Rust core does.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from arm5dof import _core
from arm5dof._errors import InputError
from arm5dof._validate import as_float_array, check_int

if TYPE_CHECKING:
    from arm5dof.arm import Arm

__all__ = [
    "finite",
    "knots",
    "knot_times",
    "M_MAX",
    "points_per_segment",
    "positive_limits",
    "per_joint",
    "limit_vector",
    "joint_bounds",
]


def finite(a: np.ndarray, name: str) -> np.ndarray:
    """``a``, or an :class:`InputError` naming its first NaN or infinity."""
    bad = np.argwhere(~np.isfinite(a))
    if bad.size:
        at = ", ".join(str(int(i)) for i in bad[0])
        raise InputError(f"{name}[{at}]: expected a finite number, got {a[tuple(bad[0])]}")
    return a


def knots(q_knots: npt.ArrayLike) -> np.ndarray:
    q = as_float_array(q_knots, "q_knots")
    if q.ndim == 1:
        q = q[:, None]
    if q.ndim != 2 or q.shape[0] < 2 or q.shape[1] < 1:
        raise InputError(
            f"q_knots: expected shape (N, n) with N >= 2 knots, got shape {np.shape(q_knots)}"
        )
    return finite(q, "q_knots")


def knot_times(t_knots: npt.ArrayLike, n_knots: int) -> np.ndarray:
    t = as_float_array(t_knots, "t_knots")
    if t.shape != (n_knots,):
        raise InputError(f"t_knots: expected shape ({n_knots},), got shape {t.shape}")
    finite(t, "t_knots")
    if np.any(np.diff(t) <= 0):
        raise InputError("t_knots: expected strictly increasing times")
    return t


#: Largest ``m`` (points per segment): far more than any plot or controller needs.
M_MAX = 10**7


def points_per_segment(m: int) -> int:
    return check_int("m", m, 2, maximum=M_MAX, note=" (points per segment incl. knots)")


def positive_limits(value: Any, n: int, name: str) -> np.ndarray:
    v = as_float_array(value, name)
    if v.ndim == 0:
        v = np.full(n, float(v))
    if v.shape != (n,):
        raise InputError(f"{name}: expected a number or shape ({n},), got shape {v.shape}")
    if np.any(np.isnan(v)) or np.any(v <= 0):
        raise InputError(f"{name}: expected positive limits (inf = unlimited), got {v.tolist()}")
    return v


def per_joint(value: Any, n: int, name: str) -> np.ndarray:
    """``value`` (a number or ``(n,)`` of them) as ``(n,)`` real numbers; the ranges
    are checked by the core."""
    v = as_float_array(value, name)
    if v.ndim == 0:
        return np.full(n, float(v))
    if v.shape != (n,):
        raise InputError(
            f"{name}: expected a number or shape ({n},) (one per joint), got shape {v.shape}"
        )
    return v


def limit_vector(value: Any, n: int, name: str) -> np.ndarray:
    """A velocity, acceleration or jerk limit per joint: :func:`per_joint`, each
    value in ``_core.TRAJECTORY_LIMIT_RANGE`` (for the jerk, which only Ruckig reads;
    the core checks the others against the same range)."""
    v = per_joint(value, n, name)
    lo, hi = _core.TRAJECTORY_LIMIT_RANGE
    bad = np.flatnonzero(~((v >= lo) & (v <= hi)))
    if bad.size:
        j = int(bad[0])
        raise InputError(
            f"{name}: expected positive limits in [{lo:g}, {hi:g}], got {name}[{j}] = {v[j]}"
        )
    return v


def joint_bounds(
    arm: Arm | None, lower: npt.ArrayLike | None, upper: npt.ArrayLike | None, n: int
) -> tuple[np.ndarray | None, np.ndarray | None]:
    if arm is not None:
        if lower is not None or upper is not None:
            raise InputError("give either arm= or lower=/upper=, not both")
        if arm.dof != n:
            raise InputError(f"arm: has {arm.dof} joints, q_knots has {n} columns")
        return np.asarray(arm.lower, dtype=float), np.asarray(arm.upper, dtype=float)
    lo = None if lower is None else per_joint(lower, n, "lower")
    hi = None if upper is None else per_joint(upper, n, "upper")
    return lo, hi
