"""The arm's descriptions in files and mappings: TOML (read and written), URDF (read),
and the joint mappings of :meth:`arm5dof.Arm.from_joints`.

The functions take the class to build (``cls``, :class:`arm5dof.Arm` or a
subclass), so this module does not import :mod:`arm5dof.arm`.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Mapping
from typing import Any

import numpy as np

from arm5dof import _toml_links
from arm5dof._errors import ArmDefinitionError, InputTypeError
from arm5dof._validate import as_float_array

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python < 3.11 only
    import tomli as tomllib

__all__ = [
    "arm_from_toml",
    "arm_from_mapping",
    "to_toml",
    "arm_from_urdf",
    "joint_spec",
    "float_array",
]


def arm_from_toml(cls: Any, path: str | os.PathLike[str]) -> Any:
    """``cls`` built from the TOML file ``path`` (see :meth:`arm5dof.Arm.from_toml`)."""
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
        raise ArmDefinitionError(f"{p}: not valid TOML here: arrays nested too deeply") from None
    return arm_from_mapping(cls, doc, source=p)


def arm_from_mapping(cls: Any, doc: dict[str, Any], *, source: str) -> Any:
    """``cls`` built from a parsed TOML document; errors name ``source``."""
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
            arm = cls(joints=toml_joints(doc["joints"], degrees), tip=doc.get("tip"), **common)
        if any(v is not None for v in speeds.values()):
            arm = arm._rebuilt(**toml_speeds(speeds, arm.kinds, degrees))
        return arm
    except (ValueError, TypeError) as exc:
        raise ArmDefinitionError(f"{source}: {exc}") from None


def toml_speeds(speeds: dict[str, Any], kinds: str, degrees: bool) -> dict[str, Any]:
    """The velocity and effort limits of a TOML arm, revolute speeds in rad/s
    (given in deg/s when ``angle_unit = "deg"``; efforts are never converted)."""
    out = {}
    for key, v in speeds.items():
        if v is None:
            continue
        a = float_array(v, key).copy()
        if degrees and key == "velocity_limits" and a.shape == (len(kinds),):
            a[[k == "R" for k in kinds]] *= math.pi / 180.0
        out[key] = a
    return out


def to_toml(arm: Any) -> str:
    """The TOML text of ``arm`` (see :meth:`arm5dof.Arm.to_toml`)."""
    lines = []
    if arm.name:
        lines.append(f"name = {toml_str(arm.name)}")
    if arm.length_unit:
        lines.append(f"length_unit = {toml_str(arm.length_unit)}")
    lines.append('angle_unit = "rad"')
    if arm.joint_names != [f"q{i + 1}" for i in range(arm.dof)]:
        lines.append(f"joint_names = [{', '.join(toml_str(n) for n in arm.joint_names)}]")
    lines.append(f"lower = {toml_vec(arm.lower)}")
    lines.append(f"upper = {toml_vec(arm.upper)}")
    for key, v in (("velocity_limits", arm.velocity_limits), ("effort_limits", arm.effort_limits)):
        if not np.isnan(v).all():
            lines.append(f"{key} = {toml_vec(v)}")
    for key, m in (("base", arm.base), ("tool", arm.tool)):
        if not np.array_equal(m, np.eye(4)):
            lines.append(f"{key} = {toml_matrix(m)}")
    links = _toml_links.links_to_toml(arm, toml_vec, toml_str)
    tables_at = next((i for i, line in enumerate(links) if line == ""), len(links))
    lines += links[:tables_at]
    joints = arm.joints
    if joints is None:
        lines.append(f'convention = "{"modified" if arm.modified else "standard"}"')
        lines.append("rows = [  # kind, theta [rad], d, a, alpha [rad]")
        for kind, (theta, d, a, alpha) in zip(arm.kinds, arm.dh):
            lines.append(f'  ["{kind}", {toml_vec([theta, d, a, alpha])[1:-1]}],')
        lines.append("]")
    else:
        if not np.array_equal(arm.tip, np.eye(4)):
            lines.append(f"tip = {toml_matrix(arm.tip)}")
        for kind, origin, axis in joints:
            lines += [
                "",
                "[[joints]]",
                f'kind = "{kind}"',
                f"origin = {toml_matrix(origin)}",
                f"axis = {toml_vec(axis)}",
            ]
    lines += links[tables_at:]
    return "\n".join(lines) + "\n"


def arm_from_urdf(
    cls: Any,
    source: str | os.PathLike[str],
    *,
    base_link: str | None,
    tip_link: str | None,
    base: Any,
    tool: Any,
    name: str | None,
    package_dirs: Any = None,
    xacro_args: Any = None,
    srdf: Any = None,
    group: Any = None,
) -> Any:
    """``cls`` built from a URDF (or xacro) file or text (see
    :meth:`arm5dof.Arm.from_urdf`)."""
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
        base=base, tool=tool, name=robot if name is None else name, length_unit="m", **kwargs
    )


def toml_str(s: str) -> str:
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


def toml_num(x: float) -> str:
    x = float(x)
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return repr(x)


def toml_vec(v: Any) -> str:
    return "[" + ", ".join(toml_num(x) for x in np.asarray(v, dtype=float).ravel()) + "]"


def toml_matrix(m: Any) -> str:
    return "[" + ", ".join(toml_vec(row) for row in np.asarray(m, dtype=float)) + "]"


def float_array(v: Any, name: str) -> np.ndarray:

    return np.asarray(as_float_array(v, name), dtype=float)


def joint_spec(i: int, j: Any, degrees: bool, extra: set[str]) -> tuple[Any, Any, Any]:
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
    rpy = float_array(j.get("rpy", (0.0, 0.0, 0.0)), f"joints[{i}].rpy")
    xyz = float_array(j.get("xyz", (0.0, 0.0, 0.0)), f"joints[{i}].xyz")
    return j["kind"], [xyz, np.radians(rpy) if degrees else rpy], j["axis"]


def toml_joints(tables: Any, degrees: bool) -> list[tuple[Any, Any, Any]]:
    """The ``[[joints]]`` tables of a TOML arm as ``Arm(joints=...)`` takes them."""
    if not isinstance(tables, list):
        raise ArmDefinitionError("joints: expected [[joints]] tables")
    return [joint_spec(i, t, degrees, set()) for i, t in enumerate(tables)]
