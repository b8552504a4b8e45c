"""Collision checking: an arm's links against each other and a static scene.

The checks run in the core (``arm5dof._core.Collider``): each link's collision
shapes (``arm.collisions``: URDF ``<collision>`` elements, or shapes given by
:func:`with_collision`) placed on its link frame (``arm.link_frames``), tested
pair by pair with a bounding-sphere broad phase; spheres, capsules and
half-spaces in closed form, everything else by parry (GJK/EPA). Which pairs:
every link solid against every obstacle, and every two link solids except those
on one chain frame or on consecutive frames (adjacent links) and the arm's
:attr:`~arm5dof.Arm.disabled_collision_pairs` (SRDF ``disable_collisions``).
See ``docs/guides/collisions.md``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Union

import numpy as np

from arm5dof import _core
from arm5dof._errors import InputError, InputTypeError

if TYPE_CHECKING:
    from arm5dof.arm import Arm

__all__ = [
    "Scene",
    "Obstacle",
    "CollisionMatrix",
    "checker",
    "in_collision",
    "collision_distance",
    "collision_matrix",
    "with_collision",
    "collision_args",
    "links_in_contact",
]

Obstacle = _core.Obstacle


class Scene(_core.Scene):
    """Static obstacles in the world frame, to check an arm against.

    Built empty, then filled with ``add_box``, ``add_sphere``,
    ``add_cylinder``, ``add_capsule``, ``add_halfspace``, ``add_mesh`` and
    ``add_points`` (each returns the scene, so calls chain); ``obstacles``
    lists what was added. Lengths in the arm's length unit; a ``pose`` is a
    4x4 rigid transform (world <- obstacle) or a position (3,).

    Saved as TOML with :meth:`save` and read with :meth:`load` (one
    ``[[obstacles]]`` table per obstacle, meshes with their vertices; see
    the collisions guide); the CLI's ``--scene file.toml`` reads such a file.
    """

    def to_toml(self) -> str:
        """The scene as TOML text (what :meth:`save` writes)."""
        from arm5dof._scene_file import scene_to_toml

        return scene_to_toml(self)

    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes the scene to the TOML file ``path`` (UTF-8); :meth:`load`
        reads it back with the same obstacles (every number written in full).

        Args:
            path: the file to write.
        """
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(self.to_toml())

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Scene:
        """The scene of the TOML file ``path`` (written by :meth:`save`).

        Args:
            path: the file to read.

        Raises:
            InputError: a file that cannot be read, is not TOML or not a scene
                file, or an obstacle that cannot be added (the message names
                the file and the obstacle, ``obstacles[k]``).
        """
        from arm5dof._scene_file import scene_from_toml

        return scene_from_toml(cls(), path)


#: MoveIt Setup Assistant's threshold: a pair in contact in at least this
#: fraction of the samples is "always" in contact.
ALWAYS_FRACTION = 0.95


def checker(
    arm: Arm,
    scene: _core.Scene | None = None,
    *,
    self_collision: bool = True,
    meshes: str = "hull",
) -> _core.Collider:
    """The collision check of ``arm`` in ``scene`` (the core's ``Collider``).

    Args:
        arm: the arm; its :attr:`~arm5dof.Arm.collisions` are the link shapes.
        scene: static obstacles in the world frame, or ``None`` (none).
        self_collision: check the links against each other too.
        meshes: ``"hull"`` (each mesh as its convex hull: fast, conservative)
            or ``"as_given"`` (the triangles: exact surfaces, slower).

    The link solids are built once per arm and mode (meshes read then) and
    shared; the scene is taken as it is now (later additions are not seen).
    """
    if scene is not None and not isinstance(scene, _core.Scene):
        raise InputTypeError(
            f"scene: expected an arm5dof.Scene or None, got {type(scene).__name__}"
        )
    return _core.Collider(arm, scene, self_collision=bool(self_collision), meshes=meshes)


def collision_args(scene: Any, self_collision: Any) -> dict[str, Any]:
    """The ``scene=`` and ``self_collision=`` arguments of the maps, placement and
    trajectories, checked: ``{"scene": Scene or None, "self_collision": bool}``
    for the core's calls (which build the check, ``optional_checker``).

    Raises:
        InputTypeError: ``scene`` not a :class:`Scene` or ``None``,
            ``self_collision`` not a bool.
    """
    if scene is not None and not isinstance(scene, _core.Scene):
        raise InputTypeError(
            f"scene: expected an arm5dof.Scene or None, got {type(scene).__name__}"
        )
    if not isinstance(self_collision, (bool, np.bool_)):
        raise InputTypeError(
            f"self_collision: expected True or False, got {type(self_collision).__name__}"
        )
    return {"scene": scene, "self_collision": bool(self_collision)}


def in_collision(
    arm: Arm,
    q: Any,
    scene: _core.Scene | None = None,
    *,
    self_collision: bool = True,
    meshes: str = "hull",
) -> Any:
    """See :meth:`arm5dof.Arm.in_collision`."""
    return checker(arm, scene, self_collision=self_collision, meshes=meshes).in_collision(q)


