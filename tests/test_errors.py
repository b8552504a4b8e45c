"""Bad input to the kinematics calls: clear exceptions, never a panic or a NaN."""

from __future__ import annotations

import numpy as np
import pytest

import arm5dof
from arm5dof import Arm5dofError, InputError, InputTypeError

METHODS = ["fk", "fk_frames", "position", "jacobian", "within_limits"]


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize(
    ("q", "exc", "match"),
    [
        (np.zeros(4), InputError, r"q: expected shape \(5,\) or \(N, 5\), got shape \(4,\)"),
        (np.zeros((3, 6)), InputError, r"q: expected shape \(5,\) or \(N, 5\), got shape \(3, 6\)"),
        (np.zeros((2, 3, 5)), InputError, r"got shape \(2, 3, 5\)"),
        (np.float64(1.0), InputError, r"got a scalar"),
        ([], InputError, r"got shape \(0,\)"),
        ([0, 0, np.nan, 0, 0], InputError, r"q\[2\]: expected a finite number, got NaN"),
        (
            [[0] * 5, [0, 0, 0, 0, np.inf]],
            InputError,
            r"q\[1, 4\]: expected a finite number, got inf",
        ),
        ([0, 0, 0, 0, -np.inf], InputError, r"q\[4\]: expected a finite number, got -inf"),
        (
            ["a", "b", "c", "d", "e"],
            InputTypeError,
            "q: expected real numbers, got an array of strings",
        ),
        (np.zeros(5, dtype=complex), InputTypeError, "complex numbers"),
        (np.zeros(5, dtype=bool), InputTypeError, "booleans"),
        ([None] * 5, InputTypeError, "Python objects"),
        ([[0, 0], [0, 0, 0]], InputError, r"q: expected an array of numbers"),
        ("00000", InputTypeError, "strings"),
    ],
)
def test_bad_q(paper, method, q, exc, match):
    with pytest.raises(exc, match=match) as info:
        getattr(paper, method)(q)
    assert isinstance(info.value, Arm5dofError)


def test_within_limits_bad_tol(paper):
    with pytest.raises(InputError, match="tol: expected a finite number >= 0"):
        paper.within_limits(paper.qmid, tol=-1.0)
    with pytest.raises(InputError, match="tol"):
        paper.within_limits(paper.qmid, tol=float("nan"))


def test_keyword_only(paper):
    with pytest.raises(TypeError):
        paper.within_limits(paper.qmid, 0.1)


def test_no_panic_on_odd_inputs(paper):
    odd = [
        np.empty((5, 0)),
        np.empty((0, 0)),
        np.empty(0),
        np.zeros((1, 5))[:, ::-1][:, ::2],
        np.array([1e308, -1e308, 1e300, 5e-324, 0.0]),
    ]
    for q in odd:
        for m in METHODS:
            try:
                out = getattr(paper, m)(q)
            except (InputError, InputTypeError):
                continue
            # accepted inputs give finite numbers
            assert np.all(np.isfinite(np.asarray(out, dtype=float)))


def test_list_fast_path_agrees_and_rejects(paper):
    q = [0.1, 20, 0.2, 0.3, 0.1]
    np.testing.assert_array_equal(paper.fk(q), paper.fk(np.array(q, dtype=float)))
    np.testing.assert_array_equal(paper.fk(tuple(q)), paper.fk(np.array(q, dtype=float)))
    with pytest.raises(InputTypeError, match="booleans"):
        paper.fk([True] * 5)
    with pytest.raises(InputError, match=r"q\[1\]: expected a finite number, got NaN"):
        paper.fk([0.0, float("nan"), 0.0, 0.0, 0.0])
    with pytest.raises(InputError, match=r"got shape \(6,\)"):
        paper.fk([0.0] * 6)


def test_out_may_not_alias_q():
    arm = arm5dof.Arm.from_dh([("R", 0, 0, 1, 0)] * 3)
    q = np.zeros((10, 3))
    with pytest.raises(InputError, match="out: shares memory with q"):
        arm.position(q, out=q)


@pytest.mark.parametrize("method", ["fk", "position"])
@pytest.mark.parametrize("use_out", [False, True])
def test_non_finite_in_large_batches_names_the_first(paper, method, use_out):
    # fk and position check finiteness inside the parallel kernel, block by block:
    # the error still names the first bad value of the whole batch
    q = np.zeros((300_000, 5))
    q[250_123, 3] = np.inf
    q[170_001, 1] = np.nan
    q[299_999, 0] = -np.inf
    shape = (300_000, 4, 4) if method == "fk" else (300_000, 3)
    kw = {"out": np.empty(shape)} if use_out else {}
    with pytest.raises(InputError, match=r"^q\[170001, 1\]: expected a finite number, got NaN$"):
        getattr(paper, method)(q, **kw)
    q[170_001, 1] = 0.0
    with pytest.raises(InputError, match=r"^q\[250123, 3\]: expected a finite number, got inf$"):
        getattr(paper, method)(q, **kw)
    q[:] = 0.0
    q[299_999, 0] = -np.inf
    with pytest.raises(InputError, match=r"q\[299999, 0\]: .* got -inf"):
        getattr(paper, method)(q, **kw)


@pytest.mark.parametrize("in_pool", [False, True])
def test_a_caught_panic_is_an_internal_error(in_pool):
    """pyo3's PanicException derives from BaseException and would escape ``except
    Exception``; every binding turns a panic into InternalError, an Arm5dofError
    (that the no-panic tests, which accept input errors only, would not accept)."""
    with pytest.raises(arm5dof.InternalError, match="internal error .please report it.") as e:
        arm5dof._core._panic_for_tests(in_pool)
    assert isinstance(e.value, Arm5dofError) and not isinstance(e.value, ValueError)
