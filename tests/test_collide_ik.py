"""Collision-free IK: ``scene=`` and ``self_collision=`` on ``ik``, ``ik_batch``,
``ik_path`` and ``ik_solutions``.

Every solution claimed with a check is checked again here: by ``arm.in_collision``
and, on the Panda of example-robot-data (convex hulls, its SRDF, a table
half-space and a box), by coal over the same pairs. A target whose every
solution collides is reported as ``"in_collision"``; a first attempt that
converges into an obstacle does not end the solve; without a check the answers
are bit for bit those of a call without the arguments.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

import arm5dof
from arm5dof import Scene


def paper_capsules() -> arm5dof.Arm:
    return arm5dof.paper_arm().with_collision(radius=2.0)


def paper_table() -> Scene:
    """The paper arm (mm) beside a table: a top 20 mm below the base and a plate."""
    return Scene().add_halfspace([0, 0, 1], -20.0).add_box([100, 60, 10], [60, -80, -5])


def free_configurations(arm, scene, count, seed, *, self_collision=True):
    """``count`` random configurations inside the limits that collide with nothing."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(arm.lower, arm.upper, (20 * count, arm.dof))
    free = ~arm.in_collision(q, scene, self_collision=self_collision)
    assert free.sum() >= count
    return q[free][:count]


def same_batch(a, b):
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.success, b.success)
    np.testing.assert_array_equal(a.iterations, b.iterations)
    np.testing.assert_array_equal(a.restarts, b.restarts)
    assert a.reason == b.reason


# --- the paper arm with capsule links ------------------------------------------------


@pytest.fixture(scope="module")
def paper_case():
    arm, scene = paper_capsules(), paper_table()
    q = free_configurations(arm, scene, 150, seed=5)
    return arm, scene, arm.position(q)


def test_paper_arm_solutions_are_collision_free_and_batches_equal_single_calls(paper_case):
    arm, scene, targets = paper_case
    plain = arm.ik_batch(targets)
    # the check has teeth: some of the unchecked solutions hit the table or the plate
    hit = plain.success & arm.in_collision(plain.q, scene)
    assert hit.any()
    checked = arm.ik_batch(targets, scene=scene, self_collision=True)
    ok = checked.success
    assert not arm.in_collision(checked.q[ok], scene).any()
    assert ok.mean() >= 0.95
    # failures are honest: a colliding solution is reported as such
    for k in np.flatnonzero(~ok):
        if checked.reason[k] == "in_collision":
            assert arm.in_collision(checked.q[k], scene)
            assert checked.position_error[k] <= 1e-9
    # targets whose unchecked solution was free are solved as before
    free = plain.success & ~arm.in_collision(plain.q, scene)
    np.testing.assert_array_equal(checked.q[free], plain.q[free])
    for k in range(0, len(targets), 17):
        one = arm.ik(targets[k], scene=scene, self_collision=True)
        np.testing.assert_array_equal(one.q, checked.q[k])
        assert (one.reason, one.restarts) == (checked.reason[k], checked.restarts[k])


def test_no_check_is_bit_equal_to_no_arguments(paper_case):
    arm, _, targets = paper_case
    plain = arm.ik_batch(targets)
    same_batch(arm.ik_batch(targets, scene=None, self_collision=False), plain)
    # a scene far from the arm changes nothing either: no solution is refused
    far = Scene().add_sphere(10.0, [5000.0, 0.0, 0.0])
    same_batch(arm.ik_batch(targets, scene=far), plain)
    path = arm.ik_path(targets[:20])
    same_batch(arm.ik_path(targets[:20], scene=far), path)


def test_a_target_inside_an_obstacle_is_in_collision():
    arm = paper_capsules()
    q = np.array([0.3, 120.0, 0.5, 0.2, 0.1])
    p = arm.position(q)
    ball = Scene().add_sphere(5.0, p)  # around the tool point: every solution collides
    r = arm.ik(p, scene=ball)
    assert not r.success and r.reason == "in_collision"
    # the best colliding configuration, honestly: it reaches the target and collides
    assert r.position_error <= 1e-9 and arm.in_collision(r.q, ball)
    assert arm.within_limits(r.q)
    sols = arm.ik_solutions(p, scene=ball, restarts=10)
    assert len(sols) == 0
    assert len(arm.ik_solutions(p, restarts=10)) > 0


def test_restarts_continue_past_a_first_solution_that_collides():
    arm = paper_capsules()
    q = np.array([0.3, 120.0, 0.5, 0.2, 0.1])
    p = arm.position(q)
    # the start itself reaches the target (0 iterations) with link2 in a box
    frames = arm.link_frames(q)
    box = Scene().add_box([10, 10, 10], frames[2][:3, 3])
    assert arm.in_collision(q, box, self_collision=False)
    start = arm.ik(p, q0=q)
    assert start.success and start.restarts == 0
    np.testing.assert_array_equal(start.q, q)
    r = arm.ik(p, q0=q, scene=box)
    assert r.success and r.restarts >= 1 and r.reason == "converged"
    assert not arm.in_collision(r.q, box) and r.position_error <= 1e-9


