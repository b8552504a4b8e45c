"""What the viewer draws besides the arm: maps, paths, IK knots, ghost bases, obstacles.

Every function adds named nodes to a viser scene (``server.scene``) in metres
(``scale``: metres per length unit) and returns the handles it made.

Obstacles are read from a scene object through a small interface, the records of
``scene.obstacles`` (or of iterating the scene): each has ``kind``, ``size`` and
``pose`` (attributes, dict keys or a ``(kind, size, pose)`` tuple), where ``pose``
is a (4, 4) world pose in length units and ``size`` is, per kind: ``"box"``
(x, y, z edge lengths), ``"sphere"`` (radius,), ``"cylinder"`` and ``"capsule"``
(radius, length; along the pose's z), ``"halfspace"`` (ignored: the half-space
below the pose's xy-plane, drawn as a square of the scene's size), ``"points"``
(an (M, 3) array in the pose's frame), ``"mesh"`` (vertices (V, 3), faces (F, 3)).
Other kinds are skipped and named in the returned notes.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from arm5dof import InputError
from arm5dof.view import _colors
from arm5dof.view._geometry import quat_from_matrix, unit_cylinder
from arm5dof.view._maps import Cloud

_F = npt.NDArray[np.float64]


def add_cloud(scene: Any, name: str, cloud: Cloud, scale: float, point_size: float) -> Any:
    """A cloud as squares: a voxel's edge for maps, ``point_size`` (m) for point sets."""
    if cloud.values is None:
        colors: Any = np.array(_colors.POINTS, dtype=np.uint8)
    else:
        colors = _colors.colormap(cloud.values, cloud.lo, cloud.hi)
    size = point_size if cloud.size is None else cloud.size * scale
    return scene.add_point_cloud(
        name,
        np.asarray(cloud.points * scale, dtype=np.float32),
        colors,
        point_size=size,
        point_shape="square" if cloud.size is not None else "circle",
        precision="float32",
        point_shading="flat",
    )


def legend_html(cloud: Cloud, unit: str) -> str:
    """The legend of a coloured cloud: its value, the colour bar and its ends."""
    if cloud.values is None:
        return f"<div style='font-size:0.8em'>{cloud.label}. {cloud.note}</div>"
    from arm5dof.view._colors import gradient_css

    edge = f"; voxels of {cloud.size:g} {unit}" if cloud.size is not None else ""
    note = f"<br>{cloud.note}" if cloud.note else ""
    return (
        f"<div style='font-size:0.8em'>{cloud.label}{edge}"
        f"<div style='height:10px;margin:3px 0;background:{gradient_css()}'></div>"
        f"<div style='display:flex;justify-content:space-between'>"
        f"<span>{cloud.lo:.3g}</span><span>{cloud.hi:.3g}</span></div>{note}</div>"
    )


def add_path(
    scene: Any, name: str, points: npt.ArrayLike, scale: float, width: float, color: Any
) -> Any:
    """A polyline through ``points`` (K, 3), length units."""
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) < 2:
        raise InputError(f"paths: expected (K, 3) positions with K >= 2, got shape {p.shape}")
    seg = np.stack([p[:-1], p[1:]], axis=1) * scale
    return scene.add_line_segments(name, seg.astype(np.float32), color, thickness=width)


def add_points(scene: Any, name: str, points: npt.ArrayLike, scale: float, size: float) -> Any:
    """Round dots at ``points`` (K, 3), length units (IK knots)."""
    p = np.asarray(points, dtype=np.float32).reshape(-1, 3) * np.float32(scale)
    return scene.add_point_cloud(
        name, p, np.array(_colors.KNOT, dtype=np.uint8), point_size=size, point_shape="circle"
    )


