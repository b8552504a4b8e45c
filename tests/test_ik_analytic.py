"""Closed-form IK (``method="analytic"``/``"auto"``): every branch of the
decomposable arms against the independent numpy FK, against the numeric solver and
against eaik; detection on arms that must not be decomposable."""

from __future__ import annotations

import numpy as np
import pytest

import arm5dof
from arm5dof import InputError, InputTypeError

import dh_reference as ref

H = np.pi / 2
# (kind, theta, d, a, alpha): Robotics Toolbox for Python's DH models
UR = {
    "UR3": ([0.1519, 0, 0, 0.11235, 0.08535, 0.0819], [0, -0.24365, -0.21325, 0, 0, 0]),
    "UR5": ([0.089459, 0, 0, 0.10915, 0.09465, 0.0823], [0, -0.425, -0.39225, 0, 0, 0]),
    "UR10": ([0.1273, 0, 0, 0.163941, 0.1157, 0.0922], [0, -0.612, -0.5723, 0, 0, 0]),
}
UR_ALPHA = [H, 0, 0, H, -H, 0]


def ur_rows(name: str) -> list[tuple]:
    d, a = UR[name]
    return [("R", 0.0, d[i], a[i], UR_ALPHA[i]) for i in range(6)]


PUMA560 = [
    ("R", 0, 0, 0, H),
    ("R", 0, 0, 0.4318, 0),
    ("R", 0, 0.15005, 0.0203, -H),
    ("R", 0, 0.4318, 0, H),
    ("R", 0, 0, 0, -H),
    ("R", 0, 0, 0, 0),
]
IRB140 = [
    ("R", 0, 0.352, 0.070, -H),
    ("R", -H, 0, 0.360, 0),
    ("R", 0, 0, 0, H),
    ("R", 0, 0.380, 0, -H),
    ("R", np.pi, 0, 0, H),
    ("R", 0, 0.065, 0, 0),
]
KR5 = [
    ("R", 0, 0.4, 0.18, H),
    ("R", 0, 0.135, 0.6, np.pi),
    ("R", 0, 0.135, 0.12, -H),
    ("R", 0, 0.62, 0, H),
    ("R", 0, 0, 0, -H),
    ("R", 0, 0.115, 0, np.pi),
]
LIMITS = {
    "Puma560": np.radians([160, 110, 135, 266, 100, 266]),
    "IRB140": np.radians([180, 100, 220, 200, 120, 400]),
    "KR5": np.radians([155, 180, 150, 350, 130, 350]),
}
SPHERICAL = {"Puma560": PUMA560, "IRB140": IRB140, "KR5": KR5}

# example-robot-data's ur5_robot.urdf, its joints and tool0 (metres, radians)
UR5_URDF = """<robot name="ur5">
<link name="base_link"/><link name="shoulder_link"/><link name="upper_arm_link"/>
<link name="forearm_link"/><link name="wrist_1_link"/><link name="wrist_2_link"/>
<link name="wrist_3_link"/><link name="tool0"/>
<joint name="shoulder_pan_joint" type="revolute"><parent link="base_link"/>
 <child link="shoulder_link"/><origin xyz="0 0 0.089159" rpy="0 0 0"/><axis xyz="0 0 1"/>
 <limit lower="-6.2832" upper="6.2832" effort="1" velocity="1"/></joint>
<joint name="shoulder_lift_joint" type="revolute"><parent link="shoulder_link"/>
 <child link="upper_arm_link"/><origin xyz="0 0.13585 0" rpy="0 1.570796325 0"/>
 <axis xyz="0 1 0"/><limit lower="-6.2832" upper="6.2832" effort="1" velocity="1"/></joint>
<joint name="elbow_joint" type="revolute"><parent link="upper_arm_link"/>
 <child link="forearm_link"/><origin xyz="0 -0.1197 0.425" rpy="0 0 0"/><axis xyz="0 1 0"/>
 <limit lower="-3.1416" upper="3.1416" effort="1" velocity="1"/></joint>
<joint name="wrist_1_joint" type="revolute"><parent link="forearm_link"/>
 <child link="wrist_1_link"/><origin xyz="0 0 0.39225" rpy="0 1.570796325 0"/>
 <axis xyz="0 1 0"/><limit lower="-6.2832" upper="6.2832" effort="1" velocity="1"/></joint>
<joint name="wrist_2_joint" type="revolute"><parent link="wrist_1_link"/>
 <child link="wrist_2_link"/><origin xyz="0 0.093 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
 <limit lower="-6.2832" upper="6.2832" effort="1" velocity="1"/></joint>
<joint name="wrist_3_joint" type="revolute"><parent link="wrist_2_link"/>
 <child link="wrist_3_link"/><origin xyz="0 0 0.09465" rpy="0 0 0"/><axis xyz="0 1 0"/>
 <limit lower="-6.2832" upper="6.2832" effort="1" velocity="1"/></joint>
<joint name="wrist_3_link-tool0_fixed_joint" type="fixed"><parent link="wrist_3_link"/>
 <child link="tool0"/><origin xyz="0 0.0823 0" rpy="-1.570796325 0 0"/></joint>
</robot>"""


