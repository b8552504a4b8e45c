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
