"""Issue 19, item 6: names a user of Robotics Toolbox or Pinocchio expects, and the
old names, which keep working with a DeprecationWarning (no silent break)."""

from __future__ import annotations

import importlib
import math

import numpy as np
import pytest

import arm5dof


def test_paper_limits_in_radians_and_the_paper_table_in_degrees():
    arm = arm5dof.paper_arm()
    lower, upper = arm5dof.PAPER_QLIM
    assert np.array_equal(lower, arm.lower) and np.array_equal(upper, arm.upper)
    assert arm5dof.PAPER_QMAX_DEG == (60.0, 200.0, 60.0, 45.0, 30.0)
    assert upper[0] == math.radians(60.0) and upper[1] == 200.0


@pytest.mark.parametrize("module", ["arm5dof", "arm5dof.arm"])
def test_paper_qmax_keeps_its_degrees_with_a_warning(module):
    mod = importlib.import_module(module)
    with pytest.warns(DeprecationWarning, match="PAPER_QMAX_DEG.*PAPER_QLIM"):
        old = mod.PAPER_QMAX
    assert old == arm5dof.PAPER_QMAX_DEG


def test_compare_is_compare_trajectories_with_a_warning():
    tr = arm5dof.stop_and_go([[0.0, 0.0], [1.0, 2.0]])
    with pytest.warns(DeprecationWarning, match="arm5dof.compare_trajectories"):
        old = arm5dof.compare
    assert old is arm5dof.compare_trajectories
    assert old(tr)[0]["duration"] == arm5dof.compare_trajectories(tr)[0]["duration"] == 1.0


OLD_PATHS = {
    "arm5dof.interpolate": {
        "Trajectory": arm5dof.Trajectory,
        "stop_and_go": arm5dof.stop_and_go,
        "smooth_spline": arm5dof.smooth_spline,
        "segment_durations": arm5dof.segment_durations,
        "compare": arm5dof.compare_trajectories,
        "cartesian_deviation": arm5dof.cartesian_deviation,
        "PathPlan": arm5dof.PathPlan,
        "follow_path": arm5dof.follow_path,
    },
    "arm5dof.timing": {
        "time_optimal": arm5dof.time_optimal,
        "jerk_limited": arm5dof.jerk_limited,
        "geometric_path": arm5dof.geometric_path,
        "ruckig_available": arm5dof.trajectories.ruckig_available,
        "runnable_trajectories": arm5dof.trajectories.runnable_trajectories,
    },
}


@pytest.mark.parametrize("module, name", [(m, n) for m, names in OLD_PATHS.items() for n in names])
def test_old_module_paths_keep_working_with_a_warning(module, name):
    mod = importlib.import_module(module)
    with pytest.warns(DeprecationWarning, match=f"{module}.{name} is deprecated") as w:
        obj = getattr(mod, name)
    assert obj is OLD_PATHS[module][name]
    assert w[0].filename == __file__  # the warning points at the user's line


def test_old_module_paths_fail_clearly_for_unknown_names():
    import arm5dof.interpolate

    with pytest.raises(AttributeError, match="arm5dof.interpolate.*nope"):
        arm5dof.interpolate.nope  # noqa: B018


def test_arm5dof_workspace_keeps_its_names():
    import arm5dof.workspace as ws

    assert ws.ReachabilityMap is arm5dof.ReachabilityMap
    assert ws.reachability_map is arm5dof.reachability_map
    assert ws.memory_budget() > 0


@pytest.mark.parametrize("module", sorted(OLD_PATHS))
def test_star_import_of_an_old_module_still_finds_its_names(module):
    scope: dict = {}
    with pytest.warns(DeprecationWarning):
        exec(f"from {module} import *", scope)  # noqa: S102
    assert set(OLD_PATHS[module]) <= set(scope)
