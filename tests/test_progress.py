"""The shared ``progress=`` argument: silent, a tqdm bar, or the caller's callable."""

import pytest

from arm5dof import InputTypeError
from arm5dof._progress import reporter


@pytest.mark.parametrize("silent", [None, False])
def test_silent(silent):
    with reporter(silent) as report:
        assert report is None


def test_callable_passed_through():
    seen = []

    def cb(done, total):
        seen.append((done, total))

    with reporter(cb) as report:
        report(1, 4)
        report(4, 4)
    assert seen == [(1, 4), (4, 4)]


def test_true_draws_a_bar_on_stderr(capsys):
    with reporter(True, desc="work", unit="cfg") as report:
        report(3, 10)
        report(10, 10)
    err = capsys.readouterr().err
    assert "work" in err and "100%" in err


@pytest.mark.parametrize("bad", [1, "yes", 2.5])
def test_bad_progress_names_the_argument(bad):
    with pytest.raises(InputTypeError, match="progress: expected True, False, None or a callable"):
        with reporter(bad):
            pass


# --- the long calls of the Arm and of trajectories (issue 20, item 11) -----------


def _far_targets(n):
    import numpy as np

    return np.tile([[400.0, 0.0, 0.0]], (n, 1))


@pytest.mark.parametrize("call", ["ik_batch", "ik_path"])
def test_ik_calls_report_progress_to_a_callable(call):
    import numpy as np

    import arm5dof

    arm = arm5dof.paper_arm()
    targets = arm.position(np.random.default_rng(0).uniform(arm.lower, arm.upper, (3000, 5)))
    seen = []
    got = getattr(arm, call)(targets, progress=lambda d, t: seen.append((d, t)))
    want = getattr(arm, call)(targets)
    np.testing.assert_array_equal(got.q, want.q)  # progress changes nothing
    assert seen and seen[-1] == (3000, 3000), seen[-3:]
    assert all(0 <= d <= t for d, t in seen)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)


def test_ik_path_minimal_motion_sweeps_grow_the_total():
    import arm5dof

    arm = arm5dof.paper_arm()
    path = arm5dof.spiral(n=40)
    seen = []
    arm.ik_path(path, minimal_motion=True, progress=lambda d, t: seen.append((d, t)))
    assert seen[-1][0] == seen[-1][1] and seen[-1][1] > 40 and seen[-1][1] % 40 == 0


def test_ik_batch_bar_and_bad_progress(capsys):
    import arm5dof

    arm = arm5dof.paper_arm()
    arm.ik_batch(_far_targets(50), restarts=2, progress=True)
    err = capsys.readouterr().err
    assert "ik_batch" in err and "100%" in err
    for call in (arm.ik_batch, arm.ik_path):
        with pytest.raises(InputTypeError, match="progress: expected True, False, None"):
            call(_far_targets(2), progress="yes")


def test_an_exception_from_progress_stops_the_call():
    import arm5dof

    arm = arm5dof.paper_arm()

    def stop(done, total):
        raise RuntimeError("enough")

    for call in (arm.ik_batch, arm.ik_path):
        with pytest.raises(RuntimeError, match="enough"):
            call(_far_targets(20_000), progress=stop)
