"""The arm model: :class:`Arm` and the paper's arm, :func:`paper_arm`."""

from __future__ import annotations

import copyreg
import math
import os
import sys
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, Union

import numpy as np

from arm5dof import _core, _toml_links
from arm5dof._checks import check_bool
from arm5dof._errors import ArmDefinitionError, InputTypeError

if TYPE_CHECKING:
    from arm5dof.symbolic import SymbolicKinematics

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python < 3.11 only
    import tomli as tomllib

__all__ = ["Arm", "paper_arm", "PAPER_DH_ROWS", "PAPER_QMAX"]

Row = Sequence[Union[str, float]]

#: Table 1 of the paper: (kind, theta [deg], d [mm], a [mm], alpha [deg]) (the
#: core's one copy, ``rust/src/dh.rs``).
PAPER_DH_ROWS: tuple[tuple[str, float, float, float, float], ...] = _core.PAPER_DH_ROWS
#: Eq. (1) of the paper: q_max in degrees (revolute) and millimetres (prismatic).
PAPER_QMAX: tuple[float, ...] = _core.PAPER_QMAX


class Arm(_core.Arm):
    """A serial chain of revolute (R) and prismatic (P) joints.

    Described by a DH table (:meth:`from_dh`) or by general joints — a constant
    transform, then a motion about or along a unit axis — read from URDF
    (:meth:`from_urdf`) or given directly (:meth:`from_joints`); mounted at
    :attr:`base` (world <- chain base) with a :attr:`tool` (flange -> tool point),
    both identity by default and included in every result (FK, frames, Jacobian,
    IK, workspace, plots).

    Joint values are radians (R) and the arm's length unit (P). Arms are immutable
    and safe to share between threads; they compare equal when their description,
    limits, base, tool, names and unit are equal, and they pickle.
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
        base: Any = None,
        tool: Any = None,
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
            base, tool: 4x4 rigid transforms (identity when ``None``): world <-
                chain base, and last DH frame -> tool point.

        Raises:
            ArmDefinitionError: no joints, a kind other than R/P, a row of the wrong
                length, a non-finite number, limits of the wrong length,
                ``lower > upper`` or both limits the same infinity, a base or tool
                that is not a rigid transform; the message names the row and field.
        """
        return cls(
            rows,
            lower=lower,
            upper=upper,
            modified=modified,
            degrees=degrees,
            name=name,
            length_unit=length_unit,
            base=base,
            tool=tool,
        )

    @classmethod
    def from_joints(
        cls,
        joints: Sequence[Mapping[str, Any]],
        *,
        tip: Any = None,
        base: Any = None,
        tool: Any = None,
        degrees: bool = False,
        name: str = "",
        length_unit: str = "",
    ) -> Arm:
        """Builds a general serial chain, the model :meth:`from_urdf` builds.

        Args:
            joints: one mapping per movable joint, base to tip, with keys
                ``kind`` (``"R"`` or ``"P"``), ``axis`` (the direction of motion in
                the joint's frame, normalised), the joint's frame relative to the
                previous one (or to the base) as ``origin`` (4x4) or ``xyz`` and
                ``rpy`` (URDF's fixed-axis roll-pitch-yaw, each default zero), and
                optionally ``lower``/``upper`` (default unbounded) and ``name``
                (default ``q1``, ``q2``, ...).
            tip: 4x4 constant transform from the last joint's frame to the flange.
            base, tool: 4x4 rigid transforms, as in :meth:`from_dh`.
            degrees: ``rpy`` and the revolute limits are in degrees.
            name, length_unit: as in :meth:`from_dh`.

        Raises:
            ArmDefinitionError: a missing or unknown key, a bad kind, an axis that
                is zero, an origin that is not a rigid transform, bad limits.
        """
        degrees = check_bool("degrees", degrees)
        specs, names = [], []
        lower: list[float] = []
        upper: list[float] = []
        for i, j in enumerate(joints):
            specs.append(_joint_spec(i, j, degrees, {"lower", "upper", "name"}))
            lim = math.pi / 180.0 if degrees and str(j["kind"]).strip().upper() == "R" else 1.0
            for key, out, default in (("lower", lower, -math.inf), ("upper", upper, math.inf)):
                value = _float_array(j.get(key, default), f"joints[{i}].{key}")
                if value.ndim != 0:
                    raise ArmDefinitionError(
                        f"joints[{i}].{key}: expected a number, got {value.tolist()}"
                    )
                out.append(float(value) * lim)
            joint_name = j.get("name", f"q{i + 1}")
            if not isinstance(joint_name, str):
                raise InputTypeError(
                    f"joints[{i}].name: expected a string, got {type(joint_name).__name__}"
                )
            names.append(joint_name)
        return cls(
            joints=specs,
            tip=tip,
            base=base,
            tool=tool,
            lower=lower,
            upper=upper,
            name=name,
            length_unit=length_unit,
            joint_names=names,
        )

    @classmethod
    def from_urdf(
        cls,
        source: str | os.PathLike[str],
        *,
        base_link: str | None = None,
        tip_link: str | None = None,
        base: Any = None,
        tool: Any = None,
        name: str | None = None,
        package_dirs: str | os.PathLike[str] | Sequence[str | os.PathLike[str]] | None = None,
        xacro_args: Mapping[str, Any] | None = None,
        srdf: str | os.PathLike[str] | None = None,
        group: str | None = None,
    ) -> Arm:
        """Reads the serial chain of a URDF (or xacro) robot description.

        Args:
            source: a path to a ``.urdf`` (or ``.urdf.xacro``, ``.xacro``) file, or
                the URDF XML text itself.
            base_link: the link the chain starts at (default: the root link).
            tip_link: the link it ends at (default: the single leaf below
                ``base_link``; with several leaves the error lists them).
            base, tool: 4x4 rigid transforms (world <- ``base_link``, and
                ``tip_link`` -> tool point); identity when ``None``.
            name: the arm's name (default: the URDF ``<robot name>``).
            package_dirs: folders holding ROS packages, where ``package://``
                mesh URIs (and xacro's ``$(find pkg)``) are looked up, as
                Pinocchio's ``package_dirs``; also searched: ``ROS_PACKAGE_PATH``
                and the file's own folder and its parents.
            xacro_args: xacro's ``name:=value`` arguments for a ``.xacro`` file,
                which is expanded with ``xacrodoc`` (the ``xacro`` extra).
            srdf: an SRDF file (or its text): its ``group_state`` elements become
                :attr:`named_configurations`, its ``disable_collisions`` pairs
                :attr:`disabled_collision_pairs`.
            group: an SRDF planning group that chooses the chain (its ``<chain>``,
                or the links its joints span), instead of ``base_link`` and
                ``tip_link``.

        Fixed joints fold into the constant transforms between movable joints;
        ``revolute`` and ``prismatic`` joints take their ``<limit>``,
        ``continuous`` joints are unbounded (``-inf``/``+inf``: IK and sampling
        treat them as angles, grids enumerate one turn). A missing ``<axis>`` is
        URDF's default ``(1, 0, 0)``. A ``<limit>`` without ``lower`` or
        ``upper`` takes 0 for it (unbounded from URDF 1.2, as urdfdom reads it);
        ``lower == upper`` is a locked joint; ``velocity`` and ``effort`` become
        :attr:`velocity_limits` and :attr:`effort_limits` (NaN where absent).
        Lengths are metres (:attr:`length_unit` ``"m"``); :attr:`joint_names` are
        the URDF joint names, :attr:`link_names` the base link and each joint's
        child link. Each link's ``<visual>`` and ``<collision>`` shapes are kept
        as data (:attr:`visuals`, :attr:`collisions`: mesh files are found, not
        loaded). Materials, textures, inertials, ``<gazebo>``, transmissions,
        comments and unknown elements are skipped, however deeply they nest.
        Text in UTF-8, UTF-16 or the encoding its XML declaration names, with or
        without a byte-order mark, is read.

        Raises:
            ArmDefinitionError: the file cannot be read, is unexpanded xacro or not
                URDF, its links and joints do not form a tree (duplicate link or
                joint names, a link with two parent joints, joints that form a
                loop), or the chain cannot be built (unknown links, several
                leaves, mimic, planar or floating joints on the chain, missing
                limits, malformed numbers), the SRDF or its group is unusable, or
                a xacro file without the ``xacro`` extra; the message names the
                file, the element and its line.
            InputTypeError: ``source`` is not a path or a string, or
                ``base_link``/``tip_link``/``name`` is not a string.
        """
        from arm5dof._robot_files import urdf_arm_kwargs

        if name is not None and not isinstance(name, str):
            raise InputTypeError(f"name: expected a string, got {type(name).__name__}")
        kwargs, robot = urdf_arm_kwargs(
            source,
            base_link=base_link,
            tip_link=tip_link,
            package_dirs=package_dirs,
            xacro_args=xacro_args,
            srdf=srdf,
            group=group,
        )
        return cls(
            base=base,
            tool=tool,
            name=robot if name is None else name,
            length_unit="m",
            **kwargs,
        )

    @classmethod
    def from_mjcf(
        cls,
        source: str | os.PathLike[str],
        *,
        base_body: str | None = None,
        tip_body: str | None = None,
        tip_site: str | None = None,
        base: Any = None,
        tool: Any = None,
        name: str | None = None,
    ) -> Arm:
        """Reads the serial chain of a MuJoCo model (MJCF) with MuJoCo's compiler.

        See :func:`arm5dof.mjcf.arm_from_mjcf` (needs the ``mjcf`` extra).
        """
        from arm5dof.mjcf import arm_from_mjcf

        return arm_from_mjcf(
            source,
            base_body=base_body,
            tip_body=tip_body,
            tip_site=tip_site,
            base=base,
            tool=tool,
            name=name,
            cls=cls,
        )

    def _rebuilt(self, **changes: Any) -> Arm:
        args, kwargs = self.__getnewargs_ex__()
        kwargs.update(changes)
        return type(self)(*args, **kwargs)

    def with_base(self, base: Any) -> Arm:
        """The same arm mounted at ``base``.

        Args:
            base: the base transform, 4x4 homogeneous (world <- chain base), length
                units.
        """
        return self._rebuilt(base=base)

    def with_tool(self, tool: Any) -> Arm:
        """The same arm with the tool ``tool``.

        Args:
            tool: the tool transform, 4x4 homogeneous (flange -> tool point), length
                units.
        """
        return self._rebuilt(tool=tool)

    @classmethod
    def from_toml(cls, path: str | os.PathLike[str]) -> Arm:
        """Reads an arm from a TOML file.

        Args:
            path: the ``.toml`` file.

        A DH arm holds the same description as :meth:`from_dh`::

            name = "paper arm"
            convention = "standard"     # or "modified"
            angle_unit = "deg"          # or "rad" (default): theta, alpha, rpy, limits
            length_unit = "mm"          # free text, used in labels
            rows = [                    # kind, theta, d, a, alpha
              ["R", 0, 0, 0, 90],
              ["P", 90, 0, 0, 0],
            ]
            lower = [0, 0]              # optional; omitted = unbounded
            upper = [60, 200]
            base = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]  # optional
            tool = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 50], [0, 0, 0, 1]]  # optional
            velocity_limits = [60, 50, 60, 90, 120]  # optional; deg/s or rad/s (angle_unit), unit/s
            effort_limits = [10, 100, 5, 5, 2]           # optional; N m, N; nan: not known

        A general chain (:meth:`from_joints`) has ``[[joints]]`` tables instead of
        ``rows``, each with ``kind``, ``axis`` and ``origin`` (4x4) or ``xyz`` /
        ``rpy``, plus an optional ``tip`` (4x4) and ``joint_names``.
        :meth:`to_toml` writes radians with every digit, so a file it wrote
        reads back to an equal arm, bit for bit.

        Raises:
            ArmDefinitionError: the file is missing, not UTF-8 TOML, or describes
                no valid arm; the message names the file and the key.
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
        known = {
            "name",
            "convention",
            "angle_unit",
            "length_unit",
            "rows",
            "joints",
            "lower",
            "upper",
            "base",
            "tool",
            "tip",
            "joint_names",
            "velocity_limits",
            "effort_limits",
        } | _toml_links.KEYS
        unknown = sorted(set(doc) - known)
        if unknown:
            raise ArmDefinitionError(
                f"{source}: unknown key(s) {unknown}; expected some of {sorted(known)}"
            )
        if ("rows" in doc) == ("joints" in doc):
            raise ArmDefinitionError(
                f"{source}: missing key 'rows' (a DH table) or [[joints]] (a general chain); "
                "expected exactly one of them"
            )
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
        degrees = angle_unit == "deg"
        common = {
            "lower": doc.get("lower"),
            "upper": doc.get("upper"),
            "degrees": degrees,
            "name": doc.get("name", ""),
            "length_unit": doc.get("length_unit", ""),
            "base": doc.get("base"),
            "tool": doc.get("tool"),
            "joint_names": doc.get("joint_names"),
            **_toml_links.links_from_toml(doc),
        }
        speeds = {k: doc.get(k) for k in ("velocity_limits", "effort_limits")}
        try:
            if "rows" in doc:
                if "tip" in doc:
                    raise ArmDefinitionError("tip: only general chains ([[joints]]) take a tip")
                arm = cls(doc["rows"], modified=convention == "modified", **common)
            else:
                arm = cls(joints=_toml_joints(doc["joints"], degrees), tip=doc.get("tip"), **common)
            if any(v is not None for v in speeds.values()):
                arm = arm._rebuilt(**_toml_speeds(speeds, arm.kinds, degrees))
            return arm
        except (ValueError, TypeError) as exc:
            raise ArmDefinitionError(f"{source}: {exc}") from None

    def to_toml(self) -> str:
        """The arm as TOML text that :meth:`from_toml` reads back to an equal arm.

        Every number is written exactly (radians, shortest round-trip ``repr``).
        """
        lines = []
        if self.name:
            lines.append(f"name = {_toml_str(self.name)}")
        if self.length_unit:
            lines.append(f"length_unit = {_toml_str(self.length_unit)}")
        lines.append('angle_unit = "rad"')
        if self.joint_names != [f"q{i + 1}" for i in range(self.dof)]:
            lines.append(f"joint_names = [{', '.join(_toml_str(n) for n in self.joint_names)}]")
        lines.append(f"lower = {_toml_vec(self.lower)}")
        lines.append(f"upper = {_toml_vec(self.upper)}")
        for key, v in (
            ("velocity_limits", self.velocity_limits),
            ("effort_limits", self.effort_limits),
        ):
            if not np.isnan(v).all():
                lines.append(f"{key} = {_toml_vec(v)}")
        for key, m in (("base", self.base), ("tool", self.tool)):
            if not np.array_equal(m, np.eye(4)):
                lines.append(f"{key} = {_toml_matrix(m)}")
        links = _toml_links.links_to_toml(self, _toml_vec, _toml_str)
        tables_at = next((i for i, line in enumerate(links) if line == ""), len(links))
        lines += links[:tables_at]
        joints = self.joints
        if joints is None:
            lines.append(f'convention = "{"modified" if self.modified else "standard"}"')
            lines.append("rows = [  # kind, theta [rad], d, a, alpha [rad]")
            for kind, (theta, d, a, alpha) in zip(self.kinds, self.dh):
                lines.append(f'  ["{kind}", {_toml_vec([theta, d, a, alpha])[1:-1]}],')
            lines.append("]")
        else:
            if not np.array_equal(self.tip, np.eye(4)):
                lines.append(f"tip = {_toml_matrix(self.tip)}")
            for kind, origin, axis in joints:
                lines += [
                    "",
                    "[[joints]]",
                    f'kind = "{kind}"',
                    f"origin = {_toml_matrix(origin)}",
                    f"axis = {_toml_vec(axis)}",
                ]
        lines += links[tables_at:]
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

        Args:
            names: the joint symbol names, one per joint; default ``q1 ... qn``.
        """
        from arm5dof.symbolic import symbolic_kinematics

        return symbolic_kinematics(self, names=names)


