"""Bounded inverse kinematics: accuracy, limits, paths, batches, poses, bad input.

Every number is checked against an independent computation: the plain-numpy
forward kinematics of dh_reference (the paper's A_i formula), SciPy's bounded least
squares, or numpy arithmetic on the returned arrays.
"""

from __future__ import annotations

import collections
import math
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

import arm5dof
from arm5dof import InputError, InputTypeError

import dh_reference as ref
from helpers import make_random_arm

# --------------------------------------------------------------------------- helpers


def np_fk(arm: arm5dof.Arm, q: np.ndarray) -> np.ndarray:
    """Tool pose by dh_reference's plain-numpy product of the A_i matrices."""
    return ref.fk(ref.rows_of(arm), q, modified=arm.modified)


def rot_angle(r1: np.ndarray, r2: np.ndarray) -> float:
    c = (np.trace(r1.T @ r2) - 1.0) / 2.0
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


def within(arm: arm5dof.Arm, q: np.ndarray) -> bool:
    return bool(np.all(q >= arm.lower) and np.all(q <= arm.upper))


def random_chain(rng: np.random.Generator, n: int = 6) -> arm5dof.Arm:
    """A random n-joint chain of unit-size links (dh_reference.random_chain)."""
    arm, _ = make_random_arm(
        rng, n, scale=1.0, revolute_span=(2 * np.pi / 3, 2 * np.pi), prismatic_span=(0.3, 1.5)
    )
    return arm


def spiral(n: int = 145) -> np.ndarray:
    """The paper's eq. (6), t in [0, 2], n points (mm)."""
    t = np.linspace(0.0, 2.0, n)
    return np.column_stack(
        [
            75.0 + 50.0 * np.cos(2 * np.pi * t),
            -100.0 + 50.0 * np.sin(2 * np.pi * t),
            13.0 + 0.2 * np.pi * t,
        ]
    )


@pytest.fixture(scope="module")
def arm() -> arm5dof.Arm:
    return arm5dof.paper_arm()


@pytest.fixture(scope="module")
def random_targets(arm):
    rng = np.random.default_rng(42)
    q = arm.lower + (arm.upper - arm.lower) * rng.random((10_000, 5))
    return q, np.array([np_fk(arm, qi)[:3, 3] for qi in q])


# ----------------------------------------------------------------- single targets


def test_round_trip_and_result_fields(arm):
    q_true = np.array([0.3, 120.0, 0.5, 0.2, 0.1])
    p = np_fk(arm, q_true)[:3, 3]
    r = arm.ik(p)
    assert isinstance(r, arm5dof.IKResult)
    assert r.success and bool(r) and r.reason == "converged"
    assert r.q.shape == (5,) and r.q.dtype == np.float64
    assert within(arm, r.q)
    err = np.linalg.norm(np_fk(arm, r.q)[:3, 3] - p)
    assert err <= 1e-9
    assert r.position_error == pytest.approx(err, abs=1e-12)
    assert r.orientation_error is None
    assert r.restarts == 0 and 1 <= r.iterations <= 100
    assert "IKResult(success=True, reason='converged'" in repr(r)
    with pytest.raises(ValueError):  # read-only array in a frozen result
        r.q[0] = 1.0
    with pytest.raises(AttributeError):
        r.success = False  # type: ignore[misc]


def test_default_start_is_middle_of_limits(arm):
    p = np_fk(arm, np.array([0.2, 50.0, 0.9, 0.7, 0.4]))[:3, 3]
    a = arm.ik(p)
    b = arm.ik(p, q0=(arm.lower + arm.upper) / 2)
    assert np.array_equal(a.q, b.q) and a.iterations == b.iterations


def test_start_already_solved_takes_no_iteration(arm):
    q = np.array([0.5, 100.0, 0.5, 0.5, 0.25])
    r = arm.ik(np_fk(arm, q)[:3, 3], q0=q)
    assert r.success and r.iterations == 0 and np.array_equal(r.q, q)


def test_tol_is_honoured(arm):
    p = np_fk(arm, np.array([0.3, 120.0, 0.5, 0.2, 0.1]))[:3, 3]
    loose = arm.ik(p, tol=1e-2)
    assert loose.success and loose.position_error <= 1e-2
    tight = arm.ik(p, tol=1e-12)
    assert tight.success and tight.position_error <= 1e-12


def test_iteration_limit_reason(arm):
    p = np_fk(arm, np.array([0.9, 20.0, 0.1, 0.7, 0.5]))[:3, 3]
    r = arm.ik(p, max_iter=1, restarts=0, tol=1e-12)
    assert not r.success and r.reason == "iteration_limit" and r.iterations == 1
    assert within(arm, r.q)


# -------------------------------------------------------------------- the spiral


def test_paper_spiral_path(arm):
    pts = spiral()
    res = arm.ik_path(pts)
    assert isinstance(res, arm5dof.IKPathResult) and len(res) == 145
    assert res.q.shape == (145, 5)
    assert res.success.all()
    fk = np.array([np_fk(arm, q)[:3, 3] for q in res.q])
    err = np.linalg.norm(fk - pts, axis=1)
    assert err.max() <= 1e-6
    np.testing.assert_allclose(res.position_error, err, rtol=0, atol=1e-12)
    assert (res.q >= arm.lower).all() and (res.q <= arm.upper).all()
    # jump detector, recomputed here: steps over joint ranges
    steps = np.diff(np.vstack([arm.qmid, res.q]), axis=0)
    np.testing.assert_array_equal(res.joint_step, steps)
    norm = np.abs(steps) / (arm.upper - arm.lower)
    expected = norm.max(axis=1)
    expected[0] = 0.0
    np.testing.assert_allclose(res.max_joint_step, expected, rtol=1e-15, atol=0)
    assert res.jump_tol == 0.25
    assert not res.jump.any()  # the documented bound holds on the paper's spiral
    assert res.max_joint_step.max() <= 0.2
    # warm starts are cheap: the later points need few evaluations
    assert np.median(res.iterations[1:]) <= 8
    np.testing.assert_array_equal(res.jump, res.max_joint_step > res.jump_tol)
    assert "IKPathResult(n=145, success=145/145" in repr(res)


def test_path_flags_a_forced_jump(arm):
    # two far-apart targets: a jump larger than a tenth of a range is flagged
    qa = np.array([0.1, 20.0, 0.1, 0.1, 0.1])
    qb = np.array([1.0, 180.0, 1.0, 0.7, 0.5])
    pts = np.array([np_fk(arm, qa)[:3, 3], np_fk(arm, qb)[:3, 3]])
    res = arm.ik_path(pts, jump_tol=0.1)
    assert res.success.all()
    assert res.jump[1] and not res.jump[0]
    assert res.max_joint_step[1] > 0.1


def test_path_equals_manual_warm_start(arm):
    pts = spiral(30)
    res = arm.ik_path(pts)
    q = arm.qmid
    for k, p in enumerate(pts):
        r = arm.ik(p, q0=q)
        assert r.success and r.restarts == 0  # warm starts succeed outright here
        np.testing.assert_array_equal(res.q[k], r.q)
        q = r.q


# ------------------------------------------------------- random reachable targets


def test_random_paper_targets_cold(arm, random_targets):
    _, p = random_targets
    res = arm.ik_batch(p)
    ok = res.success & (res.position_error <= 1e-6)
    assert ok.mean() >= 0.999
    assert (res.q >= arm.lower).all() and (res.q <= arm.upper).all()
    # FK of the returned q reproduces the reported errors (numpy FK, 500 of them)
    idx = np.random.default_rng(0).choice(len(p), 500, replace=False)
    fk = np.array([np_fk(arm, q)[:3, 3] for q in res.q[idx]])
    np.testing.assert_allclose(
        res.position_error[idx], np.linalg.norm(fk - p[idx], axis=1), rtol=0, atol=1e-11
    )


