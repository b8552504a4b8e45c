"""``arm5dof fk``: the tool pose of one configuration."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

import numpy as np

from arm5dof.cli._args import add_common, number
from arm5dof.cli._values import joint_values, load_arm


def add(sub: Any) -> None:
    """Adds the command's parser to ``sub`` (the subparsers of :func:`build_parser`)."""
    p = sub.add_parser(
        "fk",
        help="tool pose for joint values Q1 ... Qn",
        description="Forward kinematics: the tool position and the 4x4 pose of the "
        "tool frame for one configuration (radians or --degrees; length units).",
    )
    p.add_argument("q", type=number, nargs="+", metavar="Q", help="joint values, one per joint")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    add_common(p, degrees=True)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Runs the command on the parsed ``args``; returns the exit status."""
    arm = load_arm(args)
    q = joint_values(arm, args.q, args.degrees, "Q")
    inside = bool(arm.within_limits(q))
    t = np.asarray(arm.fk(q))
    if args.json:
        print(
            json.dumps({"position": t[:3, 3].tolist(), "pose": t.tolist(), "within_limits": inside})
        )
        return 0
    p = t[:3, 3]
    print(f"position: {p[0]:.6g} {p[1]:.6g} {p[2]:.6g} {arm.length_unit}")
    print("pose (4x4):")
    for row in t:
        print("  " + "  ".join(f"{v:12.6g}" for v in row))
    if not inside:
        print("note: q is outside the joint limits", file=sys.stderr)
    return 0
