"""The arm model: construction, properties, immutability, TOML, symbolic matrices."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import arm5dof
from arm5dof import Arm, ArmDefinitionError, InputError, InputTypeError

import dh_reference as ref
from helpers import make_random_arm, random_q


def test_from_dh_degrees_equals_radians():
    a = Arm.from_dh(
        arm5dof.PAPER_DH_ROWS, lower=[0] * 5, upper=arm5dof.PAPER_QMAX_DEG, degrees=True
    )
    b = Arm.from_dh(ref.PAPER_ROWS_RAD, lower=np.zeros(5), upper=ref.PAPER_QMAX)
    np.testing.assert_allclose(a.dh, b.dh, atol=1e-15)
    np.testing.assert_allclose(a.upper, b.upper, rtol=1e-15)
    # prismatic limit is a length: not converted
    assert a.upper[1] == 200.0


def test_properties_and_types(paper):
    assert isinstance(paper, Arm)
    assert isinstance(paper.dof, int)
    assert paper.kinds == "RPRRR"
    assert paper.length_unit == "mm"
    assert paper.modified is False
    assert paper.dh.shape == (5, 4)
    assert paper.lower.dtype == np.float64


def test_immutable(paper):
    for attr in ("dof", "kinds", "lower", "upper", "dh", "modified"):
        with pytest.raises(AttributeError):
            setattr(paper, attr, 1)
    with pytest.raises(AttributeError):
        paper.extra = 1  # no instance dict


def test_repr_shows_table(paper):
    r = repr(paper)
    assert "RPRRR" in r and "standard" in r
    lines = r.splitlines()
    assert len(lines) == 2 + 5
    assert "theta[deg]" in lines[1] and "alpha[deg]" in lines[1]
    assert "200.0000" in lines[3]  # prismatic upper limit in mm
    assert "60.0000" in lines[2] and "90.0000" in lines[2]


def test_unbounded_limits_by_default():
    arm = Arm.from_dh([("R", 0, 0, 1, 0), ("P", 0, 0, 0, 0)])
    assert np.all(np.isneginf(arm.lower)) and np.all(np.isposinf(arm.upper))
    np.testing.assert_array_equal(arm.qmid, [0.0, 0.0])
    one_sided = Arm.from_dh([("R", 0, 0, 1, 0)], lower=[-1.0], upper=[np.inf])
    np.testing.assert_array_equal(one_sided.qmid, [-1.0])


def test_equality_and_pickle(paper, rng):
    assert paper == arm5dof.paper_arm()
    other = Arm.from_dh(ref.PAPER_ROWS_RAD, lower=np.zeros(5), upper=ref.PAPER_QMAX, modified=True)
    assert paper != other
    clone = pickle.loads(pickle.dumps(paper))
    assert type(clone) is Arm and clone == paper
    q = random_q(rng, paper, 10)
    np.testing.assert_array_equal(clone.fk(q), paper.fk(q))


def test_kind_accepts_lowercase():
    arm = Arm.from_dh([("r", 0, 0, 1, 0), ("p", 0, 0, 0, 0)])
    assert arm.kinds == "RP"


@pytest.mark.parametrize("modified", [False, True])
def test_toml_round_trip(tmp_path, rng, modified):
    arm, _ = make_random_arm(rng, 6, modified=modified)
    path = tmp_path / "arm.toml"
    path.write_text(arm.to_toml())
    back = Arm.from_toml(path)
    np.testing.assert_allclose(back.dh, arm.dh, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(back.lower, arm.lower, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(back.upper, arm.upper, rtol=1e-14, atol=1e-14)
    assert back.modified == modified and back.kinds == arm.kinds
    q = random_q(rng, arm, 5)
    np.testing.assert_allclose(back.fk(q), arm.fk(q), atol=1e-9)


def test_toml_paper_file(tmp_path, paper):
    path = tmp_path / "paper.toml"
    path.write_text(
        """
