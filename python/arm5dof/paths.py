"""Cartesian paths for the tool: the paper's spiral, any parametric curve, polylines.

A *path function* is a callable ``f(s)`` that takes a 1-D array of path parameters
and returns an ``(len(s), 3)`` array of tool positions in the arm's length unit
(millimetres for :func:`arm5dof.paper_arm`). :func:`spiral_curve` and :func:`polyline`
make such functions; :func:`sample_path` turns any callable returning ``x, y, z``
into sampled points. The sampled paths are plain ``(n, 3)`` float arrays.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from arm5dof._errors import InputError
from arm5dof._validate import check_int

__all__ = [
    "PathFunction",
    "spiral",
    "spiral_curve",
    "sample_path",
    "polyline",
    "line_path",
]

#: Largest number of points :func:`line_path` makes (2.4 GB of positions).
_MAX_POINTS = 10**8

#: ``f(s) -> (len(s), 3)`` positions for a 1-D array of path parameters ``s``.
PathFunction = Callable[[np.ndarray], np.ndarray]


def _vec3(value: Any, name: str) -> np.ndarray:
    v = np.asarray(value, dtype=float)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise InputError(f"{name}: expected 3 finite numbers (x, y, z), got {value!r}")
    return v


def _finite(value: Any, name: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected a finite number, got {value!r}") from None
    if not math.isfinite(x):
        raise InputError(f"{name}: expected a finite number, got {value!r}")
    return x


def spiral_curve(
    *,
    center: Sequence[float] = (75.0, -100.0, 13.0),
    radius: float = 50.0,
    rise: float = 0.2 * math.pi,
) -> PathFunction:
    """The spiral of the paper's eq. (6) as a path function of ``t`` (turns).

    ``x = cx + r cos(2 pi t)``, ``y = cy + r sin(2 pi t)``, ``z = cz + rise * t``:
    one turn per unit of ``t`` and ``rise`` length units of height per turn. The
    defaults are the paper's (millimetres).

    Args:
        center: (x, y, z) of the spiral's axis at ``t = 0``, length units.
        radius: radius of the circle, length units.
        rise: height gained per turn, length units.

    Returns:
        The path function ``t -> (len(t), 3)``.
    """
    c = _vec3(center, "center")
    r = _finite(radius, "radius")
    h = _finite(rise, "rise")

    def f(t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        w = 2.0 * np.pi * t
        return np.stack([c[0] + r * np.cos(w), c[1] + r * np.sin(w), c[2] + h * t], axis=-1)

    return f


def spiral(
    n: int = 145,
    *,
    center: Sequence[float] = (75.0, -100.0, 13.0),
    radius: float = 50.0,
    rise: float = 0.2 * math.pi,
    turns: float = 2.0,
) -> np.ndarray:
    """The paper's spiral trajectory, eq. (6), sampled at ``n`` points.

    ``t`` runs over ``[0, turns]`` in ``n`` equally spaced values with both ends
    included, and the point for ``t`` is::

        x = center[0] + radius * cos(2 pi t)      (6a)
        y = center[1] + radius * sin(2 pi t)      (6b)
        z = center[2] + rise * t                  (6c)

    The defaults are the paper's: centre (75, -100, 13) mm, radius 50 mm, a rise of
    0.2 pi mm per turn, two turns (eq. 6d: t in [0, 2]) and n = 145 points. The paper
    writes ``n = 2*76 + 1 = 145``, but 2*76 + 1 is 153; the consistent reading is
    72 samples per turn (5 degrees apart) plus the closing point, ``2*72 + 1 = 145``,
    which is what n = 145 gives here.

    Args:
        n: number of points (>= 2).
        center: (x, y, z) of the spiral's axis at ``t = 0``, length units.
        radius: radius of the circle, length units.
        rise: height gained per turn, length units.
        turns: number of turns (the end value of ``t``).

    Returns:
        ``(n, 3)`` array of positions, length units.
    """
    n = check_int("n", n, 2)
    t_end = _finite(turns, "turns")
    if t_end <= 0:
        raise InputError(f"turns: expected a positive number, got {turns!r}")
    f = spiral_curve(center=center, radius=radius, rise=rise)
    with np.errstate(over="ignore", invalid="ignore"):
        pts = f(np.linspace(0.0, t_end, int(n)))
    if not np.all(np.isfinite(pts)):
        raise InputError(f"turns: {turns!r} turns overflow the spiral's angle or height")
    return pts


def sample_path(f: Callable[[np.ndarray], Any], t: npt.ArrayLike) -> np.ndarray:
    """Samples a parametric curve at the parameter values ``t``.

    Args:
        f: a callable taking a 1-D array ``t`` and returning either a tuple
            ``(x, y, z)`` of arrays (or scalars) or an ``(len(t), 3)`` array.
        t: 1-D array of parameter values.

    Returns:
        ``(len(t), 3)`` float array of positions.

    Raises:
        InputError: ``t`` is not a 1-D finite array, or ``f`` returns something that is
            not three coordinates per parameter value, or non-finite values.
    """
    ts = np.asarray(t, dtype=float)
    if ts.ndim != 1 or ts.size == 0 or not np.all(np.isfinite(ts)):
        raise InputError(
            f"t: expected a non-empty 1-D array of finite numbers, got shape {ts.shape}"
        )
    out = f(ts)
    if isinstance(out, (tuple, list)):
        if len(out) != 3:
            raise InputError(f"f: expected it to return 3 coordinates (x, y, z), got {len(out)}")
        cols = [np.broadcast_to(np.asarray(c, dtype=float), ts.shape) for c in out]
        pts = np.stack(cols, axis=-1)
    else:
        pts = np.asarray(out, dtype=float)
        if pts.shape != (ts.size, 3):
            raise InputError(
                f"f: expected it to return shape ({ts.size}, 3) or a tuple (x, y, z), "
                f"got shape {pts.shape}"
            )
    if not np.all(np.isfinite(pts)):
        raise InputError("f: returned non-finite positions (NaN or inf)")
    return np.ascontiguousarray(pts)


def _points(waypoints: npt.ArrayLike, name: str) -> np.ndarray:
    w = np.asarray(waypoints, dtype=float)
    if w.ndim != 2 or w.shape[1] != 3 or w.shape[0] < 2:
        raise InputError(f"{name}: expected shape (K, 3) with K >= 2, got shape {w.shape}")
    if not np.all(np.isfinite(w)):
        raise InputError(f"{name}: contains NaN or inf")
    return w


def polyline(waypoints: npt.ArrayLike) -> PathFunction:
    """A path function through the waypoints, straight between consecutive ones.

    The parameter ``s`` runs from 0 at the first waypoint to ``K - 1`` at the last;
    waypoint ``k`` is at ``s = k`` and ``s`` is clipped to ``[0, K - 1]``.

    Args:
        waypoints: ``(K, 3)`` positions, K >= 2, length units.

    Returns:
        The path function ``s -> (len(s), 3)``.
    """
    w = _points(waypoints, "waypoints").copy()
    k_last = w.shape[0] - 1

    def f(s: np.ndarray) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        if not np.all(np.isfinite(s)):
            raise InputError("s: expected finite path parameters, got NaN or inf")
        s = np.clip(s, 0.0, k_last)
        i = np.minimum(np.floor(s).astype(np.intp), k_last - 1)
        u = (s - i)[..., None]
        return (1.0 - u) * w[i] + u * w[i + 1]

    return f


def line_path(
    waypoints: npt.ArrayLike,
    *,
    n_per_segment: int | None = None,
    spacing: float | None = None,
) -> np.ndarray:
    """Points on straight lines between consecutive waypoints.

    Give exactly one of ``n_per_segment`` and ``spacing``. Shared waypoints appear
    once, so every waypoint is in the result, in order.

    Args:
        waypoints: ``(K, 3)`` positions, K >= 2, length units.
        n_per_segment: points per segment including both ends (>= 2), the same for
            every segment.
        spacing: the largest distance between consecutive points, length units;
            each segment gets ``ceil(length / spacing)`` equal steps.

    Returns:
        ``(M, 3)`` array of positions, length units.
    """
    w = _points(waypoints, "waypoints")
    if (n_per_segment is None) == (spacing is None):
        raise InputError("line_path: give exactly one of n_per_segment= or spacing=")
    lengths = np.linalg.norm(np.diff(w, axis=0), axis=1)
    if n_per_segment is not None:
        steps = np.full(lengths.shape, check_int("n_per_segment", n_per_segment, 2) - 1)
    else:
        h = _finite(spacing, "spacing")
        if h <= 0:
            raise InputError(f"spacing: expected a positive length, got {spacing!r}")
        with np.errstate(over="ignore"):
            ratio = lengths / h
        if not np.sum(ratio) <= _MAX_POINTS:
            raise InputError(
                f"spacing: {h!r} gives {np.sum(ratio):.3g} points over the waypoints; "
                f"expected at most {_MAX_POINTS} (use a larger spacing)"
            )
        steps = np.maximum(1, np.ceil(ratio - 1e-12).astype(int))
    parts = [w[:1]]
    for k, st in enumerate(steps):
        u = (np.arange(1, st + 1) / st)[:, None]
        parts.append((1.0 - u) * w[k] + u * w[k + 1])
    return np.concatenate(parts, axis=0)
