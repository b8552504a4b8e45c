"""Serial chains from MuJoCo models (MJCF), read by MuJoCo's own compiler.

MuJoCo (the ``mjcf`` extra, PyPI ``mujoco``) compiles the model — defaults
classes, ``<include>``, ``compiler angle=`` and ``eulerseq``, ``pos``/``quat``/
``euler``/``axisangle``/``xyaxes`` — so the chain is read from the compiled
``MjModel`` exactly as MuJoCo evaluates it (``mj_kinematics``): a body's frame is
its parent's times ``(body_pos, body_quat)``; each hinge joint of the body then
turns it by ``qpos - qpos0`` (``qpos0`` is the joint's ``ref``) about
``jnt_axis`` through ``jnt_pos``, each slide joint moves it by ``qpos - qpos0``
along ``jnt_axis``. The arm's ``q`` is MuJoCo's ``qpos`` of the chain's joints.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from arm5dof._errors import ArmDefinitionError, InputTypeError

__all__ = ["arm_from_mjcf"]


def _mujoco() -> Any:
    try:
        import mujoco
    except ImportError:
        raise ArmDefinitionError(
            "MJCF models are read by MuJoCo's compiler: pip install 'arm5dof[mjcf]'"
        ) from None
    return mujoco


def _compile(mujoco: Any, source: Any) -> tuple[Any, str]:
    if isinstance(source, mujoco.MjModel):
        return source, "mjcf model"
    if isinstance(source, str) and source.lstrip("\ufeff \t\r\n").startswith("<"):
        loader, where = mujoco.MjModel.from_xml_string, "mjcf text"
    elif isinstance(source, (str, os.PathLike)):
        loader, where = mujoco.MjModel.from_xml_path, os.fsdecode(os.fspath(source))
        source = where
    else:
        raise InputTypeError(
            "source: expected a path to an MJCF file, the MJCF text (a str) or an MjModel, "
            f"got {type(source).__name__}"
        )
    try:
        return loader(source), where
    except ValueError as exc:  # MuJoCo's compiler errors
        raise ArmDefinitionError(f"{where}: MuJoCo cannot compile the model: {exc}") from None


def _pose(pos: Any, quat: Any) -> np.ndarray:
    """The 4x4 transform of a translation and a unit quaternion (w, x, y, z)."""
    w, x, y, z = (float(v) for v in quat)
    t = np.eye(4)
    t[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]
    t[:3, 3] = pos
    return t


def _translation(v: Any) -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = v
    return t


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation by ``angle`` about the unit ``axis`` (Rodrigues)."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    t = np.eye(4)
    t[:3, :3] = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)
    return t


def _named_id(mujoco: Any, m: Any, kind: str, name: Any, what: str) -> int:
    """The id of the MuJoCo body or site (``kind``) called ``name``; ``what`` is the
    argument named in the errors."""
    if not isinstance(name, str):
        raise InputTypeError(f"{what}: expected a {kind} name (a str), got {type(name).__name__}")
    obj = mujoco.mjtObj.mjOBJ_BODY if kind == "body" else mujoco.mjtObj.mjOBJ_SITE
    i = mujoco.mj_name2id(m, obj, name)
    if i < 0:
        count = m.nbody if kind == "body" else m.nsite
        names = [mujoco.mj_id2name(m, obj, j) for j in range(count)]
        raise ArmDefinitionError(f"{what}: no {kind} named {name!r}; the {kind}s are {names}")
    return int(i)


def _body_id(mujoco: Any, m: Any, name: str | None, what: str) -> int:
    return 0 if name is None else _named_id(mujoco, m, "body", name, what)


def _tip(mujoco: Any, m: Any, base: int, tip_body: Any, tip_site: Any) -> tuple[int, np.ndarray]:
    """The tip body and the tip point's pose in it."""
    if tip_body is not None and tip_site is not None:
        raise ArmDefinitionError("tip_body, tip_site: give one of them, not both")
    if tip_site is not None:
        s = _named_id(mujoco, m, "site", tip_site, "tip_site")
        return int(m.site_bodyid[s]), _pose(m.site_pos[s], m.site_quat[s])
    if tip_body is not None:
        return _body_id(mujoco, m, tip_body, "tip_body"), np.eye(4)
    below = [b for b in range(m.nbody) if _on_path(m, b, base)]
    leaves = [b for b in below if not any(m.body_parentid[c] == b for c in below if c != b)]
    moving = [b for b in leaves if _path_has_joint(m, b, base)]
    if len(moving) != 1:
        names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in moving]
        raise ArmDefinitionError(
            f"the model has {len(moving)} moving leaf bodies {names}; choose the tip with "
            "tip_body= or tip_site="
        )
    return moving[0], np.eye(4)


def _on_path(m: Any, b: int, base: int) -> bool:
    while b != base and b != 0:
        b = int(m.body_parentid[b])
    return b == base


def _path_has_joint(m: Any, b: int, base: int) -> bool:
    while b != base:
        if m.body_jntnum[b] > 0:
            return True
        b = int(m.body_parentid[b])
    return False


