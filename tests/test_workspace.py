"""Workspace grid, streaming, reachability maps and their figures.

Every number is checked against the independent plain-numpy DH forward kinematics
of dh_reference (the paper's A_i formula and Craig's modified form), numpy
histograms and finite-difference Jacobians.
"""

from __future__ import annotations

import _thread
import itertools
import signal
import subprocess
import sys
import threading
import tracemalloc

import matplotlib
import numpy as np
import pytest

import arm5dof
from arm5dof import _core

import dh_reference as ref
from helpers import make_random_arm

matplotlib.use("Agg")

DEG = np.pi / 180


# --- independent reference (grid and manipulability; FK is dh_reference) ---------


def ref_axes(arm: arm5dof.Arm, step: np.ndarray, include_upper: bool) -> list[np.ndarray]:
    axes = []
    for lo, hi, s in zip(arm.lower, arm.upper, step):
        k = int(np.floor((hi - lo) / s + 1e-9)) + 1
        v = np.minimum(lo + s * np.arange(k), hi)
        if include_upper and hi - v[-1] > 1e-9 * s:
            v = np.append(v, hi)
        axes.append(v)
    return axes


def ref_configs(axes: list[np.ndarray]) -> np.ndarray:
    """C order, the last joint fastest (itertools.product is C order)."""
    return np.array(list(itertools.product(*axes)))