def test_batch_equals_one_by_one(arm, random_targets):
    _, p = random_targets
    sub = p[:300]
    res = arm.ik_batch(sub, seed=3)
    assert len(res) == 300 and "IKBatchResult(n=300" in repr(res)
    for k in range(300):
        r = arm.ik(sub[k], seed=3)
        assert np.array_equal(res.q[k], r.q)
        assert res.success[k] == r.success
        assert res.position_error[k] == r.position_error
        assert res.iterations[k] == r.iterations
        assert res.restarts[k] == r.restarts
        assert res.reason[k] == r.reason
    assert res.orientation_error is None
    assert res.iterations.dtype == np.int64 and res.success.dtype == np.bool_


def test_random_six_joint_mixed_chains():
    rng = np.random.default_rng(2024)
    total = ok = 0
    for _ in range(40):
        chain = random_chain(rng)
        q = chain.lower + (chain.upper - chain.lower) * rng.random((50, 6))
        p = np.array([np_fk(chain, qi)[:3, 3] for qi in q])
        res = chain.ik_batch(p)
        assert (res.q >= chain.lower).all() and (res.q <= chain.upper).all()
        fk = np.array([np_fk(chain, qi)[:3, 3] for qi in res.q])
        np.testing.assert_allclose(
            res.position_error, np.linalg.norm(fk - p, axis=1), rtol=0, atol=1e-12
        )
        total += len(p)
        ok += int((res.success & (res.position_error <= 1e-6)).sum())
    assert ok / total >= 0.99


def test_determinism_for_fixed_seed(arm):
    # targets some of which need restarts (the start is a bad local minimum): the
    # seeded restarts give the same answers every time
    rng = np.random.default_rng(5)
    chain = random_chain(rng)
    q = chain.lower + (chain.upper - chain.lower) * rng.random((200, 6))
    p = np.array([np_fk(chain, qi)[:3, 3] for qi in q])
    a = chain.ik_batch(p, seed=11)
    b = chain.ik_batch(p, seed=11)
    assert (a.restarts > 0).sum() >= 5
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.iterations, b.iterations)
    np.testing.assert_array_equal(a.restarts, b.restarts)
    far = np.array([500.0, 500.0, 500.0])
    r1, r2 = arm.ik(far, seed=9), arm.ik(far, seed=9)
    assert (
        r1.restarts == arm5dof._core.ik_defaults()["restarts"]
    )  # out of reach: every restart runs
    assert np.array_equal(r1.q, r2.q) and r1.iterations == r2.iterations


# ------------------------------------------------------------------- unreachable


def test_unreachable_is_a_result_inside_limits(arm):
    rng = np.random.default_rng(8)
    targets = rng.uniform(-400, 400, size=(300, 3))
    res = arm.ik_batch(targets)
    assert (res.q >= arm.lower).all() and (res.q <= arm.upper).all()
    fk = np.array([np_fk(arm, q)[:3, 3] for q in res.q])
    np.testing.assert_allclose(
        res.position_error, np.linalg.norm(fk - targets, axis=1), rtol=0, atol=1e-11
    )
    failed = ~res.success
    assert failed.sum() > 200  # most random boxes points are outside the workspace
    # "unreachable" exactly when proven: beyond the reach bound (218 mm)
    reasons = np.array(res.reason)
    beyond = np.linalg.norm(targets, axis=1) > np_reach_bound(arm) + 1e-9
    assert ((reasons == "unreachable") == beyond).all()
    assert set(reasons[failed & ~beyond]) == {"restarts_exhausted"}
    assert (res.position_error[failed] > 1e-9).all()
    # without restarts the one attempt's end is told
    one = arm.ik_batch(targets[~beyond], restarts=0)
    assert set(np.array(one.reason)[~one.success]) <= {
        "stalled_at_bound",
        "local_minimum",
        "iteration_limit",
    }
    assert (np.array(one.reason)[~one.success] == "stalled_at_bound").mean() > 0.5


def test_unreachable_returns_closest_configuration(arm):
    target = np.array([400.0, -50.0, 30.0])
    r = arm.ik(target)
    assert not r.success and r.reason in ("stalled_at_bound", "unreachable")
    assert within(arm, r.q)

    # SciPy's bounded least squares from many starts finds no closer point
    def resid(q):
        return np_fk(arm, q)[:3, 3] - target

    rng = np.random.default_rng(1)
    best = math.inf
    lo, hi = arm.lower, arm.upper
    for _ in range(20):
        x0 = lo + (hi - lo) * rng.random(5)
        s = least_squares(resid, x0, bounds=(lo, hi), method="trf")
        best = min(best, float(np.linalg.norm(s.fun)))
    assert r.position_error <= best + 1e-6


def test_target_out_of_reach_of_unbounded_arm():
    two_link = arm5dof.Arm.from_dh([("R", 0, 0, 1.0, 0), ("R", 0, 0, 1.0, 0)])
    r = two_link.ik([5.0, 0.0, 0.0])
    assert not r.success and r.reason == "unreachable"
    assert r.position_error == pytest.approx(3.0, abs=1e-9)  # arm stretched
    r2 = two_link.ik([0.0, 1.5, 0.0])
    assert r2.success and r2.position_error <= 1e-9


# ------------------------------------------------------ prismatic / infinite limits


def test_prismatic_never_wrapped():
    # a prismatic joint whose solution exceeds 2*pi: it must come back as is
    rail = arm5dof.Arm.from_dh(
        [("P", 0, 0, 0, 0), ("R", 0, 0, 1.0, 0)], lower=[0.0, -np.pi], upper=[100.0, np.pi]
    )
    r = rail.ik([1.0, 0.0, 9.0], q0=[50.0, 0.5])
    assert r.success
    assert r.q[0] == pytest.approx(9.0, abs=1e-8)  # not 9 - 2 pi
    assert within(rail, r.q)


def test_infinite_limits_work():
    arm = arm5dof.Arm.from_dh(
        [("R", 0, 0.5, 0.0, np.pi / 2), ("P", 0, 0, 0, -np.pi / 2), ("R", 0, 0, 0.8, 0)]
    )
    assert np.isinf(arm.lower).all()
    rng = np.random.default_rng(3)
    q = rng.uniform(-3, 3, size=(200, 3))
    p = np.array([np_fk(arm, qi)[:3, 3] for qi in q])
    res = arm.ik_batch(p)
    assert res.success.mean() >= 0.99
    assert np.isfinite(res.q).all()
    # half-bounded prismatic joint: restarts sample a finite box next to the bound
    half = arm5dof.Arm.from_dh(
        [("P", 0, 0, 0, 0), ("R", 0, 0, 1.0, 0)], lower=[2.0, -np.inf], upper=[np.inf, np.inf]
    )
    r = half.ik([0.0, 1.0, 30.0])
    assert r.success and r.q[0] == pytest.approx(30.0, abs=1e-8) and r.q[0] >= 2.0


def test_limits_hold_at_bounds_exactly(arm):
    # a target reachable only with joints on their limits
    q = arm.upper.copy()
    q[2] = 0.0
    r = arm.ik(np_fk(arm, q)[:3, 3])
    assert r.success and within(arm, r.q)


# -------------------------------------------------------------------- pose targets


def puma_like() -> arm5dof.Arm:
    """A 6R arm with a spherical wrist (full pose reachable in general)."""
    rows = [
        ("R", 0, 0.0, 0.0, np.pi / 2),
        ("R", 0, 0.0, 0.43, 0.0),
        ("R", 0, 0.15, 0.02, -np.pi / 2),
        ("R", 0, 0.43, 0.0, np.pi / 2),
        ("R", 0, 0.0, 0.0, -np.pi / 2),
        ("R", 0, 0.1, 0.0, 0.0),
    ]
    lim = np.radians([160, 110, 135, 266, 100, 266])
    return arm5dof.Arm.from_dh(rows, lower=-lim, upper=lim)


def test_full_pose_of_six_dof_arm_converges_in_orientation():
    arm = puma_like()
    rng = np.random.default_rng(4)
    q = arm.lower + (arm.upper - arm.lower) * rng.random((100, 6))
    poses = np.array([np_fk(arm, qi) for qi in q])
    res = arm.ik_batch(poses)
    assert res.orientation_error is not None
    assert res.success.mean() >= 0.97
    for k in np.flatnonzero(res.success)[:30]:
        t = np_fk(arm, res.q[k])
        assert np.linalg.norm(t[:3, 3] - poses[k][:3, 3]) <= 1e-9
        assert rot_angle(t[:3, :3], poses[k][:3, :3]) <= 1e-7
        assert res.orientation_error[k] <= 1e-9
    r = arm.ik(poses[0])
    assert r.orientation_error is not None and r.success == res.success[0]


