"""The ``arm5dof`` command: the paper end to end, workspace, IK and FK from a shell.

``arm5dof paper --out DIR`` reproduces the paper's analysis (Figures 2–7, a
``summary.json`` and a table on stdout). ``arm5dof workspace``, ``arm5dof ik``,
``arm5dof fk`` and ``arm5dof capability`` expose the library's main calls;
``arm5dof view`` opens the browser viewer (``arm5dof paper --view``: on the
paper's scene). Every
subcommand takes ``--arm FILE.toml`` (:meth:`arm5dof.Arm.from_toml`) or ``--arm
FILE.urdf`` (:meth:`arm5dof.Arm.from_urdf`, with ``--tip LINK`` / ``--base-link
LINK``; default: the paper's arm), ``--tool X Y Z [RX RY RZ]`` and ``--help``.
Angles typed on the command line are radians unless ``--degrees``; rotations are
URDF's fixed-axis roll, pitch, yaw. Bad arguments or files, outputs that cannot be
written and work too large for the memory budget give one line on stderr and exit
status 2, all checked before the work; failures while running give exit status 1.
"""

from __future__ import annotations

import argparse
import io
import json
import math
import os
import sys
import tempfile
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any, NoReturn

import numpy as np

from arm5dof.plot._style import DPI

__all__ = ["main"]

PROG = "arm5dof"


#: How the command line spells a rotation (``--tool``, ``ik --pose``).
LENGTH_UNIT = "the arm's length unit: metres for URDF arms, millimetres for the paper's arm"

ROTATION = (
    "URDF's roll, pitch, yaw: R = Rz(RZ) Ry(RY) Rx(RX), angles about the fixed x, y, z "
    "axes, radians or degrees with --degrees"
)

#: The tool frame axes an approach direction may name, as capability maps do.
AXES = ("x", "y", "z", "-x", "-y", "-z")


class UsageError(Exception):
    """A bad command line argument or input file (exit status 2)."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr, without the usage."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def _number(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(x):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return x


def _positive(text: str) -> float:
    x = _number(text)
    if x <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return x


def _nonneg(text: str) -> float:
    x = _number(text)
    if x < 0:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}")
    return x


def _integer(minimum: int) -> Callable[[str], int]:
    """An argparse type: an int >= ``minimum``."""

    def parse(text: str) -> int:
        try:
            k = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
        if k < minimum:
            raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {text!r}")
        return k

    return parse


_count = _integer(1)


def _int_in(lo: int, hi: int) -> Callable[[str], int]:
    """An argparse type: an integer in ``[lo, hi]``."""

    def parse(text: str) -> int:
        try:
            k = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
        if not lo <= k <= hi:
            raise argparse.ArgumentTypeError(f"expected an integer in [{lo}, {hi}], got {text}")
        return k

    return parse


def _common(p: argparse.ArgumentParser, *, degrees: bool) -> None:
    p.add_argument(
        "--arm",
        metavar="FILE",
        help="arm description: FILE.toml (see Arm.from_toml) or FILE.urdf (Arm.from_urdf); "
        "default: the paper's 5-DOF arm",
    )
    p.add_argument(
        "--tip", metavar="LINK", help="URDF arms: the chain's last link (default: the only leaf)"
    )
    p.add_argument(
        "--base-link", metavar="LINK", help="URDF arms: the chain's first link (default: the root)"
    )
    p.add_argument(
        "--tool",
        type=_number,
        nargs="+",
        metavar="V",
        help="the arm's tool transform (flange -> tool point), replacing the arm file's: "
        "offset X Y Z in the arm's length unit, then optionally the rotation RX RY RZ "
        f"({ROTATION})",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bars or table")
    if degrees:
        p.add_argument(
            "--degrees",
            action="store_true",
            help="revolute joint values typed here are in degrees (default: radians)",
        )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``arm5dof`` command: one ``_add_*`` per subcommand."""
    from arm5dof import __version__

    parser = _Parser(
        prog=PROG,
        description="Kinematics of serial robot arms (DH tables or URDF): the paper's analysis, "
        "workspace, inverse and forward kinematics, capability maps.",
        epilog="Units: radians (revolute) and the arm's length unit (prismatic; mm for "
        "the paper's arm); --degrees where angles are typed. "
        "Run 'arm5dof COMMAND --help' for each command.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for add in (
        _add_paper,
        _add_workspace,
        _add_ik,
        _add_fk,
        _add_capability,
        _add_view,
        _add_export,
        _add_trajectory,
    ):
        add(sub)
    return parser


