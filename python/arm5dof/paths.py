"""Cartesian paths for the tool: the paper's spiral, any parametric curve, polylines,
and paths of poses (position and orientation).

A *path function* is a callable ``f(s)`` that takes a 1-D array of path parameters
and returns an ``(len(s), 3)`` array of tool positions in the arm's length unit
(millimetres for :func:`arm5dof.paper_arm`). :func:`spiral_curve` and :func:`polyline`
make such functions; :func:`sample_path` turns any callable returning ``x, y, z``
into sampled points. The sampled paths are plain ``(n, 3)`` float arrays.

A *pose path* (:func:`pose_path`, and :func:`line_path` or :func:`polyline` given
``(K, 4, 4)`` poses) moves the tool point on straight lines and turns the tool along
the geodesic of SO(3) (SLERP) between consecutive waypoints, both at constant speed
over a segment: SO(3)×R³ rather than SE(3). The screw motion of SE(3)'s geodesic
would swing the tool point off the straight line whenever the tool turns; SO(3)×R³
keeps it on the line, which is what a Cartesian "linear" move means in industrial
controllers (MoveIt's Pilz LIN) and in Corke's Robotics Toolbox (``ctraj``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from arm5dof._errors import InputError
from arm5dof._rotations import rotation_angle, slerp
from arm5dof._validate import as_float_array, check_int

__all__ = [
    "PathFunction",
    "spiral",
    "spiral_curve",
    "sample_path",
    "polyline",
    "line_path",
    "PosePath",
    "pose_path",
    "arc_path",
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


#: Largest deviation of ``R^T R`` from the identity accepted for a rotation, the
#: core's (``RIGID_TOL`` of rust/src/model/chain.rs).
_RIGID_TOL = 1e-9


def _points(waypoints: npt.ArrayLike, name: str) -> np.ndarray:
    w = as_float_array(waypoints, name)
    if w.ndim != 2 or w.shape[1] != 3 or w.shape[0] < 2:
        raise InputError(f"{name}: expected shape (K, 3) with K >= 2, got shape {w.shape}")
    if not np.all(np.isfinite(w)):
        raise InputError(f"{name}: contains NaN or inf")
    return w


def _check_rigid(t: np.ndarray, name: str) -> None:
    """A finite 4x4 rigid transform, or an InputError naming ``name``."""
    r = t[:3, :3]
    if not np.all(np.isfinite(t)):
        raise InputError(f"{name}: expected a finite 4x4 pose, got NaN or inf")
    if np.any(np.abs(t[3] - (0.0, 0.0, 0.0, 1.0)) > _RIGID_TOL):
        raise InputError(f"{name}: expected the last row 0 0 0 1, got {t[3].tolist()}")
    dev = float(np.max(np.abs(r.T @ r - np.eye(3))))
    det = float(np.linalg.det(r))
    if dev > _RIGID_TOL or det < 0.0:
        raise InputError(
            f"{name}: the rotation part is not a rotation matrix "
            f"(|R^T R - I| = {dev:.3e}, det = {det:.6f})"
        )


def _poses(waypoints: npt.ArrayLike, name: str) -> np.ndarray:
    """``(K, 4, 4)`` rigid transforms, K >= 2, or an InputError naming the first bad one."""
    w = as_float_array(waypoints, name)
    if w.ndim != 3 or w.shape[1:] != (4, 4) or w.shape[0] < 2:
        raise InputError(
            f"{name}: expected shape (K, 4, 4) of poses with K >= 2, got shape {w.shape}"
        )
    for k, t in enumerate(w):
        _check_rigid(t, f"{name}[{k}]")
    return w


def _waypoints(waypoints: npt.ArrayLike, name: str) -> np.ndarray:
    """``(K, 3)`` points or ``(K, 4, 4)`` poses, by the number of dimensions."""
    w = as_float_array(waypoints, name)
    return _poses(w, name) if w.ndim == 3 else _points(w, name)


def _segment(w0: np.ndarray, w1: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Points or poses a fraction ``u`` (``(n,)``) of the way from ``w0`` to ``w1``:
    straight in position, SLERP in rotation (SO(3)×R³, see the module's docstring)."""
    if w0.shape == (3,):
        return (1.0 - u[:, None]) * w0 + u[:, None] * w1
    out = np.zeros((u.size, 4, 4))
    out[:, :3, 3] = (1.0 - u[:, None]) * w0[:3, 3] + u[:, None] * w1[:3, 3]
    out[:, :3, :3] = slerp(w0[:3, :3], w1[:3, :3], u)
    out[:, 3, 3] = 1.0
    exact = u == 1.0  # the knots exactly as given, not as SLERP rounds them
    out[exact] = w1
    out[u == 0.0] = w0
    return out