name = "paper"
convention = "standard"
angle_unit = "deg"
length_unit = "mm"
rows = [
  ["R", 0, 0, 0, 90],
  ["P", 90, 0, 0, 0],
  ["R", 0, 0, 0, -90],
  ["R", 0, 0, 10, -90],
  ["R", 0, 0, 8, -90],
]
lower = [0, 0, 0, 0, 0]
upper = [60, 200, 60, 45, 30]
"""
    )
    arm = Arm.from_toml(str(path))
    assert arm.name == "paper" and arm.length_unit == "mm"
    np.testing.assert_allclose(arm.upper, paper.upper, rtol=1e-15)
    np.testing.assert_allclose(arm.fk(np.zeros(5)), paper.fk(np.zeros(5)), atol=1e-15)
    unbounded = tmp_path / "free.toml"
    unbounded.write_text('rows = [["P", 0, 0, 0, 0]]\nupper = ["inf"]\n')
    with pytest.raises(ArmDefinitionError, match="upper"):
        Arm.from_toml(unbounded)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("rows = [", "not valid TOML"),
        ('name = "x"', "missing key 'rows'"),
        ('rows = [["R", 0, 0, 0, 0]]\nconvention = "craig"', "convention"),
        ('rows = [["R", 0, 0, 0, 0]]\nangle_unit = "grad"', "angle_unit"),
        ('rows = [["R", 0, 0, 0, 0]]\nwat = 3', "unknown key"),
        ('rows = [["R", 0, 0, 0, 0]]\njoints = 3', "exactly one"),
        ('rows = [["X", 0, 0, 0, 0]]', r"rows\[0\]\.kind"),
        ('rows = [["R", 0, 0, 0, 0]]\nlower = [1]\nupper = [0]', "lower limit 1 > upper"),
    ],
)
def test_toml_errors_name_file_and_key(tmp_path, text, match):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ArmDefinitionError, match=match) as info:
        Arm.from_toml(path)
    assert str(path) in str(info.value)


def test_toml_missing_file(tmp_path):
    with pytest.raises(ArmDefinitionError, match="cannot read"):
        Arm.from_toml(tmp_path / "nope.toml")


@pytest.mark.parametrize(
    ("rows", "kwargs", "exc", "match"),
    [
        ([], {}, ArmDefinitionError, "at least one joint"),
        (
            [("X", 0, 0, 0, 0)],
            {},
            ArmDefinitionError,
            r"rows\[0\]\.kind: expected 'R' .* got \"X\"",
        ),
        ([("R", 0, 0, 0, 0), (1, 0, 0, 0, 0)], {}, ArmDefinitionError, r"rows\[1\]\.kind"),
        ([("R", 0, 0, 0)], {}, ArmDefinitionError, r"rows\[0\]: expected 5 fields .* got 4"),
        ([("R", 0, 0, 0, 0, 0)], {}, ArmDefinitionError, r"rows\[0\]: expected 5 fields .* got 6"),
        (
            [("R", 0, float("nan"), 0, 0)],
            {},
            ArmDefinitionError,
            r"rows\[0\]\.d: expected a finite",
        ),
        ([("R", 0, 0, math.inf, 0)], {}, ArmDefinitionError, r"rows\[0\]\.a: expected a finite"),
        ([("R", 0, 0, 0, "x")], {}, InputTypeError, r"rows\[0\]\.alpha: expected a number"),
        (
            [("R", 0, 0, 0, 0)],
            {"lower": [1.0], "upper": [0.0]},
            ArmDefinitionError,
            r"joint 0: lower limit 1 > upper limit 0",
        ),
        (
            [("R", 0, 0, 0, 0)],
            {"lower": [0.0, 1.0]},
            InputError,
            r"lower: expected shape \(1,\), got shape \(2,\)",
        ),
        (
            [("R", 0, 0, 0, 0)],
            {"upper": [float("nan")]},
            InputError,
            r"upper\[0\]: expected a number or \+-inf, got NaN",
        ),
        ([("R", 0, 0, 0, 0)], {"upper": ["a"]}, InputTypeError, r"upper: expected real numbers"),
        ("RPR", {}, ArmDefinitionError, "got a string"),
        (5, {}, ArmDefinitionError, "expected a sequence"),
        ([5], {}, ArmDefinitionError, r"rows\[0\]: expected \(kind, theta, d, a, alpha\)"),
    ],
)
def test_invalid_descriptions(rows, kwargs, exc, match):
    with pytest.raises(exc, match=match):
        Arm.from_dh(rows, **kwargs)


def test_error_hierarchy():
    assert issubclass(arm5dof.InputError, ValueError)
    assert issubclass(arm5dof.InputError, arm5dof.Arm5dofError)
    assert issubclass(arm5dof.InputTypeError, TypeError)
    assert issubclass(arm5dof.ArmDefinitionError, arm5dof.InputError)
    assert issubclass(arm5dof.MemoryLimitError, MemoryError)


sympy = pytest.importorskip("sympy")


@pytest.mark.parametrize("modified", [False, True])
def test_symbolic_lambdified_matches_fk(rng, modified):
    arm, _ = make_random_arm(rng, 5, modified=modified)
    sym = arm.symbolic()
    assert len(sym.A) == 5 and len(sym.T) == 6
    f = sym.lambdify()
    for q in random_q(rng, arm, 20):
        np.testing.assert_allclose(f(*q), arm.fk(q), atol=1e-9)
    f2 = sym.lambdify(2)
    q = random_q(rng, arm, 1)[0]
    np.testing.assert_allclose(f2(*q), arm.fk_frames(q)[2], atol=1e-9)


def test_symbolic_paper_exact(paper):
    sym = paper.symbolic(names=["theta9", "d10", "theta11", "theta12", "theta13"])
    q = sym.q
    # A_10 = Rz(90 deg) Tz(d10): exact zeros and ones, as the paper's MATLAB prints
    assert sym.A[1] == sympy.Matrix([[0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 1, q[1]], [0, 0, 0, 1]])
    assert sym.T[0] == sympy.eye(4)
    T0 = sym.T[-1].subs({s: 0 for s in q})
    assert T0 == sympy.Matrix([[0, 0, 1, 0], [0, -1, 0, 0], [1, 0, 0, 18], [0, 0, 0, 1]])
    with pytest.raises(InputError, match="names: expected 5"):
        paper.symbolic(names=["a"])