def _add_paper(sub: Any) -> None:
    p = sub.add_parser(
        "paper",
        help="reproduce the paper: Figures 2-7 and summary.json",
        description="The paper end to end: workspace grid, spiral (eq. 6), IK along it, "
        "stop-and-go cubic interpolation (eqs. 7-12), the FK check; plus IK knots "
        "inserted where the tool strays from the path and time-scaled trajectories. "
        "Writes fig2..fig7 PNG, profiles.png, arm.png and summary.json into DIR.",
    )
    p.add_argument("--out", metavar="DIR", help="output directory (created); needed unless --view")
    p.add_argument(
        "--view",
        action="store_true",
        help="open the paper's scene in the browser viewer instead (workspace, spiral, IK "
        'knots, the interpolated path on a time slider; needs pip install "arm5dof[viewer]")',
    )
    p.add_argument("--port", type=_int_in(0, 65535), help="--view: the server's port")
    p.add_argument("--n", type=_count, default=145, help="spiral points (default 145)")
    p.add_argument(
        "--m", type=_count, default=5, help="samples per segment incl. both knots (default 5)"
    )
    p.add_argument(
        "--tolerance",
        type=_nonneg,
        default=0.01,
        metavar="LEN",
        help="insert IK knots until the tool is within LEN of the path "
        "(length units, default 0.01; 0 = no insertion)",
    )
    p.add_argument(
        "--vmax",
        type=_positive,
        nargs="+",
        metavar="V",
        help="velocity limit(s) per joint for the time-scaling comparison "
        "(rad/s or deg/s with --degrees; length unit/s); one value or one per joint",
    )
    p.add_argument(
        "--amax",
        type=_positive,
        nargs="+",
        metavar="A",
        help="acceleration limit(s) per joint (per s^2), as --vmax",
    )
    p.add_argument(
        "--dpi",
        type=_count,
        default=DPI,
        help="PNG resolution, dots per inch (default %(default)d)",
    )
    p.add_argument("--gif", action="store_true", help="also write arm.gif (an animation; slow)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    _common(p, degrees=True)
    p.set_defaults(func=_cmd_paper)


def _add_workspace(sub: Any) -> None:
    p = sub.add_parser(
        "workspace",
        help="enumerate the joint grid (or a voxel reachability map) to .npz",
        description="Every configuration of a joint grid from the lower limits in "
        "steps of STEP, its tool positions written to FILE.npz (uncompressed: fast to "
        "write and to load); with --reach a voxel reachability map instead. Joint i "
        "takes floor(range_i / step_i) + 1 values; the output says how many each got.",
    )
    p.add_argument(
        "--step",
        type=_positive,
        nargs="+",
        metavar="STEP",
        help="grid step, one value or one per joint (radians, or degrees with "
        "--degrees; length units for prismatic joints). Default: the paper's 10 deg / 10 mm",
    )
    p.add_argument(
        "--include-upper", action="store_true", help="also include each upper limit in the grid"
    )
    p.add_argument("--reach", action="store_true", help="write a voxel reachability map")
    p.add_argument(
        "--voxel",
        type=_positive,
        metavar="LEN",
        help=f"voxel edge for --reach, in {LENGTH_UNIT}",
    )
    p.add_argument(
        "--samples", type=_count, metavar="N", help="with --reach: N random configurations"
    )
    p.add_argument(
        "--seed",
        type=_int_in(0, 2**64 - 1),
        default=0,
        help="random seed for --samples (default 0)",
    )
    p.add_argument("--out", required=True, metavar="FILE.npz", help="output file")
    p.add_argument(
        "--plot",
        metavar="PNG",
        help="also draw the workspace (Figure 2; with --reach the map's configurations "
        "per voxel, summed along z) to PNG",
    )
    _common(p, degrees=True)
    p.set_defaults(func=_cmd_workspace)


def _add_ik(sub: Any) -> None:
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
        type=_number,
        nargs="*",
        metavar="X Y Z",
        help=f"target position of the tool point, in {LENGTH_UNIT} (not with --pose/--pose-file)",
    )
    p.add_argument(
        "--pose",
        type=_number,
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
        type=_number,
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
        type=_number,
        nargs="+",
        metavar="Q",
        help="initial guess, one value per joint (default: the middle of the limits)",
    )
    p.add_argument(
        "--tol",
        type=_positive,
        default=defaults["tol"],
        help=f"position tolerance, in {LENGTH_UNIT} (default %(default)g)",
    )
    p.add_argument(
        "--orientation-tol",
        type=_positive,
        default=defaults["orientation_tol"],
        metavar="RAD",
        help="with a pose or --approach: rotation tolerance, radians (default %(default)g)",
    )
    p.add_argument(
        "--restarts",
        type=_int_in(0, 10**6),
        default=defaults["restarts"],
        help="random restarts inside the limits if not converged (default %(default)d)",
    )
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    _common(p, degrees=True)
    p.set_defaults(func=_cmd_ik)


