"""Serial chains from MuJoCo models (MJCF), read by MuJoCo's own compiler.

MuJoCo (the ``mjcf`` extra, PyPI ``mujoco``) compiles the model — defaults
classes, ``<include>``, ``compiler angle=`` and ``eulerseq``, ``pos``/``quat``/
``euler``/``axisangle``/``xyaxes`` — so the chain is read from the compiled
``MjModel`` exactly as MuJoCo evaluates it (``mj_kinematics``): a body's frame is
its parent's times ``(body_pos, body_quat)``; each hinge joint of the body then
turns it by ``qpos - qpos0`` (``qpos0`` is the joint's ``ref``) about
``jnt_axis`` through ``jnt_pos``, each slide joint moves it by ``qpos - qpos0``
along ``jnt_axis``. The arm's ``q`` is MuJoCo's ``qpos`` of the chain's joints;
a joint that a joint ``<equality>`` ties to another follows it as a mimic joint.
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


#: A joint's value as a linear function of another's: ``qpos[joint] = multiplier *
#: qpos[source] + offset``; ``source`` -1: a constant (``offset``). With the
#: ``<equality>`` element it comes from and its polynomial coefficients.
_Follow = tuple[int, float, float]
_Equality = tuple[_Follow, str, list[float]]


def _joint_equalities(mujoco: Any, m: Any) -> dict[int, list[_Equality]]:
    """The active joint ``<equality>`` constraints by their ``joint1``, each as
    ``(joint2 or -1, multiplier, offset)`` in ``qpos``, its element and polycoef.

    MuJoCo's constraint (``<equality><joint>``, MuJoCo's XML reference) is
    ``y - y0 = a0 + a1 (x - x0) + a2 (x - x0)^2 + ...`` with ``y``, ``x`` the
    positions of ``joint1`` and ``joint2``, ``y0``, ``x0`` their ``qpos0`` (``ref``)
    and ``a`` the ``polycoef``; without ``joint2``, ``y = y0 + a0``. Its linear part
    is a mimic coupling ``y = a1 x + (y0 + a0 - a1 x0)``.
    """
    found: dict[int, list[_Equality]] = {}
    for e in range(m.neq):
        if int(m.eq_type[e]) != mujoco.mjtEq.mjEQ_JOINT or not bool(m.eq_active0[e]):
            continue
        y, x = int(m.eq_obj1id[e]), int(m.eq_obj2id[e])
        a = [float(v) for v in m.eq_data[e, :5]]
        element = f"<equality><joint joint1={_joint_name(mujoco, m, y)!r}" + (
            f" joint2={_joint_name(mujoco, m, x)!r}>" if x >= 0 else ">"
        )
        y0 = float(m.qpos0[m.jnt_qposadr[y]])
        if x < 0:
            follow = (-1, 0.0, y0 + a[0])
        else:
            x0 = float(m.qpos0[m.jnt_qposadr[x]])
            follow = (x, a[1], y0 + a[0] - a[1] * x0)
        found.setdefault(y, []).append((follow, element, a))
    return found


def _resolve(mujoco: Any, m: Any, where: str, j: int, eqs: dict[int, list[_Equality]]) -> _Follow:
    """Joint ``j`` as a linear function of a joint that follows none (or of a
    constant), through equalities that follow equalities.

    Raises:
        ArmDefinitionError: a quadratic or higher term, two equalities on one
            joint, or equalities in a loop on the way.
    """
    source, mult, off = j, 1.0, 0.0
    seen = [j]
    while source in eqs:
        if len(eqs[source]) > 1:
            raise ArmDefinitionError(
                f"{where}: joint {_joint_name(mujoco, m, source)!r} is joint1 of "
                f"{len(eqs[source])} joint equalities; keep one"
            )
        (s, a, b), element, coef = eqs[source][0]
        if any(coef[2:]):
            raise ArmDefinitionError(
                f"{where}: {element} has polycoef {coef}: a serial chain reads only a "
                "linear coupling (polycoef[2:] = 0); choose a tip_body before the joint"
            )
        source, mult, off = s, mult * a, mult * b + off
        if source in seen:
            names = [_joint_name(mujoco, m, k) for k in seen]
            raise ArmDefinitionError(f"{where}: the joint equalities of {names} form a loop")
        seen.append(source)
    return source, mult, off


def _motion(axis: np.ndarray, value: float, letter: str) -> np.ndarray:
    """A hinge's turn or a slide's shift by ``value``."""
    return _rotation(axis, value) if letter == "R" else _translation(value * axis)


def _joint_name(mujoco: Any, m: Any, j: int) -> str:
    return mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint{j}"


def _joint_origin(
    mujoco: Any, m: Any, j: int, pending: np.ndarray, where: str, jname: str
) -> tuple[np.ndarray, str, np.ndarray]:
    """Joint ``j``'s frame (``pending`` the body's transform so far), its kind and
    the transform after its motion: a hinge turns about ``jnt_axis`` through
    ``jnt_pos`` by ``qpos - qpos0``, a slide moves along it by ``qpos - qpos0``."""
    axis = np.array(m.jnt_axis[j], dtype=float)
    q0 = float(m.qpos0[m.jnt_qposadr[j]])
    kind = int(m.jnt_type[j])
    if kind == mujoco.mjtJoint.mjJNT_HINGE:
        anchor = np.array(m.jnt_pos[j], dtype=float)
        return pending @ _translation(anchor) @ _rotation(axis, -q0), "R", _translation(-anchor)
    if kind == mujoco.mjtJoint.mjJNT_SLIDE:
        return pending @ _translation(-q0 * axis), "P", np.eye(4)
    raise ArmDefinitionError(
        f"{where}: joint {jname!r} is a ball or free joint; a serial chain takes "
        "hinge and slide joints only (choose a base_body below it)"
    )


def _limits(m: Any, j: int) -> tuple[float, float]:
    """Joint ``j``'s ``range`` when limited, else unbounded."""
    if not bool(m.jnt_limited[j]):
        return -np.inf, np.inf
    lo, hi = (float(v) for v in m.jnt_range[j])
    return lo, hi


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
        are MuJoCo's. A chain joint that an active ``<equality><joint joint1=...
        joint2=...>`` ties to another is a mimic joint (``arm.mimic_joints``)
        following ``joint2`` by the constraint's linear part (``polycoef[0:2]``);
        a ``joint2`` off the chain becomes an independent joint of its own name
        and limits; without ``joint2`` the joint is held at ``ref + polycoef[0]``.

    Raises:
        ArmDefinitionError: ``mujoco`` is not installed, MuJoCo cannot compile
            the model, unknown bodies or sites, a tip not below the base, several
            moving leaves and no tip, a ball or free joint on the chain, or a joint
            equality on the chain with a quadratic or higher term, equalities in a
            loop or two on one joint.
    """
    mujoco = _mujoco()
    if cls is None:
        from arm5dof import Arm as cls
    m, where = _compile(mujoco, source)
    b0 = _body_id(mujoco, m, base_body, "base_body")
    tip, tip_pose = _tip(mujoco, m, b0, tip_body, tip_site)
    bodies = _chain(mujoco, m, b0, tip)
    eqs = _joint_equalities(mujoco, m)
    joints: list[dict[str, Any]] = []
    coupling: list[tuple[int, float, float, str | None]] = []
    variables: list[int] = []  # the MuJoCo joint of each q
    links = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b0) or "world"]
    pending = np.eye(4)
    for b in bodies:
        pending = pending @ _pose(m.body_pos[b], m.body_quat[b])
        for j in range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b]):
            jname = _joint_name(mujoco, m, j)
            origin, letter, after = _joint_origin(mujoco, m, j, pending, where, jname)
            axis = np.array(m.jnt_axis[j], dtype=float)
            root, mult, off = _resolve(mujoco, m, where, j, eqs)
            if root < 0:  # held at a constant by its equality: a fixed transform
                pending = origin @ _motion(axis, off, letter) @ after
                continue
            pending = after
            if root not in variables:
                variables.append(root)
            mimic = None if root == j else jname
            coupling.append((variables.index(root), mult, off, mimic))
            joints.append({"kind": letter, "origin": origin, "axis": axis, "name": jname})
            links.append(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}")
    if not joints:
        raise ArmDefinitionError(f"{where}: no hinge or slide joint between base and tip")
    model_name = name if name is not None else bytes(m.names).split(b"\0", 1)[0].decode()
    arm = cls.from_joints(
        joints, tip=pending @ tip_pose, base=base, tool=tool, name=model_name, length_unit="m"
    )
    limits = [_limits(m, v) for v in variables]
    changes: dict[str, Any] = {"link_names": links}
    if any(c[:3] != (k, 1.0, 0.0) or c[3] for k, c in enumerate(coupling)):
        changes["coupling"] = coupling
    changes["joint_names"] = [_joint_name(mujoco, m, v) for v in variables]
    changes["lower"] = [lo for lo, _ in limits]
    changes["upper"] = [hi for _, hi in limits]
    changes["velocity_limits"] = changes["effort_limits"] = [np.nan] * len(variables)
    return arm._rebuilt(**changes)