def _toml_speeds(speeds: dict[str, Any], kinds: str, degrees: bool) -> dict[str, Any]:
    """The velocity and effort limits of a TOML arm, revolute speeds in rad/s
    (given in deg/s when ``angle_unit = "deg"``; efforts are never converted)."""
    out = {}
    for key, v in speeds.items():
        if v is None:
            continue
        a = _float_array(v, key).copy()
        if degrees and key == "velocity_limits" and a.shape == (len(kinds),):
            a[[k == "R" for k in kinds]] *= math.pi / 180.0
        out[key] = a
    return out


def _toml_str(s: str) -> str:
    """A TOML basic string: quotes, backslashes and control characters escaped."""
    out = []
    for ch in s:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_num(x: float) -> str:
    x = float(x)
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return repr(x)


def _toml_vec(v: Any) -> str:
    return "[" + ", ".join(_toml_num(x) for x in np.asarray(v, dtype=float).ravel()) + "]"


def _toml_matrix(m: Any) -> str:
    return "[" + ", ".join(_toml_vec(row) for row in np.asarray(m, dtype=float)) + "]"


def _float_array(v: Any, name: str) -> np.ndarray:
    from arm5dof._errors import _as_float_array

    return np.asarray(_as_float_array(v, name), dtype=float)


def _joint_spec(i: int, j: Any, degrees: bool, extra: set[str]) -> tuple[Any, Any, Any]:
    """``(kind, origin, axis)`` of one joint mapping (``kind``, ``axis``, ``origin``
    or ``xyz``/``rpy``, plus the keys in ``extra``), as ``Arm(joints=...)`` takes it."""
    if not isinstance(j, Mapping):
        raise ArmDefinitionError(f"joints[{i}]: expected a mapping, got {type(j).__name__}")
    known = {"kind", "axis", "origin", "xyz", "rpy"} | extra
    unknown = sorted(set(j) - known)
    missing = [k for k in ("kind", "axis") if k not in j]
    if unknown or missing:
        raise ArmDefinitionError(
            f"joints[{i}]: unknown key(s) {unknown}, missing {missing}; "
            f"expected some of {sorted(known)}"
        )
    if "origin" in j:
        if "xyz" in j or "rpy" in j:
            raise ArmDefinitionError(f"joints[{i}]: give origin or xyz/rpy, not both")
        return j["kind"], j["origin"], j["axis"]
    rpy = _float_array(j.get("rpy", (0.0, 0.0, 0.0)), f"joints[{i}].rpy")
    xyz = _float_array(j.get("xyz", (0.0, 0.0, 0.0)), f"joints[{i}].xyz")
    return j["kind"], [xyz, np.radians(rpy) if degrees else rpy], j["axis"]


def _toml_joints(tables: Any, degrees: bool) -> list[tuple[Any, Any, Any]]:
    """The ``[[joints]]`` tables of a TOML arm as ``Arm(joints=...)`` takes them."""
    if not isinstance(tables, list):
        raise ArmDefinitionError("joints: expected [[joints]] tables")
    return [_joint_spec(i, t, degrees, set()) for i, t in enumerate(tables)]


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
