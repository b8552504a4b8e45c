"""``arm5dof view``: the arm in the browser viewer, or its scene as one HTML file."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

from arm5dof.cli._args import PROG, MissingExtraError, add_common, int_in, number
from arm5dof.cli._files import check_writable, read_map
from arm5dof.cli._values import joint_values, load_arm


def add(sub: Any) -> None:
    """Adds the command's parser to ``sub`` (the subparsers of :func:`build_parser`)."""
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
        "--q", type=number, nargs="+", metavar="V", help="the configuration shown first "
        "(one value per joint; default: the middle of the limits)",
    )  # fmt: skip
    p.add_argument(
        "--map", metavar="FILE.npz", help="a map saved by ReachabilityMap.save or "
        "CapabilityMap.save (arm5dof workspace/capability --out), drawn as coloured voxels",
    )  # fmt: skip
    p.add_argument("--port", type=int_in(0, 65535), help="the server's port (default 8080 "
                   "or the next free one; 0: any free port)")  # fmt: skip
    p.add_argument("--save", metavar="FILE.html", help="write the scene to FILE.html and exit")
    p.add_argument("--open", action="store_true", help="also open the page in the web browser")
    add_common(p, degrees=True)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Runs the command on the parsed ``args``; returns the exit status."""
    from arm5dof.view import view

    arm = load_arm(args)
    q = None if args.q is None else joint_values(arm, args.q, args.degrees, "--q")
    maps = () if args.map is None else read_map(args.map)
    if args.save is not None:
        check_writable("--save", args.save)
    v = open_viewer(lambda: view(arm, q, maps=maps, port=0 if args.save else args.port))
    if args.save is not None:
        with v:
            v.save(args.save)
        if not args.quiet:
            print(f"wrote {args.save}")
        return 0
    return serve(v, args)


def open_viewer(make: Callable[[], Any]) -> Any:
    """``make()``, with viser's absence as a one-line error that says what to install."""
    try:
        return make()
    except ImportError as exc:
        raise MissingExtraError(str(exc)) from None


def serve(v: Any, args: argparse.Namespace) -> int:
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
