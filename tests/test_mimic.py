"""Mimic joints (URDF ``<mimic>``): the arm's ``q`` holds the independent joints,
each mimic joint follows ``multiplier * q[source] + offset``; FK, frames and
Jacobians (columns summed into the source), batches, IK, pickling and ``to_urdf``
account for it. Checked against an FK written here from the file and against
finite differences."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import arm5dof
from arm5dof import Arm

# j1 (revolute), j2 follows j1 (-2 j1 + 0.3), j3 (prismatic), j4 follows j3 (0.5 j3)
JOINTS = [
    # name, type, xyz, rpy, axis, mimic (source, multiplier, offset)
    ("j1", "revolute", (0, 0, 0.1), (0, 0, 0), (0, 0, 1), None),
    ("j2", "revolute", (0.3, 0, 0), (0.2, 0, 0), (0, 1, 0), ("j1", -2.0, 0.3)),
    ("j3", "prismatic", (0.2, 0.1, 0), (0, 0.3, 0.1), (1, 0, 0), None),
    ("j4", "revolute", (0, 0, 0.25), (0, 0, 0.4), (0, 0.6, 0.8), ("j3", 0.5, 0.0)),
]


def _xml(joints=JOINTS, extra: str = "") -> str:
    links = "".join(f'<link name="l{k}"/>' for k in range(len(joints) + 1))
    body = ""
    for k, (name, ty, xyz, rpy, axis, mimic) in enumerate(joints):
        m = ""
        if mimic:
            m = f'<mimic joint="{mimic[0]}" multiplier="{mimic[1]}" offset="{mimic[2]}"/>'
        body += (
            f'<joint name="{name}" type="{ty}"><parent link="l{k}"/><child link="l{k + 1}"/>'
            f'<origin xyz="{" ".join(map(str, xyz))}" rpy="{" ".join(map(str, rpy))}"/>'
            f'<axis xyz="{" ".join(map(str, axis))}"/>'
            f'<limit lower="-1" upper="1" effort="1" velocity="1"/>{m}</joint>'
        )
    return f'<robot name="m">{links}{body}{extra}</robot>'


def _rot(axis, angle: float) -> np.ndarray:
    """Rodrigues' rotation about the unit ``axis``."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx


def _origin(xyz, rpy) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = _rot((0, 0, 1), rpy[2]) @ _rot((0, 1, 0), rpy[1]) @ _rot((1, 0, 0), rpy[0])
    t[:3, 3] = xyz
    return t


def _reference_fk(q) -> np.ndarray:
    """The tool pose of ``JOINTS`` at ``q = (j1, j3)``, from the URDF's definitions."""
    value = {"j1": q[0], "j3": q[1]}
    t = np.eye(4)
    for name, ty, xyz, rpy, axis, mimic in JOINTS:
        v = mimic[1] * value[mimic[0]] + mimic[2] if mimic else value[name]
        m = np.eye(4)
        if ty == "prismatic":
            m[:3, 3] = v * np.asarray(axis, float) / np.linalg.norm(axis)
        else:
            m[:3, :3] = _rot(axis, v)
        t = t @ _origin(xyz, rpy) @ m
    return t


@pytest.fixture(scope="module")
def arm() -> Arm:
    return Arm.from_urdf(_xml())


def test_q_holds_the_independent_joints_and_the_mimic_ones_are_reported(arm):
    assert arm.joint_names == ["j1", "j3"] and arm.dof == 2 and arm.kinds == "RP"
    assert arm.mimic_joints == [("j2", "j1", -2.0, 0.3), ("j4", "j3", 0.5, 0.0)]
    assert arm.link_names == ["l0", "l1", "l2", "l3", "l4"]
    assert "= -2 * j1 + 0.3" in repr(arm)
    # without mimic joints the list is empty
    assert arm5dof.paper_arm().mimic_joints == []


