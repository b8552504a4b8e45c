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
