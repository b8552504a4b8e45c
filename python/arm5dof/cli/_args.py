"""The command line's vocabulary: argument types, the options every command takes, its errors."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from typing import NoReturn

PROG = "arm5dof"

#: How the help of a length argument names its unit.
LENGTH_UNIT = "the arm's length unit: metres for URDF arms, millimetres for the paper's arm"

#: How the command line spells a rotation (``--tool``, ``ik --pose``).
ROTATION = (
    "URDF's roll, pitch, yaw: R = Rz(RZ) Ry(RY) Rx(RX), angles about the fixed x, y, z "
    "axes, radians or degrees with --degrees"
)

#: The tool frame axes an approach direction may name, as capability maps do.
AXES = ("x", "y", "z", "-x", "-y", "-z")


class UsageError(Exception):
    """A bad command line argument or input file (exit status 2)."""


class MissingExtraError(Exception):
    """An optional dependency a command needs is not installed (exit status 1)."""


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr, without the usage."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def number(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(x):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return x


def positive(text: str) -> float:
    x = number(text)
    if x <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return x


def nonneg(text: str) -> float:
    x = number(text)
    if x < 0:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}")
    return x


def integer(minimum: int) -> Callable[[str], int]:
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


count = integer(1)


def int_in(lo: int, hi: int) -> Callable[[str], int]:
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


def add_common(p: argparse.ArgumentParser, *, degrees: bool) -> None:
    """The options every command takes: the arm (``--arm``, ``--tip``, ``--base-link``,
    ``--tool``), ``--quiet`` and, where joint values are typed, ``--degrees``."""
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
        type=number,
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
