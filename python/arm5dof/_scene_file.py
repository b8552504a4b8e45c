"""Scene files: the obstacles of an :class:`arm5dof.Scene` as TOML.

One ``[[obstacles]]`` table per obstacle, in the order added, with the
arguments that add it again: ``kind`` and, per kind,

* ``box``: ``size = [x, y, z]`` (full sides), ``pose`` (4x4);
* ``sphere``: ``radius``, ``pose``;
* ``cylinder``, ``capsule``: ``radius``, ``length`` (along the pose's z), ``pose``;
* ``halfspace``: ``normal = [nx, ny, nz]`` and ``offset`` (``normal . x <= offset``);
* ``mesh``: ``vertices`` (k, 3) and ``faces`` (m, 3) (in the pose's frame),
  ``hull`` (true: the convex hull), ``pose``, and ``source`` (the file it was
  read from, for information: the vertices are saved, so the file is not needed);
* ``points``: ``points`` (k, 3) and ``radius``.

Lengths in the arm's length unit; numbers are written with every digit
(``repr``), so a scene saved and loaded again has the same obstacles.
"""

from __future__ import annotations

import os
import sys
from typing import Any, TypeVar

import numpy as np

from arm5dof import _core
from arm5dof._arm_io import toml_matrix, toml_num, toml_str, toml_vec
from arm5dof._errors import Arm5dofError, InputError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python < 3.11
    import tomli as tomllib

__all__ = ["scene_to_toml", "scene_from_toml", "FORMAT"]

S = TypeVar("S", bound=_core.Scene)

#: The value of the file's ``format`` key.
FORMAT = "arm5dof scene 1"

#: The keys of each kind's table (besides ``kind``).
KEYS = {
    "box": {"size", "pose"},
    "sphere": {"radius", "pose"},
    "cylinder": {"radius", "length", "pose"},
    "capsule": {"radius", "length", "pose"},
    "halfspace": {"normal", "offset"},
    "mesh": {"vertices", "faces", "hull", "pose", "source"},
    "points": {"points", "radius"},
}


def _table(o: Any) -> list[str]:
    """The TOML lines of one obstacle."""
    kind, size = o.kind, list(o.size)
    lines = ["[[obstacles]]", f"kind = {toml_str(kind)}"]
    if kind == "box":
        lines.append(f"size = {toml_vec(size)}")
    elif kind == "sphere":
        lines.append(f"radius = {toml_num(size[0])}")
    elif kind in ("cylinder", "capsule"):
        lines += [f"radius = {toml_num(size[0])}", f"length = {toml_num(size[1])}"]
    elif kind == "halfspace":
        lines += [f"normal = {toml_vec(size[:3])}", f"offset = {toml_num(size[3])}"]
    elif kind == "mesh":
        faces = np.asarray(o.faces, dtype=np.int64)
        lines += [
            f"vertices = {toml_matrix(o.points)}",
            "faces = [" + ", ".join(f"[{a}, {b}, {c}]" for a, b, c in faces) + "]",
            f"hull = {'true' if o.hull else 'false'}",
        ]
        if o.source is not None:
            lines.append(f"source = {toml_str(o.source)}")
    elif kind == "points":
        lines += [f"points = {toml_matrix(o.points)}", f"radius = {toml_num(size[0])}"]
    if kind in ("box", "sphere", "cylinder", "capsule", "mesh"):
        lines.append(f"pose = {toml_matrix(o.pose)}")
    return lines


def scene_to_toml(scene: _core.Scene) -> str:
    """The TOML text of ``scene`` (see :meth:`arm5dof.Scene.save`)."""
    lines = [
        "# arm5dof scene: static obstacles in the world frame (the arm's length unit)",
        f"format = {toml_str(FORMAT)}",
    ]
    for o in scene.obstacles:
        lines += ["", *_table(o)]
    return "\n".join(lines) + "\n"


def _add(scene: _core.Scene, t: dict[str, Any]) -> None:
    """Adds the obstacle of table ``t`` (its keys checked) to ``scene``."""
    kind = t.get("kind")
    if kind not in KEYS:
        raise InputError(f"kind: expected one of {', '.join(KEYS)}, got {kind!r}")
    unknown = sorted(set(t) - KEYS[kind] - {"kind"})
    if unknown:
        raise InputError(f"unknown key(s) {', '.join(unknown)} for a {kind}")
    need = KEYS[kind] - {"pose", "source", "hull"}
    missing = sorted(need - set(t))
    if missing:
        raise InputError(f"a {kind} needs {', '.join(missing)}")
    pose = t.get("pose")
    if kind == "box":
        scene.add_box(t["size"], pose)
    elif kind == "sphere":
        scene.add_sphere(t["radius"], pose)
    elif kind == "cylinder":
        scene.add_cylinder(t["radius"], t["length"], pose)
    elif kind == "capsule":
        scene.add_capsule(t["radius"], t["length"], pose)
    elif kind == "halfspace":
        scene.add_halfspace(t["normal"], t["offset"])
    elif kind == "mesh":
        hull = t.get("hull", True)
        if not isinstance(hull, bool):
            raise InputError(f"hull: expected true or false, got {hull!r}")
        scene.add_mesh(np.asarray(t["vertices"], dtype=float), pose, faces=t["faces"], hull=hull)
    else:
        scene.add_points(t["points"], t["radius"])


def scene_from_toml(scene: S, path: str | os.PathLike[str]) -> S:
    """``scene`` (empty) filled with the obstacles of the file ``path``."""
    p = os.fspath(path)
    try:
        with open(p, "rb") as fh:
            doc = tomllib.load(fh)
    except OSError as exc:
        raise InputError(f"{p}: cannot read the scene file: {exc.strerror}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{p}: not a valid TOML file: {exc}") from None
    if doc.get("format") != FORMAT:
        raise InputError(
            f"{p}: format: expected {FORMAT!r} (a file written by Scene.save), "
            f"got {doc.get('format')!r}"
        )
    unknown = sorted(set(doc) - {"format", "obstacles"})
    if unknown:
        raise InputError(f"{p}: unknown key(s) {', '.join(unknown)}; expected obstacles")
    tables = doc.get("obstacles", [])
    if not isinstance(tables, list):
        raise InputError(f"{p}: obstacles: expected [[obstacles]] tables")
    for k, t in enumerate(tables):
        try:
            if not isinstance(t, dict):
                raise InputError("expected a table")
            _add(scene, t)
        except (Arm5dofError, TypeError, ValueError) as exc:
            raise InputError(f"{p}: obstacles[{k}]: {exc}") from None
    return scene