def collision_distance(
    arm: Arm,
    q: Any,
    scene: _core.Scene | None = None,
    *,
    self_collision: bool = True,
    meshes: str = "hull",
) -> Any:
    """See :meth:`arm5dof.Arm.collision_distance`."""
    return checker(arm, scene, self_collision=self_collision, meshes=meshes).distance(q)


def links_in_contact(
    arm: Arm, q: Any, scene: _core.Scene | None = None, *, self_collision: bool = True
) -> list[str]:
    """The links that touch another link (with ``self_collision``) or an
    obstacle of ``scene`` at configuration ``q`` (n,), in the order of
    :attr:`~arm5dof.Arm.link_names`: what the collision plot highlights.

    Each link's solids are checked on their own against the scene (an arm
    with that link's shapes only), and the self pairs in contact come from
    the arm's own check (``Collider.self_contacts``).
    """
    collide = collision_args(scene, self_collision)
    shapes = list(arm.collisions)
    touching: set[str] = set()
    if collide["self_collision"]:
        c = checker(arm, None, self_collision=True)
        hit = np.asarray(c.self_contacts(np.asarray(q, dtype=float)[None]))[0]
        for (a, b), h in zip(c.pairs, hit):
            if h:
                touching.update((a, b))
    if scene is not None and len(scene):
        for link in dict.fromkeys(s.link for s in shapes):
            if link in touching:
                continue
            own = arm._rebuilt(collisions=[s for s in shapes if s.link == link])
            if bool(own.in_collision(q, scene, self_collision=False)):
                touching.add(link)
    named = [name for name in arm.link_names if name in touching]
    return named + sorted(touching - set(named))


@dataclass(frozen=True)
class CollisionMatrix:
    """Which link pairs were in contact over random configurations.

    Attributes:
        samples: the number of configurations checked.
        pairs: every self-collision pair checked, ``(link, link)``.
        counts: per pair, the configurations in which it was in contact.
        always: the pairs in contact in at least ``ALWAYS_FRACTION`` (95 %) of
            the samples (MoveIt Setup Assistant's "always in collision").
        never: the pairs never in contact.
    """

    samples: int
    pairs: tuple[tuple[str, str], ...]
    counts: tuple[int, ...]
    always: tuple[tuple[str, str], ...]
    never: tuple[tuple[str, str], ...]

    def __repr__(self) -> str:
        return (
            f"CollisionMatrix(samples={self.samples}, pairs={len(self.pairs)}, "
            f"always={len(self.always)}, never={len(self.never)})"
        )


def _random_configurations(arm: Arm, samples: int, seed: int) -> np.ndarray:
    lo, hi = np.asarray(arm.lower, float), np.asarray(arm.upper, float)
    lo = np.where(np.isfinite(lo), lo, -np.pi)
    hi = np.where(np.isfinite(hi), hi, np.pi)
    return np.random.default_rng(seed).uniform(lo, hi, size=(samples, arm.dof))


def collision_matrix(
    arm: Arm, *, samples: int = 10_000, seed: int = 0, meshes: str = "hull"
) -> CollisionMatrix:
    """See :meth:`arm5dof.Arm.collision_matrix`."""
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)):
        raise InputTypeError(f"samples: expected an integer, got {type(samples).__name__}")
    if samples < 1:
        raise InputError(f"samples: expected at least 1 configuration, got {samples}")
    c = checker(arm, None, meshes=meshes)
    hits = c.self_contacts(_random_configurations(arm, int(samples), seed))
    counts = hits.sum(axis=0)
    pairs = tuple(c.pairs)
    return CollisionMatrix(
        samples=int(samples),
        pairs=pairs,
        counts=tuple(int(k) for k in counts),
        always=tuple(p for p, k in zip(pairs, counts) if k >= ALWAYS_FRACTION * samples),
        never=tuple(p for p, k in zip(pairs, counts) if k == 0),
    )


ShapeSpec = Union[float, Mapping[str, Any], Sequence[Any]]