def _lengths(w: np.ndarray) -> np.ndarray:
    """Distance between consecutive waypoints' positions, length units."""
    pos = w if w.ndim == 2 else w[:, :3, 3]
    return np.linalg.norm(np.diff(pos, axis=0), axis=1)


def _steps_for(ratio: np.ndarray, name: str, value: float) -> np.ndarray:
    if not np.sum(ratio) <= _MAX_POINTS:
        raise InputError(
            f"{name}: {value!r} gives {np.sum(ratio):.3g} points over the waypoints; "
            f"expected at most {_MAX_POINTS} (use a larger {name})"
        )
    return np.maximum(1, np.ceil(ratio - 1e-12).astype(int))


def _spacing(spacing: Any) -> float:
    h = _finite(spacing, "spacing")
    if h <= 0:
        raise InputError(f"spacing: expected a positive length, got {spacing!r}")
    return h


def _angular_spacing(angular_spacing: Any) -> float:
    a = _finite(angular_spacing, "angular_spacing")
    if a <= 0:
        raise InputError(
            f"angular_spacing: expected a positive angle in radians, got {angular_spacing!r}"
        )
    return a


def _steps(w: np.ndarray, spacing: float | None, angular_spacing: float | None) -> np.ndarray:
    """Equal steps per segment: as many as the finer of the two spacings needs."""
    steps = np.ones(w.shape[0] - 1, dtype=int)
    if spacing is not None:
        h = _spacing(spacing)
        with np.errstate(over="ignore"):
            steps = np.maximum(steps, _steps_for(_lengths(w) / h, "spacing", h))
    if angular_spacing is not None:
        a = _angular_spacing(angular_spacing)
        angles = rotation_angle(w[:-1, :3, :3], w[1:, :3, :3])
        with np.errstate(over="ignore"):
            steps = np.maximum(steps, _steps_for(angles / a, "angular_spacing", a))
    if np.sum(steps) + 1 > _MAX_POINTS:
        raise InputError(
            f"spacing, angular_spacing: together they give {np.sum(steps) + 1} points; "
            f"expected at most {_MAX_POINTS}"
        )
    return steps