def test_fk_and_frames_equal_the_reference(arm):
    rng = np.random.default_rng(42)
    qs = rng.uniform(-1, 1, (20, 2))
    want = np.array([_reference_fk(q) for q in qs])
    np.testing.assert_allclose(arm.fk(qs), want, rtol=0, atol=1e-14)
    np.testing.assert_allclose(arm.position(qs), want[:, :3, 3], rtol=0, atol=1e-14)
    frames = arm.fk_frames(qs)
    assert frames.shape == (20, 5, 4, 4)  # one frame per link, mimic joints included
    np.testing.assert_array_equal(frames[:, -1], arm.fk(qs))
    # a batch equals single calls bit for bit
    for k in (0, 7, 19):
        np.testing.assert_array_equal(arm.fk(qs)[k], arm.fk(qs[k]))
        np.testing.assert_array_equal(arm.position(qs)[k], arm.position(qs[k]))
        np.testing.assert_array_equal(arm.jacobian(qs)[k], arm.jacobian(qs[k]))


def test_jacobian_equals_finite_differences(arm):
    rng = np.random.default_rng(7)
    h = 1e-6
    for q in rng.uniform(-0.9, 0.9, (5, 2)):
        jac = arm.jacobian(q)
        assert jac.shape == (6, 2)
        t0 = arm.fk(q)
        for i in range(2):
            dq = np.zeros(2)
            dq[i] = h
            tp, tm = arm.fk(q + dq), arm.fk(q - dq)
            lin = (tp[:3, 3] - tm[:3, 3]) / (2 * h)
            dr = (tp[:3, :3] - tm[:3, :3]) / (2 * h) @ t0[:3, :3].T  # skew(omega)
            ang = np.array([dr[2, 1], dr[0, 2], dr[1, 0]])
            np.testing.assert_allclose(jac[:3, i], lin, atol=1e-8)
            np.testing.assert_allclose(jac[3:, i], ang, atol=1e-8)


def test_ik_solves_over_the_independent_joints(arm):
    q_true = np.array([0.4, -0.3])
    target = arm.fk(q_true)
    result = arm.ik(target, q0=[0.0, 0.0])
    assert result.success, result.reason
    assert result.q.shape == (2,)
    np.testing.assert_allclose(arm.fk(result.q), target, atol=1e-8)
    position = arm.ik(target[:3, 3], q0=[0.0, 0.0])
    assert position.success, position.reason
    np.testing.assert_allclose(arm.position(position.q), target[:3, 3], atol=1e-8)


def test_pickle_and_to_urdf_round_trip(arm):
    back = pickle.loads(pickle.dumps(arm))
    assert back == arm and back.mimic_joints == arm.mimic_joints
    text = arm.to_urdf()
    assert '<mimic joint="j1" multiplier="-2.0" offset="0.3"/>' in text
    again = Arm.from_urdf(text)
    assert again.joint_names == arm.joint_names and again.mimic_joints == arm.mimic_joints
    qs = np.random.default_rng(3).uniform(-1, 1, (10, 2))
    np.testing.assert_allclose(again.fk(qs), arm.fk(qs), rtol=0, atol=1e-12)


def test_a_source_beyond_the_chain_becomes_an_independent_joint():
    # a gripper: finger_b mimics finger_a, on another branch of the hand
    xml = (
        '<robot name="g"><link name="hand"/><link name="a"/><link name="b"/>'
        '<joint name="finger_a" type="prismatic"><parent link="hand"/><child link="a"/>'
        '<axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>'
        '<joint name="finger_b" type="prismatic"><parent link="hand"/><child link="b"/>'
        '<origin xyz="0 0 0.1"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.04" effort="1" '
        'velocity="1"/><mimic joint="finger_a"/></joint></robot>'
    )
    arm = Arm.from_urdf(xml, tip_link="b")
    assert arm.joint_names == ["finger_a"] and arm.mimic_joints == [
        ("finger_b", "finger_a", 1.0, 0.0)
    ]
    np.testing.assert_allclose(arm.position([0.03]), [0, -0.03, 0.1], atol=1e-15)
    np.testing.assert_allclose(arm.upper, [0.04])  # the source's limits
    # written back with the source on a link of its own, read back the same
    again = Arm.from_urdf(arm.to_urdf(), tip_link="b")
    np.testing.assert_allclose(again.position([0.03]), arm.position([0.03]), atol=1e-15)