def _segment_capsule(
    link: str, frame: int, a: np.ndarray, b: np.ndarray, radius: float
) -> _core.LinkShape | None:
    """A capsule of ``radius`` from ``a`` to ``b`` (in frame ``frame``); ``None``
    when the two points coincide (a link of zero length has no body)."""
    axis = b - a
    length = float(np.linalg.norm(axis))
    if length <= 1e-12 * max(1.0, float(np.linalg.norm(a))):
        return None
    z = axis / length
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    origin = np.eye(4)
    origin[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    origin[:3, 3] = (a + b) / 2
    return _core.LinkShape(
        link=link, frame=frame, origin=origin, kind="capsule", radius=radius, length=length
    )


def _in_frame(frames: np.ndarray, k: int, p: np.ndarray) -> np.ndarray:
    """World point ``p`` in link frame ``k``."""
    t = frames[k]
    return t[:3, :3].T @ (p - t[:3, 3])


def _link_capsule(arm: Arm, i: int, radius: float) -> _core.LinkShape | None:
    """The capsule of joint ``i``'s link (``i`` from 1): from the origin of link
    frame ``i - 1`` to that of frame ``i``, on the frame in which that segment
    does not move with joint ``i``. A prismatic joint's link is the part that
    slides: its whole stroke back from frame ``i``'s origin along the joint."""
    names = arm.link_names
    q0 = np.asarray(arm.qmid, float)
    q1 = q0.copy()
    q1[i - 1] += 0.5 if arm.kinds[i - 1] == "R" else 1.0
    f0, f1 = arm.link_frames(q0), arm.link_frames(q1)
    o = lambda f, k: f[k][:3, 3]  # noqa: E731
    if arm.kinds[i - 1] == "P":
        lo, hi = arm.lower[i - 1], arm.upper[i - 1]
        if not (np.isfinite(lo) and np.isfinite(hi)):
            return None
        f = arm.link_frames(q0)
        axis = o(f1, i) - o(f0, i)
        axis /= np.linalg.norm(axis)
        end = _in_frame(f, i, o(f, i))
        start = _in_frame(f, i, o(f, i) - axis * (hi - lo))
        return _segment_capsule(names[i], i, start, end, radius)
    for k in (i - 1, i):
        a0, b0 = _in_frame(f0, k, o(f0, i - 1)), _in_frame(f0, k, o(f0, i))
        a1, b1 = _in_frame(f1, k, o(f1, i - 1)), _in_frame(f1, k, o(f1, i))
        if np.allclose(a0, a1, atol=1e-9) and np.allclose(b0, b1, atol=1e-9):
            return _segment_capsule(names[k], k, a0, b0, radius)
    return None


def _touching_pairs(arm: Arm, shapes: Sequence[_core.LinkShape]) -> list[tuple[str, str, str]]:
    """The link pairs whose capsules share an end point in every configuration
    (they meet at a joint): checked at a few random configurations."""
    qs = _random_configurations(arm, 4, 0)
    frames = arm.link_frames(qs)

    def ends(s: _core.LinkShape, f: np.ndarray) -> np.ndarray:
        half = float(s.length or 0.0) / 2
        pts = s.origin @ np.array([[0, 0, -half, 1.0], [0, 0, half, 1.0]]).T
        return (f[s.frame] @ pts)[:3].T

    out = []
    for i, a in enumerate(shapes):
        for b in shapes[i + 1 :]:
            if a.link == b.link:
                continue
            meet = all(
                min(np.linalg.norm(p - r) for p in ends(a, f) for r in ends(b, f))
                <= 1e-9 * max(1.0, float(np.abs(f[:, :3, 3]).max()))
                for f in frames
            )
            if meet:
                out.append((a.link, b.link, "Adjacent"))
    return out


def with_collision(
    arm: Arm, shapes: Mapping[Any, ShapeSpec] | None = None, *, radius: float | None = None
) -> Arm:
    """See :meth:`arm5dof.Arm.with_collision`."""
    names = list(arm.link_names)
    specs: dict[int, ShapeSpec] = {}
    if radius is not None:
        specs.update({i: float(radius) for i in range(1, arm.dof + 1)})
    for key, spec in (shapes or {}).items():
        if isinstance(key, str):
            if key not in names:
                raise InputError(f"shapes: no link named {key!r}; the links are {names}")
            specs[names.index(key)] = spec
        elif (
            isinstance(key, (int, np.integer)) and not isinstance(key, bool) and 0 <= key <= arm.dof
        ):
            specs[int(key)] = spec
        else:
            raise InputError(
                f"shapes: expected link names or frame numbers 0 to {arm.dof}, got {key!r}"
            )
    if not specs:
        raise InputError("with_collision: give shapes= or radius=")
    out: list[_core.LinkShape] = []
    capsules: list[_core.LinkShape] = []
    for i, spec in sorted(specs.items()):
        if isinstance(spec, _core.LinkShape):
            out.append(spec)
        elif isinstance(spec, Mapping):
            kw = dict(spec)
            kw.setdefault("origin", np.eye(4))
            out.append(_core.LinkShape(link=names[i], frame=i, **kw))
        elif isinstance(spec, (int, float, np.floating, np.integer)) and not isinstance(spec, bool):
            if not (np.isfinite(spec) and spec > 0):
                raise InputError(f"shapes[{i}]: expected a radius > 0, got {spec!r}")
            if i == 0:
                raise InputError("shapes[0]: the base has no link segment; give it a shape dict")
            cap = _link_capsule(arm, i, float(spec))
            if cap is not None:
                capsules.append(cap)
        else:
            raise InputTypeError(
                f"shapes[{i}]: expected a radius, a dict of LinkShape fields or a LinkShape, "
                f"got {type(spec).__name__}"
            )
    touching = _touching_pairs(arm, capsules)
    disabled = list(arm.disabled_collision_pairs)
    disabled += [p for p in touching if p not in disabled]
    return arm._rebuilt(collisions=out + capsules, disabled_collision_pairs=disabled)