def test_five_dof_pose_is_weighted_optimum(arm):
    q_true = np.array([0.4, 90.0, 0.3, 0.2, 0.1])
    target = np_fk(arm, q_true)
    # rotate the target orientation so that no configuration reaches it
    c, s = math.cos(0.4), math.sin(0.4)
    target[:3, :3] = target[:3, :3] @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    w = (1.0, 20.0)
    r = arm.ik(target, weights=w)
    assert not r.success and within(arm, r.q)
    t = np_fk(arm, r.q)
    assert r.position_error == pytest.approx(np.linalg.norm(t[:3, 3] - target[:3, 3]), abs=1e-9)
    assert r.orientation_error == pytest.approx(rot_angle(t[:3, :3], target[:3, :3]), abs=1e-7)

    def resid(q):
        tq = np_fk(arm, q)
        return np.concatenate(
            [
                w[0] * (tq[:3, 3] - target[:3, 3]),
                w[1] / math.sqrt(2) * (tq[:3, :3] - target[:3, :3]).T.ravel(),
            ]
        )

    def cost(q):
        return 0.5 * float(resid(q) @ resid(q))

    ours = cost(r.q)
    lo, hi = arm.lower, arm.upper
    rng = np.random.default_rng(0)
    scipy_best = math.inf
    for _ in range(10):
        x0 = lo + (hi - lo) * rng.random(5)
        sol = least_squares(resid, x0, bounds=(lo, hi), method="trf", xtol=1e-14, ftol=1e-14)
        scipy_best = min(scipy_best, cost(sol.x))
    assert ours <= scipy_best * (1 + 1e-6) + 1e-12
    # the orientation weight trades position for orientation
    r_pos = arm.ik(target, weights=(1.0, 0.01))
    assert r_pos.position_error < r.position_error
    assert r_pos.orientation_error > r.orientation_error


def test_pose_path(arm):
    qs = np.linspace([0.2, 50, 0.2, 0.2, 0.1], [0.5, 80, 0.4, 0.3, 0.2], 10)
    poses = np.array([np_fk(arm, q) for q in qs])
    res = arm.ik_path(poses, weights=(1.0, 10.0))
    assert res.success.all()
    assert res.orientation_error is not None and res.orientation_error.max() <= 1e-9


# ---------------------------------------------------------------------- bad input


def test_bad_inputs(arm):
    p = np.array([80.0, -90.0, 20.0])
    cases = [
        (dict(target=[1.0, np.nan, 0.0]), "target[1]: expected a finite number, got NaN"),
        (dict(target=[1.0, np.inf, 0.0]), "target[1]: expected a finite number, got inf"),
        (
            dict(target=[1.0, 2.0]),
            "target: expected shape (3,) (a position) or (4, 4) (a pose), got shape (2,)",
        ),
        (dict(target=np.zeros((2, 3))), "got shape (2, 3)"),
        (dict(target=p, q0=[0.1] * 4), "q0: expected shape (5,), got shape (4,)"),
        (
            dict(target=p, q0=[0.1, 10, 0.1, 0.1, 2.0]),
            "q0[4] = 2 is outside the joint limits [0, 0.5235987755982988]",
        ),
        (
            dict(target=p, q0=[0.1, np.nan, 0.1, 0.1, 0.1]),
            "q0[1]: expected a finite number, got NaN",
        ),
        (dict(target=p, tol=0.0), "tol: expected a finite number > 0, got 0"),
        (dict(target=p, tol=-1e-3), "tol: expected a finite number > 0, got -0.001"),
        (dict(target=p, tol=np.nan), "tol: expected a finite number > 0, got NaN"),
        (dict(target=p, step_tol=0.0), "step_tol: expected a finite number > 0, got 0"),
        (dict(target=p, orientation_tol=-1.0), "orientation_tol: expected a finite number > 0"),
        (dict(target=p, max_iter=0), "max_iter: expected an integer >= 1, got 0"),
        (
            dict(target=p, restarts=-1),
            "restarts: expected an integer in [0, 18446744073709551615], got -1",
        ),
        (dict(target=p, seed=-2), "seed: expected an integer in [0, 18446744073709551615], got -2"),
        (dict(target=p, weights=(1.0, 2.0)), "weights: only used with (4, 4) pose targets"),
        (dict(target=np.eye(4), weights=(1.0,)), "weights: expected shape (2,), got shape (1,)"),
        (
            dict(target=np.eye(4), weights=(-1.0, 1.0)),
            "weights: expected (position, orientation) weights",
        ),
        (dict(target=np.eye(4), weights=(0.0, 0.0)), "not both 0"),
        (
            dict(target=np.diag([2.0, 2.0, 2.0, 1.0])),
            "target: the upper-left 3x3 block is not a rotation matrix",
        ),
        (dict(target=np.diag([1.0, 1.0, -1.0, 1.0])), "is not a rotation matrix"),
        (dict(target=np.vstack([np.eye(4)[:3], [0, 0, 1, 1]])), "last row [0, 0, 0, 1]"),
        (
            dict(target=np.diag([1.0, np.inf, 1.0, 1.0])),
            "target[1, 1]: expected a finite number, got inf",
        ),
    ]
    for kwargs, msg in cases:
        target = kwargs.pop("target")
        with pytest.raises(InputError) as exc:
            arm.ik(target, **kwargs)
        assert msg in str(exc.value), (kwargs, str(exc.value))
    with pytest.raises(InputTypeError, match="target"):
        arm.ik(["a", "b", "c"])
    with pytest.raises(TypeError):
        arm.ik(p, 0.1)  # tuning arguments are keyword-only


def test_bad_batch_and_path_inputs(arm):
    good = np.array([[80.0, -90.0, 20.0], [70.0, -80.0, 15.0]])
    bad = good.copy()
    bad[1, 2] = np.nan
    for fn in (arm.ik_batch, arm.ik_path):
        with pytest.raises(InputError, match=r"targets\[1, 2\]: expected a finite number, got NaN"):
            fn(bad)
        with pytest.raises(
            InputError,
            match=r"targets: expected shape \(N, 3\) \(positions\) or \(N, 4, 4\) \(poses\), got shape \(3,\)",  # noqa: E501
        ):
            fn(good[0])
        with pytest.raises(InputError, match=r"q0: expected shape \(5,\)"):
            fn(good, q0=np.zeros(6))
        with pytest.raises(InputError, match="max_iter"):
            fn(good, max_iter=0)
        poses = np.array([np.eye(4), np.diag([2.0, 1.0, 1.0, 1.0])])
        with pytest.raises(InputError, match=r"targets\[1\]: the upper-left 3x3 block"):
            fn(poses)
    with pytest.raises(InputError, match="jump_tol: expected a finite number > 0, got 0"):
        arm.ik_path(good, jump_tol=0.0)


def test_empty_batch(arm):
    res = arm.ik_batch(np.zeros((0, 3)))
    assert len(res) == 0 and res.q.shape == (0, 5)
    path = arm.ik_path(np.zeros((0, 3)))
    assert path.q.shape == (0, 5) and path.max_joint_step.shape == (0,)


def test_path_restarts_prefer_the_nearest_solution(arm):
    # a far second point with a tiny iteration budget: the warm start fails, every
    # restart runs, and the converged one nearest the previous solution is kept;
    # Arm.ik (same start, same restart stream) keeps the first converged instead
    qa = np.array([0.1, 20.0, 0.1, 0.1, 0.1])
    pts = np.array([np_fk(arm, qa)[:3, 3], np_fk(arm, arm.upper * 0.9)[:3, 3]])
    kw = dict(max_iter=6, restarts=40, seed=1)
    res = arm.ik_path(pts, q0=qa, **kw)
    assert res.iterations[0] == 0
    assert res.success.all()
    first = arm.ik(pts[1], q0=res.q[0], **kw)
    assert first.success and first.restarts >= 1
    assert res.restarts[1] == 40  # all restarts were tried
    span = arm.upper - arm.lower

    def dist(q):
        return float(np.sum(((q - res.q[0]) / span) ** 2))

    assert dist(res.q[1]) <= dist(first.q)