def dh_arm(name: str) -> tuple[arm5dof.Arm, list[tuple]]:
    if name in UR:
        rows = ur_rows(name)
        lim = np.full(6, np.pi)
    else:
        rows, lim = SPHERICAL[name], LIMITS[name]
    return arm5dof.Arm.from_dh(rows, lower=-lim, upper=lim), rows


def random_poses(arm: arm5dof.Arm, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    lo, hi = np.maximum(arm.lower, -np.pi), np.minimum(arm.upper, np.pi)
    q = lo + (hi - lo) * rng.random((count, arm.dof))
    return q, arm.fk(q)


def rot_angle(a: np.ndarray, b: np.ndarray) -> float:
    m = a[:3, :3].T @ b[:3, :3]
    s = np.linalg.norm([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]]) / 2
    return float(np.arctan2(s, (np.trace(m) - 1) / 2))


def wrapped(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs((a - b + np.pi) % (2 * np.pi) - np.pi).max(axis=-1)


EXPECTED = {
    "UR3": "three_parallel_two_intersecting",
    "UR5": "three_parallel_two_intersecting",
    "UR10": "three_parallel_two_intersecting",
    "Puma560": "spherical_two_parallel",
    "IRB140": "spherical_two_parallel",
    "KR5": "spherical_two_parallel",
}


@pytest.mark.parametrize("name", list(EXPECTED))
def test_every_branch_is_verified_and_complete(name):
    arm, rows = dh_arm(name)
    assert arm.ik_method == EXPECTED[name]
    q_true, poses = random_poses(arm, 40, seed=1)
    for qt, pose in zip(q_true, poses):
        sols = arm.ik_solutions(pose, method="analytic", max_solutions=64)
        assert len(sols) >= 1 and set(sols.method) == {"analytic"}
        assert (sols.q >= arm.lower).all() and (sols.q <= arm.upper).all()
        for q in sols.q:  # the independent numpy DH reference
            t = ref.fk(rows, q)
            assert np.linalg.norm(t[:3, 3] - pose[:3, 3]) <= 1e-10
            assert rot_angle(t, pose) <= 1e-10
        assert wrapped(sols.q, qt).min() <= 1e-8
        # at most the 8 branches, some of them at two turns of a joint
        assert len(np.unique(np.round((sols.q + np.pi) % (2 * np.pi), 6), axis=0)) <= 8
        # ik: the branch nearest the start, here the configuration itself
        r = arm.ik(pose, q0=qt)
        assert r.method == "analytic" and r.success and np.abs(r.q - qt).max() <= 1e-8


@pytest.mark.parametrize("name", ["UR5", "Puma560"])
def test_numeric_solutions_are_among_the_branches(name):
    # completeness: whatever the numeric solver converges to is one of the branches
    arm, _ = dh_arm(name)
    _, poses = random_poses(arm, 10, seed=2)
    rng = np.random.default_rng(3)
    for pose in poses:
        sols = arm.ik_solutions(pose, max_solutions=64)
        for _ in range(4):
            q0 = arm.lower + (arm.upper - arm.lower) * rng.random(6)
            r = arm.ik(pose, q0=q0, method="numeric", restarts=5)
            if r.success:
                assert r.method == "numeric"
                assert np.abs(sols.q - r.q).max(axis=1).min() <= 1e-6


def test_urdf_ur5_matches_its_dh_model():
    urdf = arm5dof.Arm.from_urdf(UR5_URDF)
    assert urdf.ik_method == "three_parallel_two_intersecting"
    q, poses = random_poses(urdf, 30, seed=4)
    for qt, pose in zip(q, poses):
        sols = urdf.ik_solutions(pose, max_solutions=1000, method="analytic")
        t = urdf.fk(sols.q)
        assert np.abs(t - pose).max() <= 1e-10
        assert (sols.q >= urdf.lower).all() and (sols.q <= urdf.upper).all()
        assert np.abs(sols.q - qt).max(axis=1).min() <= 1e-8


def test_limits_of_two_turns_give_every_turn():
    lim = np.full(6, 2 * np.pi)
    arm = arm5dof.Arm.from_dh(ur_rows("UR5"), lower=-lim, upper=lim)
    qt = np.array([0.5, -1.0, 1.2, -0.4, 0.8, 0.3])
    sols = arm.ik_solutions(arm.fk(qt), max_solutions=10_000)
    same = wrapped(sols.q, qt) <= 1e-8
    assert same.sum() == 2**6  # each joint at q and at q -/+ 2 pi
    assert len(sols) == 8 * 2**6


def test_tighter_limits_drop_branches():
    lo = np.array([-np.pi, -np.pi, 0.0, -np.pi, -np.pi, -np.pi])  # elbow one way only
    arm = arm5dof.Arm.from_dh(ur_rows("UR5"), lower=lo, upper=np.full(6, np.pi))
    _, poses = random_poses(arm, 20, seed=5)
    full = arm5dof.Arm.from_dh(ur_rows("UR5"), lower=np.full(6, -np.pi), upper=np.full(6, np.pi))
    for pose in poses:
        a = arm.ik_solutions(pose, max_solutions=64)
        b = full.ik_solutions(pose, max_solutions=64)
        assert (a.q[:, 2] >= 0).all()
        assert len(a) == int((b.q[:, 2] >= 0).sum())


def test_eaik_returns_the_same_branches():
    eaik = pytest.importorskip("eaik.IK_DH")
    for name in ["UR5", "Puma560", "KR5"]:
        arm, _ = dh_arm(name)
        if np.any(np.asarray(arm.dh)[:, 0]):
            continue
        dh = np.asarray(arm.dh)
        bot = eaik.DhRobot(dh[:, 3], dh[:, 2], dh[:, 1])
        _, poses = random_poses(arm, 200, seed=6)
        for pose in poses:
            sol = bot.IK(pose)
            qs = np.asarray(sol.Q)[~np.asarray(sol.is_LS, dtype=bool)]
            ok = [q for q in qs if np.abs(arm.fk(q) - pose).max() <= 1e-8]
            inside = [q for q in ok if ((q >= arm.lower - 1e-9) & (q <= arm.upper + 1e-9)).all()]
            ours = arm.ik_solutions(pose, max_solutions=64)
            # eaik returns angles in (-pi, pi]; limits here are within one turn
            for q in inside:
                assert wrapped(ours.q, q).min() <= 1e-6
            assert len(ours) >= len(inside)


def test_random_and_near_decomposable_arms_are_numeric():
    rng = np.random.default_rng(7)
    for _ in range(10):
        rows = [("R", *rng.uniform([-1, 0.1, 0.1, 0.2], [1, 0.4, 0.4, 1.4])) for _ in range(6)]
        assert arm5dof.Arm.from_dh(rows).ik_method == "numeric"
    # an axis tilted or moved by 1e-6 where the structure needs it exact: axes
    # 2, 3, 4 of the UR5 parallel and its axes 5, 6 meeting; the Puma's wrist axes
    # meeting, or both its axes 2, 3 parallel and its axes 1, 2 meeting
    # ((row, column): column 4 = alpha, 3 = a, 2 = d)
    cases = [(ur_rows("UR5"), [(1, 4)]), (ur_rows("UR5"), [(2, 4)]), (ur_rows("UR5"), [(4, 3)])]
    cases += [(PUMA560, [(3, 3)]), (PUMA560, [(4, 3)]), (PUMA560, [(4, 2)])]
    cases += [(PUMA560, [(1, 4), (0, 3)])]
    for rows, moves in cases:
        near = [list(r) for r in rows]
        for k, col in moves:
            near[k][col] += 1e-6
        arm = arm5dof.Arm.from_dh([tuple(r) for r in near])
        assert arm.ik_method == "numeric", moves
        pose = arm.fk(np.full(6, 0.4))
        r = arm.ik(pose, q0=np.full(6, 0.3))
        assert r.method == "numeric" and r.success
        with pytest.raises(InputError, match='method: "analytic" needs an arm'):
            arm.ik(pose, method="analytic")
    # noise of 1e-12 keeps the decomposition, and the branches stay exact
    noisy = [(*r[:4], r[4] + 1e-12) for r in ur_rows("UR5")]
    arm = arm5dof.Arm.from_dh(noisy)
    assert arm.ik_method == "three_parallel_two_intersecting"
    pose = arm.fk(np.full(6, 0.4))
    sols = arm.ik_solutions(pose)
    assert np.abs(arm.fk(sols.q) - pose).max() <= 1e-10


def test_method_argument_is_checked():
    arm, _ = dh_arm("UR5")
    pose = arm.fk(np.full(6, 0.2))
    with pytest.raises(InputError, match='method: expected "numeric", "analytic" or "auto"'):
        arm.ik(pose, method="fast")
    with pytest.raises(InputTypeError, match="method"):
        arm.ik(pose, method=1)
    with pytest.raises(InputError, match="pose targets"):
        arm.ik(pose[:3, 3], method="analytic")
    with pytest.raises(InputError, match="samples: expected an integer >= 1"):
        arm.ik_solutions(pose, samples=0)
    # a position target goes to the numeric solver
    assert arm.ik(pose[:3, 3]).method == "numeric"
    assert arm5dof.paper_arm().ik_method == "numeric"


def test_ik_method_of_maps_is_checked_before_any_work():
    # the map's own argument is named, as the user typed it
    paper = arm5dof.paper_arm()
    kw = dict(method="ik", voxel=40.0, directions=4)
    with pytest.raises(InputError, match='ik_method: expected "numeric", "analytic" or "auto"'):
        arm5dof.capability_map(paper, ik_method="fast", **kw)
    with pytest.raises(InputTypeError, match="ik_method: expected .* got int"):
        arm5dof.capability_map(paper, ik_method=1, **kw)
    with pytest.raises(InputError, match='ik_method: "analytic" needs an arm'):
        arm5dof.capability_map(paper, ik_method="analytic", **kw)
    tasks = np.array([[300.0, 0.0, 200.0]])
    with pytest.raises(InputError, match='ik_method: "analytic" needs an arm'):
        arm5dof.base_placement(paper, tasks, ik_method="analytic")


def test_unreachable_pose_falls_back_or_says_no_solution():
    arm, _ = dh_arm("UR5")
    far = np.eye(4)
    far[:3, 3] = [2.0, 0.0, 0.0]
    r = arm.ik(far, method="analytic")
    assert not r.success and r.reason == "no_solution" and r.method == "analytic"
    assert np.array_equal(r.q, arm.qmid)
    r = arm.ik(far, restarts=2)
    assert not r.success and r.method == "numeric"
    assert len(arm.ik_solutions(far)) == 0


def test_batch_equals_single_calls_and_path_keeps_its_branch():
    arm, _ = dh_arm("UR5")
    _, poses = random_poses(arm, 50, seed=8)
    b = arm.ik_batch(poses)
    for k, pose in enumerate(poses[:10]):
        s = arm.ik(pose)
        assert np.array_equal(s.q, b.q[k]) and s.method == b.method[k]
    assert b.success.all() and set(b.method) == {"analytic"}
    # a straight line of poses: every point analytic, no jump between branches
    q0 = np.array([0.3, -1.2, 1.4, -0.6, 1.1, 0.2])
    start = arm.fk(q0)
    line = np.repeat(start[None], 40, axis=0)
    line[:, 0, 3] += np.linspace(0.0, 0.15, 40)
    p = arm.ik_path(line, q0=q0)
    assert p.success.all() and set(p.method) == {"analytic"} and not p.jump.any()
    assert p.max_joint_step.max() < 0.05


def test_wrist_singularity_is_flagged():
    arm, rows = dh_arm("Puma560")
    q = np.array([0.3, -0.5, 0.4, 0.7, 0.0, -0.2])
    pose = arm.fk(q)
    sols = arm.ik_solutions(pose)
    assert sols.singular.any()
    for qs in sols.q:
        assert np.abs(ref.fk(rows, qs) - pose).max() <= 1e-10
    assert not arm.ik(arm.fk(np.full(6, 0.4))).singular


@pytest.mark.parametrize("name", ["Panda", "iiwa"])
def test_seven_joint_arms_solve_every_pose(name):
    if name == "Panda":
        rows = [
            ("R", 0, 0.333, 0, 0),
            ("R", 0, 0, 0, -H),
            ("R", 0, 0.316, 0, H),
            ("R", 0, 0, 0.0825, H),
            ("R", 0, 0.384, -0.0825, -H),
            ("R", 0, 0, 0, H),
            ("R", 0, 0.107, 0.088, H),
        ]
        lo = [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]
        hi = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]
        arm = arm5dof.Arm.from_dh(rows, lower=lo, upper=hi, modified=True)
    else:
        rows = [
            ("R", 0, 0.36, 0, -H),
            ("R", 0, 0, 0, H),
            ("R", 0, 0.42, 0, H),
            ("R", 0, 0, 0, -H),
            ("R", 0, 0.4, 0, -H),
            ("R", 0, 0, 0, H),
            ("R", 0, 0.126, 0, 0),
        ]
        lim = np.radians([170, 120, 170, 120, 170, 120, 175])
        arm = arm5dof.Arm.from_dh(rows, lower=-lim, upper=lim)
    assert "locked" in arm.ik_method
    _, poses = random_poses(arm, 200, seed=9)
    # the closed form scans the locked joint from the start's value: most poses
    # have an in-limit branch, each polished far below the tolerances
    tol = dict(tol=1e-5, orientation_tol=1e-5)
    res = arm.ik_batch(poses, method="analytic", **tol)
    assert res.success.mean() >= 0.95 and set(res.method) == {"analytic"}
    t = arm.fk(res.q[res.success])
    assert np.abs(t - poses[res.success]).max() <= 1e-10
    for k in range(5):
        one = arm.ik(poses[k], method="analytic", **tol)
        assert np.array_equal(one.q, res.q[k]) and one.method == res.method[k]
    # "auto" (numeric for 7 joints) solves every pose
    assert arm.ik_batch(poses, **tol).success.all()
    sols = arm.ik_solutions(poses[0], samples=6, max_solutions=100)
    assert len(sols) >= 6 and set(sols.method) == {"analytic"}
    assert np.abs(arm.fk(sols.q) - poses[0]).max() <= 1e-10


