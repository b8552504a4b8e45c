"""The collision options of the commands that take them: ``--scene FILE.toml``,
``--self-collision`` and ``--capsules R`` (collision shapes for an arm without)."""

from __future__ import annotations

import argparse
import os
from typing import Any

from arm5dof.cli._args import LENGTH_UNIT, UsageError, positive


def add_scene(p: argparse.ArgumentParser, what: str) -> None:
    """Adds ``--scene``, ``--self-collision`` and ``--capsules`` to ``p``; ``what``
    says what a collision removes (for the help)."""
    p.add_argument(
        "--scene",
        metavar="FILE.toml",
        help=f"obstacles (a file written by arm5dof.Scene.save): {what} where a link touches one",
    )
    p.add_argument(
        "--self-collision",
        action="store_true",
        help=f"also {what} where two links touch",
    )
    p.add_argument(
        "--capsules",
        type=positive,
        metavar="R",
        help="give every link a capsule of radius R between its frame origins "
        f"(in {LENGTH_UNIT}), replacing the arm file's collision shapes",
    )


def collision_setup(args: argparse.Namespace, arm: Any) -> tuple[Any, dict[str, Any]]:
    """``(arm, {"scene": ..., "self_collision": ...})`` for the map and trajectory
    calls: the arm with ``--capsules`` (a URDF arm reads its ``<collision>``
    elements when a check is asked for: :func:`load_arm`), the scene of ``--scene`` (``None`` without)."""
    import arm5dof

    scene = None
    if args.scene is not None:
        if not os.path.isfile(args.scene):
            raise UsageError(f"--scene: no such file: {args.scene}")
        scene = arm5dof.Scene.load(args.scene)
    checked = scene is not None or args.self_collision
    if args.capsules is not None:
        arm = arm.with_collision(radius=args.capsules)
    if checked and not arm.collisions:
        raise UsageError(
            "--scene/--self-collision: the arm has no collision shapes to check; give "
            "--capsules R (a capsule of radius R on every link) or an arm file with them"
        )
    return arm, {"scene": scene, "self_collision": bool(args.self_collision)}