def _sample(w: np.ndarray, steps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The samples of every segment, shared waypoints once, and their path parameter
    (waypoint ``k`` at ``s = k``)."""
    parts, s = [w[:1]], [np.zeros(1)]
    for k, st in enumerate(steps):
        u = np.arange(1, st + 1) / st
        parts.append(_segment(w[k], w[k + 1], u))
        s.append(k + u)
    return np.concatenate(parts, axis=0), np.concatenate(s)


def polyline(waypoints: npt.ArrayLike) -> PathFunction:
    """A path function through the waypoints, straight between consecutive ones.

    The parameter ``s`` runs from 0 at the first waypoint to ``K - 1`` at the last;
    waypoint ``k`` is at ``s = k`` and ``s`` is clipped to ``[0, K - 1]``. Given
    poses, the function returns poses: the position moves on the straight line and
    the rotation along SLERP, both at constant speed over a segment (SO(3)×R³, see
    :func:`pose_path`).

    Args:
        waypoints: ``(K, 3)`` positions or ``(K, 4, 4)`` poses (homogeneous rigid
            transforms), K >= 2, length units.

    Returns:
        The path function ``s -> (len(s), 3)`` (or ``(len(s), 4, 4)`` for poses).
    """
    w = _waypoints(waypoints, "waypoints").copy()
    k_last = w.shape[0] - 1

    def f(s: np.ndarray) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        if not np.all(np.isfinite(s)):
            raise InputError("s: expected finite path parameters, got NaN or inf")
        shape = s.shape
        s = np.clip(s.ravel(), 0.0, k_last)
        i = np.minimum(np.floor(s).astype(np.intp), k_last - 1)
        u = s - i
        if w.ndim == 2:  # points: all segments at once
            out = (1.0 - u[:, None]) * w[i] + u[:, None] * w[i + 1]
            return out.reshape(*shape, 3)
        out = np.empty((s.size, 4, 4))
        for k in np.unique(i):  # poses: one SLERP per segment
            sel = i == k
            out[sel] = _segment(w[k], w[k + 1], u[sel])
        return out.reshape(*shape, 4, 4)

    return f


def line_path(
    waypoints: npt.ArrayLike,
    *,
    n_per_segment: int | None = None,
    spacing: float | None = None,
    angular_spacing: float | None = None,
) -> np.ndarray:
    """Points (or poses) on straight lines between consecutive waypoints.

    Give either ``n_per_segment`` or a spacing (``spacing``, and for poses
    ``angular_spacing``, or both: each segment then gets as many steps as the finer
    one needs). Shared waypoints appear once, so every waypoint is in the result,
    exactly as given, in order. Poses move as in :func:`pose_path`.

    Args:
        waypoints: ``(K, 3)`` positions or ``(K, 4, 4)`` poses, K >= 2, length units.
        n_per_segment: points per segment including both ends (>= 2), the same for
            every segment.
        spacing: the largest distance between consecutive points, length units;
            each segment gets ``ceil(length / spacing)`` equal steps.
        angular_spacing: for poses, the largest rotation between consecutive poses,
            radians; each segment gets at least ``ceil(angle / angular_spacing)``
            equal steps.

    Returns:
        ``(M, 3)`` array of positions, length units, or ``(M, 4, 4)`` poses.
    """
    w = _waypoints(waypoints, "waypoints")
    if angular_spacing is not None and w.ndim == 2:
        raise InputError(
            "angular_spacing: only for waypoints that are poses (K, 4, 4); "
            f"got points of shape {w.shape}"
        )
    by_spacing = spacing is not None or angular_spacing is not None
    if (n_per_segment is None) == (not by_spacing):
        raise InputError(
            "line_path: give exactly one of n_per_segment= or spacing= (angular_spacing=)"
        )
    if n_per_segment is not None:
        steps = np.full(w.shape[0] - 1, check_int("n_per_segment", n_per_segment, 2) - 1)
    else:
        steps = _steps(w, spacing, angular_spacing)
    return _sample(w, steps)[0]


@dataclass(frozen=True, repr=False)
class PosePath:
    """Samples of a pose path, from :func:`pose_path`.

    Attributes:
        poses: ``(N, 4, 4)`` tool poses (homogeneous rigid transforms), length units.
        s: ``(N,)`` path parameter of every sample: waypoint ``k`` is at ``s = k``,
            and ``s`` grows linearly with distance and with angle within a segment.
        knot_index: ``(K,)`` index into ``poses`` of every waypoint, which is there
            exactly as given.
    """

    poses: np.ndarray
    s: np.ndarray
    knot_index: np.ndarray

    @property
    def positions(self) -> np.ndarray:
        """``(N, 3)`` tool positions, length units."""
        return self.poses[:, :3, 3]

    def __len__(self) -> int:
        return int(self.s.size)

    def __repr__(self) -> str:
        return f"PosePath({self.s.size} poses, {self.knot_index.size} waypoints)"


def pose_path(
    waypoints: npt.ArrayLike,
    *,
    spacing: float,
    angular_spacing: float,
    blend: float | None = None,
) -> PosePath:
    """Tool poses on straight lines through the waypoints, turning by SLERP.

    Between consecutive waypoints the tool point moves on the straight line and the
    tool turns about one fixed axis (the geodesic of SO(3), Shoemake's SLERP), both
    at constant speed over the segment. This is interpolation in SO(3)×R³, not along
    SE(3)'s geodesic (a screw motion): the screw would swing the tool point off the
    line whenever the tool turns, while SO(3)×R³ keeps it on the line, as a
    Cartesian linear move does in MoveIt's Pilz LIN and in the Robotics Toolbox's
    ``ctraj``. Each segment is cut into equal steps, as many as the finer of the two
    spacings needs, so consecutive samples are at most ``spacing`` apart and turn by
    at most ``angular_spacing``; the waypoints are samples, exactly as given.

    With ``blend``, every corner between two straight segments is rounded off: the
    path leaves the first line ``blend`` before the waypoint and joins the next
    ``blend`` after it (less where a segment is shorter than twice that, so blends
    never overlap) on the circular arc tangent to both lines, and turns meanwhile
    by SLERP between the poses where it leaves and joins. A blended waypoint is
    passed near, not through: its sample (``knot_index``, at ``s = k``) is the arc's
    middle, the point of the arc nearest the waypoint, with the rotation halfway
    along the blend. Position and velocity direction stay continuous at the
    blend's ends.

    Args:
        waypoints: ``(K, 4, 4)`` tool poses (homogeneous rigid transforms: rotation
            block orthonormal with determinant +1, last row 0 0 0 1), K >= 2,
            length units.
        spacing: the largest distance between consecutive samples, length units.
        angular_spacing: the largest rotation between consecutive samples, radians.
        blend: the corner radius: the distance from a waypoint at which the path
            leaves and joins the straight lines, length units; ``None`` or 0 for
            sharp corners through the waypoints.

    Returns:
        The samples, their path parameter and the index of every waypoint.

    Raises:
        InputError: ``waypoints`` is not ``(K, 4, 4)`` rigid transforms (the message
            names the first bad one), or a spacing is not a positive finite number
            or so small that the path would exceed 10**8 samples, or ``blend`` is
            negative or not a number.
    """
    w = _poses(waypoints, "waypoints")
    if spacing is None or angular_spacing is None:
        raise InputError(
            "pose_path: give both spacing= (length units) and angular_spacing= (radians)"
        )
    r = 0.0 if blend is None else _finite(blend, "blend")
    if r < 0:
        raise InputError(f"blend: expected a corner radius >= 0 (length units), got {blend!r}")
    if r > 0 and w.shape[0] > 2:
        return _blended(w, _spacing(spacing), _angular_spacing(angular_spacing), r)
    steps = _steps(w, spacing, angular_spacing)
    poses, s = _sample(w, steps)
    knots = np.concatenate([[0], np.cumsum(steps)])
    return PosePath(poses=poses, s=s, knot_index=knots)


def _pose(value: npt.ArrayLike, name: str) -> np.ndarray:
    """One ``(4, 4)`` rigid transform, or an InputError naming ``name``."""
    t = as_float_array(value, name)
    if t.shape != (4, 4):
        raise InputError(f"{name}: expected a 4x4 pose, got shape {t.shape}")
    _check_rigid(t, name)
    return t


@dataclass(frozen=True)
class _Circle:
    """The circle through three points: centre, radius, and the in-plane basis
    (``e1`` towards the first point, ``e2`` a quarter turn on towards the others)."""

    center: np.ndarray
    radius: float
    e1: np.ndarray
    e2: np.ndarray

    def angle(self, p: np.ndarray) -> float:
        """Angle of ``p`` from ``e1``, in [0, 2 pi)."""
        d = p - self.center
        return float(np.arctan2(d @ self.e2, d @ self.e1) % (2.0 * np.pi))

    def at(self, phi: np.ndarray) -> np.ndarray:
        c, s = np.cos(phi)[:, None], np.sin(phi)[:, None]
        return self.center + self.radius * (c * self.e1 + s * self.e2)


def _circle(p0: np.ndarray, p1: np.ndarray, p2: np.ndarray) -> _Circle:
    """The circumcircle of a triangle: ``c = p0 + (|u|^2 (v x n) + |v|^2 (n x u)) /
    (2 |n|^2)`` with ``u = p1 - p0``, ``v = p2 - p0``, ``n = u x v``; ``p0, p1, p2``
    go round it anticlockwise about ``n``."""
    u, v = p1 - p0, p2 - p0
    n = np.cross(u, v)
    nn = float(n @ n)
    scale = max(float(u @ u), float(v @ v))
    if nn <= (1e-12 * scale) ** 2 or scale == 0.0:
        raise InputError(
            "via: its position is on the line through start and goal (or two of the "
            "three coincide), so no circle passes through them; expected three "
            "positions not in a line"
        )
    c = p0 + (float(u @ u) * np.cross(v, n) + float(v @ v) * np.cross(n, u)) / (2.0 * nn)
    r = float(np.linalg.norm(p0 - c))
    e1 = (p0 - c) / r
    e2 = np.cross(n / math.sqrt(nn), e1)
    return _Circle(center=c, radius=r, e1=e1, e2=e2)


def _arc_steps(length: float, theta: float, spacing: float, angular_spacing: float) -> int:
    ratios = np.array([[length / spacing, theta / angular_spacing]])
    return int(
        max(
            _steps_for(ratios[:, 0], "spacing", spacing)[0],
            _steps_for(ratios[:, 1], "angular_spacing", angular_spacing)[0],
        )
    )


def arc_path(
    start: npt.ArrayLike,
    via: npt.ArrayLike,
    goal: npt.ArrayLike,
    *,
    spacing: float,
    angular_spacing: float,
) -> PosePath:
    """Tool poses on the circular arc from ``start`` through ``via`` to ``goal``.

    The tool point moves at constant speed on the circle through the three
    positions (the arc that passes ``via``, like MoveIt's Pilz CIRC with an interim
    point); the tool turns by SLERP from ``start`` to ``via`` and on to ``goal``, at
    constant angular speed over each of the two arcs. Unlike Pilz CIRC, ``via``'s
    orientation is honoured: for Pilz's motion, give ``via`` the orientation halfway
    along the SLERP from ``start`` to ``goal``. Each of the two arcs is cut into
    equal steps, as many as the finer spacing needs; the three poses are samples,
    exactly as given, at ``s = 0, 1, 2``.

    Args:
        start: ``(4, 4)`` first pose (homogeneous rigid transform), length units.
        via: ``(4, 4)`` pose on the arc between them.
        goal: ``(4, 4)`` last pose.
        spacing: the largest distance between consecutive samples along the arc,
            length units (the chord is shorter).
        angular_spacing: the largest rotation between consecutive samples, radians.

    Returns:
        The samples, their path parameter and the index of the three poses.

    Raises:
        InputError: a pose is not a 4x4 rigid transform, the three positions are
            in a line (no circle), or a spacing is not a positive finite number.
    """
    w = np.stack([_pose(start, "start"), _pose(via, "via"), _pose(goal, "goal")])
    h, a = _spacing(spacing), _angular_spacing(angular_spacing)
    circle = _circle(w[0, :3, 3], w[1, :3, 3], w[2, :3, 3])
    phi = [0.0, circle.angle(w[1, :3, 3]), circle.angle(w[2, :3, 3])]
    parts, s, knots = [w[:1]], [np.zeros(1)], [0]
    for k in range(2):
        theta = float(rotation_angle(w[k, :3, :3], w[k + 1, :3, :3]))
        n = _arc_steps(circle.radius * (phi[k + 1] - phi[k]), theta, h, a)
        u = np.arange(1, n + 1) / n
        seg = _segment(w[k], w[k + 1], u)  # rotation by SLERP, the knots exact
        inner = u < 1.0
        seg[inner, :3, 3] = circle.at(phi[k] + u[inner] * (phi[k + 1] - phi[k]))
        parts.append(seg)
        s.append(k + u)
        knots.append(knots[-1] + n)
    return PosePath(poses=np.concatenate(parts), s=np.concatenate(s), knot_index=np.array(knots))


def _on_segment(w0: np.ndarray, w1: np.ndarray, f: float) -> np.ndarray:
    """The pose a fraction ``f`` along the segment from ``w0`` to ``w1``."""
    return _segment(w0, w1, np.array([f]))[0]


def _blend_arc(w: np.ndarray, k: int, d: float) -> tuple[_Circle, float] | None:
    """The arc tangent to segments ``k - 1`` and ``k`` at distance ``d`` from waypoint
    ``k``, as a circle (angle 0 where it leaves the first line) and its angle; None
    where the lines do not turn (or turn back on themselves)."""
    p = w[:, :3, 3]
    u_in, u_out = p[k] - p[k - 1], p[k + 1] - p[k]
    u_in, u_out = u_in / np.linalg.norm(u_in), u_out / np.linalg.norm(u_out)
    gamma = float(np.arccos(np.clip(u_in @ u_out, -1.0, 1.0)))  # the turn
    if d <= 0.0 or gamma < 1e-9 or gamma > np.pi - 1e-6:
        return None
    rho = d / math.tan(gamma / 2.0)
    n1 = u_out - (u_out @ u_in) * u_in
    n1 /= np.linalg.norm(n1)
    enter = p[k] - d * u_in
    return _Circle(center=enter + rho * n1, radius=rho, e1=-n1, e2=u_in), gamma


def _blended(w: np.ndarray, h: float, a: float, r: float) -> PosePath:
    """:func:`pose_path` with corners blended by arcs of ``r`` (see there)."""
    lengths = _lengths(w)
    if np.any(lengths == 0.0):
        k = int(np.argmax(lengths == 0.0))
        raise InputError(
            f"blend: waypoints[{k}] and waypoints[{k + 1}] are at the same position, "
            "so the corner between them has no direction to blend; expected distinct "
            "positions (or blend=None)"
        )
    kk = w.shape[0] - 1
    arcs: list[tuple[_Circle, float] | None] = [None] * (kk + 1)
    trim = np.zeros(kk + 1)  # distance cut off the lines at each waypoint
    for k in range(1, kk):
        d = min(r, 0.5 * lengths[k - 1], 0.5 * lengths[k])
        arcs[k] = _blend_arc(w, k, d)
        trim[k] = d if arcs[k] is not None else 0.0
    # (pose at start, pose at end, s at start, s at end, arc or None) of every piece
    pieces: list[tuple[np.ndarray, np.ndarray, float, float, Any]] = []
    knot_piece = [0]
    for k in range(kk):
        f0, f1 = trim[k] / lengths[k], 1.0 - trim[k + 1] / lengths[k]
        a0 = w[k] if f0 == 0.0 else _on_segment(w[k], w[k + 1], f0)
        a1 = w[k + 1] if f1 == 1.0 else _on_segment(w[k], w[k + 1], f1)
        if f1 > f0:
            pieces.append((a0, a1, k + f0, k + f1, None))
        arc = arcs[k + 1]
        if arc is not None:
            circle, gamma = arc
            b1 = _on_segment(w[k + 1], w[k + 2], trim[k + 1] / lengths[k + 1])
            mid = _on_segment(a1, b1, 0.5)
            mid[:3, 3] = circle.at(np.array([gamma / 2.0]))[0]
            pieces.append((a1, mid, k + f1, k + 1.0, (circle, 0.0, gamma / 2.0)))
            knot_piece.append(len(pieces))  # the blended waypoint: the arc's middle
            s1 = k + 1.0 + trim[k + 1] / lengths[k + 1]
            pieces.append((mid, b1, k + 1.0, s1, (circle, gamma / 2.0, gamma)))
        else:
            knot_piece.append(len(pieces))
    parts, s, ends = [w[:1]], [np.zeros(1)], [0]
    for b0, b1, s0, s1, arc in pieces:
        if arc is None:
            length = float(np.linalg.norm(b1[:3, 3] - b0[:3, 3]))
        else:
            length = arc[0].radius * (arc[2] - arc[1])
        theta = float(rotation_angle(b0[:3, :3], b1[:3, :3]))
        n = _arc_steps(length, theta, h, a)
        u = np.arange(1, n + 1) / n
        seg = _segment(b0, b1, u)
        if arc is not None:
            inner = u < 1.0
            seg[inner, :3, 3] = arc[0].at(arc[1] + u[inner] * (arc[2] - arc[1]))
        parts.append(seg)
        s.append(s0 + u * (s1 - s0))
        ends.append(ends[-1] + n)
    knots = np.array([ends[i] for i in knot_piece])
    return PosePath(poses=np.concatenate(parts), s=np.concatenate(s), knot_index=knots)