def _add_fk(sub: Any) -> None:
    p = sub.add_parser(
        "fk",
        help="tool pose for joint values Q1 ... Qn",
        description="Forward kinematics: the tool position and the 4x4 pose of the "
        "tool frame for one configuration (radians or --degrees; length units).",
    )
    p.add_argument("q", type=_number, nargs="+", metavar="Q", help="joint values, one per joint")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    _common(p, degrees=True)
    p.set_defaults(func=_cmd_fk)


def _add_capability(sub: Any) -> None:
    """The ``capability`` subcommand: a capability map to .npz."""
    p = sub.add_parser(
        "capability",
        help="capability map (approach directions per voxel) to .npz",
        description="For every voxel, which of D near-uniform directions the tool's "
        "approach axis reaches there: by binning random samples (--samples, default) or "
        "grid configurations (--step), or by constrained IK at every voxel centre "
        "(--method ik). Writes a CapabilityMap to FILE.npz.",
    )
    p.add_argument(
        "--voxel",
        type=_positive,
        required=True,
        metavar="LEN",
        help=f"voxel edge, in {LENGTH_UNIT}",
    )
    p.add_argument(
        "--directions", type=_count, default=200, metavar="D", help="directions (default 200)"
    )
    p.add_argument("--method", choices=("sample", "ik"), default="sample")
    p.add_argument("--samples", type=_count, metavar="N", help="random configurations")
    p.add_argument(
        "--step",
        type=_positive,
        nargs="+",
        metavar="STEP",
        help="bin the joint grid of this step instead (one value or one per joint; "
        "radians, or degrees with --degrees; length units for prismatic joints)",
    )
    p.add_argument("--include-upper", action="store_true", help="with --step: include the limits")
    p.add_argument(
        "--axis", default="z", help="tool frame approach axis: x, y, z, -x, -y, -z (--axis=-z)"
    )
    p.add_argument("--restarts", type=int, default=10, help="--method ik: random restarts")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--out", required=True, metavar="FILE.npz", help="output file")
    p.add_argument("--plot", metavar="PNG", help="also draw the best index along z to PNG")
    _common(p, degrees=True)
    p.set_defaults(func=_cmd_capability)


# ---------------------------------------------------------------- helpers


def _add_view(sub: Any) -> None:
    p = sub.add_parser(
        "view",
        help="open the arm in the browser viewer: joint sliders, drag the tool",
        description="Serves a 3-D viewer of the arm on this machine and prints its address: "
        "a slider per joint, a gizmo on the tool that the arm follows (bounded IK), "
        "optionally a saved reachability or capability map. Ctrl-C stops it. With "
        "--save, writes the scene as one self-contained HTML file instead. "
        'Needs pip install "arm5dof[viewer]".',
    )
    p.add_argument(
        "--q", type=_number, nargs="+", metavar="V", help="the configuration shown first "
        "(one value per joint; default: the middle of the limits)",
    )  # fmt: skip
    p.add_argument(
        "--map", metavar="FILE.npz", help="a map saved by ReachabilityMap.save or "
        "CapabilityMap.save (arm5dof workspace/capability --out), drawn as coloured voxels",
    )  # fmt: skip
    p.add_argument("--port", type=_int_in(0, 65535), help="the server's port (default 8080 "
                   "or the next free one; 0: any free port)")  # fmt: skip
    p.add_argument("--save", metavar="FILE.html", help="write the scene to FILE.html and exit")
    p.add_argument("--open", action="store_true", help="also open the page in the web browser")
    _common(p, degrees=True)
    p.set_defaults(func=_cmd_view)


def _add_export(sub: Any) -> None:
    p = sub.add_parser(
        "export",
        help="write the arm as URDF (for ROS tools, Pinocchio, RTB)",
        description="Writes the arm (DH or general, with its base and tool) as a URDF file "
        "that ROS tools (RViz, MoveIt), Pinocchio and RTB load to the same forward "
        "kinematics; lengths stay in the arm's length unit (millimetres for the paper arm).",
    )
    p.add_argument("--urdf", metavar="FILE.urdf", required=True, help="the URDF file to write")
    _common(p, degrees=False)
    p.set_defaults(func=_cmd_export)


#: The columns of ``arm5dof trajectory --out``, after ``t`` and the joints.
TRAJECTORY_TOOL_COLUMNS = ("x", "y", "z", "tool_speed")


def _add_trajectory(sub: Any) -> None:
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
    p.add_argument("--tool-speed", type=_number, metavar="V", help="tool speed limit, unit/s")
    p.add_argument(
        "--tool-acceleration", type=_number, metavar="A", help="tool acceleration limit, unit/s^2"
    )
    p.add_argument(
        "--tool-angular-speed", type=_number, metavar="W", help="tool angular speed limit, rad/s"
    )
    p.add_argument(
        "--vmax", type=_number, nargs="+", metavar="V",
        help="joint velocity limits, one or one per joint (default: the arm's own)",
    )  # fmt: skip
    p.add_argument(
        "--amax", type=_number, nargs="+", metavar="A",
        help="joint acceleration limits, one or one per joint (default: 2/s x the "
        "velocity limits: full speed in half a second)",
    )  # fmt: skip
    p.add_argument("--spacing", type=_number, help="samples of the path: largest step, unit")
    p.add_argument(
        "--angular-spacing", type=_number, default=0.02, help="largest turn between samples, rad"
    )
    p.add_argument("--tolerance", type=_number, help="largest distance from the path, unit")
    p.add_argument(
        "--angle-tolerance", type=_number, default=1e-3, help="largest angle from the path, rad"
    )
    p.add_argument("--rate", type=_number, default=100.0, help="--out samples per second")
    _common(p, degrees=True)
    p.set_defaults(func=_cmd_trajectory)