@settings(max_examples=150, derandomize=True, deadline=None)
@given(
    u=st.lists(st.floats(0.0, 1.0), min_size=5, max_size=5),
    v=st.lists(st.floats(0.0, 1.0), min_size=5, max_size=5),
)
def test_round_trip_from_any_start_property(u, v):
    arm = arm5dof.paper_arm()
    span = arm.upper - arm.lower
    q_true = arm.lower + np.array(u) * span
    q0 = arm.lower + np.array(v) * span
    p = np_fk(arm, q_true)[:3, 3]
    r = arm.ik(p, q0=q0)
    assert within(arm, r.q)
    assert r.success and r.position_error <= 1e-9
    assert np.linalg.norm(np_fk(arm, r.q)[:3, 3] - p) <= 1e-9 + 1e-12


def test_one_joint_arms():
    wheel = arm5dof.Arm.from_dh([("R", 0, 0.0, 2.0, 0)], lower=[-1.0], upper=[1.0])
    r = wheel.ik([2 * math.cos(0.7), 2 * math.sin(0.7), 0.0])
    assert r.success and r.q[0] == pytest.approx(0.7, abs=1e-9)
    beyond = [2 * math.cos(2.0), 2 * math.sin(2.0), 0.0]  # beyond the upper limit
    r = wheel.ik(beyond, restarts=0)
    assert not r.success and r.q[0] == 1.0 and r.reason == "stalled_at_bound"
    r = wheel.ik(beyond)  # within the reach bound: not proven, every restart spent
    assert not r.success and r.q[0] == 1.0 and r.reason == "restarts_exhausted"
    expected = np.linalg.norm(
        [2 * math.cos(2.0) - 2 * math.cos(1.0), 2 * math.sin(2.0) - 2 * math.sin(1.0)]
    )
    assert r.position_error == pytest.approx(expected, abs=1e-12)


def test_modified_convention_chain_round_trip():
    rng = np.random.default_rng(12)
    rows = [(k, *rng.uniform(-1, 1, 4)) for k in "RRPRRR"]
    lo = [-2.5, -2.5, 0.0, -2.5, -2.5, -2.5]
    hi = [2.5, 2.5, 1.0, 2.5, 2.5, 2.5]
    arm = arm5dof.Arm.from_dh(rows, lower=lo, upper=hi, modified=True)
    q = arm.lower + (arm.upper - arm.lower) * rng.random((300, 6))
    res = arm.ik_batch(arm.position(q))
    assert res.success.mean() >= 0.99
    assert (res.q >= arm.lower).all() and (res.q <= arm.upper).all()
    poses = arm.fk(q[:50])
    pres = arm.ik_batch(poses)
    assert pres.success.mean() >= 0.95
    t = arm.fk(pres.q)
    ok = pres.success
    assert np.abs(t[ok, :3, 3] - poses[ok, :3, 3]).max() <= 1e-9


# ------------------------------------------------------------------- task-axis mask


def rotvec(r: np.ndarray) -> np.ndarray:
    """Rotation vector of a rotation matrix (SciPy, independent of the Rust log)."""
    return Rotation.from_matrix(r).as_rotvec()


def base_rot(axis: int, angle: float) -> np.ndarray:
    return Rotation.from_rotvec(angle * np.eye(3)[axis]).as_matrix()


def test_mask_six_dof_position_and_rotation_about_z():
    arm = puma_like()
    rng = np.random.default_rng(21)
    q = arm.lower + (arm.upper - arm.lower) * rng.random((20, 6))
    poses = np.array([np_fk(arm, qi) for qi in q])
    # tilt each target about the base x axis: the full pose moves away from q_true,
    # but the rotation-vector error of q_true has no z component, so the masked
    # task (x, y, z, rz) is feasible
    for t in poses:
        t[:3, :3] = base_rot(0, 0.3) @ t[:3, :3]
    mask = [1, 1, 1, 0, 0, 1]
    res = arm.ik_batch(poses, mask=mask)
    assert res.success.mean() >= 0.95
    assert (res.q >= arm.lower).all() and (res.q <= arm.upper).all()
    free = []
    for k in range(len(poses)):
        t = np_fk(arm, res.q[k])
        dp = t[:3, 3] - poses[k][:3, 3]
        phi = rotvec(t[:3, :3] @ poses[k][:3, :3].T)
        # honest errors: full distance, full angle, masked residual norm
        assert res.position_error[k] == pytest.approx(np.linalg.norm(dp), abs=1e-12)
        assert res.orientation_error[k] == pytest.approx(np.linalg.norm(phi), abs=1e-9)
        assert res.task_error[k] == pytest.approx(math.hypot(*dp, phi[2]), abs=1e-12)
        if res.success[k]:
            assert np.linalg.norm(dp) <= 1e-9
            assert abs(phi[2]) <= 1e-9
            free.append(np.abs(phi[:2]).max())
    # the free rotation axes are not solved as well: the full angle stays large
    assert np.median(free) > 1e-3
    assert (res.orientation_error[res.success] > 1e-6).all()


def test_mask_planar_on_paper_arm(arm):
    # (x, y) only, z free: a target far above the workspace still meets the task
    q_true = np.array([0.5, 60.0, 0.4, 0.3, 0.2])
    p = np_fk(arm, q_true)[:3, 3] + np.array([0.0, 0.0, 500.0])
    assert not arm.ik(p).success
    r = arm.ik(p, mask=[1, 1, 0, 0, 0, 0])
    assert r.success and r.reason == "converged" and within(arm, r.q)
    got = np_fk(arm, r.q)[:3, 3]
    assert np.abs(got[:2] - p[:2]).max() <= 1e-9
    assert r.position_error == pytest.approx(np.linalg.norm(got - p), abs=1e-12)
    assert r.position_error > 100.0  # z is honestly far off
    assert r.task_error == pytest.approx(np.linalg.norm(got[:2] - p[:2]), abs=1e-12)
    assert r.task_error <= 1e-9 and r.orientation_error is None


def test_mask_five_axes_reach_what_a_full_pose_cannot(arm):
    q_true = np.array([0.4, 90.0, 0.3, 0.2, 0.1])
    t_true = np_fk(arm, q_true)
    for axis in range(3):
        target = t_true.copy()
        target[:3, :3] = base_rot(axis, 0.3) @ t_true[:3, :3]
        full = arm.ik(target)
        assert not full.success and full.orientation_error > 1e-3
        assert not arm.ik(target, mask=[1] * 6).success
        mask = np.ones(6)
        mask[3 + axis] = 0.0
        r = arm.ik(target, mask=mask)
        assert r.success and within(arm, r.q), (axis, r)
        t = np_fk(arm, r.q)
        phi = rotvec(t[:3, :3] @ target[:3, :3].T)
        assert np.linalg.norm(t[:3, 3] - target[:3, 3]) <= 1e-9
        assert np.abs(np.delete(phi, axis)).max() <= 1e-9
        # the freed axis carries the whole 0.3 rad the arm cannot turn
        assert r.orientation_error == pytest.approx(0.3, abs=1e-6)
        assert abs(phi[axis]) == pytest.approx(0.3, abs=1e-6)
    # a path of such poses, warm-started, with the same mask
    qs = np.linspace([0.2, 50, 0.2, 0.2, 0.1], [0.5, 80, 0.4, 0.3, 0.2], 8)
    poses = np.array([np_fk(arm, q) for q in qs])
    for t in poses:
        t[:3, :3] = base_rot(2, 0.2) @ t[:3, :3]
    path = arm.ik_path(poses, mask=[1, 1, 1, 1, 1, 0])
    assert path.success.all()
    for k, q in enumerate(path.q):
        t = np_fk(arm, q)
        phi = rotvec(t[:3, :3] @ poses[k][:3, :3].T)
        assert np.abs(phi[:2]).max() <= 1e-9
        assert np.linalg.norm(t[:3, 3] - poses[k][:3, 3]) <= 1e-9


