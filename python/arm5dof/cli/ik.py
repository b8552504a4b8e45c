"""``arm5dof ik``: joint values that put the tool at a position, along an approach axis, or at a pose."""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from typing import Any

import numpy as np

from arm5dof.cli._args import (
    AXES,
    LENGTH_UNIT,
    ROTATION,
    UsageError,
    add_common,
    int_in,
    number,
    positive,
)
from arm5dof.cli._files import read_pose
from arm5dof.cli._values import fmt_angle, fmt_q, joint_values, load_arm, transform


def add(sub: Any) -> None:
    """Adds the command's parser to ``sub`` (the subparsers of :func:`build_parser`)."""
    from arm5dof import _core

    defaults = _core.ik_defaults()
    p = sub.add_parser(
        "ik",
        help="joint values that put the tool at X Y Z (or at a pose)",
        description="Inverse kinematics within the joint limits of one target: a tool "
        "position X Y Z (length units), optionally with the direction the tool's "
        "approach axis must point in (--approach, the roll about it free), or a whole "
        "tool pose (--pose or --pose-file). Prints the joint values and the errors.",
    )
    p.add_argument(
        "position",
        type=number,
        nargs="*",
        metavar="X Y Z",
        help=f"target position of the tool point, in {LENGTH_UNIT} (not with --pose/--pose-file)",
    )
    p.add_argument(
        "--pose",
        type=number,
        nargs=6,
        metavar=("X", "Y", "Z", "RX", "RY", "RZ"),
        help=f"target tool pose: position X Y Z and rotation RX RY RZ ({ROTATION})",
    )
    p.add_argument(
        "--pose-file",
        metavar="FILE",
        help="target tool pose, a 4x4 homogeneous transform: FILE.npy, or text of 4 "
        "rows of 4 numbers (as numpy.savetxt writes)",
    )
    p.add_argument(
        "--approach",
        type=number,
        nargs=3,
        metavar=("DX", "DY", "DZ"),
        help="with X Y Z: the direction (base frame, any length) the tool's --axis must "
        "point in; the roll about it is free",
    )
    p.add_argument(
        "--axis",
        choices=AXES,
        default="z",
        help="the tool frame axis that --approach directs (default %(default)s; write "
        "--axis=-z for a negative one)",
    )
    p.add_argument(
        "--q0",
        type=number,
        nargs="+",
        metavar="Q",
        help="initial guess, one value per joint (default: the middle of the limits)",
    )
    p.add_argument(
        "--tol",
        type=positive,
        default=defaults["tol"],
        help=f"position tolerance, in {LENGTH_UNIT} (default %(default)g)",
    )
    p.add_argument(
        "--orientation-tol",
        type=positive,
        default=defaults["orientation_tol"],
        metavar="RAD",
        help="with a pose or --approach: rotation tolerance, radians (default %(default)g)",
    )
    p.add_argument(
        "--restarts",
        type=int_in(0, 10**6),
        default=defaults["restarts"],
        help="random restarts inside the limits if not converged (default %(default)d)",
    )
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    add_common(p, degrees=True)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Runs the command on the parsed ``args``; returns the exit status."""
    arm = load_arm(args)
    target, opts = _ik_target(args)
    q0 = None if args.q0 is None else joint_values(arm, args.q0, args.degrees, "--q0")
    r = arm.ik(target, q0=q0, **opts)
    q = np.asarray(r.q, dtype=float)
    result: dict[str, Any] = {
        "q": q.tolist(),
        "success": bool(r.success),
        "position_error": float(r.position_error),
    }
    if args.approach is not None:
        result["approach_error"] = _approach_error(arm, q, target, args.axis)
    elif target.shape == (4, 4):
        result["orientation_error"] = float(r.orientation_error)
    result.update(iterations=int(r.iterations), reason=str(r.reason))
    if args.json:
        print(json.dumps(result))
        return 0 if r.success else 1
    print(fmt_q(arm, q, args.degrees))
    angle = result.get("approach_error", result.get("orientation_error"))
    what = "approach axis" if args.approach is not None else "orientation"
    rotation = "" if angle is None else f", {what} error {fmt_angle(angle, args.degrees)}"
    print(
        f"success: {bool(r.success)} ({r.reason}), position error "
        f"{float(r.position_error):.3g} {arm.length_unit}{rotation}, "
        f"{int(r.iterations)} iterations"
    )
    return 0 if r.success else 1


def _ik_target(args: argparse.Namespace) -> tuple[np.ndarray, dict[str, Any]]:
    """The IK target of ``arm5dof ik`` (a position, or a 4x4 pose) and its options."""
    given = [bool(args.position), args.pose is not None, args.pose_file is not None]
    if sum(given) != 1:
        raise UsageError("give the target as X Y Z, or --pose X Y Z RX RY RZ, or --pose-file")
    if args.position and len(args.position) != 3:
        raise UsageError(f"X Y Z: expected 3 numbers, got {len(args.position)}")
    if args.approach is not None and not args.position:
        raise UsageError("--approach: only with a position X Y Z (a pose fixes its axes)")
    opts: dict[str, Any] = {"tol": args.tol, "restarts": args.restarts}
    if args.pose is not None:
        target = transform(args.pose, args.degrees)
    elif args.pose_file is not None:
        target = read_pose(args.pose_file)
    elif args.approach is not None:
        target = np.eye(4)
        target[:3, :3] = _frame_along(args.approach, args.axis)
        target[:3, 3] = args.position
        # the target's axes: position and the approach axis held, the roll about it free
        free = "xyz".index(args.axis[-1])
        opts["mask"] = [1.0, 1.0, 1.0, *(0.0 if k == free else 1.0 for k in range(3))]
        opts["mask_frame"] = "target"
    else:
        return np.array(args.position), opts
    opts["orientation_tol"] = args.orientation_tol
    return target, opts


def _frame_along(direction: Sequence[float], axis: str) -> np.ndarray:
    """A rotation whose column ``axis`` (``"x"`` ... ``"-z"``) points along
    ``direction``; the roll about it is arbitrary (the IK leaves it free)."""
    d = np.asarray(direction, dtype=float)
    norm = float(np.linalg.norm(d))
    if norm == 0.0:
        raise UsageError("--approach: expected a non-zero direction, got 0 0 0")
    e = np.zeros(3)
    e["xyz".index(axis[-1])] = -1.0 if axis.startswith("-") else 1.0
    return _basis(d / norm) @ _basis(e).T  # maps e to d


def _basis(z: np.ndarray) -> np.ndarray:
    """An orthonormal right-handed basis whose third column is the unit vector ``z``."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = helper - (helper @ z) * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _approach_error(arm: Any, q: np.ndarray, target: np.ndarray, axis: str) -> float:
    """The angle (radians) between the tool's ``axis`` at ``q`` and the target's."""
    k = "xyz".index(axis[-1])
    got, want = np.asarray(arm.fk(q))[:3, k], target[:3, k]
    return float(np.arctan2(np.linalg.norm(np.cross(got, want)), got @ want))
