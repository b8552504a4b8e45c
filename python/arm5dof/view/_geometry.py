"""The arm's drawn skeleton from its frames: pure numpy, no viewer library.

The viewer shows the scene in metres (the unit viser's grid and camera are made for):
:func:`display_scale` converts the arm's length unit. The skeleton of an arm without
link geometry is one cylinder per straight piece between consecutive joint frames
(for DH rows, via the point ``d`` along the previous z axis, so that a DH link bends
where its transform does), one marker per joint along its axis, and the tool frame.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

_F = npt.NDArray[np.float64]

#: Metres per length unit, for the units arms are written in; any other unit is
#: drawn as metres.
METRES_PER_UNIT = {"m": 1.0, "cm": 0.01, "mm": 0.001, "um": 1e-6, "in": 0.0254, "ft": 0.3048}


def display_scale(arm: Any) -> float:
    """Metres per length unit of ``arm`` (1 for a unit not in :data:`METRES_PER_UNIT`)."""
    return METRES_PER_UNIT.get(str(arm.length_unit).strip().lower(), 1.0)


class Joint(NamedTuple):
    """Where joint ``i`` is drawn: its frame index in ``fk_frames`` and its axis."""

    frame: int  # index of the frame whose origin the joint sits at
    axis: _F  # (3,) unit axis in that frame's coordinates
    kind: str  # "R" or "P"


def body_frames(arm: Any, frames: _F) -> _F:
    """``fk_frames`` with the tool transform taken off the last frame: the n+1 link
    frames (base, then the frame after each joint), shape (n+1, 4, 4)."""
    body = np.array(frames, dtype=float)
    body[-1] = body[-1] @ np.linalg.inv(np.asarray(arm.tool, dtype=float))
    return body


def joints(arm: Any) -> list[Joint]:
    """The frame and local axis of every joint, in order.

    Standard DH: joint ``i`` turns or slides about z of frame ``i-1``; modified DH:
    about z of frame ``i`` (Craig). A general chain (URDF): about its own axis in
    frame ``i`` (the child link's frame, which the joint's motion leaves the axis of).
    """
    z = np.array([0.0, 0.0, 1.0])
    out = []
    general = None if arm.is_dh else arm.joints
    for i, kind in enumerate(arm.kinds):
        if general is not None:
            axis = np.asarray(general[i][2], dtype=float)
            out.append(Joint(i + 1, axis / np.linalg.norm(axis), kind))
        else:
            out.append(Joint(i + 1 if arm.modified else i, z, kind))
    return out


def skeleton_points(arm: Any, body: _F) -> _F:
    """The polyline the links are drawn along, (K, 3) in the arm's units: each frame
    origin, with the DH elbow ``origin_{i-1} + d_i z_{i-1}`` (standard DH) or
    ``origin_{i-1} + a_i x_{i-1}`` (modified DH) between consecutive origins."""
    pts = [body[0, :3, 3]]
    for i in range(1, len(body)):
        prev, here = body[i - 1], body[i, :3, 3]
        if arm.is_dh:
            pts.append(_dh_elbow(arm, i, prev, here))
        pts.append(here)
    return np.array(pts)


def _dh_elbow(arm: Any, i: int, prev: _F, here: _F) -> _F:
    """The corner of DH link ``i`` seen from frame ``i-1`` (see :func:`skeleton_points`)."""
    if arm.modified:
        # modified: x_{i-1} by a_{i-1}, then along z_i; the corner lies on x_{i-1}
        a = float(np.dot(here - prev[:3, 3], prev[:3, 0]))
        return prev[:3, 3] + a * prev[:3, 0]
    d = float(np.dot(here - prev[:3, 3], prev[:3, 2]))
    return prev[:3, 3] + d * prev[:3, 2]


def segment_pose(a: _F, b: _F) -> tuple[_F, _F, float]:
    """Position, quaternion (w, x, y, z) and length that map the unit cylinder from
    (0, 0, 0) to (0, 0, 1) onto the segment ``a -> b`` (scaled by the length on z)."""
    d = b - a
    length = float(np.linalg.norm(d))
    if length <= 0.0:
        return a, np.array([1.0, 0.0, 0.0, 0.0]), 0.0
    return a, quat_from_z(d / length), length


def quat_from_z(u: _F) -> _F:
    """The shortest rotation that takes +z onto the unit vector ``u``, as (w, x, y, z)."""
    w = 1.0 + float(u[2])
    if w < 1e-12:  # u = -z: half a turn about x
        return np.array([0.0, 1.0, 0.0, 0.0])
    q = np.array([w, -u[1], u[0], 0.0])  # (1 + z.u, z x u)
    return q / np.linalg.norm(q)


def quat_from_matrix(r: _F) -> _F:
    """The unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's method)."""
    m = np.asarray(r, dtype=float)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    out = np.array(q)
    return out / np.linalg.norm(out)


def matrix_from_quat(wxyz: npt.ArrayLike) -> _F:
    """The rotation matrix of a quaternion (w, x, y, z) (normalised first)."""
    w, x, y, z = np.asarray(wxyz, dtype=float) / np.linalg.norm(np.asarray(wxyz, dtype=float))
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def reach(arm: Any) -> float:
    """A size of the arm for drawing, in its units: the largest distance of a frame
    origin from the base over the lower, middle and upper configurations (the limits
    clipped to one turn / the middle where infinite), at least 1e-9."""
    lo = np.where(np.isfinite(arm.lower), arm.lower, -np.pi)
    hi = np.where(np.isfinite(arm.upper), arm.upper, np.pi)
    qs = np.stack([lo, 0.5 * (lo + hi), hi, np.clip(np.zeros(arm.dof), lo, hi)])
    frames = np.asarray(arm.fk_frames(qs))
    base = np.asarray(arm.base)[:3, 3]
    return max(float(np.linalg.norm(frames[..., :3, 3] - base, axis=-1).max()), 1e-9)


def unit_cylinder(segments: int = 24) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.uint32]]:
    """A closed cylinder of radius 1 from z = 0 to z = 1: (vertices, faces)."""
    t = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    ring = np.stack([np.cos(t), np.sin(t)], axis=1)
    bottom = np.column_stack([ring, np.zeros(segments)])
    top = np.column_stack([ring, np.ones(segments)])
    verts = np.vstack([bottom, top, [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]])
    k = np.arange(segments)
    k1 = (k + 1) % segments
    c0, c1 = 2 * segments, 2 * segments + 1
    side = np.concatenate(
        [np.stack([k, k1, k1 + segments], 1), np.stack([k, k1 + segments, k + segments], 1)]
    )
    caps = np.concatenate(
        [
            np.stack([np.full(segments, c0), k1, k], 1),
            np.stack([np.full(segments, c1), k + segments, k1 + segments], 1),
        ]
    )
    return verts.astype(np.float32), np.concatenate([side, caps]).astype(np.uint32)
