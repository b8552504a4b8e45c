"""``arm5dof paper``: the paper end to end (Figures 2-7, summary.json, the table), or its scene in the viewer."""

from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any

from arm5dof.cli import _progress
from arm5dof.cli._args import PROG, UsageError, add_common, count, int_in, nonneg, positive
from arm5dof.cli._files import check_dir_out
from arm5dof.cli._values import load_arm, per_joint
from arm5dof.cli.view import open_viewer, serve
from arm5dof.plot._style import DPI


def add(sub: Any) -> None:
    """Adds the command's parser to ``sub`` (the subparsers of :func:`build_parser`)."""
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
    p.add_argument("--port", type=int_in(0, 65535), help="--view: the server's port")
    p.add_argument("--n", type=count, default=145, help="spiral points (default 145)")
    p.add_argument(
        "--m", type=count, default=5, help="samples per segment incl. both knots (default 5)"
    )
    p.add_argument(
        "--tolerance",
        type=nonneg,
        default=0.01,
        metavar="LEN",
        help="insert IK knots until the tool is within LEN of the path "
        "(length units, default 0.01; 0 = no insertion)",
    )
    p.add_argument(
        "--vmax",
        type=positive,
        nargs="+",
        metavar="V",
        help="velocity limit(s) per joint for the time-scaling comparison "
        "(rad/s or deg/s with --degrees; length unit/s); one value or one per joint",
    )
    p.add_argument(
        "--amax",
        type=positive,
        nargs="+",
        metavar="A",
        help="acceleration limit(s) per joint (per s^2), as --vmax",
    )
    p.add_argument(
        "--dpi",
        type=count,
        default=DPI,
        help="PNG resolution, dots per inch (default %(default)d)",
    )
    p.add_argument("--gif", action="store_true", help="also write arm.gif (an animation; slow)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    p.add_argument(
        "--scene",
        metavar="FILE.toml",
        help="the obstacles of the collision analysis (a file written by "
        "arm5dof.Scene.save), in the arm's base frame; default for the paper's arm: "
        "its patient table (a floor and a table top, illustrative sizes)",
    )
    add_common(p, degrees=True)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Runs the command on the parsed ``args``; returns the exit status."""
    from arm5dof.paper import FIGURES, format_summary, patient_table, run_paper

    arm = load_arm(args)
    if args.view:
        from arm5dof.view import paper_view

        v = open_viewer(lambda: paper_view(arm, n=args.n, m=max(args.m, 2), port=args.port))
        return serve(v, args)
    if args.out is None:
        raise UsageError("--out DIR is required (or --view)")
    vmax = per_joint(arm, args.vmax, args.degrees, "--vmax")
    amax = per_joint(arm, args.amax, args.degrees, "--amax")
    out = args.out
    check_dir_out(out)
    if args.scene is not None:
        import arm5dof

        if not os.path.isfile(args.scene):
            raise UsageError(f"--scene: no such file: {args.scene}")
        scene: Any = arm5dof.Scene.load(args.scene)
    else:
        scene = patient_table() if args.arm is None else None
    n_steps = 9
    with _progress.steps(_progress.shown(args), n_steps, "arm5dof paper") as advance:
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
            scene=scene,
        )
    if args.json:
        print(json.dumps(summary, indent=2))
    elif not args.quiet:
        print(format_summary(summary))
        drawn = sum(f.endswith(".png") for f in summary["files"])
        print(f"wrote {drawn} of {len(FIGURES)} figures and summary.json to {out}")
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