def test_position_mask_reproduces_position_only(arm, random_targets):
    q, p = random_targets
    poses = np.array([np_fk(arm, qi) for qi in q[:300]])
    for t in poses:  # an orientation nobody can reach: ignored by the mask
        t[:3, :3] = base_rot(1, 1.0) @ t[:3, :3]
    plain = arm.ik_batch(p[:300])
    masked = arm.ik_batch(poses, mask=[1, 1, 1, 0, 0, 0])
    on_points = arm.ik_batch(p[:300], mask=[1.0, 1.0, 1.0, 0.0, 0.0, 0.0])
    for res in (masked, on_points):
        np.testing.assert_array_equal(res.q, plain.q)
        np.testing.assert_array_equal(res.iterations, plain.iterations)
        np.testing.assert_array_equal(res.success, plain.success)
        np.testing.assert_array_equal(res.position_error, plain.position_error)
        np.testing.assert_array_equal(res.task_error, plain.position_error)
    assert on_points.orientation_error is None
    assert masked.orientation_error is not None
    angles = [rot_angle(np_fk(arm, qi)[:3, :3], t[:3, :3]) for qi, t in zip(masked.q, poses)]
    np.testing.assert_allclose(masked.orientation_error, angles, rtol=0, atol=1e-7)


def test_mask_batch_equals_one_by_one():
    arm = puma_like()
    rng = np.random.default_rng(6)
    q = arm.lower + (arm.upper - arm.lower) * rng.random((40, 6))
    poses = np.array([np_fk(arm, qi) for qi in q])
    mask = (1.0, 1.0, 1.0, 0.0, 0.5, 2.0)
    res = arm.ik_batch(poses, mask=mask, seed=4)
    assert res.success.mean() >= 0.9
    for k in range(len(poses)):
        r = arm.ik(poses[k], mask=mask, seed=4)
        assert np.array_equal(res.q[k], r.q)
        assert res.iterations[k] == r.iterations and res.reason[k] == r.reason
        assert res.task_error[k] == r.task_error
        assert res.orientation_error[k] == r.orientation_error


def test_weighted_mask_is_the_least_squares_optimum(arm):
    # an unreachable pose, all six axes weighted: compare with SciPy's bounded
    # least squares on the same residual (rotation vector from SciPy)
    target = np_fk(arm, np.array([0.4, 90.0, 0.3, 0.2, 0.1]))
    target[:3, :3] = base_rot(2, 0.4) @ target[:3, :3]
    mask = np.array([1.0, 1.0, 1.0, 20.0, 20.0, 20.0])
    r = arm.ik(target, mask=mask)
    assert not r.success and within(arm, r.q)

    def resid(q):
        t = np_fk(arm, q)
        e = np.concatenate([t[:3, 3] - target[:3, 3], rotvec(t[:3, :3] @ target[:3, :3].T)])
        return mask * e

    ours = float(resid(r.q) @ resid(r.q))
    assert r.task_error == pytest.approx(math.sqrt(ours), rel=1e-9)
    lo, hi = arm.lower, arm.upper
    rng = np.random.default_rng(0)
    best = math.inf
    for _ in range(10):
        x0 = lo + (hi - lo) * rng.random(5)
        sol = least_squares(resid, x0, bounds=(lo, hi), method="trf", xtol=1e-14, ftol=1e-14)
        best = min(best, float(sol.fun @ sol.fun))
    assert ours <= best * (1 + 1e-6) + 1e-12


def test_bad_masks(arm):
    p = np.array([80.0, -90.0, 20.0])
    pose = np_fk(arm, arm.qmid)
    cases = [
        (p, dict(mask=[1, 1, 1]), "mask: expected shape (6,), got shape (3,)"),
        (pose, dict(mask=np.ones((2, 3))), "mask: expected shape (6,), got shape (2, 3)"),
        (pose, dict(mask=[1, 1, -1, 0, 0, 0]), "mask[2]: expected a weight >= 0 (0 frees"),
        (pose, dict(mask=[1, np.nan, 1, 0, 0, 0]), "mask[1]: expected a finite number, got NaN"),
        (pose, dict(mask=[1, 1, 1, np.inf, 0, 0]), "mask[3]: expected a finite number, got inf"),
        (pose, dict(mask=[0] * 6), "mask: expected at least one non-zero weight, got all zeros"),
        (p, dict(mask=[1, 1, 1, 0, 0, 1]), "the rotation axes mask[3:6] need a (4, 4) pose"),
        (p, dict(mask=[1, 1, 1, 0, 0, 1]), "got mask[5] = 1"),
        (pose, dict(mask=[1] * 6, weights=(1, 2)), "weights and mask are exclusive"),
    ]
    for target, kwargs, msg in cases:
        with pytest.raises(InputError) as exc:
            arm.ik(target, **kwargs)
        assert msg in str(exc.value), (kwargs, str(exc.value))
    with pytest.raises(InputTypeError, match="mask"):
        arm.ik(pose, mask=["a"] * 6)
    pts = np.array([p, p])
    for fn in (arm.ik_batch, arm.ik_path):
        with pytest.raises(InputError, match=r"got mask\[4\] = 0.5"):
            fn(pts, mask=[1, 1, 1, 0, 0.5, 0])
        with pytest.raises(InputError, match="all zeros"):
            fn(np.array([pose, pose]), mask=np.zeros(6))


# ------------------------------------------- early end of restarts when out of reach


def np_reach_bound(arm: arm5dof.Arm) -> float:
    """sum_i sqrt(a_i^2 + max|d_i + q_i|^2): a bound of |p(q)| over the limits."""
    s = 0.0
    for kind, (_, d, a, _), lo, hi in zip(arm.kinds, arm.dh, arm.lower, arm.upper):
        dmax = max(abs(d + lo), abs(d + hi)) if kind == "P" else abs(d)
        s += math.hypot(a, dmax)
    return s


def test_reach_bound_holds_on_random_configurations(arm):
    assert np_reach_bound(arm) == pytest.approx(218.0)
    rng = np.random.default_rng(31)
    for chain in [arm, puma_like()] + [random_chain(rng) for _ in range(5)]:
        q = chain.lower + (chain.upper - chain.lower) * rng.random((2000, chain.dof))
        assert np.linalg.norm(chain.position(q), axis=1).max() <= np_reach_bound(chain) + 1e-12


def test_provably_unreachable_targets_stop_restarting_early(arm):
    rng = np.random.default_rng(17)
    d = rng.normal(size=(200, 3))
    far = d / np.linalg.norm(d, axis=1)[:, None] * rng.uniform(230.0, 500.0, (200, 1))
    assert (np.linalg.norm(far, axis=1) > np_reach_bound(arm)).all()
    quick = arm.ik_batch(far, unreachable_patience=3)
    full = arm.ik_batch(far)
    assert not quick.success.any() and not full.success.any()
    assert (full.restarts == 100).all()
    assert quick.restarts.mean() < 8 and (quick.restarts < 100).mean() > 0.9
    assert (quick.q >= arm.lower).all() and (quick.q <= arm.upper).all()
    # all restarts can only find closer configurations; the early end keeps most
    assert (full.position_error <= quick.position_error * (1 + 1e-12)).all()
    close = quick.position_error <= full.position_error * (1 + 1e-9)
    assert close.mean() >= 0.9
    # patience 1 stops after the first attempt; a large one runs every restart
    one = arm.ik(far[0], unreachable_patience=1)
    assert one.restarts == 0
    assert arm.ik(far[0], unreachable_patience=1000).restarts == 100
    # inside the bound nothing is proven: every restart runs
    inside = np.array([115.41957433, 147.95860468, -43.56607738])
    assert np.linalg.norm(inside) < np_reach_bound(arm)
    r = arm.ik(inside, unreachable_patience=3)
    assert not r.success and r.restarts == 100
    # a mask that frees a position axis proves nothing either
    r = arm.ik([400.0, 0.0, 0.0], mask=[1, 1, 0, 0, 0, 0], unreachable_patience=3)
    assert not r.success and r.restarts == 100
    assert arm.ik([400.0, 0.0, 0.0], unreachable_patience=3).restarts < 100
    assert arm.ik([400.0, 0.0, 0.0]).restarts == 100  # the default runs every restart
    with pytest.raises(
        InputError,
        match=re.escape(
            "unreachable_patience: expected an integer in [0, 18446744073709551615], got -1"
        ),
    ):
        arm.ik(far[0], unreachable_patience=-1)


