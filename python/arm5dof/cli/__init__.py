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

The package: ``_args`` (argument types, the options every command takes),
``_values`` (the arm and the values as typed), ``_files`` (files read and
written), ``_progress`` (progress bars), and one module per command with its
``add(sub)`` (the parser) and ``run(args)`` (the exit status).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from arm5dof.cli import capability, export, fk, ik, paper, trajectory, view, workspace
from arm5dof.cli._args import PROG, MissingExtraError, Parser, UsageError

__all__ = ["main", "build_parser"]

#: The subcommands, in the order ``--help`` lists them.
COMMANDS = (paper, workspace, ik, fk, capability, view, export, trajectory)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``arm5dof`` command: one module per subcommand (its ``add`` and ``run``)."""
    from arm5dof import __version__

    parser = Parser(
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
    for command in COMMANDS:
        command.add(sub)
    return parser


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
