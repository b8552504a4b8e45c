"""``arm5dof workspace``: the joint grid's tool positions, or a voxel reachability map, to .npz."""

from __future__ import annotations

import argparse
import sys
from typing import Any

import numpy as np

from arm5dof.cli import _progress
from arm5dof.cli._args import LENGTH_UNIT, PROG, UsageError, add_common, count, int_in, positive
from arm5dof.cli._files import check_npz_out, check_plot_out, save_npz, write_map
from arm5dof.cli._values import fmt_value, load_arm, per_joint
from arm5dof.plot._style import DPI


def add(sub: Any) -> None:
    """Adds the command's parser to ``sub`` (the subparsers of :func:`build_parser`)."""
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
        type=positive,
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
        type=positive,
        metavar="LEN",
        help=f"voxel edge for --reach, in {LENGTH_UNIT}",
    )
    p.add_argument(
        "--samples", type=count, metavar="N", help="with --reach: N random configurations"
    )
    p.add_argument(
        "--seed",
        type=int_in(0, 2**64 - 1),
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
    add_common(p, degrees=True)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Runs the command on the parsed ``args``; returns the exit status."""
    import arm5dof

    arm = load_arm(args)
    check_npz_out(args.out)
    check_plot_out(args.plot)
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
    with _progress.bar(_progress.shown(args) and count > (1 << 18), count, "cfg") as bar:
        save_npz(args.out, arrays, "points", points, stream, bar)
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
    with _progress.map_bar(_progress.shown(args), "cfg") as progress:
        rm = arm5dof.reachability_map(
            arm,
            step=step,
            samples=args.samples,
            voxel=args.voxel,
            seed=args.seed,
            include_upper=args.include_upper,
            progress=progress,
        )
    return write_map(
        rm, args, "reachability", f"occupied volume {rm.volume():.6g} {arm.length_unit}^3 -> "
    )


def _grid_step(args: argparse.Namespace, arm: Any) -> np.ndarray:
    """The grid step of every joint in radians / length units (default: the paper's
    10 deg / 10 length units); says on stderr which joints get only one value."""
    if args.step is None:
        return per_joint(arm, [10.0], True, "--step")
    step = per_joint(arm, args.step, args.degrees, "--step")
    span = np.asarray(arm.upper) - np.asarray(arm.lower)
    over = [i for i in range(arm.dof) if step[i] > span[i]]
    if over and not args.quiet:
        joints = ", ".join(f"{i + 1} ({fmt_value(arm, i, span[i], args.degrees)})" for i in over)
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
    steps = ", ".join(fmt_value(arm, i, s, degrees) for i, s in enumerate(step))
    return f"{stream.count:,} configurations: values per joint {shape} (steps {steps})"
