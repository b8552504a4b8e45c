"""IK along pose paths (issue 23): follow_pose_path's deviation bounds, checked on the
time-optimal motion sampled at 1 kHz against the ideal line and circle (SciPy's
Rotation and Slerp for the angles), on a UR5 and a Panda (example-robot-data) and the
paper arm's spiral."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from test_urdf_peers import robot_path

import arm5dof
from arm5dof import InputError, follow_pose_path, pose_deviation

POS_TOL, ANG_TOL = 1e-5, 1e-4  # m, rad: the targets for URDF arms


def sampled_fk(arm, plan, amax=5.0, rate=1000.0):
    tr = arm5dof.time_optimal(plan.q_knots, vmax=plan.vmax, amax=amax, arm=arm, path=plan.path)
    t = np.arange(0.0, tr.duration, 1.0 / rate)
    return arm.fk(tr.at(t)[0])


def angle_to_slerp(rots: np.ndarray, r0: np.ndarray, r1: np.ndarray) -> np.ndarray:
    """Smallest angle from each rotation to the geodesic from r0 to r1, in closed form.

    The geodesic is r0 * exp(phi k) for phi in [0, theta] (SciPy's rotation vector of
    r0^-1 r1 gives theta k); with q = (w, v) the quaternion of r0^-1 r, the angle to
    r0 * exp(phi k) is 2 arccos|cos(phi/2) w + sin(phi/2) k.v|, largest in |.| at
    phi/2 = atan2(k.v, w) (clipped to the arc); SciPy then measures that angle.
    """
    rv = (Rotation.from_matrix(r0).inv() * Rotation.from_matrix(r1)).as_rotvec()
    theta = np.linalg.norm(rv)
    k = rv / theta
    rel = Rotation.from_matrix(r0).inv() * Rotation.from_matrix(rots)
    x, y, z, w = rel.as_quat().T  # SciPy: scalar last
    half = np.arctan2(np.stack([x, y, z], axis=1) @ k, w)
    half = np.where(half < -np.pi / 2, half + np.pi, np.where(half > np.pi / 2, half - np.pi, half))
    phi = np.clip(2 * half, 0.0, theta)
    near = Rotation.from_matrix(r0) * Rotation.from_rotvec(phi[:, None] * k)
    return (near.inv() * Rotation.from_matrix(rots)).magnitude()


@pytest.fixture(scope="module")
def ur5():
    return arm5dof.Arm.from_urdf(
        robot_path("erd", "ur_description/urdf/ur5_robot.urdf"), tip_link="tool0"
    )


@pytest.fixture(scope="module")
def panda():
    return arm5dof.Arm.from_urdf(
        robot_path("erd", "panda_description/urdf/panda.urdf"), tip_link="panda_hand_tcp"
    )


UR5_Q0 = np.array([0.2, -1.2, 1.5, -1.8, -1.5, 0.3])
PANDA_Q0 = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])


@pytest.mark.parametrize("which", ["ur5", "panda"])
def test_line_within_tolerances_at_1khz(request, which):
    arm = request.getfixturevalue(which)
    q0 = UR5_Q0 if which == "ur5" else PANDA_Q0
    dq = np.linspace(0.3, -0.3, arm.dof)
    ta, tb = arm.fk(q0), arm.fk(q0 + dq)
    pp = arm5dof.pose_path(np.stack([ta, tb]), spacing=0.01, angular_spacing=0.02)
    plan = follow_pose_path(arm, pp, q0=q0, position_tolerance=POS_TOL, angle_tolerance=ANG_TOL)
    assert plan.success.all() and not plan.ik.jump.any()
    assert plan.max_position_deviation <= POS_TOL and plan.max_angle_deviation <= ANG_TOL
    assert plan.s_knots.size == len(pp) + plan.inserted
    got = sampled_fk(arm, plan)
    a, b = ta[:3, 3], tb[:3, 3]
    u = np.clip((got[:, :3, 3] - a) @ (b - a) / np.dot(b - a, b - a), 0, 1)
    off_line = np.linalg.norm(got[:, :3, 3] - a - u[:, None] * (b - a), axis=1)
    assert off_line.max() <= 1.05 * POS_TOL
    assert angle_to_slerp(got[:, :3, :3], ta[:3, :3], tb[:3, :3]).max() <= 1.05 * ANG_TOL


@pytest.mark.parametrize("which", ["ur5", "panda"])
def test_circle_within_tolerances_at_1khz(request, which):
    arm = request.getfixturevalue(which)
    q = UR5_Q0 if which == "ur5" else PANDA_Q0
    start = arm.fk(q)
    centre = start[:3, 3] + [0.0, 0.08, 0.0]
    poses = []
    for phi in (0.0, 1.2, 2.4):
        t = start.copy()
        t[:3, 3] = centre + 0.08 * np.array([np.sin(phi), -np.cos(phi), 0.0])
        t[:3, :3] = Rotation.from_rotvec([0, 0, 0.3 * phi]).as_matrix() @ start[:3, :3]
        poses.append(t)
    # 1 mm spacing: the chords stray from the circle by 1e-6 m at most (h^2 / 8r)
    arc = arm5dof.arc_path(*poses, spacing=0.001, angular_spacing=0.02)
    plan = follow_pose_path(arm, arc, q0=q, position_tolerance=POS_TOL, angle_tolerance=ANG_TOL)
    assert plan.success.all() and plan.max_position_deviation <= POS_TOL
    assert plan.max_angle_deviation <= ANG_TOL
    got = sampled_fk(arm, plan)[:, :3, 3] - centre
    off = np.hypot(np.hypot(got[:, 0], got[:, 1]) - 0.08, got[:, 2])
    assert off.max() <= 1.05 * POS_TOL + 1.3e-6


def paper_spiral_poses(arm):
    """The paper's spiral (145 samples) with the approach axis the arm reaches there.

    The approach axis along the spiral's normal, or any one fixed axis, is out of the
    paper arm's reach along most of the spiral (its five joints reach a cone of
    approach directions that turns with the base joint): so the orientation is that of
    its own position-only solution, smoothed into a pose path the arm can follow.
    """
    ik = arm.ik_path(arm5dof.spiral(145), q0=arm.qmid)
    return arm.fk(ik.q)


def test_paper_spiral_with_the_approach_axis():
    arm = arm5dof.paper_arm()
    poses = paper_spiral_poses(arm)
    plan = follow_pose_path(
        arm, poses, q0=arm.qmid, mask=[1, 1, 1, 1, 1, 0], mask_frame="target",
        position_tolerance=0.01, angle_tolerance=ANG_TOL,
    )  # fmt: skip
    assert plan.success.all()
    assert plan.max_position_deviation <= 0.01 and plan.max_angle_deviation <= ANG_TOL
    assert plan.max_position_deviation_before > 0.01  # the knots alone are not enough


def test_deviation_is_measured_on_the_geometric_path(ur5):
    # two knots: the FK of the joint path between them, against the chord
    q = np.stack([UR5_Q0, UR5_Q0 + 0.2])
    poses = ur5.fk(q)
    pos, ang = pose_deviation(ur5, q, poses, resolution=200)
    s, path = arm5dof.geometric_path(q, vmax=ur5.velocity_limits, arm=ur5)
    mid = ur5.fk(path(np.linspace(s[0], s[1], 200)))
    a, b = poses[0, :3, 3], poses[1, :3, 3]
    u = np.clip((mid[:, :3, 3] - a) @ (b - a) / np.dot(b - a, b - a), 0, 1)
    want = np.linalg.norm(mid[:, :3, 3] - a - u[:, None] * (b - a), axis=1).max()
    assert pos.shape == ang.shape == (1,)
    np.testing.assert_allclose(pos[0], want, rtol=1e-9)
    assert ang[0] > 0
    # a roll left free (about the tool's z axis) is not counted: rolling both
    # targets turns the SLERP with them and leaves the approach axes as they were
    roll = poses.copy()
    roll[:, :3, :3] = poses[:, :3, :3] @ Rotation.from_rotvec([0, 0, 0.5]).as_matrix()
    mask = {"mask": [1, 1, 1, 1, 1, 0], "mask_frame": "target"}
    _, free = pose_deviation(ur5, q, roll, **mask)
    _, plain = pose_deviation(ur5, q, poses, **mask)
    _, full = pose_deviation(ur5, q, roll)
    np.testing.assert_allclose(free, plain, atol=1e-6)
    assert full[0] > 0.45


def test_bad_input_names_the_argument(ur5):
    pp = np.stack([ur5.fk(UR5_Q0)] * 2)
    with pytest.raises(InputError, match="path: expected a PosePath or"):
        follow_pose_path(ur5, np.zeros((3, 3)))
    with pytest.raises(InputError, match="position_tolerance: expected a positive length"):
        follow_pose_path(ur5, pp, position_tolerance=-1.0)
    with pytest.raises(InputError, match="angle_tolerance"):
        follow_pose_path(ur5, pp, angle_tolerance=0.0)
    with pytest.raises(InputError, match="mask: a single rotation axis"):
        follow_pose_path(ur5, pp, mask=[1, 1, 1, 1, 0, 0])
    with pytest.raises(InputError, match="poses: expected shape"):
        pose_deviation(ur5, np.stack([UR5_Q0] * 3), pp)