def test_every_binary_mask_on_feasible_poses():
    # target = FK(q_true) meets every mask; each of the 63 non-empty 0/1 masks must
    # reach its axes (checked with numpy FK and SciPy's rotation vector)
    arm = puma_like()
    rng = np.random.default_rng(77)
    q = arm.lower + (arm.upper - arm.lower) * rng.random((6, 6))
    poses = np.array([np_fk(arm, qi) for qi in q])
    total = ok = 0
    for bits in range(1, 64):
        mask = np.array([(bits >> k) & 1 for k in range(6)], dtype=float)
        res = arm.ik_batch(poses, mask=mask)
        for k in range(len(poses)):
            total += 1
            t = np_fk(arm, res.q[k])
            e = np.concatenate([t[:3, 3] - poses[k][:3, 3], rotvec(t[:3, :3] @ poses[k][:3, :3].T)])
            on = mask > 0
            pos, rot = np.linalg.norm(e[:3][on[:3]]), np.linalg.norm(e[3:][on[3:]])
            if res.success[k]:  # the masked axes are met (slack: SciPy's rounding)
                assert pos <= 1e-9 + 1e-12 and rot <= 1e-9 + 1e-12, (mask, k, e)
            assert res.task_error[k] == pytest.approx(np.linalg.norm(mask * e), abs=1e-11)
            ok += int(res.success[k])
    assert ok / total >= 0.97


def test_singular_corner_target_converges():
    # q = (0, 0, 0, 22.5 deg, 0): the columns of joints 1, 3 and 5 are parallel and
    # the solution sits on a corner of the limits, where projected LM alone converges
    # only linearly (found by hypothesis); the first restart snaps near-bound joints
    arm = arm5dof.paper_arm()
    span = arm.upper - arm.lower
    q_true = arm.lower + np.array([0, 0, 0, 0.5, 0]) * span
    p = np_fk(arm, q_true)[:3, 3]
    r = arm.ik(p, q0=arm.lower + np.array([0, 0, 0, 0, 1.0]) * span)
    assert r.success and r.restarts == 1
    assert np.linalg.norm(np_fk(arm, r.q)[:3, 3] - p) <= 1e-9
    assert within(arm, r.q)


# ------------------------------------------------------- mask in the target frame


def z_angle(a: np.ndarray, b: np.ndarray) -> float:
    """Angle between the z axes of two poses (atan2 of cross and dot: exact near 0)."""
    za, zb = a[:3, 2], b[:3, 2]
    return math.atan2(np.linalg.norm(np.cross(za, zb)), za @ zb)


def test_mask_frame_target_frees_the_roll_about_the_approach_axis():
    arm = puma_like()
    rng = np.random.default_rng(23)
    q = arm.lower + (arm.upper - arm.lower) * rng.random((40, 6))
    poses = np.array([np_fk(arm, qi) for qi in q])
    # roll each target about its own z axis: FK(q_true) still has the target's
    # position and z axis, so (x, y, z, rx, ry) in the target frame is feasible
    gamma = rng.uniform(-np.pi, np.pi, len(poses))
    for t, g in zip(poses, gamma):
        t[:3, :3] = t[:3, :3] @ base_rot(2, g)
    mask = [1, 1, 1, 1, 1, 0]
    res = arm.ik_batch(poses, mask=mask, mask_frame="target")
    assert res.success.mean() >= 0.95
    assert (res.q >= arm.lower).all() and (res.q <= arm.upper).all()
    rolls = []
    for k in np.flatnonzero(res.success):
        t, tgt = np_fk(arm, res.q[k]), poses[k]
        assert np.linalg.norm(t[:3, 3] - tgt[:3, 3]) <= 1e-9
        assert z_angle(t, tgt) <= 1e-9
        # the task residual is the mask times the target-frame error (numpy, SciPy)
        e = np.concatenate(
            [tgt[:3, :3].T @ (t[:3, 3] - tgt[:3, 3]), rotvec(tgt[:3, :3].T @ t[:3, :3])]
        )
        assert res.task_error[k] == pytest.approx(np.linalg.norm(np.multiply(mask, e)), abs=1e-9)
        rolls.append(res.orientation_error[k])
    # the roll was left free: most solutions keep a roll error of their own
    assert np.median(rolls) > 0.1
    # the same mask in base axes asks something else (rz about the base frees a
    # different rotation): those solutions do not keep the approach axis
    base = arm.ik_batch(poses, mask=mask)
    z_base = [z_angle(np_fk(arm, base.q[k]), poses[k]) for k in range(len(poses))]
    assert max(z_base) > 1e-3
    # one by one, and as a path, with the same results as the batch
    for k in range(3):
        r = arm.ik(poses[k], mask=mask, mask_frame="target")
        assert r.success == res.success[k] and np.array_equal(r.q, res.q[k])
    path = arm.ik_path(poses[:5], mask=mask, mask_frame="target")
    for k in np.flatnonzero(path.success):
        t = np_fk(arm, path.q[k])
        assert np.linalg.norm(t[:3, 3] - poses[k][:3, 3]) <= 1e-9
        assert t[:3, 2] @ poses[k][:3, 2] >= 1 - 1e-12


def test_mask_frame_is_a_no_op_for_equal_weights_and_checked():
    arm = puma_like()
    q = arm.lower + 0.3 * (arm.upper - arm.lower)
    pose = np_fk(arm, q) @ np.diag([1.0, 1.0, 1.0, 1.0])
    pose[:3, 3] += 0.01
    a = arm.ik(pose, mask=[1, 1, 1, 0, 0, 0], mask_frame="target")
    b = arm.ik(pose, mask=[1, 1, 1, 0, 0, 0])
    assert a.success and b.success
    with pytest.raises(InputError, match='mask_frame: expected "base" or "target", got "tool"'):
        arm.ik(pose, mask=[1] * 6, mask_frame="tool")
    with pytest.raises(InputError, match=r'mask_frame="target" needs a \(4, 4\) pose target'):
        arm.ik(pose[:3, 3], mask=[1, 1, 1, 0, 0, 0], mask_frame="target")
    with pytest.raises(TypeError, match="mask_frame"):
        arm.ik(pose, mask=[1] * 6, mask_frame=1)
    with pytest.raises(TypeError, match="unexpected keyword argument 'tols'"):
        arm.ik(pose, tols=1e-3)


# ------------------------------------- the TRAC-IK protocol on published DH tables

# Robotics Toolbox for Python's DH models (roboticstoolbox/models/DH/UR5.py,
# Panda.py): (kind, theta offset, d, a, alpha), metres and radians; UR5 standard DH
# with RTB's default limits +-pi, Panda modified DH with Franka's limits (flange,
# no tool).
UR5_DH = [
    ("R", 0.0, 0.089459, 0.0, np.pi / 2),
    ("R", 0.0, 0.0, -0.42500, 0.0),
    ("R", 0.0, 0.0, -0.39225, 0.0),
    ("R", 0.0, 0.10915, 0.0, np.pi / 2),
    ("R", 0.0, 0.09465, 0.0, -np.pi / 2),
    ("R", 0.0, 0.0823, 0.0, 0.0),
]
PANDA_DH = [
    ("R", 0.0, 0.333, 0.0, 0.0),
    ("R", 0.0, 0.0, 0.0, -np.pi / 2),
    ("R", 0.0, 0.316, 0.0, np.pi / 2),
    ("R", 0.0, 0.0, 0.0825, np.pi / 2),
    ("R", 0.0, 0.384, -0.0825, -np.pi / 2),
    ("R", 0.0, 0.0, 0.0, np.pi / 2),
    ("R", 0.0, 0.107, 0.088, np.pi / 2),
]
PANDA_LIMITS = np.array(
    [
        [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973],
        [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973],
    ]
)


