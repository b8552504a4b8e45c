"""Real URDF arms from PyPI packages against Pinocchio, and IK, grids and maps on them.

The URDF files come from ``example-robot-data`` (UR5, Panda, Kinova Jaco 2, xArm 7,
SO-101, Unitree Z1) and ``pybullet`` (KUKA iiwa, xArm 6), installed by the ``test``
extra; Pinocchio (``pin``) is the independent implementation. Each test skips with
the reason when a package is missing.
"""

from __future__ import annotations

import os
import sys
import sysconfig

import numpy as np
import pytest

import arm5dof
from arm5dof import Arm
from arm5dof._arm_io import arm_from_mapping

ERD = os.path.join(
    sysconfig.get_paths()["purelib"], "cmeel.prefix", "share", "example-robot-data", "robots"
)


def _pybullet_data() -> str | None:
    try:
        import pybullet_data
    except ImportError:
        return None
    return str(pybullet_data.getDataPath())


# (id, package, path inside it, tip link, what it covers)
ROBOTS = [
    ("ur5", "erd", "ur_description/urdf/ur5_robot.urdf", "tool0"),
    ("panda", "erd", "panda_description/urdf/panda.urdf", "panda_hand_tcp"),
    ("jaco2", "erd", "kinova_description/robots/kinova.urdf", "j2s6s200_end_effector"),
    ("xarm7", "erd", "xarm_description/urdf/xarm7.urdf", None),
    ("so101", "erd", "so_arm_description/urdf/so101.urdf", "gripper_frame_link"),
    ("z1", "erd", "z1_description/urdf/z1.urdf", None),
    ("iiwa", "pybullet", "kuka_iiwa/model.urdf", None),
    ("xarm6", "pybullet", "xarm/xarm6_robot.urdf", None),
]


def missing(
    what: str, *, from_python: tuple[int, int] = (3, 9), below: tuple[int, ...] = (99,)
) -> str:
    """A true skip reason for a package of the test extra that is not installed: the
    extra installs it on CPython ``from_python`` up to (not including) ``below``."""
    if from_python <= sys.version_info[:2] < below:
        return f"{what} is not installed (pip install '.[test]')"
    where = (
        f">= {from_python[0]}.{from_python[1]}" if below == (99,) else f"< {below[0]}.{below[1]}"
    )
    return f"{what} is not installed (the test extra installs it on CPython {where} only)"


def robot_path(package: str, rel: str) -> str:
    if package == "erd":
        base, why = ERD, missing("example-robot-data")
    else:  # pybullet ships wheels up to CPython 3.11 only
        base, why = _pybullet_data() or "", missing("pybullet", below=(3, 12))
    path = os.path.join(base, rel)
    if not os.path.exists(path):
        pytest.skip(f"{why}: no {rel}")
    return path


@pytest.fixture(params=ROBOTS, ids=[r[0] for r in ROBOTS])
def robot(request):
    _, package, rel, tip = request.param
    path = robot_path(package, rel)
    return path, tip, Arm.from_urdf(path, tip_link=tip)


def sample_q(arm: Arm, rng: np.random.Generator, n: int) -> np.ndarray:
    lo = np.where(np.isfinite(arm.lower), arm.lower, -np.pi)
    hi = np.where(np.isfinite(arm.upper), arm.upper, np.pi)
    return rng.uniform(lo, hi, size=(n, arm.dof))


def pinocchio_model(path: str):
    pin = pytest.importorskip("pinocchio", reason=missing("Pinocchio (pin)", from_python=(3, 10)))
    return pin, pin.buildModelFromUrdf(path)


def pin_config(pin, model, arm: Arm, q: np.ndarray) -> np.ndarray:
    """Pinocchio's configuration vector for our joint values; continuous joints are
    (cos, sin) pairs there, every joint off the chain stays neutral."""
    qp = pin.neutral(model)
    for name, qi in zip(arm.joint_names, q):
        j = model.joints[model.getJointId(name)]
        if j.nq == 2:
            qp[j.idx_q : j.idx_q + 2] = [np.cos(qi), np.sin(qi)]
        else:
            qp[j.idx_q] = qi
    return qp