def test_auto_on_a_seven_joint_arm_stays_near_the_seed():
    """A 7-joint closed form locks one joint at its start value: where the start's
    branch is singular or out of the limits there, the branch found is another
    one. "auto" leaves single solves and paths to the numeric solver there, so a
    path does not jump between its samples."""
    rows = [("R", 0, 0.333, 0, 0), ("R", 0, 0, 0, -H), ("R", 0, 0.316, 0, H),
            ("R", 0, 0, 0.0825, H), ("R", 0, 0.384, -0.0825, -H), ("R", 0, 0, 0, H),
            ("R", 0, 0.107, 0.088, H)]  # fmt: skip
    lo = [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]
    hi = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]
    arm = arm5dof.Arm.from_dh(rows, lower=lo, upper=hi, modified=True)
    assert "locked" in arm.ik_method
    q0 = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])
    goal = q0 + 0.01
    r = arm.ik(arm.fk(goal), q0=q0)
    assert r.success and r.method == "numeric"
    assert np.abs(r.q - goal).max() < 1e-3
    line = np.repeat(arm.fk(q0)[None], 30, axis=0)
    line[:, 1, 3] += np.linspace(0.0, 0.1, 30)
    p = arm.ik_path(line, q0=q0)
    assert p.success.all() and not p.jump.any() and p.max_joint_step.max() < 0.05
    assert set(p.method) == {"numeric"}
    assert arm.ik(arm.fk(goal), q0=q0, method="analytic").method == "analytic"


def test_capability_map_in_closed_form_reaches_every_numeric_pair():
    rows = [(k, t, 1000 * d, 1000 * a, al) for k, t, d, a, al in ur_rows("UR5")]
    arm = arm5dof.Arm.from_dh(rows, lower=[-2 * np.pi] * 6, upper=[2 * np.pi] * 6)
    kw = dict(voxel=250.0, directions=16, method="ik", restarts=5, max_pairs=None)
    fast = arm5dof.capability_map(arm, ik_method="auto", **kw)
    slow = arm5dof.capability_map(arm, ik_method="numeric", **kw)
    assert "ik (auto)" in fast.source and "ik (numeric)" in slow.source
    # every pair the numeric map reaches, the closed form reaches
    bits = np.unpackbits(slow.bits.view(np.uint8), axis=3, bitorder="little")
    pairs = np.argwhere(bits[..., : len(slow.directions)])
    assert len(pairs) > 100
    cx, cy, cz = (slow.centers(a) for a in range(3))
    points = np.stack([cx[pairs[:, 0]], cy[pairs[:, 1]], cz[pairs[:, 2]]], axis=1)
    assert np.asarray(fast.reachable(points, slow.directions[pairs[:, 3]])).all()
    assert fast.occupied >= slow.occupied
