"""``arm5dof trajectory``: a time-optimal tool motion through poses, within tool and joint limits."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from arm5dof.cli._args import UsageError, add_common, number
from arm5dof.cli._files import check_plot_out, check_writable, read_poses
from arm5dof.cli._scene import add_scene, collision_setup
from arm5dof.cli._values import load_arm
from arm5dof.plot._style import DPI

#: The columns of ``arm5dof trajectory --out``, after ``t`` and the joints.
TOOL_COLUMNS = ("x", "y", "z", "tool_speed")


def add(sub: Any) -> None:
    """Adds the command's parser to ``sub`` (the subparsers of :func:`build_parser`)."""
    p = sub.add_parser(
        "trajectory",
        help="a time-optimal tool motion through poses, within tool and joint limits",
        description="Cartesian motion: the tool moves on straight lines between the poses "
        "of --poses (SLERP in rotation), IK along them with knots added until the tool "
        "stays within --tolerance and --angle-tolerance of the path, then the fastest "
        "timing within the joint limits (the arm's velocity limits, or --vmax; --amax) "
        "and --tool-speed. --poses is a CSV file, one pose per row: X Y Z RX RY RZ "
        "(position in the arm's length unit, rotation vector in radians, or degrees "
        "with --degrees) or the 16 values of the 4x4 transform, row by row; commas or "
        "spaces; lines starting with # are comments.",
    )
    p.add_argument("--poses", metavar="CSV", required=True, help="the waypoints, one pose a row")
    p.add_argument("--out", metavar="CSV", help="write the trajectory sampled at --rate")
    p.add_argument("--plot", metavar="PNG", help="draw the tool path and speed to PNG")
    p.add_argument("--tool-speed", type=number, metavar="V", help="tool speed limit, unit/s")
    p.add_argument(
        "--tool-acceleration", type=number, metavar="A", help="tool acceleration limit, unit/s^2"
    )
    p.add_argument(
        "--tool-angular-speed", type=number, metavar="W", help="tool angular speed limit, rad/s"
    )
    p.add_argument(
        "--vmax", type=number, nargs="+", metavar="V",
        help="joint velocity limits, one or one per joint (default: the arm's own)",
    )  # fmt: skip
    p.add_argument(
        "--amax", type=number, nargs="+", metavar="A",
        help="joint acceleration limits, one or one per joint (default: 2/s x the "
        "velocity limits: full speed in half a second)",
    )  # fmt: skip
    p.add_argument("--spacing", type=number, help="samples of the path: largest step, unit")
    p.add_argument(
        "--angular-spacing", type=number, default=0.02, help="largest turn between samples, rad"
    )
    p.add_argument("--tolerance", type=number, help="largest distance from the path, unit")
    p.add_argument(
        "--angle-tolerance", type=number, default=1e-3, help="largest angle from the path, rad"
    )
    p.add_argument("--rate", type=number, default=100.0, help="--out samples per second")
    add_scene(p, "refuse the motion")
    add_common(p, degrees=True)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Runs the command on the parsed ``args``; returns the exit status."""
    import arm5dof

    arm = load_arm(args)
    arm, collide = collision_setup(args, arm)
    poses = read_poses(args.poses, args.degrees)
    if args.out is not None:
        check_writable("--out", args.out)
    check_plot_out(args.plot)
    if not args.rate > 0:
        raise UsageError(
            f"--rate: expected a positive number of samples per second, got {args.rate}"
        )
    length = float(np.sum(np.linalg.norm(np.diff(poses[:, :3, 3], axis=0), axis=1)))
    spacing = args.spacing if args.spacing is not None else max(length / 200, 1e-12)
    tolerance = args.tolerance if args.tolerance is not None else spacing / 100
    vmax = None if args.vmax is None else np.array(args.vmax)
    if args.amax is not None:
        amax = np.array(args.amax)
    else:
        own = np.asarray(arm.velocity_limits if vmax is None else vmax, dtype=float)
        if not np.all(np.isfinite(own)):
            raise UsageError(
                "--amax: the arm gives no velocity limits to derive it from; pass --vmax and --amax"
            )
        amax = 2.0 * own
    path = arm5dof.pose_path(poses, spacing=spacing, angular_spacing=args.angular_spacing)
    plan = arm5dof.follow_pose_path(
        arm, path, position_tolerance=tolerance, angle_tolerance=args.angle_tolerance, vmax=vmax
    )
    if not plan.success.all():
        bad = int(np.count_nonzero(~plan.success))
        raise arm5dof.Arm5dofError(
            f"{bad} of {plan.success.size} poses along the path are out of reach "
            f"(first at path parameter s = {plan.s_knots[~plan.success][0]:.4g})"
        )
    tr = arm5dof.time_optimal(
        plan.q_knots, vmax=vmax, amax=amax, arm=arm, tool_speed=args.tool_speed,
        tool_acceleration=args.tool_acceleration, tool_angular_speed=args.tool_angular_speed,
        **collide,
    )  # fmt: skip
    if args.out is not None:
        _write_trajectory(arm, tr, args.out, args.rate)
    if args.plot is not None:
        from arm5dof import plot as P

        fig = P.tool_trajectory(arm, tr, path.poses, tool_speed=True, speed_limit=args.tool_speed)
        fig.savefig(args.plot, dpi=DPI)
    if not args.quiet:
        unit = arm.length_unit or "unit"
        print(f"path: {len(path)} poses, {length:.4g} {unit}; knots: {plan.s_knots.size} "
              f"({plan.inserted} inserted)")  # fmt: skip
        print(f"deviation: {plan.max_position_deviation:.3g} {unit}, "
              f"{plan.max_angle_deviation:.3g} rad")  # fmt: skip
        share = tr.scaling.time_share() if tr.scaling is not None else {}
        print(f"duration: {tr.duration:.4g} s; active: "
              + ", ".join(f"{k} {v:.3g} s" for k, v in share.items()))  # fmt: skip
    return 0


def _write_trajectory(arm: Any, tr: Any, path: str, rate: float) -> None:
    """``--out``: the CSV of ``t``, the joints, the tool position and speed."""
    t = np.append(np.arange(0.0, tr.duration, 1.0 / rate), tr.duration)
    q, qd, _ = tr.at(t)
    pos = np.asarray(arm.position(q))
    speed = np.linalg.norm(np.einsum("mij,mj->mi", np.asarray(arm.jacobian(q))[:, :3], qd), axis=1)
    names = list(arm.joint_names) or [f"q{j}" for j in range(arm.dof)]
    header = ",".join(["t", *names, *TOOL_COLUMNS])
    np.savetxt(path, np.column_stack([t, q, pos, speed]), delimiter=",", header=header,
               comments="", fmt="%.9g")  # fmt: skip
