"""Joint-space interpolation against SciPy and the paper's closed form, eq. (12)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import BPoly, CubicHermiteSpline, CubicSpline

import arm5dof
from arm5dof.paths import polyline, spiral_curve
from arm5dof.trajectories import (
    cartesian_deviation,
    compare_trajectories,
    follow_path,
    segment_durations,
    smooth_spline,
    stop_and_go,
)


@pytest.fixture
def knots(rng):
    q = np.cumsum(rng.normal(scale=0.3, size=(12, 4)), axis=0)
    t = np.concatenate([[0.5], 0.5 + np.cumsum(rng.uniform(0.4, 2.0, size=11))])
    return q, t


def dense_times(t_knots, k=200):
    """Times strictly inside every segment (avoids the one-sided knot values)."""
    u = (np.arange(k) + 0.5) / k
    return (t_knots[:-1, None] + np.diff(t_knots)[:, None] * u).ravel()


def test_layout_and_knots(knots):
    q, t = knots
    tr = stop_and_go(q, t, m=5)
    n_seg = len(q) - 1
    assert tr.t.shape == (n_seg * 4 + 1,)
    assert tr.q.shape == tr.qd.shape == tr.qdd.shape == (n_seg * 4 + 1, 4)
    np.testing.assert_array_equal(tr.knot_index, np.arange(len(q)) * 4)
    np.testing.assert_array_equal(tr.q[tr.knot_index], q)  # passes every knot
    np.testing.assert_array_equal(tr.t[tr.knot_index], t)
    np.testing.assert_array_equal(tr.qd[tr.knot_index], 0.0)  # stops at every knot
    # 3 interior samples per segment, equally spaced in time
    np.testing.assert_allclose(np.diff(tr.t[:5]), (t[1] - t[0]) / 4)
    assert tr.duration == pytest.approx(t[-1] - t[0])
    assert tr.kind == "stop-and-go cubic"
    # the paper's case: 145 knots, m = 5 -> 577 samples
    assert stop_and_go(np.zeros((145, 5))).t.size == 577


def test_equals_scipy_hermite_with_zero_slopes(knots):
    q, t = knots
    tr = stop_and_go(q, t, m=7)
    ref = CubicHermiteSpline(t, q, np.zeros_like(q), axis=0)
    np.testing.assert_allclose(tr.q, ref(tr.t), rtol=0, atol=1e-12)
    np.testing.assert_allclose(tr.qd, ref(tr.t, 1), rtol=0, atol=1e-11)
    inner = np.setdiff1d(np.arange(tr.t.size), tr.knot_index)
    np.testing.assert_allclose(tr.qdd[inner], ref(tr.t[inner], 2), rtol=0, atol=1e-10)
    tt = dense_times(t, 37)
    for k in range(3):
        np.testing.assert_allclose(tr.poly(tt, k) if k else tr.poly(tt), ref(tt, k), atol=1e-10)
    # at the velocity derivative of the PPoly too, knots are rests
    np.testing.assert_allclose(tr.poly.derivative()(t), 0.0, atol=1e-12)


def test_equals_closed_form_of_eq12(knots):
    q, t = knots
    tr = stop_and_go(q, t, m=5)
    for k in range(len(t) - 1):
        t0, tf = t[k], t[k + 1]
        M = np.array(
            [
                [1, t0, t0**2, t0**3],
                [0, 1, 2 * t0, 3 * t0**2],
                [1, tf, tf**2, tf**3],
                [0, 1, 2 * tf, 3 * tf**2],
            ]
        )
        ts = tr.t[4 * k : 4 * k + 5]
        for j in range(q.shape[1]):
            a = np.linalg.solve(M, [q[k, j], 0.0, q[k + 1, j], 0.0])  # eq. (12)
            np.testing.assert_allclose(
                tr.q[4 * k : 4 * k + 5, j], np.polyval(a[::-1], ts), atol=1e-9
            )
            vel = a[1] + 2 * a[2] * ts + 3 * a[3] * ts**2  # eq. (9)
            np.testing.assert_allclose(tr.qd[4 * k : 4 * k + 5, j], vel, atol=1e-8)


def test_default_times_and_single_joint():
    tr = stop_and_go([0.0, 1.0, 3.0], m=3)
    np.testing.assert_array_equal(tr.t_knots, [0, 1, 2])
    np.testing.assert_allclose(tr.q[:, 0], [0, 0.5, 1, 2, 3])


@pytest.mark.parametrize("profile", ["cubic", "quintic"])
def test_time_scaling_respects_limits(knots, profile):
    q, _ = knots
    vmax = np.array([0.5, 1.0, 2.0, 0.8])
    amax = np.array([1.0, 3.0, 0.7, 2.0])
    dur = segment_durations(q, vmax=vmax, amax=amax, profile=profile)
    tr = stop_and_go(q, vmax=vmax, amax=amax, profile=profile)
    np.testing.assert_allclose(np.diff(tr.t_knots), dur)
    assert tr.duration == pytest.approx(dur.sum())
    # Independent reference: SciPy Hermite / Bernstein polynomials with rests at knots.
    tk = tr.t_knots
    if profile == "cubic":
        ref = CubicHermiteSpline(tk, q, np.zeros_like(q), axis=0)
    else:
        ref = BPoly.from_derivatives(tk, np.stack([q, 0 * q, 0 * q], axis=1))
    tt = np.concatenate([dense_times(tk, 400), tk[:-1] + 1e-12, tk[1:] - 1e-12])
    v = np.abs(ref(tt, 1))
    a = np.abs(ref(tt, 2))
    np.testing.assert_allclose(tr.poly(tt), ref(tt), atol=1e-10)
    assert np.all(v <= vmax * (1 + 1e-9))
    assert np.all(a <= amax * (1 + 1e-6))
    # tight: every segment has a joint at (within sampling) its velocity or accel limit
    seg = np.searchsorted(tk, tt, side="right") - 1
    ratio = np.maximum(v / vmax, a / amax).max(axis=1)
    per_seg = np.array([ratio[seg == k].max() for k in range(len(tk) - 1)])
    assert np.all(per_seg > 0.999)
    # reported exact peaks agree with the dense maxima
    np.testing.assert_allclose(tr.peak_qd, v.max(axis=0), rtol=1e-4)
    np.testing.assert_allclose(tr.peak_qdd, a.max(axis=0), rtol=1e-4)


def test_peak_factors_closed_form():
    # cubic: 1.5 dq/T and 6 dq/T^2; quintic: 15/8 and 10/sqrt(3)
    d = segment_durations([[0.0], [2.0]], vmax=1.0, amax=np.inf)
    assert d[0] == pytest.approx(3.0)
    d = segment_durations([[0.0], [2.0]], vmax=np.inf, amax=3.0)
    assert d[0] == pytest.approx(2.0)
    d = segment_durations([[0.0], [2.0]], vmax=1.0, amax=np.inf, profile="quintic")
    assert d[0] == pytest.approx(3.75)
    d = segment_durations([[0.0], [2.0]], vmax=np.inf, amax=1.0, profile="quintic")
    assert d[0] == pytest.approx(np.sqrt(20 / np.sqrt(3)))


def test_quintic_rests_and_smoothness(knots):
    q, t = knots
    tr = stop_and_go(q, t, profile="quintic", m=4)
    np.testing.assert_array_equal(tr.q[tr.knot_index], q)
    np.testing.assert_allclose(tr.poly.derivative(1)(t), 0, atol=1e-12)
    np.testing.assert_allclose(tr.poly.derivative(2)(t), 0, atol=1e-9)
    np.testing.assert_allclose(tr.qdd[tr.knot_index], 0, atol=1e-9)
    ref = BPoly.from_derivatives(t, np.stack([q, 0 * q, 0 * q], axis=1))
    np.testing.assert_allclose(tr.q, ref(tr.t), atol=1e-10)


def test_smooth_spline_is_c2_and_clamped(knots):
    q, t = knots
    tr = smooth_spline(q, t, m=5)
    ref = CubicSpline(t, q, axis=0, bc_type="clamped")
    np.testing.assert_allclose(tr.q, ref(tr.t), atol=1e-12)
    np.testing.assert_array_equal(tr.q[tr.knot_index], q)
    # rest at both ends, continuous velocity and acceleration at interior knots
    np.testing.assert_allclose(tr.qd[[0, -1]], 0.0, atol=1e-12)
    eps = 1e-7
    for k in (1, 2):
        left = tr.poly(t[1:-1] - eps, k)
        right = tr.poly(t[1:-1] + eps, k)
        np.testing.assert_allclose(left, right, atol=1e-4)
    # velocities at interior knots are not zero: the arm does not stop
    assert np.all(np.abs(tr.poly(t[1:-1], 1)).max(axis=1) > 1e-6)


def test_at_no_extrapolation(knots):
    q, t = knots
    for tr in (stop_and_go(q, t), smooth_spline(q, t)):
        qq, qd, qdd = tr.at([t[0] - 1.0, t[0], t[-1]])
        assert np.all(np.isnan(qq[0])) and np.all(np.isnan(qd[0]))
        np.testing.assert_allclose(qq[1:], q[[0, -1]], atol=1e-12)


def test_smooth_spline_time_scaled_respects_limits(knots):
    q, _ = knots
    vmax, amax = 0.7, 1.3
    tr = smooth_spline(q, vmax=vmax, amax=amax)
    tt = np.concatenate([dense_times(tr.t_knots, 400), tr.t_knots])
    v = np.abs(tr.poly(tt, 1))
    a = np.abs(tr.poly(tt, 2))
    assert v.max() <= vmax * (1 + 1e-9) and a.max() <= amax * (1 + 1e-9)
    assert max(v.max() / vmax, a.max() / amax) > 0.999  # tight
    np.testing.assert_allclose(tr.peak_qd, v.max(axis=0), rtol=1e-4, atol=1e-12)


def test_compare_smooth_knots():
    t = np.linspace(0, 2 * np.pi, 40)
    q = np.stack([np.sin(t), 0.5 * np.cos(t)], axis=1)
    kw = dict(vmax=1.0, amax=2.0)
    rows = compare_trajectories(
        stop_and_go(q, **kw), stop_and_go(q, profile="quintic", **kw), smooth_spline(q, **kw)
    )
    cubic, quintic, spline = rows
    assert cubic["stops"] == quintic["stops"] == 38 and spline["stops"] == 0
    assert cubic["max_accel_jump"] > 0.5
    assert quintic["max_accel_jump"] < 1e-9 and spline["max_accel_jump"] < 1e-9
    # no stops: much faster along a smooth path, and less effort
    assert spline["duration"] < 0.5 * cubic["duration"]
    assert spline["effort"] < cubic["effort"]


@pytest.mark.parametrize(
    "call",
    [
        lambda: stop_and_go(np.zeros((1, 3))),
        lambda: stop_and_go([[0.0], [np.nan]]),
        lambda: stop_and_go(np.zeros((3, 2)), [0, 2, 1]),
        lambda: stop_and_go(np.zeros((3, 2)), [0, 1]),
        lambda: stop_and_go(np.zeros((3, 2)), m=1),
        lambda: stop_and_go(np.zeros((3, 2)), profile="septic"),
        lambda: stop_and_go(np.zeros((3, 2)), [0, 1, 2], vmax=1),
        lambda: segment_durations(np.zeros((3, 2)), vmax=[1, 2, 3], amax=1),
        lambda: segment_durations(np.zeros((3, 2)), vmax=-1, amax=1),
    ],
)
def test_bad_input(call):
    with pytest.raises(arm5dof.InputError):
        call()


def test_cartesian_deviation_against_brute_force(paper, rng):
    qk = rng.uniform(paper.lower, paper.upper, size=(6, 5))
    qk = qk[np.argsort(qk[:, 0])]
    pk = paper.position(qk)
    tr = stop_and_go(qk, m=9)
    dev = cartesian_deviation(paper, tr, polyline(pk), np.arange(6.0))
    np.testing.assert_allclose(dev[tr.knot_index], 0.0, atol=1e-9)
    # brute force: distance to a fine sampling of each segment's straight chord
    p = paper.position(tr.q)
    for i in range(tr.t.size):
        k = min(i // 8, 4)
        u = np.linspace(0, 1, 20001)[:, None]
        chord = (1 - u) * pk[k] + u * pk[k + 1]
        want = np.min(np.linalg.norm(chord - p[i], axis=1))
        if i % 8 == 0 and 0 < i < tr.t.size - 1:
            continue  # knots: checked above
        assert dev[i] == pytest.approx(want, abs=1e-3)
    assert dev.max() > 1.0  # joint-space lines are not Cartesian lines


def test_follow_path_tolerance_inserts_knots(paper):
    s = np.linspace(0.0, 2.0, 37)
    plan = follow_path(paper, spiral_curve(), s, q0=paper.qmid, tolerance=0.05)
    assert plan.max_deviation_before > 0.05
    assert plan.max_deviation_after <= 0.05
    assert plan.inserted == plan.s_knots.size - 37 > 0
    assert np.all(np.isin(s, plan.s_knots))
    assert np.all(np.diff(plan.s_knots) > 0)
    assert np.all(plan.success)
    np.testing.assert_allclose(paper.position(plan.q_knots), plan.targets, atol=1e-3)
    np.testing.assert_allclose(plan.targets, spiral_curve()(plan.s_knots))
    assert np.all(paper.within_limits(plan.trajectory.q))
    assert plan.deviation.max() == pytest.approx(plan.max_deviation_after)


def test_trajectory_is_read_only(knots):
    tr = stop_and_go(knots[0])
    with pytest.raises(ValueError):
        tr.q[0, 0] = 1.0
    with pytest.raises(AttributeError):
        tr.m = 3  # frozen dataclass


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        ({"tolerance": "a"}, arm5dof.InputTypeError, "tolerance: expected a number"),
        ({"tolerance": True}, arm5dof.InputTypeError, "tolerance: expected a number"),
        ({"max_rounds": 1.5}, arm5dof.InputTypeError, "max_rounds: expected an integer"),
        ({"max_knots": 1}, arm5dof.InputError, "max_knots: expected an integer >= 2"),
    ],
)
def test_follow_path_checks_its_scalars(paper, kwargs, exc, match):
    with pytest.raises(exc, match=match):
        follow_path(paper, spiral_curve(), np.linspace(0, 1, 5), **kwargs)


def test_knots_and_times_of_the_wrong_type_are_type_errors():
    with pytest.raises(arm5dof.InputTypeError, match="q_knots: expected real numbers"):
        stop_and_go([["0", "1"], ["1", "2"]])
    with pytest.raises(arm5dof.InputError, match=r"q_knots\[1, 0\]: expected a finite number"):
        stop_and_go([[0.0, 1.0], [np.nan, 2.0]])
