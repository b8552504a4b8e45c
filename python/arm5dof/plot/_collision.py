"""The arm's collision shapes and a scene's obstacles in 3-D, colliding links highlighted.

:func:`collision_scene` draws every collision shape of the arm (``arm.collisions``)
at a configuration, placed on its link frame, every obstacle of a scene, and the
links in contact (:func:`arm5dof.collide.links_in_contact`) in red. Each drawn
shape carries a ``gid``: ``"link:<name>"`` for a link's shape, ``"scene[k]"``
for obstacle ``k`` (the names the collision queries use). Shapes are drawn as
surfaces of ``resolution`` facets around; link meshes, which the core reads from
their files, are drawn as their frame's origin only.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from arm5dof._errors import InputError
from arm5dof.plot._style import FIGSIZE_POSE, axis_label, new_figure

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from arm5dof._core import Scene
    from arm5dof.arm import Arm

__all__ = ["collision_scene", "HIT_COLOR", "LINK_COLOR", "OBSTACLE_COLOR"]

#: Face colour of a link in contact.
HIT_COLOR = "tab:red"
#: Face colour of a link that touches nothing.
LINK_COLOR = "tab:blue"
#: Face colour of the obstacles.
OBSTACLE_COLOR = "0.6"


def _apply(pose: npt.NDArray[np.float64], pts: npt.NDArray[np.float64]) -> Any:
    """Points (..., 3) mapped by the 4x4 ``pose``."""
    return pts @ pose[:3, :3].T + pose[:3, 3]


def _round(radius: float, half: float, k: int) -> npt.NDArray[np.float64]:
    """A sphere (``half = 0``) or capsule (two hemispheres ``half`` apart along z)
    as a grid (rows, k + 1, 3) of surface points in the shape's frame."""
    u = np.linspace(0, 2 * np.pi, k + 1)
    v = np.linspace(0, np.pi, k + 1)
    ring = np.stack([np.cos(u), np.sin(u), np.zeros_like(u)], axis=-1)
    rows = []
    for j, a in enumerate(v):
        z = radius * np.cos(a) + (half if j <= k // 2 else -half)
        rows.append(radius * np.sin(a) * ring + [0.0, 0.0, z])
    return np.array(rows)


def _cylinder(radius: float, length: float, k: int) -> npt.NDArray[np.float64]:
    """A closed cylinder along z, centred, as a grid (4, k + 1, 3): the bottom
    centre, the bottom and top rims, the top centre."""
    u = np.linspace(0, 2 * np.pi, k + 1)
    ring = np.stack([radius * np.cos(u), radius * np.sin(u), np.zeros_like(u)], axis=-1)
    h = np.array([0.0, 0.0, length / 2])
    return np.array([0 * ring - h, ring - h, ring + h, 0 * ring + h])


def _box_faces(size: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """The six faces (6, 4, 3) of a box of full sides ``size`` about its centre."""
    h = np.asarray(size, dtype=float) / 2
    c = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * h
    quads = [(0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5)]
    return np.array([[c[i] for i in q] for q in quads])


def _surface(ax: Any, grid: npt.NDArray[np.float64], color: Any, gid: str) -> Any:
    s = ax.plot_surface(
        grid[..., 0], grid[..., 1], grid[..., 2], color=color, alpha=0.45, linewidth=0, shade=False
    )
    s.set_gid(gid)
    return s


def _polys(ax: Any, faces: npt.NDArray[np.float64], color: Any, gid: str) -> Any:
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    p = Poly3DCollection(list(faces), facecolor=color, edgecolor="0.3", alpha=0.45, lw=0.3)
    p.set_gid(gid)
    ax.add_collection3d(p)
    return p


def _primitive(
    ax: Any, kind: str, dims: dict[str, Any], pose: Any, color: Any, gid: str, k: int
) -> tuple[Any, npt.NDArray[np.float64]]:
    """A box, sphere, cylinder or capsule at ``pose``: its artist and points."""
    if kind == "box":
        faces = _apply(pose, _box_faces(dims["size"]))
        return _polys(ax, faces, color, gid), faces.reshape(-1, 3)
    if kind == "sphere":
        grid = _apply(pose, _round(dims["radius"], 0.0, k))
    elif kind == "capsule":
        grid = _apply(pose, _round(dims["radius"], dims["length"] / 2, k))
    else:
        grid = _apply(pose, _cylinder(dims["radius"], dims["length"], k))
    return _surface(ax, grid, color, gid), grid.reshape(-1, 3)


def _link_shapes(
    ax: Any, arm: Arm, q: npt.NDArray[np.float64], hit: set[str], k: int
) -> npt.NDArray[np.float64]:
    """Every collision shape of ``arm`` at ``q``; the points drawn."""
    frames = np.asarray(arm.link_frames(q))
    pts = [frames[:, :3, 3]]
    for s in arm.collisions:
        pose = frames[s.frame] @ np.asarray(s.origin)
        color = HIT_COLOR if s.link in hit else LINK_COLOR
        gid = f"link:{s.link}"
        if s.kind == "mesh":
            pts.append(pose[None, :3, 3])
            continue
        dims = {"size": s.size, "radius": s.radius, "length": s.length}
        _, drawn = _primitive(ax, s.kind, dims, pose, color, gid, k)
        pts.append(drawn)
    return np.concatenate(pts)


def _halfspace(ax: Any, size: list[float], box: npt.NDArray[np.float64], gid: str) -> None:
    """The square of the plane ``n . x = offset`` that covers ``box``'s extent."""
    n, off = np.asarray(size[:3]), size[3]
    c = box.mean(axis=0)
    c = c - (n @ c - off) * n
    r = float(np.max(box.max(axis=0) - box.min(axis=0))) * 0.6 + 1e-9
    a = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(n, a)
    quad = np.array([c + r * (sa * a + sb * b) for sa, sb in ((-1, -1), (1, -1), (1, 1), (-1, 1))])
    _polys(ax, quad[None], OBSTACLE_COLOR, gid)


def _obstacles(ax: Any, scene: Scene, k: int) -> tuple[npt.NDArray[np.float64], list[Any]]:
    """Every bounded obstacle of ``scene``; their points and the half-spaces left."""
    pts, planes = [np.zeros((0, 3))], []
    for i, o in enumerate(scene.obstacles):
        gid = f"scene[{i}]"
        size, pose = list(o.size), np.asarray(o.pose)
        if o.kind == "halfspace":
            planes.append((size, gid))
        elif o.kind == "points":
            p = np.asarray(o.points)
            ax.scatter(p[:, 0], p[:, 1], p[:, 2], color=OBSTACLE_COLOR, s=8, gid=gid)
            pts.append(p)
        elif o.kind == "mesh":
            v = _apply(pose, np.asarray(o.points))
            _polys(ax, v[np.asarray(o.faces)], OBSTACLE_COLOR, gid)
            pts.append(v)
        else:
            dims = {
                "size": size,
                "radius": size[0],
                "length": size[1] if len(size) > 1 else 0.0,
            }
            _, drawn = _primitive(ax, o.kind, dims, pose, OBSTACLE_COLOR, gid, k)
            pts.append(drawn)
    return np.concatenate(pts), planes


def collision_scene(
    arm: Arm,
    q: npt.ArrayLike | None = None,
    scene: Scene | None = None,
    *,
    self_collision: bool = True,
    ax: Any = None,
    title: str | None = None,
    resolution: int = 16,
) -> Figure:
    """The arm's collision shapes at ``q`` with the obstacles of ``scene``.

    Links in contact (with another link when ``self_collision``, or with an
    obstacle) are drawn in red (:data:`HIT_COLOR`), the others in blue, the
    obstacles in grey; a half-space as a square of its plane over the drawing.
    Every shape's artist has a ``gid`` (``"link:<name>"``, ``"scene[k]"``).

    Args:
        arm: the arm, with collision shapes (``arm.collisions``; e.g.
            ``arm.with_collision(radius=...)``).
        q: ``(n,)`` the configuration (default ``arm.qmid``), rad / length units.
        scene: an :class:`arm5dof.Scene`, or ``None``.
        self_collision: count links touching each other as in contact.
        ax: a 3-D axes to draw into; default a new figure.
        title: the axes' title; default the links in contact.
        resolution: facets around a round shape (int >= 4).

    Raises:
        InputError: ``q`` of the wrong shape, an arm without collision shapes,
            a resolution below 4.
    """
    from arm5dof.collide import links_in_contact

    if not arm.collisions:
        raise InputError(
            "arm: no collision shapes to draw; give them with arm.with_collision(...) "
            "or Arm.from_urdf(..., collision=True)"
        )
    if isinstance(resolution, bool) or not isinstance(resolution, (int, np.integer)):
        raise InputError(f"resolution: expected an int >= 4, got {resolution!r}")
    if resolution < 4:
        raise InputError(f"resolution: expected an int >= 4, got {resolution}")
    qa = np.asarray(arm.qmid if q is None else q, dtype=float)
    if qa.shape != (arm.dof,):
        raise InputError(f"q: expected shape ({arm.dof},), got {qa.shape}")
    hit = set(links_in_contact(arm, qa, scene, self_collision=self_collision))
    fig, ax = new_figure(ax, three_d=True, figsize=FIGSIZE_POSE)
    pts = _link_shapes(ax, arm, qa, hit, int(resolution))
    planes: list[Any] = []
    if scene is not None:
        drawn, planes = _obstacles(ax, scene, int(resolution))
        pts = np.concatenate([pts, drawn])
    for size, gid in planes:
        _halfspace(ax, size, pts, gid)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    c, r = (lo + hi) / 2, max(float(np.max(hi - lo)), 1e-9) * 0.55
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)
    ax.set_box_aspect((1, 1, 1))
    unit = arm.length_unit
    ax.set_xlabel(axis_label("x", unit))
    ax.set_ylabel(axis_label("y", unit))
    ax.set_zlabel(axis_label("z", unit))
    default = "in contact: " + ", ".join(sorted(hit)) if hit else "no link in contact"
    ax.set_title(title or default)
    return fig