def _grid_configs(arm, step):
    """The configurations of ``workspace_grid(arm, step)``, C order, from numpy."""
    axes = [np.arange(lo, hi + 1e-9, st) for lo, hi, st in zip(arm.lower, arm.upper, step)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(axes))


def test_a_joint_grid_is_over_the_independent_joints_the_mimic_ones_follow(arm):
    step = [0.25, 0.125]
    ws = arm5dof.workspace_grid(arm, step, frames=True)
    q = _grid_configs(arm, step)
    np.testing.assert_array_equal(ws.q(np.arange(len(ws))), q)
    ref = np.array([_reference_fk(x)[:3, 3] for x in q])
    np.testing.assert_allclose(ws.points, ref, rtol=0, atol=1e-12)
    # one frame origin per link, the mimic ones included, as arm.fk_frames
    frames = arm.fk_frames(q)[:, :, :3, 3]
    assert ws.joint_points.shape == (len(q), 5, 3)
    np.testing.assert_allclose(ws.joint_points, frames, rtol=0, atol=1e-12)


def test_a_mimic_joint_near_the_tip_following_the_first_joint():
    # j4 follows j1: the grid's tabulated tail cannot hold j4 without j1
    joints = [*JOINTS[:3], (*JOINTS[3][:5], ("j1", 0.5, -0.2))]
    arm = Arm.from_urdf(_xml(joints))
    step = [0.1, 0.05]
    ws = arm5dof.workspace_grid(arm, step, frames=True)
    q = _grid_configs(arm, step)
    np.testing.assert_allclose(ws.points, arm.position(q), rtol=0, atol=1e-12)
    np.testing.assert_allclose(ws.joint_points, arm.fk_frames(q)[:, :, :3, 3], atol=1e-12)


def test_a_grid_reachability_map_counts_and_manipulability_follow_the_full_fk():
    # three independent joints (a Gram determinant that is not zero) and two mimic ones
    five = [("j0", "revolute", (0, 0, 0.05), (0, 0, 0), (1, 0, 0), None), *JOINTS]
    arm = Arm.from_urdf(_xml(five))
    step, voxel = [0.25, 0.2, 0.25], 0.05
    m = arm5dof.reachability_map(arm, step=step, voxel=voxel, manipulability=True)
    q = _grid_configs(arm, step)
    idx = np.floor(arm.position(q) / voxel).astype(int)
    keys = np.unique(idx, axis=0)
    assert m.total == len(q) and m.counts.sum() == len(q)
    got = {tuple(int(v) for v in k) for k in np.argwhere(m.counts > 0) + m.base}
    assert got == {tuple(k) for k in keys}
    jv = arm.jacobian(q)[:, :3]  # the chain rule through the mimic joints (tested above)
    w = np.sqrt(np.maximum(np.linalg.det(jv @ np.transpose(jv, (0, 2, 1))), 0))
    best: dict[tuple[int, ...], float] = {}
    for k, v in zip(map(tuple, idx), w):
        best[k] = max(best.get(k, 0.0), v)
    assert max(best.values()) > 1e-3
    for k, v in best.items():
        got_w = m.manipulability[tuple(np.subtract(k, m.base))]
        np.testing.assert_allclose(got_w, v, rtol=1e-9, atol=1e-12)
    plain = arm5dof.reachability_map(arm, step=step, voxel=voxel)
    np.testing.assert_array_equal(plain.counts, m.counts)


def test_sampling_an_arm_with_mimic_joints_says_what_to_do(arm):
    with pytest.raises(arm5dof.Arm5dofError, match=r"mimic joints.*step= instead of samples="):
        arm5dof.reachability_map(arm, samples=1000, voxel=0.05)