def add_ghost_base(scene: Any, name: str, candidate: Any, scale: float, size: float) -> list[Any]:
    """A base-placement candidate: a translucent pedestal, its axes and its score."""
    pose = np.asarray(candidate.base, dtype=float)
    pos, wxyz = pose[:3, 3] * scale, quat_from_matrix(pose[:3, :3])
    v, f = unit_cylinder()
    r, h = 0.06 * size, 0.015 * size
    pedestal = scene.add_mesh_simple(
        f"{name}/pedestal",
        v * [r, r, h] - [0.0, 0.0, h],
        f,
        color=_colors.GHOST,
        opacity=0.45,
        position=pos,
        wxyz=wxyz,
    )
    axes = scene.add_frame(
        f"{name}/axes", axes_length=0.1 * size, axes_radius=0.004 * size, position=pos, wxyz=wxyz
    )
    text = f"{candidate.fraction:.0%} verified"
    label = scene.add_label(f"{name}/label", text, position=pos + [0.0, 0.0, 2 * h])
    return [pedestal, axes, label]


def obstacle_records(scene: Any) -> list[tuple[str, Any, _F]]:
    """``(kind, size, pose)`` of each obstacle of a scene (see the module doc)."""
    records = getattr(scene, "obstacles", scene)
    try:
        items = list(records)
    except TypeError:
        raise InputError(
            f"scene: expected an arm5dof.Scene (records of obstacles), got {type(scene).__name__}"
        ) from None
    out = []
    for rec in items:
        if isinstance(rec, tuple):
            kind, size, pose = rec
        elif isinstance(rec, dict):
            kind, size, pose = rec["kind"], rec["size"], rec["pose"]
        else:
            kind, size, pose = rec.kind, rec.size, rec.pose
        out.append((str(kind).lower(), size, np.asarray(pose, dtype=float)))
    return out


def add_obstacles(scene: Any, obstacles: Any, scale: float, extent: float) -> list[str]:
    """Draws each obstacle in grey; returns notes on what could not be drawn.

    Args:
        extent: side of a drawn half-space, metres.
    """
    import trimesh

    notes = []
    for k, (kind, size, pose) in enumerate(obstacle_records(obstacles)):
        mesh = _obstacle_mesh(trimesh, kind, size, extent / scale)
        name = f"/scene/obstacle_{k}"
        pos, wxyz = pose[:3, 3] * scale, quat_from_matrix(pose[:3, :3])
        if kind == "points":
            pts = np.asarray(size, dtype=np.float32).reshape(-1, 3) * np.float32(scale)
            scene.add_point_cloud(
                name, pts, np.array(_colors.OBSTACLE, dtype=np.uint8), point_size=0.005,
                position=pos, wxyz=wxyz,
            )  # fmt: skip
        elif mesh is None:
            notes.append(f"obstacle {k}: kind {kind!r} not drawn")
        else:
            scene.add_mesh_simple(
                name,
                np.asarray(mesh.vertices * scale, dtype=np.float32),
                np.asarray(mesh.faces, dtype=np.uint32),
                color=_colors.OBSTACLE,
                opacity=0.6 if kind == "halfspace" else None,
                side="double",
                position=pos,
                wxyz=wxyz,
            )
    return notes


def _obstacle_mesh(trimesh: Any, kind: str, size: Any, extent: float) -> Any:
    s = np.atleast_1d(np.asarray(size, dtype=object if kind == "mesh" else float))
    if kind == "box":
        return trimesh.creation.box(extents=s[:3])
    if kind == "sphere":
        return trimesh.creation.icosphere(subdivisions=2, radius=float(s[0]))
    if kind == "cylinder":
        return trimesh.creation.cylinder(radius=float(s[0]), height=float(s[1]))
    if kind == "capsule":
        return trimesh.creation.capsule(radius=float(s[0]), height=float(s[1]))
    if kind == "halfspace":
        return trimesh.creation.box(extents=(extent, extent, 1e-3 * extent))
    if kind == "mesh":
        return trimesh.Trimesh(np.asarray(size[0], dtype=float), np.asarray(size[1]))
    return None
