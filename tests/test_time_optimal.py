"""Time-optimal and jerk-limited trajectories: limits on dense samples, SciPy, toppra, Ruckig."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from scipy.interpolate import CubicSpline, PchipInterpolator

import arm5dof
from arm5dof.paper import default_limits
from arm5dof.trajectories import (
    geometric_path,
    jerk_limited,
    ruckig_available,
    stop_and_go,
    time_optimal,
)

from helpers import make_random_arm

REL = 1e-9
values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, 1e308, -1e308, 5e-324, 1e-300, 1.0]),
)
needs_ruckig = pytest.mark.skipif(not ruckig_available(), reason="ruckig is not installed")


@pytest.fixture(scope="module")
def spiral_knots():
    arm = arm5dof.paper_arm()
    ik = arm.ik_path(arm5dof.spiral(), q0=arm.qmid)
    v, a = default_limits(arm)
    return arm, np.asarray(ik.q), v, a


def random_walk(rng, arm, count):
    """Knots of a random walk inside the arm's limits, a tenth of the range per step,
    with some knots on a limit."""
    lo, hi = np.asarray(arm.lower), np.asarray(arm.upper)
    q = [rng.uniform(lo, hi)]
    for _ in range(count - 1):
        q.append(np.clip(q[-1] + rng.normal(scale=0.1 * (hi - lo)), lo, hi))
    return np.array(q)


def dense(tr, per_segment=64):
    """Times on every knot segment (>= 50 each), plus every breakpoint of tr.poly."""
    tk = tr.t_knots
    u = np.linspace(0.0, 1.0, per_segment + 1)
    t = (tk[:-1, None] + np.diff(tk)[:, None] * u).ravel()
    return np.unique(np.concatenate([t, tr.poly.x]))


def assert_runnable(tr, q, vmax, amax, lower=None, upper=None, jmax=None, knot_tol=1e-9):
    t = dense(tr)
    p = tr.poly
    qs, qd, qdd = p(t), p.derivative(1)(t), p.derivative(2)(t)
    # one-sided values at the breakpoints: also just before each one
    left = np.clip(p.x[1:] - 1e-12 * max(tr.duration, 1.0), p.x[0], None)
    qdd = np.concatenate([qdd, p.derivative(2)(left)])
    assert np.all(np.abs(qd) <= vmax * (1 + REL)), np.max(np.abs(qd) / vmax)
    assert np.all(np.abs(qdd) <= amax * (1 + REL)), np.max(np.abs(qdd) / amax)
    if jmax is not None:
        mid = 0.5 * (p.x[:-1] + p.x[1:])
        jerk = p.derivative(3)(np.concatenate([t[:-1] + 0.5 * np.diff(t), mid]))
        assert np.all(np.abs(jerk) <= jmax * (1 + REL)), np.max(np.abs(jerk) / jmax)
    if lower is not None:
        assert np.all(qs >= lower - 1e-9) and np.all(qs <= upper + 1e-9)
    # every knot passed, at the knot times and in the samples
    np.testing.assert_allclose(p(tr.t_knots), q, rtol=0, atol=knot_tol)
    np.testing.assert_array_equal(tr.q[tr.knot_index], q)
    # at rest at both ends; the exact peaks bound the samples and are reached
    np.testing.assert_allclose(p.derivative(1)(tr.t_knots[[0, -1]]), 0.0, atol=1e-9)
    assert np.all(np.abs(qd).max(axis=0) <= tr.peak_qd * (1 + 1e-9) + 1e-12)
    assert np.all(np.abs(qd).max(axis=0) >= tr.peak_qd * (1 - 1e-2) - 1e-12)
    # the samples are the polynomial's
    np.testing.assert_allclose(tr.qd, p.derivative(1)(tr.t), rtol=1e-12, atol=1e-12)


def test_geometric_path_is_scipys_pchip_and_stays_in_the_box(rng):
    q = np.cumsum(rng.normal(size=(30, 4)), axis=0)
    q[10] = q[9] + [1, -1, 0, 0]  # a joint at rest on one segment
    vmax = np.array([1.0, 2.0, 0.5, 3.0])
    s, path = geometric_path(q, vmax=vmax, path="pchip")
    ds = np.linalg.norm(np.diff(q, axis=0) / vmax, axis=1)
    np.testing.assert_allclose(s, np.concatenate([[0.0], np.cumsum(ds)]), rtol=1e-14)
    ref = PchipInterpolator(s, q, axis=0)
    ss = np.linspace(0, s[-1], 5001)
    for order in (0, 1, 2):
        np.testing.assert_allclose(path(ss, order), ref(ss, order), rtol=1e-9, atol=1e-9)
    # monotone on every segment: inside the box of its two knots
    u = np.linspace(0, 1, 101)
    for k in range(len(s) - 1):
        seg = path(s[k] + (s[k + 1] - s[k]) * u)
        lo, hi = np.minimum(q[k], q[k + 1]), np.maximum(q[k], q[k + 1])
        assert np.all(seg >= lo - 1e-12) and np.all(seg <= hi + 1e-12)


def test_spline_path_is_scipys_spline_except_where_it_would_leave_the_limits(rng):
    q = np.cumsum(rng.normal(size=(40, 3)), axis=0)
    vmax = np.array([1.0, 2.0, 0.5])
    s, path = geometric_path(q, vmax=vmax)  # unbounded: the natural C2 spline
    ref = CubicSpline(s, q, axis=0, bc_type="natural")
    ss = np.linspace(0, s[-1], 4001)
    for order in (0, 1, 2):
        np.testing.assert_allclose(path(ss, order), ref(ss, order), rtol=1e-8, atol=1e-8)
    # limits through some knots: the spline would overshoot them
    lower, upper = q.min(axis=0), q.max(axis=0)
    assert np.any(ref(ss) < lower) or np.any(ref(ss) > upper)
    s2, bounded = geometric_path(q, vmax=vmax, lower=lower, upper=upper)
    np.testing.assert_array_equal(s2, s)
    dense_q = bounded(np.linspace(0, s[-1], 100 * len(s)))
    assert np.all(dense_q >= lower - 1e-12) and np.all(dense_q <= upper + 1e-12)
    # every knot slope is the spline's or PCHIP's, and most are the spline's
    d, d_sp, d_pc = bounded(s, 1), ref(s, 1), PchipInterpolator(s, q, axis=0)(s, 1)
    spline_like = np.isclose(d, d_sp, rtol=1e-9, atol=1e-12)
    assert np.all(spline_like | np.isclose(d, d_pc, rtol=1e-9, atol=1e-12))
    assert spline_like.mean() > 0.7


def test_spiral_is_runnable_and_much_faster_than_stop_and_go(spiral_knots):
    arm, q, v, a = spiral_knots
    tr = time_optimal(q, vmax=v, amax=a, arm=arm)
    assert tr.kind == "time-optimal (spline path, TOPP-RA)"
    assert_runnable(tr, q, v, a, arm.lower, arm.upper)
    assert np.count_nonzero(~np.asarray(arm.within_limits(tr.q, tol=1e-9))) == 0
    sg = stop_and_go(q, vmax=v, amax=a)
    assert tr.duration < 0.3 * sg.duration
    # q(t) is the geometric path: at the knots and along it
    s, path = geometric_path(q, vmax=v, arm=arm)
    np.testing.assert_allclose(tr.at(tr.t_knots)[0], path(s), atol=1e-9)
    pchip = time_optimal(q, vmax=v, amax=a, arm=arm, path="pchip")
    assert_runnable(pchip, q, v, a, arm.lower, arm.upper)
    assert tr.duration < pchip.duration


@pytest.mark.parametrize("seed", range(10))
def test_random_arms_are_runnable(seed):
    rng = np.random.default_rng(seed)
    arm, _ = make_random_arm(rng, int(rng.integers(2, 7)))
    q = random_walk(rng, arm, int(rng.integers(2, 25)))
    v = rng.uniform(0.2, 3.0, arm.dof)
    a = rng.uniform(0.2, 8.0, arm.dof)
    shape = ("spline", "pchip")[seed % 2]
    tr = time_optimal(q, vmax=v, amax=a, arm=arm, per_segment=int(rng.integers(1, 20)), path=shape)
    assert_runnable(tr, q, v, a, arm.lower, arm.upper)
    # every joint needs at least |dq| / vmax on every segment
    seg = np.diff(tr.t_knots)
    assert np.all(seg >= np.max(np.abs(np.diff(q, axis=0)) / v, axis=1) * (1 - 1e-9))


def test_straight_line_is_the_bang_bang_optimum():
    # two knots: a line; the optimum is a trapezoid in velocity, D / v + v / a
    tr = time_optimal([[0.0, 0.0], [3.0, 1.5]], vmax=[1.0, 1.0], amax=[2.0, 2.0], per_segment=200)
    assert tr.duration == pytest.approx(3.0 / 1.0 + 1.0 / 2.0, rel=1e-3)


# --- like-for-like against TOPP-RA (toppra from PyPI), on the same path and grid ---


def toppra_duration(q, vmax, amax, per_segment, arm):
    ta = pytest.importorskip("toppra", reason="toppra is not installed")
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    s, path = geometric_path(q, vmax=vmax, arm=arm)

    class Path(ta.interpolator.AbstractGeometricPath):
        def __call__(self, ss, order=0):
            return path(np.clip(ss, s[0], s[-1]), order)

        @property
        def dof(self):
            return q.shape[1]

        @property
        def path_interval(self):
            return np.array([s[0], s[-1]])

    grid = np.concatenate(
        [s[k] + (s[k + 1] - s[k]) * np.arange(per_segment) / per_segment for k in range(len(s) - 1)]
        + [s[-1:]]
    )
    cons = [
        constraint.JointVelocityConstraint(np.stack([-vmax, vmax], axis=1)),
        constraint.JointAccelerationConstraint(np.stack([-amax, amax], axis=1)),
    ]
    inst = algo.TOPPRA(cons, Path(), gridpoints=grid, parametrizer="ParametrizeConstAccel")
    traj = inst.compute_trajectory(0, 0)
    assert traj is not None
    return traj.duration


def test_spiral_duration_matches_toppra(spiral_knots):
    arm, q, v, a = spiral_knots
    ours = time_optimal(q, vmax=v, amax=a, arm=arm, per_segment=16)
    ref = toppra_duration(q, v, a, 16, arm)
    assert ours.duration == pytest.approx(ref, rel=0.02)


def test_random_durations_match_toppra():
    pytest.importorskip("toppra", reason="toppra is not installed")
    ratios = []
    for seed in range(50):
        rng = np.random.default_rng(1000 + seed)
        arm, _ = make_random_arm(rng, int(rng.integers(2, 7)))
        q = random_walk(rng, arm, int(rng.integers(3, 20)))
        v = rng.uniform(0.2, 3.0, arm.dof)
        a = rng.uniform(0.2, 8.0, arm.dof)
        ours = time_optimal(q, vmax=v, amax=a, arm=arm).duration
        ratios.append(ours / toppra_duration(q, v, a, 32, arm))
    ratios = np.array(ratios)
    assert np.all(np.abs(ratios - 1) <= 0.02), ratios


# --- jerk-limited (Ruckig) ---


@needs_ruckig
@pytest.mark.parametrize("through", [False, True])
def test_jerk_limited_spiral(spiral_knots, through):
    arm, q, v, a = spiral_knots
    j = 5 * a
    tr = jerk_limited(q[:40], vmax=v, amax=a, jmax=j, arm=arm, through=through)
    # through the knots, Ruckig meets a target state with speed to its precision, 1e-8
    tol = 1e-8 if through else 1e-9
    assert_runnable(tr, q[:40], v, a, arm.lower, arm.upper, jmax=j, knot_tol=tol)
    # acceleration continuous: zero at every knot
    np.testing.assert_allclose(tr.poly.derivative(2)(tr.t_knots), 0.0, atol=1e-9)
    knot_v = tr.poly.derivative(1)(tr.t_knots)
    if not through:
        np.testing.assert_allclose(knot_v, 0.0, atol=1e-9)
    else:
        assert np.count_nonzero(np.abs(knot_v).max(axis=1) > 1e-6) > 10
        stop = jerk_limited(q[:40], vmax=v, amax=a, jmax=j, arm=arm)
        assert tr.duration < 0.8 * stop.duration


@needs_ruckig
def test_jerk_limited_is_ruckigs_trajectory(rng):
    import ruckig

    q = np.cumsum(rng.normal(size=(4, 3)), axis=0)
    v, a, j = np.array([1.0, 2.0, 1.5]), np.array([2.0, 3.0, 1.0]), np.array([5.0, 9.0, 4.0])
    tr = jerk_limited(q, vmax=v, amax=a, jmax=j)
    assert_runnable(tr, q, v, a, jmax=j)
    inp = ruckig.InputParameter(3)
    inp.current_position, inp.target_position = q[1].tolist(), q[2].tolist()
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = v.tolist(), a.tolist(), j.tolist()
    ref = ruckig.Trajectory(3)
    ruckig.Ruckig(3).calculate(inp, ref)
    assert tr.t_knots[2] - tr.t_knots[1] == pytest.approx(ref.duration, rel=1e-12)
    for tau in np.linspace(0, ref.duration, 37):
        p, vel, acc = ref.at_time(tau)
        got = tr.at(tr.t_knots[1] + tau)
        np.testing.assert_allclose(got[0], p, atol=1e-9)
        np.testing.assert_allclose(got[1], vel, atol=1e-9)
        np.testing.assert_allclose(got[2], acc, atol=1e-9)


@needs_ruckig
def test_time_optimal_with_jmax_is_jerk_limited_through_the_knots(spiral_knots):
    arm, q, v, a = spiral_knots
    tr = time_optimal(q[:20], vmax=v, amax=a, jmax=5 * a, arm=arm)
    assert tr.kind == "jerk-limited through knots (Ruckig)"


@needs_ruckig
@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        # issue 20, item 19: ruckig.RuckigError escaped for jmax=1e-300
        ({"jmax": 1e-300}, arm5dof.InputError, r"jmax: expected positive limits in \[1e-100"),
        ({"jmax": [1.0, -1.0]}, arm5dof.InputError, r"jmax\[1\] = -1"),
        ({"jmax": "a"}, arm5dof.InputTypeError, "jmax: expected real numbers"),
        ({"vmax": 1e-300}, arm5dof.InputError, "vmax: expected positive limits"),
        ({"amax": 1e300}, arm5dof.InputError, "amax: expected positive limits"),
        # in range, but beyond Ruckig's precision: a clear error naming the segment
        ({"jmax": 1e-30}, arm5dof.InputError, r"segment 0 \(knots 0 and 1\): Ruckig finds no"),
        ({"through": "yes"}, arm5dof.InputTypeError, "through: expected True or False"),
    ],
)
def test_jerk_limited_bad_limits_are_input_errors(kwargs, exc, match):
    args = {"vmax": 1.0, "amax": 2.0, "jmax": 5.0, "through": True, **kwargs}
    with pytest.raises(exc, match=match):
        jerk_limited([[0.0, 0.0], [1.0, 0.5], [0.3, 1.0]], **args)


@needs_ruckig
def test_jerk_limited_reports_progress_per_segment():
    seen = []
    q = [[0.0, 0.0], [1.0, 0.5], [0.3, 1.0], [0.0, 0.2]]
    jerk_limited(q, vmax=1, amax=2, jmax=5, through=True, progress=lambda d, t: seen.append((d, t)))
    assert seen == [(k, 6) for k in range(1, 7)]


def test_time_optimal_reports_progress_and_stops_on_its_error():
    rng = np.random.default_rng(1)
    q = np.cumsum(rng.uniform(-0.1, 0.1, (200, 3)), axis=0)
    seen = []
    got = time_optimal(q, vmax=1, amax=2, progress=lambda d, t: seen.append((d, t)))
    want = time_optimal(q, vmax=1, amax=2)
    np.testing.assert_array_equal(got.q, want.q)
    assert seen and seen[-1][0] == seen[-1][1] >= 3 * 199 * 32

    def stop(done, total):
        raise RuntimeError("enough")

    with pytest.raises(RuntimeError, match="enough"):
        time_optimal(q, vmax=1, amax=2, progress=stop)


def test_jerk_without_ruckig_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "ruckig", None)
    with pytest.raises(ImportError, match=r"arm5dof\[jerk\]"):
        jerk_limited([[0.0], [1.0]], vmax=1, amax=1, jmax=1)
    assert not ruckig_available()


# --- bad input ---


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"vmax": 0.0}, "vmax"),
        ({"vmax": np.inf}, "vmax"),
        ({"amax": [1.0, np.nan]}, "amax"),
        ({"amax": [1.0, 1.0, 1.0]}, "amax"),
        ({"per_segment": 0}, "per_segment"),
        ({"lower": [0.0, 0.0], "upper": [0.5, 5.0]}, "outside the joint limits"),
        ({"m": 1}, "m"),
        ({"path": "akima"}, "path"),
        # issue 20, item 19: the argument named, in the user's words
        ({"lower": [0.0, 0.0, 0.0]}, r"lower: expected a number or shape \(2,\)"),
        ({"upper": [[1.0, 1.0]]}, r"upper: expected a number or shape \(2,\)"),
        (
            {"lower": [1.047, 0.0], "upper": [0.0, 5.0]},
            r"lower\[0\] = 1.047 > upper\[0\] = 0: the joint limits are inverted",
        ),
        ({"vmax": [1.0, 1e101]}, r"vmax: expected positive limits in \[1e-100, 1e\+?100\]"),
    ],
)
def test_bad_input_names_the_argument(kwargs, match):
    args = {"vmax": 1.0, "amax": 1.0, **kwargs}
    with pytest.raises(arm5dof.InputError, match=match):
        time_optimal([[0.0, 0.0], [1.0, 2.0], [0.2, 1.0]], **args)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"per_segment": True}, "per_segment: expected an integer >= 1, got True"),
        ({"per_segment": 2.5}, "per_segment: expected an integer"),
        ({"vmax": "a"}, "vmax: expected real numbers, got an array of strings"),
        ({"amax": True}, "amax: expected real numbers, got an array of booleans"),
        ({"lower": ["0", "0"]}, "lower: expected real numbers"),
        ({"m": True}, "m: expected an integer"),
    ],
)
def test_values_of_the_wrong_type_are_type_errors(kwargs, match):
    args = {"vmax": 1.0, "amax": 1.0, **kwargs}
    with pytest.raises(arm5dof.InputTypeError, match=match):
        time_optimal([[0.0, 0.0], [1.0, 2.0], [0.2, 1.0]], **args)
    with pytest.raises(arm5dof.InputTypeError, match="q_knots: expected real numbers"):
        time_optimal([[True, False], [False, True]], vmax=1.0, amax=1.0)


def test_bad_knots_are_input_errors():
    with pytest.raises(arm5dof.InputError, match="equal"):
        time_optimal([[0.0, 1.0], [0.0, 1.0]], vmax=1, amax=1)
    with pytest.raises(arm5dof.InputError, match="q_knots"):
        time_optimal([[0.0, np.nan], [0.0, 1.0]], vmax=1, amax=1)
    with pytest.raises(arm5dof.InputError, match="q_knots"):
        time_optimal([[0.0, 1.0]], vmax=1, amax=1)
    arm = arm5dof.paper_arm()
    with pytest.raises(arm5dof.InputError, match="arm= or lower"):
        time_optimal(np.tile(arm.qmid, (2, 1)), vmax=1, amax=1, arm=arm, lower=arm.lower)


def test_profiles_plot_shows_jerk(spiral_knots):
    import arm5dof.plot as P

    arm, q, v, a = spiral_knots
    tr = time_optimal(q[:10], vmax=v, amax=a, arm=arm)
    assert P.profiles is P.joint_profiles  # the name the trajectory API uses
    fig = P.profiles(arm, tr, vmax=v, amax=a, jmax=10 * a, degrees=False)
    axs = fig.get_axes()
    assert len(axs) == 3 * arm.dof
    assert "/s³" in axs[2].get_ylabel()
    # the drawn velocity of joint 1 is the polynomial's
    x, y = axs[0].get_lines()[0].get_data()
    ok = np.isfinite(x)
    np.testing.assert_allclose(y[ok], tr.poly.derivative(1)(x[ok])[:, 0], atol=1e-12)
    # the jerk limit lines sit at +-jmax
    limits = [ln.get_ydata()[0] for ln in axs[2].get_lines()[1:]]
    np.testing.assert_allclose(sorted(limits), [-10 * a[0], 10 * a[0]])


# --- every trajectory type on the same dense sampling; malformed input never panics ---


@pytest.mark.parametrize("profile", ["cubic", "quintic"])
def test_stop_and_go_is_runnable(spiral_knots, profile):
    arm, q, v, a = spiral_knots
    tr = stop_and_go(q, vmax=v, amax=a, profile=profile)
    assert_runnable(tr, q, v, a, arm.lower, arm.upper)


def test_c2_spline_keeps_the_rates_but_leaves_the_limits(spiral_knots):
    # the explicitly unconstrained one: within vmax/amax, not within the joint limits
    arm, q, v, a = spiral_knots
    tr = arm5dof.smooth_spline(q, vmax=v, amax=a)
    with pytest.raises(AssertionError):
        assert_runnable(tr, q, v, a, arm.lower, arm.upper)
    assert_runnable(tr, q, v, a)


@settings(max_examples=150, deadline=None)
@given(
    q=hnp.arrays(np.float64, st.sampled_from([(2, 1), (3, 2), (5, 3)]), elements=values),
    lim=st.sampled_from([1e-300, 1e-9, 1.0, 1e300]),
    spacing=st.sampled_from([1e-300, 1e-12, 1.0]),
)
def test_extreme_input_is_a_result_or_an_input_error(q, lim, spacing):
    with np.errstate(all="ignore"):
        increasing = np.cumsum(np.abs(q) * spacing + spacing, axis=0)
    for knots in (q, increasing):
        try:
            tr = time_optimal(knots, vmax=lim, amax=lim)
        except arm5dof.InputError:
            continue
        assert np.all(np.isfinite(tr.t)) and np.all(np.isfinite(tr.q))
        assert np.all(tr.peak_qd <= lim * (1 + 1e-9)) and np.all(tr.peak_qdd <= lim * (1 + 1e-9))


def test_a_grid_too_coarse_to_leave_a_stop_is_refined():
    # on one step per segment the greedy pass stops this path at a grid point it
    # cannot leave (s' = 0 at both ends of a step); the grid is refined instead
    rng = np.random.default_rng(1010)
    arm, _ = make_random_arm(rng, int(rng.integers(2, 7)))
    q = random_walk(rng, arm, int(rng.integers(3, 20)))
    v = rng.uniform(0.2, 3.0, arm.dof)
    tr = time_optimal(q, vmax=v, amax=1.0, arm=arm, per_segment=1, path="pchip")
    assert np.isfinite(tr.duration)
    assert_runnable(tr, q, v, np.ones(arm.dof), arm.lower, arm.upper)