@pytest.mark.parametrize(
    "mimic, match",
    [
        ('<mimic joint="nope"/>', r'mimics joint "nope", which the file does not have'),
        ('<mimic joint="j2"/>', "follow each other in a loop"),
    ],
)
def test_bad_mimic_elements_are_refused_by_name(mimic, match):
    xml = (
        '<robot name="r"><link name="a"/><link name="b"/><link name="c"/>'
        '<joint name="j1" type="continuous"><parent link="a"/><child link="b"/>'
        f"{mimic}</joint>"
        '<joint name="j2" type="continuous"><parent link="b"/><child link="c"/>'
        '<mimic joint="j1"/></joint></robot>'
    )
    with pytest.raises(arm5dof.ArmDefinitionError, match=match):
        Arm.from_urdf(xml)


def test_a_six_joint_arm_with_a_mimic_joint_has_no_closed_form():
    # six independent revolute joints (a spherical wrist) and a mimic joint after them
    joints = [
        (f"j{k}", "revolute", (0, 0, 0.3 * (k < 3)), (0, 0, 0), axis, None)
        for k, axis in enumerate([(0, 0, 1), (0, 1, 0), (0, 1, 0), (1, 0, 0), (0, 1, 0), (1, 0, 0)])
    ] + [("m", "revolute", (0, 0, 0.1), (0, 0, 0), (0, 0, 1), ("j5", 1.0, 0.0))]
    arm = Arm.from_urdf(_xml(joints))
    assert arm.dof == 6 and arm.ik_method == "numeric"
    target = arm.fk(np.full(6, 0.2))
    result = arm.ik(target, q0=np.full(6, 0.1))
    assert result.success, result.reason
    np.testing.assert_allclose(arm.fk(result.q), target, atol=1e-8)


MIMIC_BOXES = """<robot name="r">
<link name="base"/>
<link name="a"/>
<link name="b"><collision><origin xyz="0.15 0 0"/><geometry><box size="0.3 0.05 0.05"/></geometry></collision></link>
<link name="c"><collision><origin xyz="0.15 0 0"/><geometry><box size="0.3 0.05 0.05"/></geometry></collision></link>
<joint name="j1" type="revolute"><parent link="base"/><child link="a"/><origin xyz="0 0 0.05"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
<joint name="j2" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0 0.4"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
<joint name="j3" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0.3 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/><mimic joint="j2" multiplier="-2"/></joint>
</robot>"""


def _turn(axis, angle: float) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = _rot(axis, angle)
    return t


def test_link_frames_and_collisions_of_a_mimic_link_follow_its_source():
    """Link c hangs on the mimic joint j3 = -2 j2: its frame (one per link, four for
    two independent joints) and its collision box move with j2; a sphere at the
    middle of c's box, placed from the reference FK, touches it."""
    arm = Arm.from_urdf(MIMIC_BOXES, collision=True)
    assert arm.dof == 2 and arm.link_names == ["base", "a", "b", "c"]
    rng = np.random.default_rng(3)
    for q in rng.uniform(-1.0, 1.0, (5, 2)):
        frames = arm.link_frames(q)
        assert frames.shape == (4, 4, 4)
        j2, j3 = _turn([0, 1, 0], q[1]), _turn([0, 1, 0], -2.0 * q[1])
        c = _origin([0, 0, 0.05], [0, 0, 0]) @ _turn([0, 0, 1], q[0])
        c = c @ _origin([0, 0, 0.4], [0, 0, 0]) @ j2
        c = c @ _origin([0.3, 0, 0], [0, 0, 0]) @ j3
        np.testing.assert_allclose(frames[3], c, atol=1e-12)
        middle = (c @ [0.15, 0.0, 0.0, 1.0])[:3]
        pose = np.eye(4)
        pose[:3, 3] = middle
        near = arm5dof.Scene().add_sphere(0.01, pose)
        assert arm.in_collision(q, scene=near)
        pose[:3, 3] = middle + 0.2 * (c[:3, :3] @ [0.0, 0.0, 1.0])
        assert not arm.in_collision(q, scene=arm5dof.Scene().add_sphere(0.01, pose))