def _chain(mujoco: Any, m: Any, base: int, tip: int) -> list[int]:
    path = []
    b = tip
    while b != base:
        if b == 0:
            bn = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, base)
            tn = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, tip)
            raise ArmDefinitionError(f"the tip body {tn!r} is not below the base body {bn!r}")
        path.append(b)
        b = int(m.body_parentid[b])
    return path[::-1]


def _refuse_joint_equalities(mujoco: Any, m: Any, where: str, names: list[str]) -> None:
    """Refuses a chain joint that a joint ``<equality>`` makes follow another
    (its ``joint1``): the arm would move it freely (the URDF reader's mimic joints
    are not built here). Its ``joint2`` on the chain is an independent joint."""
    for e in range(m.neq):
        if int(m.eq_type[e]) != mujoco.mjtEq.mjEQ_JOINT:
            continue
        follower = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, int(m.eq_obj1id[e]))
        if follower in names:
            raise ArmDefinitionError(
                f"{where}: joint {follower!r} follows another by an <equality "
                "joint=...> constraint, which Arm.from_mjcf does not read yet; choose a "
                "tip_body before it, or load the robot's URDF (mimic joints are read there)"
            )


def arm_from_mjcf(
    source: str | os.PathLike[str],
    *,
    base_body: str | None = None,
    tip_body: str | None = None,
    tip_site: str | None = None,
    base: Any = None,
    tool: Any = None,
    name: str | None = None,
    cls: Any = None,
) -> Any:
    """Reads the chain of a MuJoCo model from ``base_body`` to ``tip_body`` (or to
    the site ``tip_site``).

    Args:
        source: a path to an MJCF (``.xml``) file, the MJCF text, or a compiled
            ``mujoco.MjModel``.
        base_body: the body the chain starts at (default: the world body).
        tip_body: the body it ends at (default: the only leaf body below the base
            that a joint moves).
        tip_site: a site whose frame is the chain's tip (instead of ``tip_body``).
        base, tool: 4x4 rigid transforms, as in :meth:`arm5dof.Arm.from_urdf`.
        name: the arm's name (default: the model's ``<mujoco model>``).
        cls: the class to build (default :class:`arm5dof.Arm`).

    Returns:
        An arm whose ``q`` is MuJoCo's ``qpos`` of the chain's hinge (revolute,
        radians) and slide (prismatic, metres) joints, base to tip; limited joints
        take their ``range``, unlimited ones are unbounded. Joint and link names
        are MuJoCo's.

    Raises:
        ArmDefinitionError: ``mujoco`` is not installed, MuJoCo cannot compile
            the model, unknown bodies or sites, a tip not below the base, several
            moving leaves and no tip, or a ball or free joint on the chain.
    """
    mujoco = _mujoco()
    if cls is None:
        from arm5dof import Arm as cls
    m, where = _compile(mujoco, source)
    b0 = _body_id(mujoco, m, base_body, "base_body")
    tip, tip_pose = _tip(mujoco, m, b0, tip_body, tip_site)
    joints: list[dict[str, Any]] = []
    names: list[str] = []
    links = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b0) or "world"]
    pending = np.eye(4)
    for b in _chain(mujoco, m, b0, tip):
        pending = pending @ _pose(m.body_pos[b], m.body_quat[b])
        for j in range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b]):
            kind = int(m.jnt_type[j])
            jname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint{j}"
            axis = np.array(m.jnt_axis[j], dtype=float)
            q0 = float(m.qpos0[m.jnt_qposadr[j]])
            if kind == mujoco.mjtJoint.mjJNT_HINGE:
                anchor = np.array(m.jnt_pos[j], dtype=float)
                origin = pending @ _translation(anchor) @ _rotation(axis, -q0)
                pending = _translation(-anchor)
                letter = "R"
            elif kind == mujoco.mjtJoint.mjJNT_SLIDE:
                origin = pending @ _translation(-q0 * axis)
                pending = np.eye(4)
                letter = "P"
            else:
                raise ArmDefinitionError(
                    f"{where}: joint {jname!r} is a ball or free joint; a serial chain takes "
                    "hinge and slide joints only (choose a base_body below it)"
                )
            limited = bool(m.jnt_limited[j])
            lo, hi = (float(v) for v in m.jnt_range[j]) if limited else (-np.inf, np.inf)
            joints.append(
                {
                    "kind": letter,
                    "origin": origin,
                    "axis": axis,
                    "lower": lo,
                    "upper": hi,
                    "name": jname,
                }
            )
            names.append(jname)
            links.append(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}")
    if not joints:
        raise ArmDefinitionError(f"{where}: no hinge or slide joint between base and tip")
    _refuse_joint_equalities(mujoco, m, where, names)
    model_name = name if name is not None else bytes(m.names).split(b"\0", 1)[0].decode()
    arm = cls.from_joints(
        joints, tip=pending @ tip_pose, base=base, tool=tool, name=model_name, length_unit="m"
    )
    return arm._rebuilt(link_names=links)
