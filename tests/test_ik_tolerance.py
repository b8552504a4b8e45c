"""The IK's default position tolerance scales with the arm: ``1e-9`` length units,
or ``1e-13`` times the arm's length scale (its reach bound) for arms larger than
10,000 units, where ``1e-9`` nears the rounding of the kinematics. Checked on an
RTB-like Frankie (a Panda on a prismatic base of limits ±999,999 m) and on one with a
longer rail against a numpy forward kinematics written here, and on the paper's arm,
whose answers do not change."""

from __future__ import annotations

import numpy as np
import pytest

import arm5dof
from arm5dof import Arm, paper_arm

# The Panda in modified DH (Franka's documentation): a, d, alpha, limits; flange 0.107 m.
A = [0, 0, 0, 0.0825, -0.0825, 0, 0.088]
D = [0.333, 0, 0.316, 0, 0.384, 0, 0]
ALPHA = [0, -np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, np.pi / 2]
LO = [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]
HI = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]
RAIL = 999_999.0


def _rx(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    t = np.eye(4)
    t[1:3, 1:3] = [[c, -s], [s, c]]
    return t


def _rz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    t = np.eye(4)
    t[:2, :2] = [[c, -s], [s, c]]
    return t


def _t(x: float, y: float, z: float) -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = [x, y, z]
    return t


def _origin(i: int) -> np.ndarray:
    return _rx(ALPHA[i]) @ _t(A[i], 0, 0) @ _t(0, 0, D[i])


def _frankie_fk(q: np.ndarray) -> np.ndarray:
    """The flange pose: the rail along x, then Craig's ``Rx(α) Tx(a) Rz(θ) Tz(d)``."""
    t = _t(q[0], 0, 0)
    for i in range(7):
        t = t @ _origin(i) @ _rz(q[i + 1])
    return t @ _t(0, 0, 0.107)


def _frankie(rail: float) -> Arm:
    joints = [{"kind": "P", "axis": (1, 0, 0), "origin": np.eye(4), "lower": -rail, "upper": rail}]
    joints += [
        {"kind": "R", "axis": (0, 0, 1), "origin": _origin(i), "lower": LO[i], "upper": HI[i]}
        for i in range(7)
    ]
    return Arm.from_joints(joints, tip=_t(0, 0, 0.107), name="frankie", length_unit="m")


@pytest.fixture(scope="module")
def frankie() -> Arm:
    return _frankie(RAIL)


def test_the_default_tolerance_follows_the_arms_size(frankie):
    tol = arm5dof._core.ik_defaults(frankie)["tol"]
    # the reach bound: the rail's 999,999 m plus the Panda's links and flange
    assert 1e-13 * RAIL < tol < 1e-13 * (RAIL + 2)
    assert arm5dof._core.ik_defaults(paper_arm())["tol"] == 1e-9  # 218 mm across
    assert arm5dof._core.ik_defaults()["tol"] == 1e-9


def test_default_ik_solves_frankie_and_reports_the_error_it_achieved(frankie):
    rng = np.random.default_rng(42)
    q = rng.uniform(frankie.lower, frankie.upper, (24, frankie.dof))
    poses = np.array([_frankie_fk(x) for x in q])
    np.testing.assert_allclose(frankie.fk(q), poses, rtol=0, atol=1e-9)
    tol = arm5dof._core.ik_defaults(frankie)["tol"]
    for targets in (poses[:, :3, 3], poses):
        res = frankie.ik_batch(targets)
        assert res.success.all(), res.reason
        # the reported errors are the residuals of an FK written here
        got = np.array([_frankie_fk(x) for x in res.q])
        err = np.linalg.norm(got[:, :3, 3] - poses[:, :3, 3], axis=1)
        np.testing.assert_allclose(res.position_error, err, rtol=0, atol=1e-9)
        assert (res.position_error <= tol).all()
        if targets.ndim == 3:
            rel = np.einsum("nji,njk->nik", poses[:, :3, :3], got[:, :3, :3])
            angle = np.arccos(np.clip((np.trace(rel, axis1=1, axis2=2) - 1) / 2, -1, 1))
            assert res.orientation_error is not None
            np.testing.assert_allclose(res.orientation_error, angle, rtol=0, atol=1e-7)
    one = frankie.ik(poses[0])
    assert one.success and one.position_error <= tol


def test_a_given_tolerance_is_applied_as_given(frankie):
    target = _frankie_fk(np.array([4.2e5, 0.1, 0.2, 0.3, -1.0, 0.5, 1.5, 0.7]))[:3, 3]
    for tol in (1e-3, 1e-5, 1e-9):
        r = frankie.ik(target, tol=tol, restarts=0)
        assert r.success and r.position_error <= tol
    # below the rounding of a point 420 km out: never met
    r = frankie.ik(target, tol=1e-300, restarts=2)
    assert not r.success and r.reason == "restarts_exhausted" and r.position_error > 1e-300


def test_on_a_longer_rail_the_default_is_met_where_1e_9_is_below_rounding():
    # a point 5e7 m out is known to 7.5e-9 m (one ulp): 1e-9 cannot be met there
    arm = _frankie(99_999_999.0)
    tol = arm5dof._core.ik_defaults(arm)["tol"]
    assert 1e-5 < tol < 1.1e-5
    q = np.random.default_rng(3).uniform(arm.lower, arm.upper, (40, arm.dof))
    targets = np.array([_frankie_fk(x)[:3, 3] for x in q])
    res = arm.ik_batch(targets)
    assert res.success.all() and (res.position_error <= tol).all()
    got = np.array([_frankie_fk(x)[:3, 3] for x in res.q])
    np.testing.assert_allclose(res.position_error, np.linalg.norm(got - targets, axis=1), atol=1e-7)


def test_the_paper_arms_answers_do_not_change():
    arm = paper_arm()
    rng = np.random.default_rng(7)
    targets = arm.position(rng.uniform(arm.lower, arm.upper, (50, arm.dof)))
    default = arm.ik_batch(targets)
    given = arm.ik_batch(targets, tol=1e-9)
    np.testing.assert_array_equal(default.q, given.q)
    np.testing.assert_array_equal(default.position_error, given.position_error)
    assert default.success.all() and (default.position_error <= 1e-9).all()