def ref_manipulability(arm: arm5dof.Arm, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """sqrt(det(Jv Jv^T)) with Jv by central differences of the numpy FK."""
    n = q.shape[1]
    cols = []
    for j in range(n):
        dq = np.zeros(n)
        dq[j] = h
        cols.append((ref.origins(arm, q + dq)[:, -1] - ref.origins(arm, q - dq)[:, -1]) / (2 * h))
    J = np.stack(cols, axis=2)  # (N, 3, n)
    return np.sqrt(np.maximum(np.linalg.det(J @ J.transpose(0, 2, 1)), 0.0))


@pytest.fixture(scope="module")
def arm() -> arm5dof.Arm:
    return arm5dof.paper_arm()


# --- the paper's grid ------------------------------------------------------------


@pytest.mark.parametrize(
    ("include_upper", "shape"), [(False, (7, 21, 7, 5, 4)), (True, (7, 21, 7, 6, 4))]
)
def test_paper_grid_counts_and_order(arm, include_upper, shape):
    ws = arm5dof.paper_grid(include_upper=include_upper, frames=True)
    assert ws.shape == shape
    assert ws.count == len(ws) == int(np.prod(shape)) == (24_696 if include_upper else 20_580)
    assert ws.points.shape == (ws.count, 3)
    assert ws.joint_points.shape == (ws.count, 6, 3)
    step = np.array([10 * DEG, 10, 10 * DEG, 10 * DEG, 10 * DEG])
    axes = ref_axes(arm, step, include_upper)
    for got, want in zip(ws.axes, axes):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ws.axes[1], np.arange(0, 201, 10.0))
    assert ws.axes[3][-1] == pytest.approx((45 if include_upper else 40) * DEG)
    q = ref_configs(axes)
    np.testing.assert_allclose(ws.q(np.arange(ws.count)), q, atol=1e-12)
    np.testing.assert_allclose(ws.q(5), q[5], atol=1e-12)
    np.testing.assert_allclose(ws.q(-1), q[-1], atol=1e-12)
    np.testing.assert_allclose(ws.step, step, atol=1e-12)
    # Every point and every frame origin equals the numpy FK of its configuration.
    want = ref.origins(arm, q)
    np.testing.assert_allclose(ws.joint_points, want, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(ws.joint_points[:, -1], ws.points)
    lo, hi = ws.bounds()
    np.testing.assert_allclose(lo, want[:, -1].min(axis=0), atol=1e-9)
    np.testing.assert_allclose(hi, want[:, -1].max(axis=0), atol=1e-9)


def test_positions_without_frames_equal_frames_path(arm):
    a = arm5dof.paper_grid()
    b = arm5dof.paper_grid(frames=True)
    assert a.joint_points is None
    np.testing.assert_allclose(a.points, b.joint_points[:, -1], rtol=0, atol=1e-12)
    assert a.points.flags.c_contiguous


def test_step_forms_agree(arm):
    a = arm5dof.workspace_grid(arm, [10, 10, 10, 10, 10], degrees=True)
    b = arm5dof.workspace_grid(arm, np.array([10 * DEG, 10, 10 * DEG, 10 * DEG, 10 * DEG]))
    c = arm5dof.workspace_grid(arm, 10, degrees=True)
    assert a.shape == b.shape == c.shape == (7, 21, 7, 5, 4)
    np.testing.assert_allclose(a.points, b.points, atol=1e-9)
    np.testing.assert_array_equal(a.points, c.points)
    d = arm5dof.workspace_grid(arm, np.float64(0.5))
    assert d.shape[1] == 401  # 0.5 mm on the prismatic joint, 0.5 rad elsewhere


def test_fine_grid_random_subset(arm):
    ws = arm5dof.workspace_grid(arm, 3, degrees=True, include_upper=True)
    assert ws.shape == (21, 68, 21, 16, 11)  # 0..198 mm and 200 mm
    rng = np.random.default_rng(42)
    idx = rng.integers(0, ws.count, 20_000)
    q = ws.q(idx)
    assert np.all(arm.within_limits(q))
    np.testing.assert_allclose(ws.points[idx], ref.origins(arm, q)[:, -1], rtol=0, atol=1e-9)
    want_axes = ref_axes(arm, np.array([3 * DEG, 3, 3 * DEG, 3 * DEG, 3 * DEG]), True)
    manual = np.stack([ax[k] for ax, k in zip(want_axes, np.unravel_index(idx, ws.shape))], 1)
    np.testing.assert_allclose(q, manual, atol=1e-12)


@pytest.mark.parametrize("modified", [False, True])
def test_random_six_joint_chain(modified):
    rng = np.random.default_rng(7 + modified)
    arm, _ = make_random_arm(rng, 6, modified=modified, scale=1.0, prismatic_span=(0.3, 1.5))
    step = (arm.upper - arm.lower) / rng.uniform(4.5, 7.5, 6)
    ws = arm5dof.workspace_grid(arm, step, include_upper=True, frames=True)
    axes = ref_axes(arm, step, True)
    assert ws.shape == tuple(len(a) for a in axes)
    q = ref_configs(axes)
    np.testing.assert_allclose(ws.q(np.arange(ws.count)), q, atol=1e-12)
    np.testing.assert_allclose(ws.joint_points, ref.origins(arm, q), rtol=0, atol=1e-9)
    np.testing.assert_array_equal(ws.joint_points[:, -1], ws.points)


def test_single_value_axis():
    arm = arm5dof.Arm.from_dh(
        [("R", 0, 0, 1, 0), ("R", 0, 0, 1, 0)], lower=[0.5, -1], upper=[0.5, 1]
    )
    ws = arm5dof.workspace_grid(arm, 0.5)
    assert ws.shape == (1, 5)
    np.testing.assert_allclose(ws.points, ref.origins(arm, ws.q(np.arange(5)))[:, -1], atol=1e-12)


# --- streaming and the memory guard ----------------------------------------------


@pytest.mark.parametrize("frames", [False, True])
def test_stream_concatenates_to_grid(arm, frames):
    full = arm5dof.workspace_grid(arm, 5, degrees=True, frames=frames)
    stream = arm5dof.iter_workspace(arm, 5, degrees=True, chunk=9_999, frames=frames)
    assert stream.count == full.count and stream.shape == full.shape
    chunks = list(stream)
    assert len(chunks) == len(stream) == -(-full.count // 9_999)
    assert [c.start for c in chunks] == list(range(0, full.count, 9_999))
    assert all(c.stop == c.start + len(c.points) for c in chunks)
    np.testing.assert_array_equal(np.concatenate([c.points for c in chunks]), full.points)
    if frames:
        jp = np.concatenate([c.joint_points for c in chunks])
        np.testing.assert_array_equal(jp, full.joint_points)
    else:
        assert all(c.joint_points is None for c in chunks)
    start, pts, _ = chunks[3]  # unpacks as a tuple
    np.testing.assert_allclose(
        pts, ref.origins(arm, stream.q(start + np.arange(len(pts))))[:, -1], rtol=0, atol=1e-9
    )
    assert len(list(stream)) == len(chunks)  # iterable again


def test_memory_guard_before_allocating(arm):
    tracemalloc.start()
    with pytest.raises(arm5dof.MemoryLimitError) as e:
        arm5dof.workspace_grid(arm, 1, degrees=True, frames=True, progress=no_work)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert peak < 1 << 20  # 1.07e9 x 144 bytes asked for, nothing allocated
    msg = str(e.value)
    assert f"{1_066_535_346 * 144:,} bytes" in msg
    assert "iter_workspace" in msg and "reachability_map" in msg
    assert isinstance(e.value, MemoryError)
    with pytest.raises(arm5dof.MemoryLimitError, match="memory_limit"):
        arm5dof.workspace_grid(arm, 10, degrees=True, memory_limit=20_580 * 24 - 1)
    ws = arm5dof.workspace_grid(arm, 10, degrees=True, memory_limit=20_580 * 24)
    assert ws.count == 20_580
    with pytest.raises(arm5dof.MemoryLimitError, match="smaller chunk"):
        arm5dof.iter_workspace(arm, 1, degrees=True, chunk=10**6, memory_limit=10**6)
    stream = arm5dof.iter_workspace(arm, 1, degrees=True, chunk=10**4, memory_limit=10**6)
    assert stream.count == 1_066_535_346 and len(stream) == 106_654
    with pytest.raises(arm5dof.MemoryLimitError, match="larger voxel"):
        arm5dof.reachability_map(arm, step=10, degrees=True, voxel=0.01, memory_limit=10**6)


# --- reachability maps -----------------------------------------------------------


def numpy_map(points: np.ndarray, origin: np.ndarray, voxel: float, shape) -> np.ndarray:
    """The documented lattice: p is in voxel floor(p * (1/voxel)) - origin/voxel."""
    base = np.round(origin / voxel).astype(np.int64)
    idx = np.floor(points * (1.0 / voxel)).astype(np.int64) - base
    assert idx.min() >= 0 and np.all(idx.max(axis=0) < np.array(shape))
    counts = np.zeros(shape, dtype=np.int64)
    np.add.at(counts, tuple(idx.T), 1)
    return counts


def test_grid_map_equals_numpy_histogram(arm):
    # 7.5 deg / 7.5 mm: 76,545 configurations, several per occupied voxel
    step = np.array([7.5 * DEG, 7.5, 7.5 * DEG, 7.5 * DEG, 7.5 * DEG])
    r = arm5dof.reachability_map(arm, step=step, voxel=4.0, manipulability=True)
    q = ref_configs(ref_axes(arm, step, False))
    pts = ref.origins(arm, q)[:, -1]
    assert r.total == len(q) == int(r.counts.sum())
    assert r.counts.dtype.kind == "u"
    # Voxel faces on multiples of the voxel; cropped to the occupied box.
    np.testing.assert_allclose(r.origin / 4.0, np.round(r.origin / 4.0), atol=1e-12)
    for ax in range(3):
        assert np.moveaxis(r.counts, ax, 0)[0].any() and np.moveaxis(r.counts, ax, 0)[-1].any()
    # Exact against a numpy histogram of the grid's points (checked against the
    # numpy FK above); against the reference points only points lying on a voxel
    # face (within rounding) may fall on the other side.
    ws_pts = arm5dof.workspace_grid(arm, step).points
    np.testing.assert_allclose(ws_pts, pts, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(r.counts, numpy_map(ws_pts, r.origin, 4.0, r.counts.shape))
    diff = np.abs(r.counts.astype(np.int64) - numpy_map(pts, r.origin, 4.0, r.counts.shape))
    u = pts / 4.0
    on_face = np.any(np.abs(u - np.round(u)) < 1e-9, axis=1).sum()
    assert diff.sum() <= 2 * on_face
    assert r.occupied == np.count_nonzero(r.counts)
    assert r.volume() == pytest.approx(r.occupied * 64.0)
    assert np.all(r.contains(ws_pts))
    lo, hi = r.bounds()
    assert np.all(lo <= pts.min(0)) and np.all(hi >= pts.max(0))
    # Best manipulability per voxel against finite differences of the numpy FK.
    w = ref_manipulability(arm, q)
    idx = tuple((np.floor(ws_pts / 4.0) - np.round(r.origin / 4.0)).astype(int).T)
    best = np.full(r.counts.shape, -np.inf)
    np.maximum.at(best, idx, w)
    occ = r.counts > 0
    np.testing.assert_allclose(r.manipulability[occ], best[occ], rtol=1e-5, atol=1e-6)
    assert np.all(np.isnan(r.manipulability[~occ]))
    assert np.nanmax(r.manipulability) > 0


def test_map_contains_random_configurations(arm):
    r = arm5dof.reachability_map(arm, step=3, degrees=True, voxel=20.0, include_upper=True)
    rng = np.random.default_rng(42)
    q = rng.uniform(arm.lower, arm.upper, (5_000, 5))
    assert np.all(r.contains(ref.origins(arm, q)[:, -1]))
    far = np.array([[1e4, 0, 0], [0, 1e4, 0], r.origin - 1.0])
    assert not np.any(r.contains(far))
    assert r.contains(far[0]) is False


def test_sampled_map(arm):
    r = arm5dof.reachability_map(arm, samples=50_000, voxel=8.0, seed=3)
    assert r.total == 50_000 == int(r.counts.sum())
    q = _core.sample_configs(arm, 0, 50_000, seed=3)
    assert np.all(arm.within_limits(q))
    assert q[:, 1].min() < 5 and q[:, 1].max() > 195  # covers the prismatic range
    pts = ref.origins(arm, q)[:, -1]
    np.testing.assert_array_equal(r.counts, numpy_map(pts, r.origin, 8.0, r.counts.shape))
    again = arm5dof.reachability_map(arm, samples=50_000, voxel=8.0, seed=3)
    np.testing.assert_array_equal(again.counts, r.counts)
    other = arm5dof.reachability_map(arm, samples=50_000, voxel=8.0, seed=4)
    assert not np.array_equal(other.counts, r.counts) or not np.allclose(other.origin, r.origin)
    m = arm5dof.reachability_map(arm, samples=2_000, voxel=8.0, manipulability=True)
    qm = _core.sample_configs(arm, 0, 2_000, seed=0)
    w, pm = ref_manipulability(arm, qm), ref.origins(arm, qm)[:, -1]
    idx = tuple((np.floor(pm / 8.0) - np.round(m.origin / 8.0)).astype(int).T)
    best = np.full(m.counts.shape, -np.inf)
    np.maximum.at(best, idx, w)
    np.testing.assert_allclose(m.manipulability[m.counts > 0], best[m.counts > 0], rtol=1e-5)


def test_sample_configs_any_range(arm):
    # Each sample comes from its index alone: any range is a slice of a larger one.
    whole = _core.sample_configs(arm, 0, 400_000, seed=7)
    np.testing.assert_array_equal(
        _core.sample_configs(arm, 4_093, 8_200, seed=7), whole[4_093:8_200]
    )
    np.testing.assert_array_equal(_core.sample_configs(arm, 399_999, 400_000, seed=7), whole[-1:])
    assert _core.sample_configs(arm, 5, 5).shape == (0, 5)
    # Uniform over the joint box: the mean of each joint near the middle of its range
    # (12,500 tails of 32 samples: standard error 0.26 % of the range).
    span = arm.upper - arm.lower
    assert np.all(np.abs(whole.mean(axis=0) - (arm.lower + span / 2)) < 0.01 * span)
    assert np.all(np.abs(whole.std(axis=0) - span / np.sqrt(12)) < 0.01 * span)
    # The scheme: tails of 32 samples share joints 2..n; joint 1 of sample k of a tail
    # lies in stratum k of its range, jittered by one draw per tail.
    tails = whole.reshape(-1, 32, 5)
    assert np.all(tails[:, :, 1:] == tails[:, :1, 1:])
    strata = (tails[:, :, 0] - arm.lower[0]) / (span[0] / 32)
    k = np.arange(32)
    assert np.all((strata >= k - 1e-9) & (strata <= k + 1 + 1e-9))
    jitter = strata - k
    np.testing.assert_allclose(jitter, jitter[:, :1] * np.ones(32), atol=1e-9)
    assert 0.49 < jitter[:, 0].mean() < 0.51


def _first_joint_arms():
    """Random DH arms (standard and modified) whose first joint is revolute and
    prismatic, with the seeds that give them."""
    found = {}
    for seed in range(100):
        for modified in (False, True):
            rng = np.random.default_rng(seed)
            arm, _ = make_random_arm(
                rng, 6, modified=modified, scale=1.0, prismatic_span=(0.3, 1.5)
            )
            found.setdefault((modified, arm.kinds[0]), arm)
    return [found[k] for k in sorted(found)]


@pytest.mark.parametrize("index", range(4))
def test_sampled_map_matches_numpy_any_first_joint(index):
    # The map counts M_k v_t (joint 1's pose times a tail point) and the manipulability
    # of each tail once; both against the numpy FK of the full sampled configurations
    # and finite differences of it (so a wrong invariance in joint 1 fails here).
    arm = _first_joint_arms()[index]
    n, voxel = 20_000, 0.2
    m = arm5dof.reachability_map(arm, samples=n, voxel=voxel, seed=2, manipulability=True)
    q = np.asarray(_core.sample_configs(arm, 0, n, seed=2))
    pts = ref.origins(arm, q)[:, -1]
    np.testing.assert_array_equal(m.counts, numpy_map(pts, m.origin, voxel, m.counts.shape))
    w = ref_manipulability(arm, q)
    idx = tuple((np.floor(pts / voxel) - np.round(m.origin / voxel)).astype(int).T)
    best = np.full(m.counts.shape, -np.inf)
    np.maximum.at(best, idx, w)
    occ = m.counts > 0
    np.testing.assert_allclose(m.manipulability[occ], best[occ], rtol=1e-5, atol=1e-7)
    assert np.all(np.isnan(m.manipulability[~occ]))


def test_sampled_map_same_with_exact_bound_pass(arm):
    # A budget too small for the one-pass (conservative) box forces the exact
    # bound pass; the cropped maps are identical.
    a = arm5dof.reachability_map(arm, samples=100_000, voxel=1.0, seed=5)
    budget = a.counts.size * 4 * 3 * 2  # 2 threads; far below the wide box's needs
    b = arm5dof.reachability_map(arm, samples=100_000, voxel=1.0, seed=5, memory_limit=budget)
    np.testing.assert_array_equal(a.counts, b.counts)
    np.testing.assert_array_equal(a.origin, b.origin)
    with pytest.raises(arm5dof.MemoryLimitError):
        arm5dof.reachability_map(arm, samples=100_000, voxel=1.0, seed=5, memory_limit=1000)


def test_save_load_round_trip(arm, tmp_path):
    for manip in (False, True):
        r = arm5dof.reachability_map(arm, step=10, degrees=True, voxel=5.0, manipulability=manip)
        path = tmp_path / f"map{manip}.npz"
        r.save(path)
        s = arm5dof.ReachabilityMap.load(path)
        np.testing.assert_array_equal(s.counts, r.counts)
        assert s.counts.dtype == r.counts.dtype
        np.testing.assert_array_equal(s.origin, r.origin)
        assert (s.voxel, s.total, s.length_unit, s.source) == (
            r.voxel,
            r.total,
            "mm",
            "grid 7x21x7x5x4",
        )
        if manip:
            np.testing.assert_array_equal(s.manipulability, r.manipulability)
        else:
            assert s.manipulability is None
    np.savez(tmp_path / "other.npz", a=np.zeros(3))
    with pytest.raises(arm5dof.InputError, match="not a ReachabilityMap"):
        arm5dof.ReachabilityMap.load(tmp_path / "other.npz")


def test_map_constructor_checks_its_arrays():
    with pytest.raises(arm5dof.InputError, match="counts"):
        arm5dof.ReachabilityMap(np.zeros((2, 2)), [0, 0, 0], 1.0)
    with pytest.raises(arm5dof.InputError, match="origin"):
        arm5dof.ReachabilityMap(np.zeros((2, 2, 2), np.uint32), [0, 0], 1.0)
    with pytest.raises(arm5dof.InputError, match="voxel"):
        arm5dof.ReachabilityMap(np.zeros((2, 2, 2), np.uint32), [0, 0, 0], 0.0)
    r = arm5dof.ReachabilityMap(np.eye(2, dtype=np.uint32)[None], [-1.0, 0, 0], 0.5)
    assert r.total == 2 and r.occupied == 2 and r.volume() == 0.25
    assert r.contains([-0.9, 0.1, 0.1]) and not r.contains([-0.9, 0.1, 0.6])
    assert r.contains([-0.9, 0.6, 0.6]) and not r.contains([-1.1, 0.1, 0.1])


@pytest.fixture
def sigint_raises():
    """Python's Ctrl-C handler, also where SIGINT is inherited as ignored (a shell's
    background job), in which case interrupt_main would do nothing."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)


def test_ctrl_c_stops_a_long_map(arm, sigint_raises):
    timer = threading.Timer(0.3, _thread.interrupt_main)
    seen = []
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            arm5dof.reachability_map(  # ~1e9 configs
                arm, step=1, degrees=True, voxel=1.0, progress=lambda d, t: seen.append((d, t))
            )
    finally:
        timer.cancel()
    # stopped between chunks, long before the end (the latency: benchmarks/bench_guards.py)
    assert not seen or seen[-1][0] < seen[-1][1]


# --- bad input -------------------------------------------------------------------


# Prismatic joints without upper limits: nothing finite to enumerate or sample (a
# revolute joint would take one turn).
INF_ARM = arm5dof.Arm.from_dh([("P", 0, 0, 1, 0), ("P", 0, 0, 1, 0)], lower=[-1, -1], upper=None)


@pytest.mark.parametrize(
    ("call", "exc", "match"),
    [
        (lambda a: arm5dof.workspace_grid(a, 0), arm5dof.InputError, r"step: .*> 0.*got 0"),
        (lambda a: arm5dof.workspace_grid(a, -1.0), arm5dof.InputError, "step"),
        (lambda a: arm5dof.workspace_grid(a, np.nan), arm5dof.InputError, "step: .*NaN"),
        (lambda a: arm5dof.workspace_grid(a, np.inf), arm5dof.InputError, "step"),
        (lambda a: arm5dof.workspace_grid(a, [1, 2]), arm5dof.InputError, r"shape \(5,\)"),
        (lambda a: arm5dof.workspace_grid(a, [[1] * 5]), arm5dof.InputError, "step"),
        (lambda a: arm5dof.workspace_grid(a, "1"), arm5dof.InputTypeError, "step"),
        (lambda a: arm5dof.workspace_grid(a, True), arm5dof.InputTypeError, "step"),
        (lambda a: arm5dof.workspace_grid(a, 1e-9), arm5dof.InputError, "at most"),
        (lambda a: arm5dof.workspace_grid(INF_ARM, 0.1), arm5dof.InputError, "joint 0.*finite"),
        (lambda a: arm5dof.workspace_grid("arm", 0.1), arm5dof.InputTypeError, "arm"),
        (
            lambda a: arm5dof.workspace_grid(a, 1, include_upper=1),
            arm5dof.InputTypeError,
            "include_upper",
        ),
        (lambda a: arm5dof.workspace_grid(a, 1, memory_limit=-1), arm5dof.InputError, "memory"),
        (lambda a: arm5dof.iter_workspace(a, 1, chunk=0), arm5dof.InputError, "chunk"),
        (lambda a: arm5dof.iter_workspace(a, 0), arm5dof.InputError, "step"),
        (lambda a: arm5dof.reachability_map(a, voxel=1.0), arm5dof.InputError, "neither"),
        (
            lambda a: arm5dof.reachability_map(a, step=1, samples=10, voxel=1.0),
            arm5dof.InputError,
            "both",
        ),
        (lambda a: arm5dof.reachability_map(a, step=1, voxel=0), arm5dof.InputError, "voxel"),
        (lambda a: arm5dof.reachability_map(a, step=1, voxel=-2), arm5dof.InputError, "voxel"),
        (lambda a: arm5dof.reachability_map(a, step=1, voxel=np.nan), arm5dof.InputError, "voxel"),
        (lambda a: arm5dof.reachability_map(a, step=1, voxel="1"), arm5dof.InputTypeError, "voxel"),
        (lambda a: arm5dof.reachability_map(a, samples=0, voxel=1), arm5dof.InputError, "samples"),
        (
            lambda a: arm5dof.reachability_map(a, samples=2.5, voxel=1),
            arm5dof.InputTypeError,
            "samples",
        ),
        (
            lambda a: arm5dof.reachability_map(a, samples=10, voxel=1, seed=-1),
            arm5dof.InputError,
            "seed",
        ),
        (
            lambda a: arm5dof.reachability_map(INF_ARM, samples=10, voxel=1),
            arm5dof.InputError,
            "joint 0.*finite",
        ),
        (
            lambda a: arm5dof.reachability_map(INF_ARM, step=0.1, voxel=1),
            arm5dof.InputError,
            "finite",
        ),
        (lambda a: arm5dof.paper_grid().q(20_580), arm5dof.InputError, "index"),
        (lambda a: arm5dof.paper_grid().q(1.0), arm5dof.InputTypeError, "index"),
    ],
)
def test_bad_input(arm, call, exc, match):
    with pytest.raises(exc, match=match):
        call(arm)


def test_bad_input_is_caught_before_work(arm):
    with pytest.raises(arm5dof.InputError):
        arm5dof.reachability_map(
            arm, step=[1, 1, 1, 1, 0], voxel=1.0, degrees=True, progress=no_work
        )


# --- figures ---------------------------------------------------------------------


def test_import_does_not_load_matplotlib():
    code = "import sys, arm5dof, arm5dof.workspace; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_workspace_figures(arm, tmp_path):
    import arm5dof.plot as plot

    ws = arm5dof.paper_grid()
    fig = plot.workspace(ws)
    ax = fig.axes[0]
    assert (ax.get_xlabel(), ax.get_ylabel(), ax.get_zlabel()) == ("x [mm]", "y [mm]", "z [mm]")
    labels = ax.get_legend_handles_labels()[1]
    assert "tool (frame 5)" in labels and "frames 2, 3 origin" in labels
    assert "subset" not in ax.get_title()
    # The drawn tool cloud is the workspace itself.
    tool = [c for c in ax.collections if c.get_label() == "tool (frame 5)"][0]
    assert len(tool._offsets3d[0]) == ws.count
    fig.savefig(tmp_path / "ws.png")
    for proj, (xl, yl) in {"xy": ("x", "y"), "xz": ("x", "z"), "yz": ("y", "z")}.items():
        f = plot.workspace(ws, projection=proj)
        a = f.axes[0]
        assert (a.get_xlabel(), a.get_ylabel()) == (f"{xl} [mm]", f"{yl} [mm]")
        assert a.get_aspect() == 1.0
    f = plot.workspace(ws, projection="all")
    assert len(f.axes) == 4
    f.savefig(tmp_path / "all.png")
    with pytest.raises(arm5dof.InputError, match="projection"):
        plot.workspace(ws, projection="xw")
    with pytest.raises(arm5dof.InputTypeError, match="ws"):
        plot.workspace(ws.points)


def test_large_workspace_is_downsampled(arm, tmp_path):
    import arm5dof.plot as plot

    ws = arm5dof.workspace_grid(arm, 3, degrees=True)  # 4.1 M points
    fig = plot.workspace(ws, max_points=5_000)
    fig.savefig(tmp_path / "big.png")
    assert "random subset of 5,000 drawn" in fig.axes[0].get_title()
    # Frames were computed for the drawn subset only; they lie on the grid's points.
    tool = [c for c in fig.axes[0].collections if c.get_label().startswith("tool")][0]
    drawn = np.column_stack(tool._offsets3d)
    assert len(drawn) == 5_000
    idx = np.sort(np.random.default_rng(0).choice(ws.count, 5_000, replace=False))
    np.testing.assert_allclose(drawn, ws.points[idx], atol=1e-9)


def test_reachability_figures(arm, tmp_path):
    import arm5dof.plot as plot

    r = arm5dof.reachability_map(arm, step=5, degrees=True, voxel=4.0, manipulability=True)
    f = plot.reachability(r)
    a = f.axes[0]
    assert (a.get_xlabel(), a.get_ylabel()) == ("x [mm]", "y [mm]")
    img = a.images[0].get_array()
    np.testing.assert_allclose(np.nan_to_num(np.asarray(img.filled(np.nan))).sum(), r.total)
    f.savefig(tmp_path / "r.png")
    f = plot.reachability(r, axis="y", value="manipulability", index=-1)
    assert f.axes[0].get_xlabel() == "x [mm]" and f.axes[0].get_ylabel() == "z [mm]"
    f = plot.reachability(r, axis="x", value="occupancy")
    assert f.axes[0].get_ylabel() == "z [mm]"
    with pytest.raises(arm5dof.InputError, match="axis"):
        plot.reachability(r, axis="w")
    r2 = arm5dof.reachability_map(arm, step=10, degrees=True, voxel=4.0)
    with pytest.raises(arm5dof.InputError, match="manipulability=True"):
        plot.reachability(r2, value="manipulability")


def test_reachability_map_refuses_years_of_work_before_starting(arm):
    with pytest.raises(
        arm5dof.InputError,
        match=r"grid has 9.05e\+16 configurations, more than max_configurations=1e\+11",
    ):
        arm5dof.reachability_map(arm, step=1e-3, voxel=1.0, progress=no_work)
    with pytest.raises(arm5dof.InputError, match="samples= asks for 2e\\+11"):
        arm5dof.reachability_map(arm, samples=2 * 10**11, voxel=1.0, progress=no_work)
    with pytest.raises(arm5dof.InputError, match="max_configurations"):
        arm5dof.reachability_map(arm, step=0.5, voxel=1.0, max_configurations=0)
    small = arm5dof.reachability_map(arm, step=0.5, voxel=5.0, max_configurations=None)
    assert small.total == arm5dof.workspace_grid(arm, 0.5).count


def test_stream_repr(arm):
    s = arm5dof.iter_workspace(arm, 10, degrees=True, chunk=1000)
    assert repr(s) == "<WorkspaceStream 20,580 configurations (7x21x7x5x4) in 21 chunks of 1,000>"


def test_map_progress_reports_every_configuration(arm):
    calls = []
    r = arm5dof.reachability_map(  # 35.7 M configurations: counted in 3 chunks
        arm, step=2, degrees=True, voxel=5.0, progress=lambda d, t: calls.append((d, t))
    )
    done, total = np.array(calls).T
    assert len(calls) >= 2 and (total == r.total).all() and done[-1] == r.total
    assert (np.diff(done) > 0).all()
    calls.clear()
    s = arm5dof.reachability_map(
        arm, samples=5_000_000, voxel=5.0, progress=lambda d, t: calls.append((d, t))
    )
    done, total = np.array(calls).T
    assert len(calls) >= 2 and done[-1] == total[-1] == s.total == 5_000_000
    assert (np.diff(done) > 0).all()


def test_map_progress_exception_stops_the_work(arm):
    def stop(done, total):
        raise KeyError("stop")

    with pytest.raises(KeyError, match="stop"):
        arm5dof.reachability_map(arm, step=2, degrees=True, voxel=5.0, progress=stop)
    calls = []

    def stop_second(done, total):
        calls.append(done)
        if len(calls) == 2:
            raise KeyError("stop")

    with pytest.raises(KeyError, match="stop"):
        arm5dof.reachability_map(arm, samples=20_000_000, voxel=5.0, progress=stop_second)
    assert len(calls) == 2  # the core driver stopped at the first chunk boundary after


@pytest.mark.parametrize("voxel", [0.0, -1.0, float("nan"), float("inf")])
def test_map_voxel_checked_for_grids_and_samples(arm, voxel):
    for kw in ({"step": 20, "degrees": True}, {"samples": 100}):
        with pytest.raises(arm5dof.InputError, match="voxel: expected a finite number > 0"):
            arm5dof.reachability_map(arm, voxel=voxel, **kw)


# --- issue 20: progress, the integer lattice, damaged files ---------------------------


@pytest.mark.parametrize("frames", [False, True])
def test_workspace_grid_progress(arm, frames, capsys):
    seen = []
    ws = arm5dof.workspace_grid(
        arm, 5, degrees=True, frames=frames, progress=lambda d, t: seen.append((d, t))
    )
    assert seen and seen[-1] == (ws.count, ws.count)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)
    arm5dof.workspace_grid(arm, 5, degrees=True, frames=frames, progress=True)
    assert "workspace_grid" in capsys.readouterr().err
    with pytest.raises(arm5dof.InputTypeError, match="progress"):
        arm5dof.workspace_grid(arm, 10, degrees=True, progress=1)
    with pytest.raises(arm5dof.InputTypeError, match="frames"):
        arm5dof.workspace_grid(arm, 10, degrees=True, frames=1)


def test_iter_workspace_progress_advances_with_the_chunks(arm, capsys):
    seen = []
    stream = arm5dof.iter_workspace(
        arm, 10, degrees=True, chunk=5000, progress=lambda d, t: seen.append((d, t))
    )
    starts = []
    for chunk in stream:
        starts.append(chunk.start)
        assert seen[-1] == (chunk.stop, stream.count)  # reported as each chunk arrives
    assert len(seen) == len(stream) == len(starts)
    for _ in arm5dof.iter_workspace(arm, 10, degrees=True, chunk=5000, progress=True):
        pass
    assert "iter_workspace" in capsys.readouterr().err
    with pytest.raises(arm5dof.InputTypeError, match="progress"):
        arm5dof.iter_workspace(arm, 10, degrees=True, progress="bar")


@pytest.mark.parametrize("kw", [{"step": 10, "degrees": True}, {"samples": 50_000}])
def test_reachability_map_progress_true(arm, kw, capsys):
    m = arm5dof.reachability_map(arm, voxel=5.0, progress=True, **kw)
    assert "reachability_map" in capsys.readouterr().err and m.total > 0


def test_maps_carry_their_integer_lattice(arm, tmp_path):
    m = arm5dof.reachability_map(arm, samples=20_000, voxel=2.2)  # refused by capability maps
    assert m.base.dtype == np.int64 and np.array_equal(m.origin, m.base * 2.2)
    pts = arm.position(np.asarray(_core.sample_configs(arm, 0, 20_000)))
    assert np.array_equal(m.voxel_index(pts), np.floor(pts * (1 / 2.2)).astype(np.int64) - m.base)
    m.save(tmp_path / "m.npz")
    back = arm5dof.ReachabilityMap.load(tmp_path / "m.npz")
    assert np.array_equal(back.base, m.base) and np.array_equal(back.counts, m.counts)
    # From an origin: it must be a lattice point.
    with pytest.raises(arm5dof.InputError, match="origin: expected a lattice point"):
        arm5dof.ReachabilityMap(m.counts, m.origin + 0.5, 2.2)
    with pytest.raises(arm5dof.InputError, match="base"):
        arm5dof.ReachabilityMap(m.counts, None, 2.2, base=[1.5, 0, 0])
    same = arm5dof.ReachabilityMap(m.counts, m.origin, 2.2)
    assert np.array_equal(same.base, m.base)


def test_damaged_reachability_files_are_one_clear_error(arm, tmp_path):
    m = arm5dof.reachability_map(arm, samples=2000, voxel=10.0, manipulability=True)
    m.save(tmp_path / "good.npz")
    with np.load(tmp_path / "good.npz") as z:
        good = {k: z[k] for k in z.files}
    cases = {
        "counts": (good["counts"].astype(np.float64), "entry 'counts': expected a 3-D"),
        "manipulability": (good["manipulability"][:1], "manipulability: expected floats"),
        "total": (np.float64(2.5), "entry 'total': expected one number"),
        "source": (np.zeros(2), "entry 'source': expected a string"),
        "voxel": (np.float64(-1.0), "voxel: expected a finite number > 0"),
    }
    for key, (value, match) in cases.items():
        path = tmp_path / f"{key}.npz"
        np.savez(path, **{**good, key: value})
        with pytest.raises(arm5dof.InputError, match=match) as e:
            arm5dof.ReachabilityMap.load(path)
        assert str(e.value).startswith(str(path))
    raw = (tmp_path / "good.npz").read_bytes()
    (tmp_path / "cut.npz").write_bytes(raw[: len(raw) - 40])
    with pytest.raises(arm5dof.InputError, match="cut.npz: "):
        arm5dof.ReachabilityMap.load(tmp_path / "cut.npz")


def no_work(done, total):
    raise AssertionError(f"work started ({done} of {total}) before the refusal")