def test_fk_frames_and_jacobian_equal_pinocchio(robot, rng):
    path, tip, arm = robot
    pin, model = pinocchio_model(path)
    data = model.createData()
    joint_ids = [model.getJointId(n) for n in arm.joint_names]
    with open(path, encoding="utf-8") as fh:
        tip_link = arm5dof._core.read_urdf_arm(fh.read(), tip_link=tip)["tip_link"]
    tip_frame = model.getFrameId(tip_link)
    base = ref_transform(rng, 0.5)
    tool = ref_transform(rng, 0.1)
    mounted = arm.with_base(base).with_tool(tool)
    # the tool as a Pinocchio frame on the tip's parent joint
    tip_f = model.frames[tip_frame]
    tool_frame = model.addFrame(
        pin.Frame(
            "arm5dof_tool",
            tip_f.parentJoint,
            tip_frame,
            tip_f.placement * pin.SE3(tool),
            pin.FrameType.OP_FRAME,
        )
    )
    data = model.createData()
    rot = np.kron(np.eye(2), base[:3, :3])
    for q in sample_q(arm, rng, 20):
        qp = pin_config(pin, model, arm, q)
        pin.forwardKinematics(model, data, qp)
        pin.updateFramePlacements(model, data)
        frames = arm.fk_frames(q)
        for i, jid in enumerate(joint_ids[:-1]):
            np.testing.assert_allclose(frames[i + 1], data.oMi[jid].homogeneous, atol=1e-12)
        np.testing.assert_allclose(frames[-1], data.oMf[tip_frame].homogeneous, atol=1e-12)
        np.testing.assert_allclose(arm.fk(q), data.oMf[tip_frame].homogeneous, atol=1e-12)
        np.testing.assert_allclose(
            mounted.fk(q), base @ data.oMf[tool_frame].homogeneous, atol=1e-12
        )
        cols = [model.joints[j].idx_v for j in joint_ids]
        for frame, a, pre in ((tip_frame, arm, np.eye(6)), (tool_frame, mounted, rot)):
            jp = pin.computeFrameJacobian(model, data, qp, frame, pin.LOCAL_WORLD_ALIGNED)
            np.testing.assert_allclose(a.jacobian(q), pre @ jp[:, cols], atol=1e-12)


def ref_transform(rng, scale):
    import dh_reference

    return dh_reference.random_transform(rng, scale)


def test_urdf_chain_properties(robot):
    path, tip, arm = robot
    assert arm.length_unit == "m"
    assert len(arm.joint_names) == arm.dof and arm.dof >= 5
    assert not arm.is_dh
    # exact TOML round trip of a real arm
    assert arm_from_mapping(Arm, _toml(arm.to_toml()), source="t") == arm


def _toml(text: str):
    import sys

    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover
        import tomli as tomllib
    return tomllib.loads(text)


def test_position_ik_solves_reachable_targets(robot):
    """On the arm mounted with a base and a tool: IK works in the world frame."""
    _, _, arm = robot
    rng = np.random.default_rng(7)
    arm = arm.with_base(ref_transform(rng, 0.5)).with_tool(ref_transform(rng, 0.05))
    q = sample_q(arm, rng, 1000)
    targets = arm.position(q)
    # 50 restarts: with the default 20, 3 of these 1000 SO-101 targets next to the
    # upper limits of joints 2-3 stop at a bound.
    res = arm.ik_batch(targets, restarts=50)
    ok = np.asarray(res.success)
    assert ok.mean() >= 0.999, f"{arm.name}: {ok.mean():.4f} of targets solved"
    assert np.all(arm.within_limits(res.q[ok]))
    err = np.linalg.norm(arm.position(res.q[ok]) - targets[ok], axis=1)
    assert err.max() < 1e-6


def test_grid_and_reachability_map_run(robot):
    _, _, arm = robot
    step = np.where(arm.upper - arm.lower > 0, 0.9, 1.0)
    ws = arm5dof.workspace_grid(arm, step)
    idx = np.random.default_rng(3).integers(0, len(ws), 50)
    np.testing.assert_allclose(ws.points[idx], arm.position(ws.q(idx)), atol=1e-12)
    rm = arm5dof.reachability_map(arm, samples=20_000, voxel=0.05, seed=1)
    assert rm.volume() > 0
    assert np.asarray(rm.counts).sum() == 20_000


def test_the_set_covers_continuous_and_inner_fixed_joints():
    """Jaco 2 has continuous joints; the Z1 has a fixed joint between two movable
    ones (joint6 -> gripper stator -> jointGripper); Panda ends in three fixed ones."""
    jaco = Arm.from_urdf(
        robot_path("erd", "kinova_description/robots/kinova.urdf"),
        tip_link="j2s6s200_end_effector",
    )
    assert np.isinf(jaco.upper).sum() == 3 and np.isinf(jaco.lower).sum() == 3
    z1 = Arm.from_urdf(robot_path("erd", "z1_description/urdf/z1.urdf"))
    assert z1.joint_names[-2:] == ["joint6", "jointGripper"]
    panda = Arm.from_urdf(
        robot_path("erd", "panda_description/urdf/panda.urdf"), tip_link="panda_hand_tcp"
    )
    assert not np.array_equal(panda.tip, np.eye(4))
