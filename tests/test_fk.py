"""Forward kinematics, frames, position and Jacobian against independent references."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import arm5dof

import dh_reference as ref
from helpers import make_random_arm, random_q


def rot_err(R1, R2):
    return np.abs(R1 - R2).max()


def test_q_zero_hand_checked(paper):
    T = paper.fk(np.zeros(5))
    assert T.shape == (4, 4)
    np.testing.assert_allclose(T[:3, 3], [0.0, 0.0, 18.0], atol=1e-12)
    np.testing.assert_allclose(T[:3, :3], [[0, 0, 1], [0, -1, 0], [1, 0, 0]], atol=1e-15)
    np.testing.assert_array_equal(T[3], [0, 0, 0, 1])


def test_paper_arm_matches_table():
    arm = arm5dof.paper_arm()
    assert arm.dof == 5
    assert arm.kinds == "RPRRR"
    np.testing.assert_allclose(arm.lower, 0.0)
    np.testing.assert_allclose(arm.upper, ref.PAPER_QMAX, rtol=1e-15)
    expected = np.array([[t, d, a, al] for _, t, d, a, al in ref.PAPER_ROWS_RAD])
    np.testing.assert_allclose(arm.dh, expected, rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(arm.qmid, ref.PAPER_QMAX / 2)


def test_paper_arm_10k_against_reference(paper, rng):
    Q = random_q(rng, paper, 10_000)
    T = paper.fk(Q)
    R = ref.fk_many(ref.PAPER_ROWS_RAD, Q)
    assert np.abs(T[:, :3, 3] - R[:, :3, 3]).max() <= 1e-9
    assert rot_err(T[:, :3, :3], R[:, :3, :3]) <= 1e-12
    np.testing.assert_array_equal(T[:, 3], np.tile([0, 0, 0, 1.0], (len(Q), 1)))


@pytest.mark.parametrize("modified", [False, True])
@pytest.mark.parametrize("n", [6, 7])
def test_random_chains_10k_against_reference(rng, n, modified):
    for _ in range(4):
        arm, rows = make_random_arm(rng, n, modified=modified)
        Q = random_q(rng, arm, 2_500)
        T = arm.fk(Q)
        R = ref.fk_many(rows, Q, modified=modified)
        assert np.abs(T[:, :3, 3] - R[:, :3, 3]).max() <= 1e-9
        assert rot_err(T[:, :3, :3], R[:, :3, :3]) <= 1e-12
        # the loop reference (one matrix product at a time) agrees too
        for k in range(0, len(Q), 500):
            np.testing.assert_allclose(T[k], ref.fk(rows, Q[k], modified=modified), atol=1e-9)


def test_any_finite_q_outside_limits(paper):
    q = np.array([-7.0, -350.0, 12.0, 100.0, -3.0])
    np.testing.assert_allclose(paper.fk(q), ref.fk(ref.PAPER_ROWS_RAD, q), atol=1e-9)


@pytest.mark.parametrize("modified", [False, True])
def test_frames_against_reference_and_last_is_fk(rng, modified):
    arm, rows = make_random_arm(rng, 6, modified=modified)
    Q = random_q(rng, arm, 200)
    F = arm.fk_frames(Q)
    assert F.shape == (200, 7, 4, 4)
    np.testing.assert_array_equal(F[:, 0], np.broadcast_to(np.eye(4), (200, 4, 4)))
    np.testing.assert_array_equal(F[:, -1], arm.fk(Q))
    for k in range(0, 200, 20):
        for Fi, Ri in zip(F[k], ref.frames(rows, Q[k], modified=modified)):
            np.testing.assert_allclose(Fi, Ri, atol=1e-9)


def test_paper_frames_single(paper):
    q = paper.qmid
    F = paper.fk_frames(q)
    assert F.shape == (6, 4, 4)
    for Fi, Ri in zip(F, ref.frames(ref.PAPER_ROWS_RAD, q)):
        np.testing.assert_allclose(Fi, Ri, atol=1e-12)


@pytest.mark.parametrize("modified", [False, True])
def test_position_equals_fk_translation(rng, modified):
    arm, _ = make_random_arm(rng, 7, modified=modified)
    Q = random_q(rng, arm, 1000)
    P = arm.position(Q)
    assert P.shape == (1000, 3)
    np.testing.assert_allclose(P, arm.fk(Q)[:, :3, 3], rtol=0, atol=1e-10)


def _fd_jacobian(arm, q, h=1e-6):
    n = arm.dof
    J = np.zeros((6, n))
    T0 = arm.fk(q)
    for i in range(n):
        dq = np.zeros(n)
        dq[i] = h
        Tp, Tm = arm.fk(q + dq), arm.fk(q - dq)
        J[:3, i] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        Rdot = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h)
        W = Rdot @ T0[:3, :3].T  # skew(omega)
        J[3:, i] = [W[2, 1], W[0, 2], W[1, 0]]
    return J


@pytest.mark.parametrize("modified", [False, True])
def test_jacobian_matches_central_differences(rng, modified):
    for n in (1, 3, 6, 7):
        arm, _ = make_random_arm(rng, n, modified=modified)
        for q in random_q(rng, arm, 20):
            J = arm.jacobian(q)
            assert J.shape == (6, n)
            scale = max(1.0, np.abs(J).max())
            np.testing.assert_allclose(J, _fd_jacobian(arm, q), atol=1e-6 * scale)


def test_paper_jacobian_prismatic_column(paper, rng):
    for q in random_q(rng, paper, 20):
        J = paper.jacobian(q)
        # joint 2 is prismatic: pure translation along z_1, no rotation
        np.testing.assert_array_equal(J[3:, 1], 0.0)
        np.testing.assert_allclose(np.linalg.norm(J[:3, 1]), 1.0, rtol=1e-15)
        np.testing.assert_allclose(J, _fd_jacobian(paper, q), atol=1e-5)


@pytest.mark.parametrize("method", ["fk", "fk_frames", "position", "jacobian"])
def test_batch_equals_single_bit_for_bit(paper, rng, method):
    Q = random_q(rng, paper, 3000)  # large enough to run in parallel
    f = getattr(paper, method)
    B = f(Q)
    for k in range(0, 3000, 97):
        np.testing.assert_array_equal(B[k], f(Q[k]))


@pytest.mark.parametrize("method", ["fk", "position"])
def test_general_chain_batch_equals_single_bit_for_bit(rng, method):
    # the general path's lane kernel (prismatic joint, oblique axis, base and tool),
    # every row: full groups of lanes and the leftover rows
    tool = np.eye(4)
    tool[:3, 3] = [0.0, 0.1, 0.2]
    base = np.eye(4)
    base[:3, 3] = [1.0, -2.0, 0.5]
    joints = [
        {"kind": "R", "axis": [0, 0, 1], "xyz": [0, 0, 0.3]},
        {"kind": "R", "axis": [0, 1, 0], "xyz": [0.1, 0, 0.2], "rpy": [0.3, -0.2, 0.1]},
        {"kind": "P", "axis": [0.3, 0.4, 0.5], "xyz": [0, 0.2, 0], "lower": -0.2, "upper": 0.4},
        {"kind": "R", "axis": [1, 0, 0], "xyz": [0.2, 0, 0], "rpy": [0, 0.5, 0]},
    ]
    arm = arm5dof.Arm.from_joints(joints, base=base, tool=tool)
    Q = rng.uniform(-2.0, 2.0, (3001, arm.dof))
    f = getattr(arm, method)
    B = f(Q)
    np.testing.assert_array_equal(B, np.stack([f(q) for q in Q]))


def test_within_limits(paper):
    assert paper.within_limits(paper.qmid) is True
    assert paper.within_limits(paper.lower) is True
    assert paper.within_limits(paper.upper) is True
    beyond = paper.upper.copy()
    beyond[1] += 1e-9
    assert paper.within_limits(beyond) is False
    assert paper.within_limits(beyond, tol=1e-6) is True
    Q = np.stack([paper.qmid, beyond, paper.lower - 1])
    np.testing.assert_array_equal(paper.within_limits(Q), [True, False, False])
    assert paper.within_limits(Q).dtype == np.bool_


@pytest.mark.parametrize(
    ("method", "inner"),
    [("fk", (4, 4)), ("fk_frames", (6, 4, 4)), ("position", (3,)), ("jacobian", (6, 5))],
)
def test_empty_batch_shapes(paper, method, inner):
    out = getattr(paper, method)(np.empty((0, 5)))
    assert out.shape == (0, *inner)
    assert out.dtype == np.float64
    assert paper.within_limits(np.empty((0, 5))).shape == (0,)


def test_input_forms_agree(paper, rng):
    Q = random_q(rng, paper, 50)
    expected = paper.fk(Q)
    np.testing.assert_array_equal(paper.fk(Q.tolist()), expected)
    np.testing.assert_array_equal(paper.fk(np.asfortranarray(Q)), expected)
    wide = np.zeros((50, 10))
    wide[:, ::2] = Q
    np.testing.assert_array_equal(paper.fk(wide[:, ::2]), expected)  # non-contiguous
    np.testing.assert_array_equal(paper.fk(Q[::-1])[::-1], expected)  # negative strides
    q32 = Q.astype(np.float32)
    np.testing.assert_array_equal(paper.fk(q32), paper.fk(q32.astype(np.float64)))
    np.testing.assert_array_equal(paper.fk((0, 0, 0, 0, 0)), paper.fk(np.zeros(5)))
    np.testing.assert_array_equal(paper.fk(np.zeros(5, dtype=np.int64)), paper.fk(np.zeros(5)))


def test_outputs_are_fresh_arrays(paper):
    q = paper.qmid
    T1 = paper.fk(q)
    T1[:] = 0
    assert paper.fk(q)[3, 3] == 1.0
    lo = paper.lower
    lo[:] = 5
    np.testing.assert_array_equal(paper.lower, 0.0)


def test_shared_between_threads(paper, rng):
    Q = random_q(rng, paper, 20_000)
    expected = paper.fk(Q)
    results = [None] * 4

    def work(i):
        results[i] = paper.fk(Q)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for r in results:
        np.testing.assert_array_equal(r, expected)


finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)


@settings(max_examples=150, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 9),
    modified=st.booleans(),
    scale=st.sampled_from([1e-3, 1.0, 1e3]),
)
def test_property_fk_against_reference(seed, n, modified, scale):
    rng = np.random.default_rng(seed)
    arm, rows = make_random_arm(rng, n, modified=modified)
    q = rng.uniform(-1, 1, n) * scale
    T = arm.fk(q)
    R = ref.fk(rows, q, modified=modified)
    tol = 1e-12 * max(1.0, np.abs(R[:3, 3]).max())
    np.testing.assert_allclose(T[:3, 3], R[:3, 3], atol=max(tol, 1e-9))
    np.testing.assert_allclose(T[:3, :3], R[:3, :3], atol=1e-11)
    # the rotation block stays orthonormal
    np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(q=st.lists(finite, min_size=5, max_size=5))
def test_property_paper_position(q):
    arm = arm5dof.paper_arm()
    np.testing.assert_allclose(
        arm.position(q), ref.fk(ref.PAPER_ROWS_RAD, np.array(q))[:3, 3], atol=1e-9
    )


@pytest.mark.parametrize(
    ("method", "inner"),
    [("fk", (4, 4)), ("fk_frames", (6, 4, 4)), ("position", (3,)), ("jacobian", (6, 5))],
)
def test_out_argument(paper, rng, method, inner):
    f = getattr(paper, method)
    Q = random_q(rng, paper, 1000)
    buf = np.full((1000, *inner), np.nan)
    res = f(Q, out=buf)
    assert res is buf
    np.testing.assert_array_equal(buf, f(Q))
    one = np.empty(inner)
    assert f(Q[3], out=one) is one
    np.testing.assert_array_equal(one, f(Q[3]))
    with pytest.raises(arm5dof.InputError, match=r"out: expected shape \(999, "):
        f(Q[:999], out=buf)
    with pytest.raises(arm5dof.InputError, match="out: expected a float64 numpy array"):
        f(Q, out=buf.astype(np.float32))
    with pytest.raises(arm5dof.InputError, match="out: expected a float64 numpy array"):
        f(Q, out=buf.tolist())
    with pytest.raises(arm5dof.InputError, match="C-contiguous"):
        f(Q, out=np.asfortranarray(buf))
    buf.flags.writeable = False
    with pytest.raises(arm5dof.InputError, match="out: cannot write"):
        f(Q, out=buf)


def test_large_output_path_equals_single(paper, rng):
    # 400,000 x 6 frames = 38.4 M values: above the size from which the output is
    # allocated in Rust and handed to numpy without a copy
    Q = random_q(rng, paper, 400_000)
    F = paper.fk_frames(Q)
    assert F.shape == (400_000, 6, 4, 4) and F.flags.c_contiguous and F.flags.writeable
    for k in (0, 1, 199_999, 399_999):
        np.testing.assert_array_equal(F[k], paper.fk_frames(Q[k]))
    F[0, 0, 0, 0] = 5.0  # owned, writeable memory
    assert F[0, 0, 0, 0] == 5.0
