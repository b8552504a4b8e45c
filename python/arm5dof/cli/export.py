"""``arm5dof export``: the arm as a URDF file."""

from __future__ import annotations

import argparse
from typing import Any

from arm5dof.cli._args import add_common
from arm5dof.cli._values import load_arm


def add(sub: Any) -> None:
    """Adds the command's parser to ``sub`` (the subparsers of :func:`build_parser`)."""
    p = sub.add_parser(
        "export",
        help="write the arm as URDF (for ROS tools, Pinocchio, RTB)",
        description="Writes the arm (DH or general, with its base and tool) as a URDF file "
        "that ROS tools (RViz, MoveIt), Pinocchio and RTB load to the same forward "
        "kinematics; lengths stay in the arm's length unit (millimetres for the paper arm).",
    )
    p.add_argument("--urdf", metavar="FILE.urdf", required=True, help="the URDF file to write")
    add_common(p, degrees=False)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Runs the command on the parsed ``args``; returns the exit status."""
    arm = load_arm(args)
    with open(args.urdf, "w", encoding="utf-8") as fh:
        fh.write(arm.to_urdf())
    if not args.quiet:
        print(
            f"wrote {args.urdf} ({arm.dof} joints, lengths in {arm.length_unit or 'the arm unit'})"
        )
    return 0
