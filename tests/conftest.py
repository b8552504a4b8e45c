import os
import sys

import numpy as np
import pytest

# The tests import the installed package; only the reference helpers live here.
sys.path.insert(0, os.path.dirname(__file__))

import arm5dof  # noqa: E402


@pytest.fixture
def paper():
    return arm5dof.paper_arm()


@pytest.fixture
def rng():
    return np.random.default_rng(42)


#: Slow tests whose answer does not depend on the Python version: the Rust core
#: against a peer over hundreds of files or thousands of map pairs, and whole CLI
#: runs beside the one that reproduces the paper. The README's test run has them;
#: ``.ci/run``'s wheel runs on the oldest and newest CPython set
#: ``ARM5DOF_SKIP_ONCE_TESTS=1`` and skip them (CI's time limit), the paper's own
#: CLI run included in those runs.
ONCE = {
    "test_urdf_walk.py::test_every_chain_equals_pinocchio",
    "test_capability.py::test_ik_method_witnesses_are_the_map",
    "test_cli.py::test_paper_without_ruckig_prints_the_jerk_rows_as_skipped",
    "test_cli.py::test_paper_other_arm_unreachable_spiral",
    "test_distributed.py::test_killed_workers_lose_no_piece",
    "test_adversarial.py::test_ctrl_c_stops_time_optimal_on_many_knots",
    "test_adversarial.py::test_time_optimal_on_a_fine_grid_raises_memory_limit_error_under_rlimit_as",
    "test_time_optimal.py::test_random_durations_match_toppra",
    "test_ik.py::test_unreachable_returns_closest_configuration",
    "test_ik.py::test_weighted_mask_is_the_least_squares_optimum",
    "test_ik.py::test_minimal_motion_shortens_the_paper_spiral",
    "test_ik_analytic.py::test_capability_map_in_closed_form_reaches_every_numeric_pair",
    "test_workspace.py::test_grid_map_equals_numpy_histogram",
    "test_workspace.py::test_random_six_joint_chain",
    "test_workspace.py::test_sampled_map_matches_numpy_any_first_joint",
    "test_injected_panic.py::test_an_injected_worker_panic_is_an_internal_error_the_no_panic_tests_refuse",
    "test_adversarial.py::test_timeout_is_honoured_inside_an_attempt",
    "test_adversarial.py::test_deeply_nested_unknown_elements_are_skipped",
}


def pytest_collection_modifyitems(config, items):
    if os.environ.get("ARM5DOF_SKIP_ONCE_TESTS") != "1":
        return
    skip = pytest.mark.skip(reason="ARM5DOF_SKIP_ONCE_TESTS=1: runs in the README's test run only")
    for item in items:
        if item.nodeid.split("/")[-1].split("[")[0] in ONCE:
            item.add_marker(skip)
