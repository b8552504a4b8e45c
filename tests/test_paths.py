"""Paths: the spiral of eq. (6) point by point, sampled curves, polylines."""

from __future__ import annotations

import math

import numpy as np
import pytest

import arm5dof
from arm5dof.paths import line_path, polyline, sample_path, spiral, spiral_curve


def test_spiral_matches_eq6_point_by_point():
    p = spiral()
    assert p.shape == (145, 3)
    for k in range(145):
        t = 2.0 * k / 144  # t in [0, 2], both ends, 145 samples
        x = 75 + 50 * math.cos(2 * math.pi * t)
        y = -100 + 50 * math.sin(2 * math.pi * t)
        z = 13 + 0.2 * math.pi * t
        np.testing.assert_allclose(p[k], [x, y, z], rtol=0, atol=1e-12)


def test_spiral_is_72_samples_per_turn():
    p = spiral()
    # 2*72 + 1: points 0, 72 and 144 are at the same angle, one rise apart.
    np.testing.assert_allclose(p[72, :2], p[0, :2], atol=1e-12)
    np.testing.assert_allclose(p[144, :2], p[0, :2], atol=1e-12)
    np.testing.assert_allclose(p[72, 2] - p[0, 2], 0.2 * math.pi, atol=1e-12)
    # consecutive points 5 degrees apart on the circle
    ang = np.unwrap(np.arctan2(p[:, 1] + 100, p[:, 0] - 75))
    np.testing.assert_allclose(np.diff(ang), math.radians(5), atol=1e-12)


def test_spiral_arguments():
    p = spiral(9, center=(1, 2, 3), radius=2, rise=4, turns=0.5)
    t = np.linspace(0, 0.5, 9)
    np.testing.assert_allclose(p[:, 0], 1 + 2 * np.cos(2 * np.pi * t), atol=1e-14)
    np.testing.assert_allclose(p[:, 2], 3 + 4 * t, atol=1e-14)
    np.testing.assert_allclose(spiral_curve()(np.linspace(0, 2, 145)), spiral(), atol=0)
    assert arm5dof.spiral is spiral


@pytest.mark.parametrize(
    "kw, exc",
    [
        ({"n": 1}, arm5dof.InputError),
        ({"n": 2.5}, arm5dof.InputTypeError),  # an int argument, as in the Rust core
        ({"turns": 0}, arm5dof.InputError),
        ({"center": (1, 2)}, arm5dof.InputError),
        ({"radius": float("nan")}, arm5dof.InputError),
    ],
)
def test_spiral_bad_input(kw, exc):
    with pytest.raises(exc, match=next(iter(kw))):
        spiral(**kw)


def test_sample_path_tuple_and_array():
    t = np.linspace(0, 1, 11)
    a = sample_path(lambda s: (s, s**2, 3.0), t)
    assert a.shape == (11, 3)
    np.testing.assert_allclose(a[:, 1], t**2)
    np.testing.assert_allclose(a[:, 2], 3.0)
    b = sample_path(lambda s: np.stack([s, s**2, np.full_like(s, 3.0)], axis=1), t)
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(
    "f, t",
    [
        (lambda s: (s, s), [0.0, 1.0]),
        (lambda s: np.zeros((len(s), 2)), [0.0, 1.0]),
        (lambda s: (s, s, s / 0.0), [0.0, 1.0]),
        (lambda s: (s, s, s), [[0.0, 1.0]]),
        (lambda s: (s, s, s), [0.0, np.nan]),
    ],
)
def test_sample_path_bad(f, t):
    with np.errstate(divide="ignore", invalid="ignore"), pytest.raises(arm5dof.InputError):
        sample_path(f, t)


def test_line_path_n_per_segment():
    w = np.array([[0.0, 0, 0], [10, 0, 0], [10, 20, 0]])
    p = line_path(w, n_per_segment=5)
    assert p.shape == (9, 3)  # shared waypoint once
    np.testing.assert_allclose(p[[0, 4, 8]], w)
    np.testing.assert_allclose(p[:5, 0], [0, 2.5, 5, 7.5, 10])
    np.testing.assert_allclose(p[4:, 1], [0, 5, 10, 15, 20])


def test_line_path_spacing():
    w = np.array([[0.0, 0, 0], [10, 0, 0], [10, 3, 4]])
    p = line_path(w, spacing=3.0)
    steps = np.linalg.norm(np.diff(p, axis=0), axis=1)
    assert steps.max() <= 3.0 + 1e-12
    assert len(p) == 1 + math.ceil(10 / 3) + math.ceil(5 / 3)
    for wp in w:  # every waypoint is a sample
        assert np.min(np.linalg.norm(p - wp, axis=1)) < 1e-12
    with pytest.raises(arm5dof.InputError):
        line_path(w)
    with pytest.raises(arm5dof.InputError):
        line_path(w, spacing=-1)
    with pytest.raises(arm5dof.InputError):
        line_path(w[:1], n_per_segment=3)


def test_polyline():
    w = np.array([[0.0, 0, 0], [2, 0, 0], [2, 4, 0]])
    f = polyline(w)
    np.testing.assert_allclose(f(np.array([0.0, 1.0, 2.0])), w)
    np.testing.assert_allclose(f(np.array([0.5, 1.25])), [[1, 0, 0], [2, 1, 0]])
    np.testing.assert_allclose(f(np.array([-1.0, 5.0])), w[[0, 2]])  # clipped