def _read_poses(path: str, degrees: bool) -> np.ndarray:
    """``--poses``: ``(K, 4, 4)`` poses from rows of 6 (X Y Z RX RY RZ) or 16 values."""
    from scipy.spatial.transform import Rotation

    try:
        with open(path, encoding="utf-8") as fh:
            rows = np.loadtxt(io.StringIO(fh.read().replace(",", " ")), ndmin=2, comments="#")
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise UsageError(f"--poses: cannot read poses from {path!r}: {exc}") from None
    if rows.shape[0] < 2 or rows.shape[1] not in (6, 16):
        raise UsageError(
            f"--poses: expected at least 2 rows of 6 (X Y Z RX RY RZ) or 16 values "
            f"(a 4x4 row by row) in {path!r}, got shape {rows.shape}"
        )
    if rows.shape[1] == 16:
        return rows.reshape(-1, 4, 4)
    out = np.tile(np.eye(4), (rows.shape[0], 1, 1))
    out[:, :3, 3] = rows[:, :3]
    rv = np.radians(rows[:, 3:]) if degrees else rows[:, 3:]
    out[:, :3, :3] = Rotation.from_rotvec(rv).as_matrix()
    return out


def _cmd_trajectory(args: argparse.Namespace) -> int:
    import arm5dof

    arm = _arm(args)
    poses = _read_poses(args.poses, args.degrees)
    if args.out is not None:
        _check_writable("--out", args.out)
    _check_plot_out(args.plot)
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
    header = ",".join(["t", *names, *TRAJECTORY_TOOL_COLUMNS])
    np.savetxt(path, np.column_stack([t, q, pos, speed]), delimiter=",", header=header,
               comments="", fmt="%.9g")  # fmt: skip


def _cmd_export(args: argparse.Namespace) -> int:
    arm = _arm(args)
    with open(args.urdf, "w", encoding="utf-8") as fh:
        fh.write(arm.to_urdf())
    if not args.quiet:
        print(
            f"wrote {args.urdf} ({arm.dof} joints, lengths in {arm.length_unit or 'the arm unit'})"
        )
    return 0


def _read_map(path: str) -> Any:
    from arm5dof import Arm5dofError, CapabilityMap, ReachabilityMap

    try:
        return ReachabilityMap.load(path)
    except Arm5dofError:
        return CapabilityMap.load(path)


def _cmd_view(args: argparse.Namespace) -> int:
    from arm5dof.view import view

    arm = _arm(args)
    q = None if args.q is None else _joint_values(arm, args.q, args.degrees, "--q")
    maps = () if args.map is None else _read_map(args.map)
    if args.save is not None:
        _check_writable("--save", args.save)
    v = _open_viewer(lambda: view(arm, q, maps=maps, port=0 if args.save else args.port))
    if args.save is not None:
        with v:
            v.save(args.save)
        if not args.quiet:
            print(f"wrote {args.save}")
        return 0
    return _serve(v, args)


class MissingExtraError(Exception):
    """An optional dependency a command needs is not installed (exit status 1)."""


def _open_viewer(make: Callable[[], Any]) -> Any:
    """``make()``, with viser's absence as a one-line error that says what to install."""
    try:
        return make()
    except ImportError as exc:
        raise MissingExtraError(str(exc)) from None


def _serve(v: Any, args: argparse.Namespace) -> int:
    """Prints the viewer's address and serves it until Ctrl-C."""
    with v:
        try:
            print(f"{PROG}: viewer at {v.url} (Ctrl-C stops it)", flush=True)
            if getattr(args, "open", False):
                import webbrowser

                webbrowser.open(v.url)
            v.wait()
        except KeyboardInterrupt:
            pass  # the way to stop it
    return 0


