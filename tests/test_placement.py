"""Base placement: every claimed task verified by IK and FK from the chosen base."""

from __future__ import annotations

import math

import numpy as np
import pytest

import arm5dof
from arm5dof import _core
from arm5dof.capability import capability_map
from arm5dof.placement import base_placement


def world(base, t):
    return np.einsum("ij,njk->nik", base, t)


def reached_from(arm, base, q):
    """World tool poses of ``q`` with the arm's base at ``base``."""
    if hasattr(arm, "with_base"):
        return arm.with_base(base).fk(q)
    return world(base, arm.fk(q))


def check_claims(arm, cand, tasks, pose):
    assert cand.reached.any()
    q = cand.q[cand.reached]
    assert all(arm.within_limits(qi) for qi in q)
    t = reached_from(arm, cand.base, q)
    want = tasks[cand.reached]
    got_p = t[:, :3, 3]
    want_p = want[:, :3, 3] if pose else want
    assert np.abs(got_p - want_p).max() <= 1e-5
    if pose:
        cos = np.sum(t[:, :3, 2] * want[:, :3, 2], axis=1)
        assert np.arccos(np.clip(cos, -1, 1)).max() <= 1e-4
    assert cand.fraction == pytest.approx(cand.reached.mean())


@pytest.fixture(scope="module")
def setup():
    arm = arm5dof.paper_arm()
    cmap = capability_map(arm, voxel=5.0, samples=10**6, seed=2)
    # 12 samples of different tails (37 apart; tails are 32 long), joint 1 in
    # different strata.
    q = np.asarray(_core.sample_configs(arm, 0, 12 * 37, seed=9))[::37]
    true_base = np.array(
        [
            [math.cos(math.pi / 3), -math.sin(math.pi / 3), 0, 20.0],
            [math.sin(math.pi / 3), math.cos(math.pi / 3), 0, -30.0],
            [0, 0, 1, 0],
            [0, 0, 0, 1],
        ]
    )
    return arm, cmap, world(true_base, arm.fk(q)), true_base


def test_points_best_base_reaches_every_task(setup):
    arm, cmap, tasks, true_base = setup
    pts = tasks[:, :3, 3]
    out = base_placement(arm, pts, capability=cmap, region=((-50, 50), (-50, 50)), step=10)
    assert len(out) == 5
    assert [c.fraction for c in out] == sorted((c.fraction for c in out), reverse=True)
    best = out[0]
    assert best.fraction == 1.0
    for c in out:
        if c.reached.any():
            check_claims(arm, c, pts, pose=False)
    # A base far from every task reaches none, and claims none.
    far = base_placement(arm, pts, capability=cmap, region=((5000, 5000), (0, 0)), yaw=[0.0])
    assert far[0].fraction == 0.0 and np.isnan(far[0].q).all()
    assert "tasks verified" in repr(best)


def test_bad_tasks(setup):
    arm, cmap, _, _ = setup
    with pytest.raises(arm5dof.InputError, match="tasks"):
        base_placement(arm, np.zeros((3, 2)), capability=cmap)
    with pytest.raises(arm5dof.InputError, match="tasks"):
        base_placement(arm, np.full((1, 3), np.nan), capability=cmap)
    with pytest.raises(arm5dof.InputError, match="region"):
        base_placement(arm, np.zeros((1, 3)), capability=cmap, region=((1, 0), (0, 1)))


def test_poses_best_base_reaches_the_tasks(setup):
    arm, cmap, tasks, true_base = setup
    out = base_placement(
        arm, tasks, capability=cmap, region=((-50, 50), (-50, 50)), step=10, candidates=3
    )
    best = out[0]
    assert best.fraction >= 0.9
    for c in out:
        if c.reached.any():
            check_claims(arm, c, tasks, pose=True)
    assert np.allclose(best.base, true_base)


def test_plot_draws_tasks_in_the_best_base_frame(setup):
    import arm5dof.plot as P

    arm, cmap, tasks, true_base = setup
    out = base_placement(arm, tasks[:, :3, 3], capability=cmap, region=((20, 20), (-30, -30)))
    fig = P.capability(cmap, placement=out[:2], tasks=tasks)
    drawn = fig.axes[0].collections[0].get_offsets()
    local = np.linalg.solve(out[0].base, np.c_[tasks[:, :3, 3], np.ones(len(tasks))].T).T
    assert np.allclose(drawn, local[:, :2])


# --- issue 20 -------------------------------------------------------------------------


def test_defaults_work_on_the_paper_arm(setup):
    # Item 1: the default map's voxel (max(dims) / 40 = 6.15 mm) was refused, so
    # base_placement failed with its own defaults.
    arm, _, tasks, _ = setup
    out = base_placement(arm, tasks[:4, :3, 3], candidates=2, restarts=2)
    assert len(out) == 2 and out[0].fraction > 0


def _separated(out, radius, angle=math.pi):
    for i, a in enumerate(out):
        for b in out[:i]:
            d = np.hypot(*(a.base[:2, 3] - b.base[:2, 3]))
            ya = math.atan2(a.base[1, 0], a.base[0, 0])
            yb = math.atan2(b.base[1, 0], b.base[0, 0])
            turn = abs((ya - yb + math.pi) % (2 * math.pi) - math.pi)
            if d < radius and turn <= angle + 1e-12:
                return False
    return True


