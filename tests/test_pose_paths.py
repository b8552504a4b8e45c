"""Pose paths (issue 23): straight lines in position, SLERP in rotation (SO(3)×R³),
checked against SciPy's Rotation/Slerp and by distances and angles between samples."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

import arm5dof
from arm5dof import InputError, arc_path, line_path, polyline, pose_path


def pose(rotvec, p) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = Rotation.from_rotvec(rotvec).as_matrix()
    t[:3, 3] = p
    return t


@pytest.fixture
def waypoints(rng) -> np.ndarray:
    # random orientations, including one nearly a half turn from its neighbour
    rots = Rotation.random(5, random_state=rng)
    w = np.stack([pose(r.as_rotvec(), rng.uniform(-200, 200, 3)) for r in rots])
    w[3, :3, :3] = w[2, :3, :3] @ Rotation.from_rotvec([0, 0, math.pi - 1e-3]).as_matrix()
    return w


def angle(r0: np.ndarray, r1: np.ndarray) -> np.ndarray:
    """Geodesic angle by SciPy, radians."""
    return (Rotation.from_matrix(r0).inv() * Rotation.from_matrix(r1)).magnitude()


def test_rotation_is_scipys_slerp_and_position_the_straight_line(waypoints):
    path = pose_path(waypoints, spacing=7.0, angular_spacing=math.radians(3))
    for k in range(len(waypoints) - 1):
        sel = (path.s >= k) & (path.s <= k + 1)
        u = path.s[sel] - k
        ref = Slerp([0.0, 1.0], Rotation.from_matrix(waypoints[k : k + 2, :3, :3]))(u)
        np.testing.assert_allclose(path.poses[sel, :3, :3], ref.as_matrix(), atol=1e-12)
        line = (1 - u[:, None]) * waypoints[k, :3, 3] + u[:, None] * waypoints[k + 1, :3, 3]
        np.testing.assert_allclose(path.positions[sel], line, atol=1e-10)
    np.testing.assert_array_equal(path.poses[:, 3], np.tile([0, 0, 0, 1.0], (len(path), 1)))


def test_samples_at_whichever_spacing_needs_more(waypoints):
    h, a = 7.0, math.radians(3)
    path = pose_path(waypoints, spacing=h, angular_spacing=a)
    d = np.linalg.norm(np.diff(path.positions, axis=0), axis=1)
    turn = angle(path.poses[:-1, :3, :3], path.poses[1:, :3, :3])
    assert d.max() <= h * (1 + 1e-12) and turn.max() <= a * (1 + 1e-9)
    for k in range(len(waypoints) - 1):
        i0, i1 = path.knot_index[k], path.knot_index[k + 1]
        length = np.linalg.norm(waypoints[k + 1, :3, 3] - waypoints[k, :3, 3])
        theta = angle(waypoints[k, :3, :3], waypoints[k + 1, :3, :3])
        assert i1 - i0 == max(math.ceil(length / h), math.ceil(theta / a))
        # equal steps: constant speed in both
        np.testing.assert_allclose(d[i0:i1], length / (i1 - i0), rtol=1e-9)
        np.testing.assert_allclose(turn[i0:i1], theta / (i1 - i0), rtol=1e-6, atol=1e-9)


def test_knots_are_exact_and_at_integer_s(waypoints):
    path = pose_path(waypoints, spacing=5.0, angular_spacing=0.1)
    np.testing.assert_array_equal(path.poses[path.knot_index], waypoints)
    np.testing.assert_array_equal(path.s[path.knot_index], np.arange(len(waypoints)))
    assert np.all(np.diff(path.s) > 0) and repr(path).startswith("PosePath(")


def test_shorter_arc_and_a_pure_rotation():
    w = np.stack([pose([0, 0, 0], [0, 0, 0]), pose([0, 0, 0.75 * math.tau], [0, 0, 0])])
    path = pose_path(w, spacing=1.0, angular_spacing=math.radians(10))
    # 270 degrees one way is 90 the other: 9 steps of 10 degrees, turning through -z
    assert len(path) == 10
    turn = Rotation.from_matrix(path.poses[:, :3, :3]).as_rotvec()
    expected = np.outer(np.arange(10), [0, 0, -math.radians(10)])
    np.testing.assert_allclose(turn, expected, atol=1e-12)
    np.testing.assert_array_equal(path.positions, 0.0)


def test_line_path_and_polyline_take_poses(waypoints):
    path = pose_path(waypoints, spacing=7.0, angular_spacing=0.05)
    both = line_path(waypoints, spacing=7.0, angular_spacing=0.05)
    np.testing.assert_array_equal(both, path.poses)
    fixed = line_path(waypoints, n_per_segment=4)
    assert fixed.shape == (3 * 4 + 1, 4, 4)
    np.testing.assert_array_equal(fixed[::3], waypoints)
    f = polyline(waypoints)
    np.testing.assert_allclose(f(path.s), path.poses, atol=1e-12)
    np.testing.assert_array_equal(f(np.arange(5.0)), waypoints)
    assert f(np.array([[0.5, 1.5]])).shape == (1, 2, 4, 4)
    # points still work as before, without angular_spacing
    assert arm5dof.line_path(waypoints[:, :3, 3], spacing=7.0).shape[1] == 3


def test_bad_input_names_the_argument(waypoints):
    bent = waypoints.copy()
    bent[2, 0, 0] += 1e-6
    mirrored = waypoints.copy()
    mirrored[1, :3, 0] *= -1
    row = waypoints.copy()
    row[0, 3, 0] = 1.0
    nan = waypoints.copy()
    nan[4, 1, 3] = np.nan
    cases = [
        (bent, r"waypoints\[2\]: the rotation part is not a rotation matrix"),
        (mirrored, r"waypoints\[1\]: .*det = -1"),
        (row, r"waypoints\[0\]: expected the last row 0 0 0 1"),
        (nan, r"waypoints\[4\]: .*NaN"),
        (waypoints[:1], r"waypoints: expected shape \(K, 4, 4\) .* got shape \(1, 4, 4\)"),
        (waypoints[:, :3, :3], r"waypoints: expected shape \(K, 4, 4\)"),
    ]
    for w, message in cases:
        with pytest.raises(InputError, match=message):
            pose_path(w, spacing=1.0, angular_spacing=0.1)
    for kw, message in [
        ({"spacing": 0.0, "angular_spacing": 0.1}, "spacing: expected a positive length"),
        ({"spacing": 1.0, "angular_spacing": -1.0}, "angular_spacing: expected a positive"),
        ({"spacing": 1.0, "angular_spacing": math.nan}, "angular_spacing: expected a finite"),
        ({"spacing": 1.0, "angular_spacing": 1e-300}, "angular_spacing: .* at most"),
        ({"spacing": None, "angular_spacing": 0.1}, "give both spacing= .* angular_spacing="),
    ]:
        with pytest.raises(InputError, match=message):
            pose_path(waypoints, **kw)
    with pytest.raises(InputError, match="angular_spacing: only for waypoints that are poses"):
        line_path(waypoints[:, :3, 3], spacing=1.0, angular_spacing=0.1)
    with pytest.raises(arm5dof.InputTypeError, match="waypoints: expected real numbers"):
        pose_path(np.full((2, 4, 4), "1"), spacing=1.0, angular_spacing=0.1)


def test_quaternions_match_scipy_on_every_branch(rng):
    from arm5dof._rotations import matrix_from_quat, quat_from_matrix

    # random rotations and half turns about each axis and a diagonal (Shepperd's
    # four branches: w, x, y or z the largest component)
    axes = (
        np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]])
        / np.array([1, 1, 1, 3**0.5])[:, None]
    )
    rots = Rotation.concatenate(
        [Rotation.random(200, random_state=rng), Rotation.from_rotvec(math.pi * axes)]
    )
    m = rots.as_matrix()
    q = quat_from_matrix(m)
    ref = np.roll(rots.as_quat(), 1, axis=-1)  # (x, y, z, w) -> (w, x, y, z)
    same = np.minimum(np.abs(q - ref).max(-1), np.abs(q + ref).max(-1))
    assert same.max() < 1e-12 and np.all(q[:, 0] >= 0)
    np.testing.assert_allclose(matrix_from_quat(q), m, atol=1e-12)


@pytest.mark.parametrize("phi_via, phi_goal", [(0.4, 1.0), (2.0, 4.5), (5.0, 6.0)])
def test_arc_through_the_via_pose(rng, phi_via, phi_goal):
    c, r = np.array([10.0, -20.0, 5.0]), 30.0
    e1, e2 = np.array([1.0, 0, 0]), np.array([0, 0.6, 0.8])  # a tilted plane
    point = lambda phi: c + r * (math.cos(phi) * e1 + math.sin(phi) * e2)  # noqa: E731
    rots = Rotation.random(3, random_state=rng).as_rotvec()
    w = [pose(rots[0], point(0.0)), pose(rots[1], point(phi_via)), pose(rots[2], point(phi_goal))]
    h, a = 2.0, math.radians(4)
    path = arc_path(*w, spacing=h, angular_spacing=a)
    np.testing.assert_array_equal(path.poses[path.knot_index], np.stack(w))
    np.testing.assert_array_equal(path.s[path.knot_index], [0, 1, 2])
    d = path.positions - c
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), r, rtol=1e-12)
    np.testing.assert_allclose(d @ np.cross(e1, e2), 0.0, atol=1e-10)
    phi = np.unwrap(np.arctan2(d @ e2, d @ e1))
    np.testing.assert_allclose(phi[path.knot_index], [0.0, phi_via, phi_goal], atol=1e-10)
    for k, (p0, p1) in enumerate([(0.0, phi_via), (phi_via, phi_goal)]):
        i0, i1 = path.knot_index[k], path.knot_index[k + 1]
        theta = angle(w[k][:3, :3], w[k + 1][:3, :3])
        assert i1 - i0 == max(math.ceil(r * (p1 - p0) / h), math.ceil(theta / a))
        np.testing.assert_allclose(np.diff(phi[i0 : i1 + 1]), (p1 - p0) / (i1 - i0), rtol=1e-9)
        u = path.s[i0 : i1 + 1] - k
        ref = Slerp([0.0, 1.0], Rotation.from_matrix([w[k][:3, :3], w[k + 1][:3, :3]]))(u)
        np.testing.assert_allclose(path.poses[i0 : i1 + 1, :3, :3], ref.as_matrix(), atol=1e-12)


def test_arc_bad_input_names_the_argument():
    a, b, c = (pose([0, 0, 0], p) for p in ([0, 0, 0], [1, 1, 1], [2, 2, 2]))
    with pytest.raises(InputError, match="via: its position is on the line"):
        arc_path(a, b, c, spacing=0.1, angular_spacing=0.1)
    with pytest.raises(InputError, match="via: its position is on the line"):
        arc_path(a, a, c, spacing=0.1, angular_spacing=0.1)
    with pytest.raises(InputError, match=r"goal: expected a 4x4 pose, got shape \(3,\)"):
        arc_path(a, b, [1, 2, 3], spacing=0.1, angular_spacing=0.1)
    bent = c.copy()
    bent[0, 1] = 0.5
    with pytest.raises(InputError, match="start: the rotation part is not a rotation"):
        arc_path(bent, b, c, spacing=0.1, angular_spacing=0.1)
    with pytest.raises(InputError, match="spacing: expected a positive length"):
        arc_path(a, pose([0, 0, 0], [0, 1, 0]), c, spacing=-1, angular_spacing=0.1)


@pytest.fixture
def corner() -> list[np.ndarray]:
    """A right-angle corner at (100, 0, 0), a turn of 1 rad about z on the way."""
    return [pose([0, 0, 0], [0, 0, 0]), pose([0, 0, 1], [100, 0, 0]), pose([0, 0, 1], [100, 60, 0])]


def test_blend_is_the_tangent_arc_of_the_corner_radius(corner):
    h, a, r = 1.0, 0.01, 10.0
    path = pose_path(corner, spacing=h, angular_spacing=a, blend=r)
    p = path.positions
    # a 90-degree turn blended at 10 from the corner: the circle of radius 10 about
    # (90, 10, 0), from (90, 0, 0) to (100, 10, 0)
    on_arc = (p[:, 0] > 90) & (p[:, 1] < 10)
    np.testing.assert_allclose(np.linalg.norm(p[on_arc] - [90, 10, 0], axis=1), 10, rtol=1e-12)
    on_lines = ~on_arc
    assert np.all((p[on_lines, 1] == 0) | (np.abs(p[on_lines, 0] - 100) < 1e-12))
    assert np.any(np.all(np.abs(p - [90, 0, 0]) < 1e-12, axis=1))  # leaves the line there
    # the blended waypoint's sample: the arc's middle, at s = 1
    mid = [90 + 10 * math.sqrt(0.5), 10 - 10 * math.sqrt(0.5), 0]
    np.testing.assert_allclose(p[path.knot_index[1]], mid, atol=1e-12)
    assert path.s[path.knot_index[1]] == 1.0
    np.testing.assert_array_equal(path.poses[path.knot_index[[0, 2]]], [corner[0], corner[2]])
    # spacings hold, and the direction of travel turns gradually (tangent arc)
    step = np.diff(p, axis=0)
    d = np.linalg.norm(step, axis=1)
    assert d.max() <= h * (1 + 1e-12)
    assert angle(path.poses[:-1, :3, :3], path.poses[1:, :3, :3]).max() <= a * (1 + 1e-9)
    cos = np.sum(step[1:] * step[:-1], axis=1) / (d[1:] * d[:-1])
    assert np.arccos(np.clip(cos, -1, 1)).max() <= h / r * 1.01
    # the rotation in the blend: SLERP between the poses where it leaves and joins
    i0, i1 = np.flatnonzero(on_arc)[[0, -1]] + [-1, 1]
    u = np.linspace(0, 1, i1 - i0 + 1)
    ref = Slerp([0, 1], Rotation.from_matrix(path.poses[[i0, i1], :3, :3]))(u)
    np.testing.assert_allclose(path.poses[i0 : i1 + 1, :3, :3], ref.as_matrix(), atol=1e-9)


def test_blend_shrinks_to_half_a_segment_and_zero_is_sharp(corner):
    big = pose_path(corner, spacing=1.0, angular_spacing=0.01, blend=1000.0)
    # limited to half the shorter segment (60 / 2): leaves the first line at x = 70
    assert np.any(np.all(np.abs(big.positions - [70, 0, 0]) < 1e-12, axis=1))
    assert big.positions[:, 0].max() <= 100 + 1e-12 and big.positions[:, 1].min() >= -1e-12
    sharp = pose_path(corner, spacing=1.0, angular_spacing=0.01)
    for none in (0.0, None):
        same = pose_path(corner, spacing=1.0, angular_spacing=0.01, blend=none)
        np.testing.assert_array_equal(same.poses, sharp.poses)
    straight = [corner[0], pose([0, 0, 1], [50, 0, 0]), corner[1]]  # no corner to blend
    path = pose_path(straight, spacing=1.0, angular_spacing=0.01, blend=5.0)
    np.testing.assert_array_equal(path.poses[path.knot_index], np.stack(straight))


def test_blend_bad_input(corner):
    for blend, message in [(-1.0, "blend: expected a corner radius >= 0"), (math.nan, "blend: ")]:
        with pytest.raises(InputError, match=message):
            pose_path(corner, spacing=1.0, angular_spacing=0.1, blend=blend)
    twice = [corner[0], corner[1], corner[1], corner[2]]
    with pytest.raises(
        InputError, match=r"blend: waypoints\[1\] and waypoints\[2\] are at the same"
    ):
        pose_path(twice, spacing=1.0, angular_spacing=0.1, blend=1.0)