def _arm(args: argparse.Namespace) -> Any:
    from arm5dof import Arm, ArmDefinitionError, paper_arm

    urdf = args.arm is not None and os.fspath(args.arm).lower().endswith((".urdf", ".xacro"))
    if not urdf and (args.tip or args.base_link):
        raise UsageError("--tip/--base-link: only for a URDF arm (--arm FILE.urdf)")
    if args.arm is None:
        arm = paper_arm()
    elif urdf:
        try:
            arm = Arm.from_urdf(args.arm, tip_link=args.tip, base_link=args.base_link)
        except ArmDefinitionError as exc:  # the reader's keywords are the CLI's flags here
            message = str(exc).replace("tip_link=", "--tip").replace("base_link=", "--base-link")
            raise ArmDefinitionError(message.replace("tip_link:", "--tip:").replace(
                "base_link:", "--base-link:")) from None  # fmt: skip
    else:
        arm = Arm.from_toml(args.arm)
    if args.tool is not None:
        if len(args.tool) not in (3, 6):
            raise UsageError(
                f"--tool: expected X Y Z or X Y Z RX RY RZ, got {len(args.tool)} values"
            )
        arm = arm.with_tool(_transform(args.tool, args.degrees))
    return arm


def _transform(values: Sequence[float], degrees: bool) -> np.ndarray:
    """The 4x4 transform of ``X Y Z [RX RY RZ]`` as typed (:data:`ROTATION`)."""
    from scipy.spatial.transform import Rotation

    t = np.eye(4)
    t[:3, 3] = values[:3]
    if len(values) == 6:
        # extrinsic "xyz": about the fixed x, then y, then z axis, R = Rz Ry Rx (URDF)
        t[:3, :3] = Rotation.from_euler("xyz", values[3:], degrees=degrees).as_matrix()
    return t


def _read_pose(path: str) -> np.ndarray:
    """``--pose-file``: a 4x4 transform from ``.npy`` or text (checked by the IK)."""
    try:
        if path.endswith(".npy"):
            t = np.load(path, allow_pickle=False)
        else:
            with open(path, encoding="utf-8") as fh:
                t = np.loadtxt(io.StringIO(fh.read().replace(",", " ")), ndmin=2)
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise UsageError(f"--pose-file: cannot read a 4x4 transform from {path!r}: {exc}") from None
    if np.shape(t) != (4, 4):
        raise UsageError(
            f"--pose-file: expected a 4x4 transform in {path!r}, got shape {np.shape(t)}"
        )
    return np.asarray(t, dtype=float)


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


def _joint_values(arm: Any, values: Any, degrees: bool, name: str) -> np.ndarray:
    """One value per joint as typed, revolute ones converted from degrees when
    ``degrees`` (the command line's only degrees-to-radians conversion)."""
    q = np.asarray(values, dtype=float)
    if q.shape != (arm.dof,):
        joints = " ".join(arm.joint_names)
        raise UsageError(
            f"{name}: expected {arm.dof} values, one per joint ({joints}), got {q.size}"
        )
    if degrees:
        q = np.where(np.array([k == "R" for k in arm.kinds]), np.radians(q), q)
    return q


def _per_joint(arm: Any, values: Sequence[float] | None, degrees: bool, name: str) -> Any:
    """One value for every joint or one per joint (``None`` stays ``None``)."""
    if values is None:
        return None
    if len(values) not in (1, arm.dof):
        raise UsageError(
            f"{name}: expected 1 value (for every joint) or {arm.dof} (one per joint), "
            f"got {len(values)}"
        )
    return _joint_values(arm, np.broadcast_to(values, (arm.dof,)), degrees, name)


def _show_progress(args: argparse.Namespace) -> bool:
    return not args.quiet and sys.stderr.isatty() and sys.stdout.isatty()


def _tqdm(enabled: bool, total: int, **kw: Any) -> Any:
    """A tqdm bar on stderr, or ``None`` when disabled."""
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, file=sys.stderr, leave=False, **kw)


@contextmanager
def _bar(enabled: bool, total: int, unit: str) -> Iterator[Callable[[int], None]]:
    """``update(k)``: advances a progress bar of ``total`` ``unit`` by ``k``."""
    bar = _tqdm(enabled, total, unit=unit, unit_scale=True)
    try:
        yield (lambda k: None) if bar is None else bar.update
    finally:
        if bar is not None:
            bar.refresh()  # the final count, also when the work beat tqdm's redraw interval
            bar.close()


@contextmanager
def _steps(enabled: bool, total: int, desc: str) -> Iterator[Callable[[str], None]]:
    """``advance(name)``: a progress bar of ``total`` named steps."""
    bar = _tqdm(enabled, total, desc=desc, unit="step")
    calls = [0]

    def advance(name: str) -> None:
        if bar is not None:
            if calls[0] and bar.n < total:
                bar.update(1)
            calls[0] += 1
            bar.set_postfix_str(name)

    try:
        yield advance
    finally:
        if bar is not None:
            bar.close()


def _fmt_value(arm: Any, i: int, v: float, degrees: bool) -> str:
    """``'30 deg'``, ``'0.524 rad'`` or ``'100 mm'``: joint ``i``'s value ``v`` with its unit."""
    if arm.kinds[i] == "R":
        return f"{math.degrees(v):.6g} deg" if degrees else f"{v:.6g} rad"
    return f"{v:.6g} {arm.length_unit or 'length unit'}"