@pytest.mark.parametrize("name", ["UR5", "Panda"])
def test_trac_ik_protocol_with_default_options(name):
    # FK of uniform random q inside the limits, tolerances 1e-5 m and 1e-5 rad,
    # started at the middle of the limits; every target is reachable by construction
    if name == "UR5":
        rows, lo, hi, modified = UR5_DH, -np.pi * np.ones(6), np.pi * np.ones(6), False
    else:
        rows, (lo, hi), modified = PANDA_DH, PANDA_LIMITS, True
    arm = arm5dof.Arm.from_dh(rows, lower=lo, upper=hi, modified=modified)
    rng = np.random.default_rng(42)
    q = lo + (hi - lo) * rng.random((1000, len(rows)))
    poses = ref.fk_many(rows, q, modified=modified)
    res = arm.ik_batch(poses, tol=1e-5, orientation_tol=1e-5)
    assert res.success.all(), collections.Counter(np.array(res.reason)[~res.success])
    assert (res.q >= lo).all() and (res.q <= hi).all()
    got = ref.fk_many(rows, res.q, modified=modified)
    assert np.linalg.norm(got[:, :3, 3] - poses[:, :3, 3], axis=1).max() <= 1e-5
    angles = [rot_angle(g[:3, :3], t[:3, :3]) for g, t in zip(got, poses)]
    assert max(angles) <= 1e-5 + 1e-9


# ------------------------------------------------------------ every solution branch


def wrapped_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Largest joint difference modulo one turn (revolute joints)."""
    return np.abs((a - b + np.pi) % (2 * np.pi) - np.pi).max(axis=-1)


def test_ik_solutions_finds_distinct_verified_branches_of_a_6r_arm():
    lo, hi = -np.pi * np.ones(6), np.pi * np.ones(6)
    arm = arm5dof.Arm.from_dh(UR5_DH, lower=lo, upper=hi)
    rng = np.random.default_rng(5)
    counts = []
    for _ in range(5):
        q_true = lo + (hi - lo) * rng.random(6)
        pose = ref.fk(UR5_DH, q_true)
        sols = arm.ik_solutions(pose, max_solutions=64)
        k = len(sols)
        counts.append(k)
        assert sols.success.all() and set(sols.reason) == {"converged"}
        assert (sols.q >= lo).all() and (sols.q <= hi).all()
        for q in sols.q:  # each verified by the numpy DH reference
            t = ref.fk(UR5_DH, q)
            assert np.linalg.norm(t[:3, 3] - pose[:3, 3]) <= 1e-9
            assert np.linalg.norm(rotvec(t[:3, :3].T @ pose[:3, :3])) <= 1e-9
        # distinct (limits +-pi: one representative per branch) and at most the
        # 8 branches of a UR arm; the configuration the pose came from is among them
        d = wrapped_distance(sols.q[:, None, :], sols.q[None, :, :])
        assert (d[~np.eye(k, dtype=bool)] > 1e-3).all()
        assert k <= 8
        assert wrapped_distance(sols.q, q_true).min() <= 1e-6
        # the first is what ik returns from the same start
        assert np.array_equal(sols.q[0], arm.ik(pose).q) or sols.restarts[0] > 0
    assert max(counts) == 8
    # a cap, and a target out of reach: none
    assert len(arm.ik_solutions(pose, max_solutions=2)) == 2
    far = pose.copy()
    far[:3, 3] = [5.0, 0.0, 0.0]
    assert len(arm.ik_solutions(far)) == 0


def test_ik_solutions_spreads_the_self_motion_of_a_7r_arm():
    lo, hi = PANDA_LIMITS
    arm = arm5dof.Arm.from_dh(PANDA_DH, lower=lo, upper=hi, modified=True)
    q_true = lo + (hi - lo) * np.random.default_rng(6).random(7)
    pose = ref.fk(PANDA_DH, q_true, modified=True)
    sols = arm.ik_solutions(pose, max_solutions=10, min_distance=0.05)
    assert len(sols) == 10
    got = ref.fk_many(PANDA_DH, sols.q, modified=True)
    assert np.abs(got - pose).max() <= 1e-8
    d = np.abs(sols.q[:, None, :] - sols.q[None, :, :]).max(axis=-1)
    assert (d[~np.eye(10, dtype=bool)] > 0.05).all()
    with pytest.raises(InputError, match="max_solutions: expected an integer >= 1, got 0"):
        arm.ik_solutions(pose, max_solutions=0)
    with pytest.raises(InputError, match="min_distance: expected a finite number > 0"):
        arm.ik_solutions(pose, min_distance=-1.0)


# ------------------------------------------------------------------------- Ctrl-C

#: The child restores Python's Ctrl-C handler: a shell starts background jobs with
#: SIGINT ignored, and Python then installs none (the interrupt would be lost).
INTERRUPT_CHILD = """
import signal, sys, time
import numpy as np
import arm5dof
signal.signal(signal.SIGINT, signal.default_int_handler)
arm = arm5dof.paper_arm()
far = np.tile([[400.0, 0.0, 0.0]], ({n}, 1))
seen = []
report = lambda done, total: seen.append(done < total)
print("ready", flush=True)
try:
    {call}
except KeyboardInterrupt:
    # before the end: no progress report yet, or the last one short of the total
    print("interrupted", "early" if not seen or seen[-1] else "at the end", flush=True)
    sys.exit(0)
print("finished", flush=True)
"""


@pytest.mark.parametrize(
    "n, call",
    [
        (200_000, "arm.ik_batch(far, progress=report)"),
        (200_000, "arm.ik_path(far, progress=report)"),
        (1, "arm.ik(far[0], restarts=10**9)"),
        (1, "arm.ik_solutions(far[0] * 0.1, restarts=10**9, tol=1e-300)"),
    ],
)
def test_ik_stops_on_ctrl_c(n, call):
    import signal
    import subprocess
    import sys
    import time

    code = INTERRUPT_CHILD.format(n=n, call=call)
    child = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        assert child.stdout is not None
        assert child.stdout.readline().strip() == "ready"
        time.sleep(0.2)
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=30)
    finally:
        child.kill()
    assert child.returncode == 0, err
    # stopped before the work was done (the latency: benchmarks/bench_guards.py)
    assert out.startswith("interrupted early"), (out, err)


# ------------------------------------------------------------ minimal joint motion


def path_motion(start: np.ndarray, q: np.ndarray, span: np.ndarray) -> float:
    """Total joint motion: the sum of span-normalised step norms (what
    ``minimal_motion`` lowers)."""
    return float(np.linalg.norm(np.diff(np.vstack([start, q]), axis=0) / span, axis=1).sum())


def assert_locally_shortest(arm, q, start, residual, points) -> None:
    """SciPy SLSQP, minimising a point's share of the total motion under the task
    constraint with its neighbours fixed, finds no configuration more than 0.1 %
    shorter than the returned one."""
    from scipy.optimize import minimize

    span = arm.upper - arm.lower
    for k in points:
        prev = start if k == 0 else q[k - 1]
        nxt = q[k + 1] if k + 1 < len(q) else None

        def share(x, prev=prev, nxt=nxt):
            tail = 0.0 if nxt is None else np.linalg.norm((nxt - x) / span)
            return np.linalg.norm((x - prev) / span) + tail

        best = minimize(
            share,
            q[k],
            constraints=[{"type": "eq", "fun": lambda x, k=k: residual(x, k)}],
            bounds=list(zip(arm.lower, arm.upper)),
            method="SLSQP",
            options=dict(ftol=1e-12, maxiter=300),
        )
        if np.abs(residual(best.x, k)).max() < 1e-7:
            assert best.fun >= share(q[k]) * (1 - 1e-3), k


def test_minimal_motion_shortens_the_paper_spiral(arm):
    pts = spiral()
    plain = arm.ik_path(pts)
    least = arm.ik_path(pts, minimal_motion=True)
    assert plain.success.all() and least.success.all()
    fk = np.array([np_fk(arm, q)[:3, 3] for q in least.q])
    assert np.linalg.norm(fk - pts, axis=1).max() <= 1e-9
    assert (least.q >= arm.lower).all() and (least.q <= arm.upper).all()
    span = arm.upper - arm.lower
    # measured: 5.209 plain, 4.839 minimal
    assert path_motion(arm.qmid, least.q, span) < 0.95 * path_motion(arm.qmid, plain.q, span)
    assert not least.jump.any()
    # one point from the same previous configuration: the minimal-motion step is
    # the shorter (span-normalised) of the two
    for k in range(1, len(pts), 4):
        prev = plain.q[k - 1]
        a = arm.ik_path(pts[k : k + 1], q0=prev).q[0]
        b = arm.ik_path(pts[k : k + 1], q0=prev, minimal_motion=True).q[0]
        assert np.linalg.norm((b - prev) / span) <= np.linalg.norm((a - prev) / span) * (1 + 1e-6)
    # the reported steps are the differences of the returned rows
    np.testing.assert_array_equal(least.joint_step[1:], np.diff(least.q, axis=0))

    def residual(x, k):
        return np_fk(arm, x)[:3, 3] - pts[k]

    assert_locally_shortest(arm, least.q, arm.qmid, residual, range(0, len(pts), 12))


def panda() -> arm5dof.Arm:
    """Franka Panda, modified DH (Franka's published table, flange included)."""
    h = np.pi / 2
    rows = [
        ("R", 0, 0.333, 0, 0),
        ("R", 0, 0, 0, -h),
        ("R", 0, 0.316, 0, h),
        ("R", 0, 0, 0.0825, h),
        ("R", 0, 0.384, -0.0825, -h),
        ("R", 0, 0, 0, h),
        ("R", 0, 0.107, 0.088, h),
    ]
    lo = [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]
    hi = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]
    return arm5dof.Arm.from_dh(rows, lower=lo, upper=hi, modified=True, name="Panda")


