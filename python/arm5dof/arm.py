"""The arm model: :class:`Arm` and the paper's arm, :func:`paper_arm`."""

from __future__ import annotations

import copyreg
import math
import os
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Union

import numpy as np

from arm5dof import _core
from arm5dof._errors import ArmDefinitionError

if TYPE_CHECKING:
    from arm5dof.symbolic import SymbolicKinematics

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python < 3.11 only
    import tomli as tomllib

__all__ = ["Arm", "paper_arm", "PAPER_DH_ROWS", "PAPER_QMAX"]

Row = Sequence[Union[str, float]]

#: Table 1 of the paper: (kind, theta [deg], d [mm], a [mm], alpha [deg]).
PAPER_DH_ROWS: tuple[tuple[str, float, float, float, float], ...] = (
    ("R", 0.0, 0.0, 0.0, 90.0),
    ("P", 90.0, 0.0, 0.0, 0.0),
    ("R", 0.0, 0.0, 0.0, -90.0),
    ("R", 0.0, 0.0, 10.0, -90.0),
    ("R", 0.0, 0.0, 8.0, -90.0),
)
#: Eq. (1) of the paper: q_max in degrees (revolute) and millimetres (prismatic).
PAPER_QMAX: tuple[float, ...] = (60.0, 200.0, 60.0, 45.0, 30.0)