def test_candidates_are_distinct_places(setup):
    # Item 3: 4 of 5 candidates stood at one (x, y) with different yaws.
    arm, cmap, tasks, _ = setup
    pts = tasks[:4, :3, 3]
    kw = {"capability": cmap, "restarts": 2}
    everything = base_placement(arm, pts, min_distance=0, **kw)
    places = [tuple(c.base[:2, 3]) for c in everything]
    assert len(set(places)) < len(places)  # unsuppressed, yaws of one place crowd in
    out = base_placement(arm, pts, **kw)
    assert len(out) == 5 and len({tuple(c.base[:2, 3]) for c in out}) == 5
    assert _separated(out, cmap.voxel)
    wide = base_placement(arm, pts, min_distance=60, **kw)
    assert len(wide) == 5 and _separated(wide, 60)
    # min_yaw=0 with a huge radius: the best base of each of 5 yaws.
    yaws = base_placement(arm, pts, min_distance=1e9, min_yaw=0, **kw)
    assert len({round(math.atan2(c.base[1, 0], c.base[0, 0]), 9) for c in yaws}) == 5
    for c in out + wide:
        if c.reached.any():
            check_claims(arm, c, pts, pose=False)


@pytest.mark.parametrize(
    ("kw", "exc", "match"),
    [
        ({"yaw": []}, arm5dof.InputError, "yaw: expected at least one angle"),
        ({"yaw": [0.0, np.nan]}, arm5dof.InputError, r"yaw\[1\]: expected a finite angle"),
        ({"yaw": True}, arm5dof.InputTypeError, "yaw"),
        ({"yaw": ["a"]}, arm5dof.InputTypeError, "yaw"),
        ({"yaw": 0}, arm5dof.InputError, "yaw"),
        ({"z": np.nan}, arm5dof.InputError, "z: expected a finite number"),
        ({"z": "0"}, arm5dof.InputTypeError, "z: expected a number"),
        ({"step": True}, arm5dof.InputTypeError, "step"),
        ({"step": -1.0}, arm5dof.InputError, "step"),
        ({"region": ((0, np.inf), (0, 1))}, arm5dof.InputError, "region"),
        ({"region": 5}, arm5dof.InputError, "region"),
        ({"min_distance": -1.0}, arm5dof.InputError, "min_distance"),
        ({"min_yaw": 4.0}, arm5dof.InputError, "min_yaw"),
        ({"candidates": True}, arm5dof.InputTypeError, "candidates"),
        ({"tol": "a"}, arm5dof.InputTypeError, "tol"),
        ({"orientation_tol": 0.0}, arm5dof.InputError, "orientation_tol"),
        ({"capability": "map"}, arm5dof.InputTypeError, "capability"),
        ({"max_bases": 0}, arm5dof.InputError, "max_bases"),
    ],
)
def test_bad_arguments_are_named(setup, kw, exc, match):
    arm, cmap, tasks, _ = setup
    kw = {"capability": cmap, "region": ((-10, 10), (-10, 10)), "step": 10, **kw}
    with pytest.raises(exc, match=match):
        base_placement(arm, tasks, **kw)


def test_tasks_are_checked_as_ik_targets_and_named(setup):
    # Item 19: a non-rigid task was named "targets[0]", a last row [1, 0, 0, 1]
    # was accepted (and silently replaced).
    arm, cmap, tasks, _ = setup
    kw = {"capability": cmap, "region": ((-10, 10), (-10, 10)), "step": 10}
    sheared = tasks.copy()
    sheared[2, 0, 1] += 0.3
    with pytest.raises(arm5dof.InputError, match=r"tasks\[2\]: .*not a rotation"):
        base_placement(arm, sheared, **kw)
    bottom = tasks.copy()
    bottom[1, 3] = [1.0, 0.0, 0.0, 1.0]
    with pytest.raises(arm5dof.InputError, match=r"tasks\[1\]: .*last row \[0, 0, 0, 1\]"):
        base_placement(arm, bottom, **kw)
    nan = tasks.copy()
    nan[3, 1, 3] = np.nan
    with pytest.raises(arm5dof.InputError, match=r"tasks\[3, 1, 3\]: expected a finite number"):
        base_placement(arm, nan, **kw)
    with pytest.raises(arm5dof.InputError, match="at least one task"):
        base_placement(arm, np.zeros((0, 3)), **kw)
    with pytest.raises(arm5dof.InputTypeError, match="tasks"):
        base_placement(arm, [[True, False, True]], **kw)
    with pytest.raises(arm5dof.InputError, match=r"tasks: expected task poses \(N, 4, 4\) or"):
        base_placement(arm, np.zeros(3), **kw)


def test_progress(setup, capsys):
    arm, cmap, tasks, _ = setup
    kw = {"capability": cmap, "region": ((-20, 20), (-20, 20)), "step": 10, "candidates": 2}
    seen = []
    base_placement(arm, tasks, progress=lambda d, t: seen.append((d, t)), **kw)
    bases = 5 * 5 * 12
    assert seen[-1] == (bases + 2, bases + 2) and seen[0][0] <= bases
    base_placement(arm, tasks, progress=True, **kw)
    assert "base_placement" in capsys.readouterr().err