def test_minimal_motion_pose_path_of_a_7r_arm():
    bot = panda()
    t0 = np_fk(bot, np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8]))
    t = np.linspace(0.0, 2 * np.pi, 40)
    poses = np.repeat(t0[None], len(t), axis=0)
    poses[:, 0, 3] += 0.15 * (np.cos(t) - 1.0)
    poses[:, 1, 3] += 0.15 * np.sin(t)
    tol = dict(tol=1e-9, orientation_tol=1e-9)
    plain = bot.ik_path(poses, **tol)
    least = bot.ik_path(poses, minimal_motion=True, **tol)
    assert plain.success.all() and least.success.all()
    for q, pose in zip(least.q, poses):
        f = np_fk(bot, q)
        assert np.linalg.norm(f[:3, 3] - pose[:3, 3]) <= 1e-9
        assert Rotation.from_matrix(f[:3, :3].T @ pose[:3, :3]).magnitude() <= 2e-9
    span = bot.upper - bot.lower
    assert path_motion(bot.qmid, least.q, span) < path_motion(bot.qmid, plain.q, span)

    def residual(x, k):
        # 6 equations for 7 unknowns (SciPy < 1.16's Fortran SLSQP aborts the
        # process when there are more equality constraints than variables): the
        # position error and sin(angle) * axis of the rotation error.
        f = np_fk(bot, x)
        e = f[:3, :3].T @ poses[k, :3, :3]
        rot = 0.5 * np.array([e[2, 1] - e[1, 2], e[0, 2] - e[2, 0], e[1, 0] - e[0, 1]])
        return np.concatenate([f[:3, 3] - poses[k, :3, 3], rot])

    assert_locally_shortest(bot, least.q, bot.qmid, residual, range(0, len(poses), 8))


# ------------------------------------------------- budgets, seeds, extreme numbers


def test_timeout_ends_the_restarts_with_its_reason(arm):
    # (how soon after the budget it returns is timed in benchmarks/bench_guards.py)
    r = arm.ik([100.0, 0.0, 120.0], restarts=10**9, tol=1e-300, timeout=0.05)
    assert not r.success and r.reason == "timeout"
    assert 0 < r.restarts < 10**9
    assert within(arm, r.q)
    # a solve that converges first is unaffected by a budget
    p = np_fk(arm, arm.qmid + 0.1)[:3, 3]
    assert arm.ik(p, timeout=10.0).reason == "converged"
    for bad in (0.0, -1.0, -math.inf, math.nan):
        with pytest.raises(
            InputError, match=r"timeout: expected a number of seconds > 0 \(or None\)"
        ):
            arm.ik(p, timeout=bad)


@pytest.mark.parametrize("timeout", [1e19, 1e300, math.inf, 1.7976931348623157e308])
def test_huge_timeouts_saturate(arm, timeout):
    """A budget beyond what the clock holds never runs out (issue 20, item 15: the
    deadline overflowed, a PanicException): every IK call gives what it gives
    without a timeout."""
    far = np.array([[100.0, 0.0, 120.0], [300.0, 0.0, 0.0]])
    kw = {"restarts": 3}
    for call, target in [
        (arm.ik, far[0]),
        (arm.ik_solutions, far[0] * 0.5),
        (arm.ik_batch, far),
        (arm.ik_path, far),
    ]:
        got, want = call(target, timeout=timeout, **kw), call(target, **kw)
        np.testing.assert_array_equal(got.q, want.q)
        assert got.reason == want.reason


def test_restart_sequence_is_deterministic_per_seed():
    arm = puma_like()
    rng = np.random.default_rng(12)
    q = arm.lower + (arm.upper - arm.lower) * rng.random((60, 6))
    poses = np.array([np_fk(arm, qi) for qi in q])
    # the numeric solver's restarts (the closed form, the default here, has none)
    a = arm.ik_batch(poses, seed=3, method="numeric")
    b = arm.ik_batch(poses, seed=3, method="numeric")
    c = arm.ik_batch(poses, seed=4, method="numeric")
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.restarts, b.restarts)
    restarted = a.restarts > 1
    assert restarted.any()
    # another seed draws other restart configurations
    assert not np.array_equal(a.q[restarted], c.q[restarted])


def test_huge_numbers_give_finite_honest_errors(arm):
    r = arm.ik([1e155, 0.0, 0.0])
    assert not r.success and r.reason == "unreachable"
    assert math.isfinite(r.position_error) and r.position_error == pytest.approx(1e155)
    assert r.task_error == pytest.approx(1e155)
    r = arm.ik([1e-200, 0.0, 3e-200], restarts=0)
    assert math.isfinite(r.position_error)
    pose = np_fk(arm, arm.qmid)
    for kwargs, name in [
        (dict(mask=[1e-160, 1, 1, 0, 0, 0]), "mask[0]"),
        (dict(mask=[1, 1, 1, 1e200, 0, 0]), "mask[3]"),
        (dict(weights=(1.0, 1e-120)), "weights[1]"),
    ]:
        with pytest.raises(InputError, match=rf"{re.escape(name)}: expected 0 or a weight in"):
            arm.ik(pose, **kwargs)
    # the edges of the range are accepted
    assert arm.ik(pose, mask=[1e-100, 1e100, 1, 0, 0, 0]).q.shape == (5,)


def test_tuning_keywords_are_converted_once_with_named_errors(arm):
    p = np_fk(arm, arm.qmid + 0.05)[:3, 3]
    # numpy scalars are numbers and integers like Python's
    r = arm.ik(p, restarts=np.int64(3), max_iter=np.uint8(50), tol=np.float32(1e-6))
    assert r.success and r.position_error <= 1e-6
    for kwargs, msg in [
        (dict(restarts=True), "restarts: expected an integer, got bool"),
        (dict(restarts=3.0), "restarts: expected an integer, got float"),
        (dict(tol="1"), "tol: expected a number, got str"),
        (dict(tol=True), "tol: expected a number, got bool"),
        (dict(mask_frame=None), "mask_frame"),
        (dict(tols=1e-3), "unexpected keyword argument 'tols'"),
    ]:
        with pytest.raises(TypeError, match=re.escape(msg)):
            arm.ik(p, **kwargs)
    with pytest.raises(
        InputError, match=re.escape(f"seed: expected an integer in [0, {2**64 - 1}], got {2**70}")
    ):
        arm.ik(p, seed=2**70)
    for fn in (arm.ik_batch, arm.ik_path):
        with pytest.raises(TypeError, match="unexpected keyword argument 'tols'"):
            fn(np.array([p]), tols=1e-3)