def _fmt_q(arm: Any, q: np.ndarray, degrees: bool) -> str:
    return "\n".join(
        f"{name} = {_fmt_value(arm, i, v, degrees)}"
        for i, (name, v) in enumerate(zip(arm.joint_names, q))
    )


# ---------------------------------------------------------------- commands


def _cmd_paper(args: argparse.Namespace) -> int:
    from arm5dof.paper import FIGURES, format_summary, run_paper

    arm = _arm(args)
    if args.view:
        from arm5dof.view import paper_view

        v = _open_viewer(lambda: paper_view(arm, n=args.n, m=max(args.m, 2), port=args.port))
        return _serve(v, args)
    if args.out is None:
        raise UsageError("--out DIR is required (or --view)")
    vmax = _per_joint(arm, args.vmax, args.degrees, "--vmax")
    amax = _per_joint(arm, args.amax, args.degrees, "--amax")
    out = args.out
    _check_dir_out(out)
    n_steps = 8
    with _steps(_show_progress(args), n_steps, "arm5dof paper") as advance:
        summary = run_paper(
            out,
            arm=arm,
            n=args.n,
            m=max(args.m, 2),
            tolerance=args.tolerance if args.tolerance > 0 else None,
            vmax=vmax,
            amax=amax,
            dpi=args.dpi,
            gif=args.gif,
            progress=advance,
        )
    if args.json:
        print(json.dumps(summary, indent=2))
    elif not args.quiet:
        print(format_summary(summary))
        print(f"wrote {len(FIGURES)} figures and summary.json to {out}")
    ik = summary["ik"]
    bad = ik["limit_violations"] + summary["interpolation"]["limit_violations"]
    if bad:
        print(f"{PROG} paper: error: {bad} joint limit violations", file=sys.stderr)
    failed = ik["points"] - ik["success"]
    if failed:
        print(
            f"{PROG} paper: IK did not converge for {failed} of {ik['points']} path points "
            "(out of this arm's reach?); the figures show the result",
            file=sys.stderr,
        )
    return 1 if bad or failed else 0


def _grid_step(args: argparse.Namespace, arm: Any) -> np.ndarray:
    """The grid step of every joint in radians / length units (default: the paper's
    10 deg / 10 length units); says on stderr which joints get only one value."""
    if args.step is None:
        return _per_joint(arm, [10.0], True, "--step")
    step = _per_joint(arm, args.step, args.degrees, "--step")
    span = np.asarray(arm.upper) - np.asarray(arm.lower)
    over = [i for i in range(arm.dof) if step[i] > span[i]]
    if over and not args.quiet:
        joints = ", ".join(f"{i + 1} ({_fmt_value(arm, i, span[i], args.degrees)})" for i in over)
        hint = "" if args.degrees else "; steps are radians unless --degrees"
        print(
            f"{PROG} workspace: warning: --step exceeds the range of joint(s) {joints}: "
            f"they take only their lower limit{hint}",
            file=sys.stderr,
        )
    return step


def _grid_summary(arm: Any, stream: Any, step: np.ndarray, degrees: bool) -> str:
    """``'20,580 configurations: values per joint 7 x 21 x ... (steps ...)'``."""
    shape = " x ".join(map(str, stream.shape))
    steps = ", ".join(_fmt_value(arm, i, s, degrees) for i, s in enumerate(step))
    return f"{stream.count:,} configurations: values per joint {shape} (steps {steps})"


def _check_npz_out(path: str) -> None:
    """``--out``: a ``.npz`` file that can be written."""
    if not path.endswith(".npz"):
        raise UsageError(f"--out: expected a file name ending in .npz, got {path!r}")
    _check_writable("--out", path)


def _check_plot_out(path: str | None) -> None:
    """``--plot``: an image file matplotlib can write (by its extension) and that can
    be written."""
    if path is None:
        return
    from matplotlib.backend_bases import FigureCanvasBase

    kinds = FigureCanvasBase.get_supported_filetypes()
    if os.path.splitext(path)[1].lstrip(".").lower() not in kinds:
        raise UsageError(
            f"--plot: expected an image file name ending in one of "
            f"{', '.join('.' + k for k in sorted(kinds))}, got {path!r}"
        )
    _check_writable("--plot", path)


def _check_writable(name: str, path: str) -> None:
    """Refuses, before any work, a file ``path`` that cannot be written: tried by
    opening it (an existing file is not truncated; a new one is removed again)."""
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise UsageError(f"{name}: directory {folder!r} does not exist")
    if os.path.isdir(path):
        raise UsageError(f"{name}: {path!r} is a directory, expected a file name")
    try:
        if os.path.exists(path):
            open(path, "r+b").close()
        else:
            open(path, "xb").close()
            os.remove(path)
    except OSError as exc:
        raise UsageError(f"{name}: cannot write {path!r}: {exc.strerror}") from None


