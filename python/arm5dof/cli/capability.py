"""``arm5dof capability``: a capability map (approach directions per voxel) to .npz."""

from __future__ import annotations

import argparse
from typing import Any

from arm5dof.cli import _progress
from arm5dof.cli._args import LENGTH_UNIT, UsageError, add_common, count, positive
from arm5dof.cli._files import check_npz_out, check_plot_out, write_map
from arm5dof.cli._values import load_arm


def add(sub: Any) -> None:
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
        type=positive,
        required=True,
        metavar="LEN",
        help=f"voxel edge, in {LENGTH_UNIT}",
    )
    p.add_argument(
        "--directions", type=count, default=200, metavar="D", help="directions (default 200)"
    )
    p.add_argument("--method", choices=("sample", "ik"), default="sample")
    p.add_argument("--samples", type=count, metavar="N", help="random configurations")
    p.add_argument(
        "--step",
        type=positive,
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
    add_common(p, degrees=True)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Runs the command on the parsed ``args``; returns the exit status."""
    from arm5dof.capability import capability_map

    arm = load_arm(args)
    check_npz_out(args.out)
    check_plot_out(args.plot)
    step: Any = None
    if args.step is not None:
        if len(args.step) not in (1, arm.dof):
            raise UsageError(f"--step: expected 1 or {arm.dof} values, got {len(args.step)}")
        step = args.step[0] if len(args.step) == 1 else list(args.step)
    kw: dict[str, Any] = {}
    if args.method == "ik":
        if step is not None or args.samples is not None:
            raise UsageError("--method ik checks voxel centres; --step/--samples do not apply")
        kw["restarts"] = args.restarts
    unit = "check" if args.method == "ik" else "cfg"
    with _progress.map_bar(_progress.shown(args), unit) as progress:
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
    return write_map(cm, args, "capability", "-> ")
