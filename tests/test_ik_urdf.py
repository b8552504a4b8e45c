"""The full-pose protocol of issue 10 (TRAC-IK's: FK of q uniform in the limits,
1e-5 m and 1e-5 rad, from the middle of the limits) on URDF arms, reduced to 300
poses: the default options solve every one.

The arms are loaded as in ``test_urdf_peers.py`` (whose FK tests check them against
Pinocchio); each case skips with the reason when its package is missing.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from test_urdf_peers import robot_path, sample_q

from arm5dof import Arm

POSE_ARMS = [
    ("ur5", "erd", "ur_description/urdf/ur5_robot.urdf", "tool0"),
    ("panda", "erd", "panda_description/urdf/panda.urdf", "panda_hand_tcp"),
    ("jaco2", "erd", "kinova_description/robots/kinova.urdf", "j2s6s200_end_effector"),
    ("iiwa", "pybullet", "kuka_iiwa/model.urdf", None),
]


@pytest.mark.parametrize(
    ("package", "rel", "tip"), [a[1:] for a in POSE_ARMS], ids=[a[0] for a in POSE_ARMS]
)
def test_default_options_solve_every_reachable_pose(package, rel, tip):
    arm = Arm.from_urdf(robot_path(package, rel), tip_link=tip)
    q_true = sample_q(arm, np.random.default_rng(42), 300)
    targets = arm.fk(q_true)
    res = arm.ik_batch(targets, tol=1e-5, orientation_tol=1e-5)
    assert np.asarray(res.success).all(), sorted(set(res.reason))
    assert np.all(arm.within_limits(res.q))
    got = arm.fk(res.q)
    assert np.linalg.norm(got[:, :3, 3] - targets[:, :3, 3], axis=1).max() <= 1e-5
    rel_rot = np.einsum("nji,njk->nik", got[:, :3, :3], targets[:, :3, :3])
    assert Rotation.from_matrix(rel_rot).magnitude().max() <= 1e-5
