"""The arm a command works on and the joint values, transforms and units as typed and printed."""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from arm5dof.cli._args import UsageError


def load_arm(args: argparse.Namespace) -> Any:
    from arm5dof import Arm, ArmDefinitionError, paper_arm

    urdf = args.arm is not None and os.fspath(args.arm).lower().endswith((".urdf", ".xacro"))
    if not urdf and (args.tip or args.base_link):
        raise UsageError("--tip/--base-link: only for a URDF arm (--arm FILE.urdf)")
    if args.arm is None:
        arm = paper_arm()
    elif urdf:
        try:
            # the <collision> elements when a command checks collisions (cli/_scene.py)
            collision = bool(getattr(args, "scene", None) or getattr(args, "self_collision", False))
            arm = Arm.from_urdf(
                args.arm, tip_link=args.tip, base_link=args.base_link, collision=collision
            )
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
        arm = arm.with_tool(transform(args.tool, args.degrees))
    return arm


def transform(values: Sequence[float], degrees: bool) -> np.ndarray:
    """The 4x4 transform of ``X Y Z [RX RY RZ]`` as typed (:data:`ROTATION`)."""
    from scipy.spatial.transform import Rotation

    t = np.eye(4)
    t[:3, 3] = values[:3]
    if len(values) == 6:
        # extrinsic "xyz": about the fixed x, then y, then z axis, R = Rz Ry Rx (URDF)
        t[:3, :3] = Rotation.from_euler("xyz", values[3:], degrees=degrees).as_matrix()
    return t


def joint_values(arm: Any, values: Any, degrees: bool, name: str) -> np.ndarray:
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


def per_joint(arm: Any, values: Sequence[float] | None, degrees: bool, name: str) -> Any:
    """One value for every joint or one per joint (``None`` stays ``None``)."""
    if values is None:
        return None
    if len(values) not in (1, arm.dof):
        raise UsageError(
            f"{name}: expected 1 value (for every joint) or {arm.dof} (one per joint), "
            f"got {len(values)}"
        )
    return joint_values(arm, np.broadcast_to(values, (arm.dof,)), degrees, name)


def fmt_value(arm: Any, i: int, v: float, degrees: bool) -> str:
    """``'30 deg'``, ``'0.524 rad'`` or ``'100 mm'``: joint ``i``'s value ``v`` with its unit."""
    if arm.kinds[i] == "R":
        return f"{math.degrees(v):.6g} deg" if degrees else f"{v:.6g} rad"
    return f"{v:.6g} {arm.length_unit or 'length unit'}"


def fmt_q(arm: Any, q: np.ndarray, degrees: bool) -> str:
    return "\n".join(
        f"{name} = {fmt_value(arm, i, v, degrees)}"
        for i, (name, v) in enumerate(zip(arm.joint_names, q))
    )


def fmt_angle(rad: float, degrees: bool) -> str:
    return f"{math.degrees(rad):.3g} deg" if degrees else f"{rad:.3g} rad"