def _check_dir_out(path: str) -> None:
    """``paper --out``: a directory that exists or can be made, and written into."""
    if os.path.exists(path) and not os.path.isdir(path):
        raise UsageError(f"--out: {path!r} exists and is not a directory")
    where = os.path.abspath(path)
    while not os.path.exists(where):  # the directory the output's folders are made in
        where = os.path.dirname(where)
    if not os.path.isdir(where):
        raise UsageError(f"--out: cannot make {path!r}: {where!r} is not a directory")
    try:
        tempfile.TemporaryFile(dir=where).close()
    except OSError as exc:
        raise UsageError(f"--out: cannot write in {where!r}: {exc.strerror}") from None


def _cmd_workspace(args: argparse.Namespace) -> int:
    import arm5dof

    arm = _arm(args)
    _check_npz_out(args.out)
    _check_plot_out(args.plot)
    if not args.reach and (args.voxel is not None or args.samples is not None):
        raise UsageError("--voxel and --samples need --reach")
    if args.reach:
        return _reach(args, arm)
    step = _grid_step(args, arm)
    stream = arm5dof.iter_workspace(arm, step, include_upper=args.include_upper, chunk=1 << 16)
    count = stream.count
    need = count * 3 * 8
    budget = arm5dof.workspace.memory_budget()
    if need > budget:
        raise UsageError(
            f"--step: {count:,} configurations need {need / 2**30:.1f} GiB for the "
            f"points, over the memory budget of {budget / 2**30:.1f} GiB; use a coarser "
            "--step or --reach --voxel LEN"
        )
    arrays: dict[str, Any] = {f"axis{i + 1}": np.asarray(ax) for i, ax in enumerate(stream.axes)}
    arrays["shape"] = np.asarray(stream.shape)
    points = np.empty((count, 3))
    with _bar(_show_progress(args) and count > (1 << 18), count, "cfg") as bar:
        _save_npz(args.out, arrays, "points", points, stream, bar)
    if not args.quiet:
        lo, hi = points.min(axis=0), points.max(axis=0)
        u = arm.length_unit
        print(f"{_grid_summary(arm, stream, step, args.degrees)} -> {args.out}")
        print(f"bounds min {np.round(lo, 4).tolist()} max {np.round(hi, 4).tolist()} {u}")
    if args.plot:
        import arm5dof.plot as P

        ws = arm5dof.Workspace(arm, stream.grid, points, None, step)
        P.workspace(ws).savefig(args.plot, dpi=DPI)
    return 0


def _reach(args: argparse.Namespace, arm: Any) -> int:
    import arm5dof

    if args.voxel is None:
        raise UsageError(f"--reach needs --voxel LEN (the voxel edge, in {LENGTH_UNIT})")
    if args.samples is not None and args.step is not None:
        raise UsageError("give either --step or --samples with --reach, not both")
    step = None if args.samples is not None else _grid_step(args, arm)
    bar = _tqdm(_show_progress(args), 0, unit="cfg", unit_scale=True)

    def progress(done: int, total: int) -> None:
        bar.total = total
        bar.update(done - bar.n)
        bar.refresh()  # calls are seconds apart: show each

    try:
        rm = arm5dof.reachability_map(
            arm,
            step=step,
            samples=args.samples,
            voxel=args.voxel,
            seed=args.seed,
            include_upper=args.include_upper,
            progress=None if bar is None else progress,
        )
    finally:
        if bar is not None:
            bar.close()
    return _write_map(
        rm, args, "reachability", f"occupied volume {rm.volume():.6g} {arm.length_unit}^3 -> "
    )


def _write_map(m: Any, args: argparse.Namespace, figure: str, summary: str) -> int:
    """Saves a map to ``--out``, prints it and ``summary`` (unless ``--quiet``) and
    draws the figure ``arm5dof.plot.<figure>`` to ``--plot``; the exit status."""
    m.save(args.out)
    if not args.quiet:
        print(repr(m))
        print(f"{summary}{args.out}")
    if args.plot:
        import arm5dof.plot as P

        getattr(P, figure)(m).savefig(args.plot, dpi=DPI)
    return 0


