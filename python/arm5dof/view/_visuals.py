"""The arm's link geometry as triangle meshes to draw.

Read from ``arm.visuals`` (URDF ``<visual>`` elements kept by the URDF reader: one
record per element with ``link``, ``origin`` (4x4, in the link's frame, fixed
joints folded in), ``kind`` (``"box"``, ``"cylinder"``, ``"sphere"``, ``"capsule"``,
``"mesh"``), ``size``/``radius``/``length``, ``filename`` (resolved through
``package_dirs``), ``scale``, ``rgba`` and ``frame``, the index of the link frame
the shape moves with: a link hung on a fixed joint, such as a hand, moves with the
frame of the last moving joint before it, origin included). Records without a
``frame`` are placed by ``arm.link_names`` (the base link, then the child link of
each joint). An arm without them (a DH table) has no
visuals and is drawn as its skeleton. Primitives follow URDF: centred on their
origin, cylinders and capsules along z. Meshes are read with trimesh (STL, OBJ,
and Collada when pycollada is installed); a file that cannot be read is skipped
and named in :attr:`Visuals.skipped`, and its link is drawn as skeleton.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

_F = npt.NDArray[np.float64]

#: Colour of a visual without a material colour (RGBA 0-1).
DEFAULT_RGBA = (0.75, 0.75, 0.78, 1.0)


@dataclass(frozen=True)
class Shape:
    """One visual ready to draw: a mesh in its own frame and where that frame is.

    Attributes:
        frame: index into the arm's link frames (0 = base, i = after joint i).
        origin: (4, 4) pose of the mesh in that frame, length units.
        vertices: (V, 3) float32, length units; faces: (F, 3) uint32.
        rgba: colour, 0-1 each.
        mesh: the trimesh object when it carries its own materials (Collada), else
            ``None`` (drawn in ``rgba``).
    """

    frame: int
    origin: _F
    vertices: npt.NDArray[np.float32]
    faces: npt.NDArray[np.uint32]
    rgba: tuple[float, float, float, float]
    mesh: Any = None


@dataclass
class Visuals:
    """The shapes of an arm and what could not be drawn."""

    shapes: list[Shape] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)

    def frames(self) -> set[int]:
        """The link frames that have at least one shape."""
        return {s.frame for s in self.shapes}


def arm_visuals(arm: Any) -> Visuals:
    """The shapes of ``arm.visuals`` (none when the arm has no such data)."""
    records = getattr(arm, "visuals", None)
    names = getattr(arm, "link_names", None)
    out = Visuals()
    if not records or not names:
        return out
    index = {str(name): k for k, name in enumerate(names)}
    for rec in records:
        link = str(_field(rec, "link", ""))
        frame = _field(rec, "frame", index.get(link))
        if frame is None or not 0 <= int(frame) < len(names):
            continue  # geometry of a link outside the chain (past the tip)
        try:
            shape = _shape(rec, int(frame))
        except Exception as exc:  # a mesh file trimesh cannot read: draw the rest
            out.skipped.append(f"{link}: {_field(rec, 'filename', '')} ({exc})")
            continue
        if shape is not None:
            out.shapes.append(shape)
    return out


def _field(rec: Any, name: str, default: Any = None) -> Any:
    if isinstance(rec, dict):
        return rec.get(name, default)
    return getattr(rec, name, default)


def _shape(rec: Any, frame: int) -> Shape | None:
    import trimesh

    kind = str(_field(rec, "kind", "")).lower()
    mesh = _primitive(trimesh, kind, rec) if kind != "mesh" else _mesh(trimesh, rec)
    if mesh is None:
        return None
    rgba = _field(rec, "rgba")
    color = DEFAULT_RGBA if rgba is None else tuple(float(c) for c in rgba)
    origin = np.asarray(_field(rec, "origin", np.eye(4)), dtype=float)
    own = mesh if kind == "mesh" and rgba is None and _has_material(mesh) else None
    return Shape(
        frame,
        origin,
        np.asarray(mesh.vertices, dtype=np.float32),
        np.asarray(mesh.faces, dtype=np.uint32),
        (color[0], color[1], color[2], color[3] if len(color) > 3 else 1.0),
        own,
    )


def _primitive(trimesh: Any, kind: str, rec: Any) -> Any:
    radius = _field(rec, "radius")
    length = _field(rec, "length")
    if kind == "box":
        return trimesh.creation.box(extents=np.asarray(_field(rec, "size"), dtype=float))
    if kind == "sphere":
        return trimesh.creation.icosphere(subdivisions=2, radius=float(radius))
    if kind == "cylinder":
        return trimesh.creation.cylinder(radius=float(radius), height=float(length))
    if kind == "capsule":
        return trimesh.creation.capsule(height=float(length), radius=float(radius))
    return None


def _mesh(trimesh: Any, rec: Any) -> Any:
    # the readers' own deprecation notices (pycollada on newer NumPy) are not the
    # user's to act on, and under an error filter they would skip the mesh
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        mesh = trimesh.load(str(_field(rec, "filename")), force="mesh")
    scale = _field(rec, "scale")
    if scale is not None:
        mesh.apply_scale(np.broadcast_to(np.asarray(scale, dtype=float), (3,)))
    return mesh


def _has_material(mesh: Any) -> bool:
    visual = getattr(mesh, "visual", None)
    return visual is not None and getattr(visual, "kind", None) in ("face", "vertex", "texture")