class Arm(_core.Arm):
    """A serial chain of revolute (R) and prismatic (P) joints in DH convention.

    Joint values are radians (R) and the arm's length unit (P). Arms are immutable
    and safe to share between threads; they compare equal when their tables, limits,
    convention, name and unit are equal, and they pickle.

    Build one with :meth:`from_dh`, :meth:`from_toml` or :func:`paper_arm`.
    """

    __slots__ = ()

    @classmethod
    def from_dh(
        cls,
        rows: Sequence[Row],
        *,
        lower: Any = None,
        upper: Any = None,
        modified: bool = False,
        degrees: bool = False,
        name: str = "",
        length_unit: str = "",
    ) -> Arm:
        """Builds an arm from a DH table.

        Args:
            rows: one ``(kind, theta, d, a, alpha)`` per joint. ``kind`` is ``"R"``
                (the joint variable adds to ``theta``) or ``"P"`` (it adds to ``d``);
                ``theta`` and ``d`` are the constant offsets. The paper's row 10 is
                ``("P", 90, 0, 0, 0)`` with ``degrees=True``.
            lower, upper: joint limits, shape (n,); ``None`` means unbounded
                (``-inf``/``+inf``). Radians (R) or length units (P).
            modified: use the modified (Craig) convention
                ``Rx(alpha) Tx(a) Rz(theta) Tz(d)`` instead of the standard
                ``Rz(theta) Tz(d) Tx(a) Rx(alpha)``.
            degrees: ``theta``, ``alpha`` and the revolute limits are given in degrees
                (they are stored in radians). Lengths are never converted.
            name: free text shown in ``repr`` and plots.
            length_unit: unit of every length, e.g. ``"mm"``; used in plot labels.

        Raises:
            ArmDefinitionError: no joints, a kind other than R/P, a row of the wrong
                length, a non-finite number, limits of the wrong length or
                ``lower > upper``; the message names the row and field.
        """
        return cls(
            rows,
            lower=lower,
            upper=upper,
            modified=modified,
            degrees=degrees,
            name=name,
            length_unit=length_unit,
        )

    @classmethod
    def from_toml(cls, path: str | os.PathLike[str]) -> Arm:
        """Reads an arm from a TOML file.

        The file holds the same description as :meth:`from_dh`::

            name = "paper arm"
            convention = "standard"     # or "modified"
            angle_unit = "deg"          # or "rad": theta, alpha, revolute limits
            length_unit = "mm"          # free text, used in labels
            rows = [                    # kind, theta, d, a, alpha
              ["R", 0, 0, 0, 90],
              ["P", 90, 0, 0, 0],
            ]
            lower = [0, 0]              # optional; omitted = unbounded
            upper = [60, 200]

        Raises:
            ArmDefinitionError: the file is missing, not TOML, or describes no valid
                arm; the message names the file and the key.
        """
        p = os.fspath(path)
        try:
            with open(p, "rb") as fh:
                doc = tomllib.load(fh)
        except OSError as exc:
            raise ArmDefinitionError(f"{p}: cannot read the arm file: {exc.strerror}") from None
        except tomllib.TOMLDecodeError as exc:
            raise ArmDefinitionError(f"{p}: not valid TOML: {exc}") from None
        except UnicodeDecodeError as exc:  # binary, UTF-16, Latin-1, ...
            raise ArmDefinitionError(
                f"{p}: not a TOML file: TOML is UTF-8 text, but byte {exc.start} is not UTF-8"
            ) from None
        except RecursionError:
            raise ArmDefinitionError(
                f"{p}: not valid TOML here: arrays nested too deeply"
            ) from None
        return cls._from_mapping(doc, source=p)

    @classmethod
    def _from_mapping(cls, doc: dict[str, Any], *, source: str) -> Arm:
        known = {"name", "convention", "angle_unit", "length_unit", "rows", "lower", "upper"}
        unknown = sorted(set(doc) - known)
        if unknown:
            raise ArmDefinitionError(
                f"{source}: unknown key(s) {unknown}; expected some of {sorted(known)}"
            )
        if "rows" not in doc:
            raise ArmDefinitionError(f"{source}: missing key 'rows' (the DH table)")
        convention = doc.get("convention", "standard")
        if convention not in ("standard", "modified"):
            raise ArmDefinitionError(
                f"{source}: convention: expected 'standard' or 'modified', got {convention!r}"
            )
        angle_unit = doc.get("angle_unit", "rad")
        if angle_unit not in ("deg", "rad"):
            raise ArmDefinitionError(
                f"{source}: angle_unit: expected 'deg' or 'rad', got {angle_unit!r}"
            )
        for key in ("name", "length_unit"):
            if not isinstance(doc.get(key, ""), str):
                raise ArmDefinitionError(f"{source}: {key}: expected a string")
        try:
            return cls(
                doc["rows"],
                lower=doc.get("lower"),
                upper=doc.get("upper"),
                modified=convention == "modified",
                degrees=angle_unit == "deg",
                name=doc.get("name", ""),
                length_unit=doc.get("length_unit", ""),
            )
        except (ValueError, TypeError) as exc:
            raise ArmDefinitionError(f"{source}: {exc}") from None

    def to_toml(self) -> str:
        """The arm as TOML text that :meth:`from_toml` reads back (angles in degrees)."""

        def num(x: float) -> str:
            if math.isinf(x):
                return "inf" if x > 0 else "-inf"
            return repr(float(x))

        deg = 180.0 / math.pi
        lines = []
        if self.name:
            lines.append(f"name = {_toml_str(self.name)}")
        lines.append(f'convention = "{"modified" if self.modified else "standard"}"')
        lines.append('angle_unit = "deg"')
        if self.length_unit:
            lines.append(f"length_unit = {_toml_str(self.length_unit)}")
        lines.append("rows = [  # kind, theta, d, a, alpha")
        for kind, (theta, d, a, alpha) in zip(self.kinds, self.dh):
            lines.append(
                f'  ["{kind}", {num(theta * deg)}, {num(d)}, {num(a)}, {num(alpha * deg)}],'
            )
        lines.append("]")
        scale = np.array([deg if k == "R" else 1.0 for k in self.kinds])
        lines.append(f"lower = [{', '.join(num(x) for x in self.lower * scale)}]")
        lines.append(f"upper = [{', '.join(num(x) for x in self.upper * scale)}]")
        return "\n".join(lines) + "\n"

    def __reduce__(self) -> tuple[Any, ...]:
        # The constructor's arguments for every pickle protocol (0 and 1 too, which
        # would otherwise call ``__new__`` with the object itself).
        args, kwargs = self.__getnewargs_ex__()
        return (copyreg.__newobj_ex__, (type(self), args, kwargs))  # type: ignore[attr-defined]

    def symbolic(self, *, names: Sequence[str] | None = None) -> SymbolicKinematics:
        """The A_i and T_i matrices as sympy expressions in the joint symbols.

        As the paper's MATLAB code prints them. Needs the ``symbolic`` extra (sympy).
        See :func:`arm5dof.symbolic.symbolic_kinematics`.
        """
        from arm5dof.symbolic import symbolic_kinematics

        return symbolic_kinematics(self, names=names)


def _toml_str(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def paper_arm() -> Arm:
    """The paper's 5-DOF medical arm (``RPRRR``): Table 1 with the limits of eq. (1).

    Millimetres and radians: ``0 <= q <= [60 deg, 200 mm, 60 deg, 45 deg, 30 deg]``.
    At ``q = 0`` the tool is at (0, 0, 18) mm.
    """
    return Arm.from_dh(
        PAPER_DH_ROWS,
        lower=[0.0] * 5,
        upper=list(PAPER_QMAX),
        degrees=True,
        name="5-DOF medical arm (paper)",
        length_unit="mm",
    )