def _save_npz(
    path: str, arrays: dict[str, Any], name: str, out: np.ndarray, chunks: Any, bar: Any
) -> None:
    """Writes ``arrays`` and ``out`` (filled from ``chunks`` as they come) to an
    uncompressed ``.npz`` that ``numpy.load`` reads; ``bar(k)`` after each chunk.

    Uncompressed on purpose: tool positions compress to ~93 % at a hundred times the
    time of writing them.
    """
    import zipfile

    fmt = np.lib.format
    with zipfile.ZipFile(path, "w", zipfile.ZIP_STORED, allowZip64=True) as zf:
        for key, a in arrays.items():
            with zf.open(f"{key}.npy", "w") as fh:
                fmt.write_array(fh, np.ascontiguousarray(a), allow_pickle=False)
        with zf.open(f"{name}.npy", "w", force_zip64=True) as fh:
            fmt.write_array_header_1_0(fh, fmt.header_data_from_array_1_0(out))
            for chunk in chunks:
                block = out[chunk.start : chunk.stop]
                block[...] = chunk.points
                fh.write(block.data)
                bar(len(block))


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
        target = _transform(args.pose, args.degrees)
    elif args.pose_file is not None:
        target = _read_pose(args.pose_file)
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


def _approach_error(arm: Any, q: np.ndarray, target: np.ndarray, axis: str) -> float:
    """The angle (radians) between the tool's ``axis`` at ``q`` and the target's."""
    k = "xyz".index(axis[-1])
    got, want = np.asarray(arm.fk(q))[:3, k], target[:3, k]
    return float(np.arctan2(np.linalg.norm(np.cross(got, want)), got @ want))


def _cmd_ik(args: argparse.Namespace) -> int:
    arm = _arm(args)
    target, opts = _ik_target(args)
    q0 = None if args.q0 is None else _joint_values(arm, args.q0, args.degrees, "--q0")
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
    print(_fmt_q(arm, q, args.degrees))
    angle = result.get("approach_error", result.get("orientation_error"))
    what = "approach axis" if args.approach is not None else "orientation"
    rotation = "" if angle is None else f", {what} error {_fmt_angle(angle, args.degrees)}"
    print(
        f"success: {bool(r.success)} ({r.reason}), position error "
        f"{float(r.position_error):.3g} {arm.length_unit}{rotation}, "
        f"{int(r.iterations)} iterations"
    )
    return 0 if r.success else 1


def _fmt_angle(rad: float, degrees: bool) -> str:
    return f"{math.degrees(rad):.3g} deg" if degrees else f"{rad:.3g} rad"


def _cmd_fk(args: argparse.Namespace) -> int:
    arm = _arm(args)
    q = _joint_values(arm, args.q, args.degrees, "Q")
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


def _cmd_capability(args: argparse.Namespace) -> int:
    from arm5dof.capability import capability_map

    arm = _arm(args)
    _check_npz_out(args.out)
    _check_plot_out(args.plot)
    step: Any = None
    if args.step is not None:
        if len(args.step) not in (1, arm.dof):
            raise UsageError(f"--step: expected 1 or {arm.dof} values, got {len(args.step)}")
        step = args.step[0] if len(args.step) == 1 else list(args.step)
    unit = "check" if args.method == "ik" else "cfg"
    # tqdm's rate and ETA; the total is known once the map's box is.
    bar = _tqdm(_show_progress(args), 1, unit=unit, unit_scale=True)

    def progress(done: int, total: int) -> None:
        if bar is not None:
            bar.total = total
            bar.update(done - bar.n)

    try:
        kw: dict[str, Any] = {}
        if args.method == "ik":
            if step is not None or args.samples is not None:
                raise UsageError("--method ik checks voxel centres; --step/--samples do not apply")
            kw["restarts"] = args.restarts
        cm = capability_map(
            arm,
            voxel=args.voxel,
            directions=args.directions,
            method=args.method,
            samples=args.samples,
            step=step,
            degrees=args.degrees,
            include_upper=args.include_upper,
            approach_axis=args.axis,
            seed=args.seed,
            progress=progress,
            **kw,
        )
    finally:
        if bar is not None:
            bar.close()
    return _write_map(cm, args, "capability", "-> ")


def main(argv: Sequence[str] | None = None) -> int:
    """Runs the ``arm5dof`` command; returns the exit status."""
    from arm5dof._errors import Arm5dofError, ArmDefinitionError, InputError, MemoryLimitError

    parser = build_parser()
    args = parser.parse_args(argv)
    prog = f"{PROG} {args.command}"
    try:
        status = int(args.func(args))
        sys.stdout.flush()  # a closed pipe fails here, not at interpreter exit
        return status
    except BrokenPipeError:
        # stdout closed early (``arm5dof paper --json | head``): stop quietly, as a
        # SIGPIPE-killed command would, and keep Python from failing on the final flush.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except (UsageError, ArmDefinitionError, InputError, MemoryLimitError) as exc:
        # MemoryLimitError: work that cannot fit the budget, refused before it starts
        print(f"{prog}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except (Arm5dofError, OSError, ValueError, MemoryError, MissingExtraError) as exc:
        print(f"{prog}: error: {_one_line(exc)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130


def _one_line(exc: BaseException) -> str:
    text = str(exc) or type(exc).__name__
    if isinstance(exc, OSError) and exc.filename and exc.strerror:
        text = f"{exc.filename}: {exc.strerror}"
    return " ".join(text.split())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