def test_a_colliding_path_point_fails_with_in_collision():
    arm = paper_capsules()
    q = np.linspace([0.2, 110.0, 0.4, 0.1, 0.0], [0.6, 130.0, 0.8, 0.4, 0.3], 12)
    targets = arm.position(q)
    ball = Scene().add_sphere(0.5, targets[6])
    path = arm.ik_path(targets, q0=q[0], scene=ball)
    assert path.reason[6] == "in_collision" and not path.success[6]
    others = np.delete(np.arange(12), 6)
    assert path.success[others].all()
    assert not arm.in_collision(path.q[others], ball).any()


def test_bad_scene_and_self_collision_arguments_are_refused():
    arm = paper_capsules()
    p = arm.position(arm.qmid)
    with pytest.raises(arm5dof.InputTypeError, match="scene: expected an arm5dof.Scene"):
        arm.ik(p, scene="table")
    with pytest.raises(TypeError, match="self_collision: expected True or False"):
        arm.ik_batch(p[None], self_collision=1)
    with pytest.raises(arm5dof.InputTypeError, match="scene"):
        arm.ik_path(p[None], scene=[1, 2])
    with pytest.raises(arm5dof.InputTypeError, match="scene"):
        arm.ik_solutions(p, scene=3.0)


# --- arms of example-robot-data; coal checks the Panda's answers ---------------------


@pytest.fixture(scope="module")
def coal_ref():
    """tests/test_collide_coal.py: its coal reference of example-robot-data's arms."""
    mod = pytest.importorskip("test_collide_coal")
    if not os.path.isdir(mod.ERD):
        pytest.skip("example-robot-data is not installed")
    return mod


@pytest.fixture(scope="module")
def ur5(coal_ref):
    urdf, srdf, kw = coal_ref.ROBOTS["ur5"]
    return arm5dof.Arm.from_urdf(
        os.path.join(coal_ref.ERD, urdf),
        srdf=os.path.join(coal_ref.ERD, srdf),
        collision=True,
        **kw,
    )


def test_closed_form_branches_that_collide_are_dropped(ur5):
    q = np.array([0.4, -1.2, 1.3, -0.5, 1.1, 0.3])
    target = ur5.fk(q)
    every = ur5.ik_solutions(target, method="analytic", max_solutions=4096)
    table = Scene().add_halfspace([0, 0, 1], -0.05)
    hits = ur5.in_collision(every.q, table, self_collision=True)
    assert hits.any() and not hits.all()
    kept = ur5.ik_solutions(
        target, method="analytic", max_solutions=4096, scene=table, self_collision=True
    )
    np.testing.assert_array_equal(kept.q, every.q[~hits])
    # ik: the nearest branch that is free (from a colliding branch: not itself)
    seed = every.q[np.flatnonzero(hits)[0]]
    r = ur5.ik(target, q0=seed, method="analytic", scene=table, self_collision=True)
    assert r.success and r.method == "analytic"
    assert not ur5.in_collision(r.q, table)
    assert any(np.array_equal(r.q, b) for b in kept.q)
    # a ball around the tool point: every branch collides, the nearest is returned
    ball = Scene().add_sphere(0.02, target[:3, 3])
    r = ur5.ik(target, q0=seed, method="analytic", scene=ball)
    assert r.reason == "in_collision" and not r.success
    assert r.position_error <= 1e-9 and ur5.in_collision(r.q, ball)


def panda_box(coal_ref, size, at):
    """A box obstacle, in a Scene and as coal's (shape, pose)."""
    pose = np.eye(4)
    pose[:3, 3] = at
    return Scene().add_box(size, pose), (coal_ref.coal.Box(*size), pose)


@pytest.fixture(scope="module")
def panda(coal_ref):
    return coal_ref.Reference("panda")


def test_panda_claimed_solutions_are_collision_free_by_coal(coal_ref, panda):
    arm = panda.arm
    scene, box = panda_box(coal_ref, [0.2, 0.3, 0.3], [0.5, 0.0, 0.25])
    scene.add_halfspace([0, 0, 1], -0.01)
    objs = [box, (coal_ref.coal.Halfspace(np.array([0, 0, 1.0]), -0.01), np.eye(4))]
    q = free_configurations(arm, scene, 60, seed=11)
    targets = arm.fk(q)
    plain = arm.ik_batch(targets)
    checked = arm.ik_batch(targets, scene=scene, self_collision=True)
    assert checked.success.mean() >= 0.95
    pairs = arm5dof.collide.checker(arm).pairs
    for x in checked.q[checked.success]:
        assert panda.nearest(x, pairs, objs) > 0
    assert not arm.in_collision(checked.q[checked.success], scene).any()
    # without the check, some solutions collide (so the check did something)
    assert (plain.success & arm.in_collision(plain.q, scene)).any()


def test_panda_restarts_pass_a_start_inside_the_box(coal_ref, panda):
    arm = panda.arm
    q = np.array([0.0, 0.3, 0.0, -1.8, 0.0, 2.0, 0.8])
    # a box around the elbow at q: the start solves the pose and collides
    elbow = arm.link_frames(q)[4][:3, 3]
    scene, box = panda_box(coal_ref, [0.1, 0.1, 0.1], elbow)
    assert arm.in_collision(q, scene, self_collision=False)
    target = arm.fk(q)
    assert arm.ik(target, q0=q).restarts == 0
    r = arm.ik(target, q0=q, scene=scene, self_collision=True)
    assert r.success and r.restarts >= 1
    assert not arm.in_collision(r.q, scene)
    assert panda.nearest(r.q, arm5dof.collide.checker(arm).pairs, [box]) > 0
