"""Collision checking: primitives against analytic distances, the Scene and the
arm's collision methods, and bad input."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import arm5dof
from arm5dof import Arm, Scene
from arm5dof.collide import checker


def probe(shape: dict, origin=None) -> Arm:
    """A one-joint prismatic arm along x carrying ``shape`` on its link: joint
    value ``x`` puts the shape's centre at (x, 0, 0)."""
    arm = Arm.from_joints([{"kind": "P", "axis": [1, 0, 0], "lower": -10, "upper": 10}])
    return arm.with_collision({1: dict(shape, origin=np.eye(4) if origin is None else origin)})


def at(x, y, z):
    t = np.eye(4)
    t[:3, 3] = [x, y, z]
    return t


X = np.linspace(-3, 3, 61)[:, None]


@pytest.mark.parametrize(
    "shape, obstacle, expected",
    [
        # sphere r=0.5 against a sphere r=1 at the origin: |x| - 1.5
        ({"kind": "sphere", "radius": 0.5}, ("sphere", 1.0), lambda x: abs(x) - 1.5),
        # sphere against the half-space x <= -1 (normal +x): x - 0.5 + 1
        ({"kind": "sphere", "radius": 0.5}, ("halfspace",), lambda x: x + 0.5),
        # capsule along z (r 0.25, length 2) against a capsule along z at the origin
        (
            {"kind": "capsule", "radius": 0.25, "length": 2.0},
            ("capsule", 0.5, 1.0),
            lambda x: abs(x) - 0.75,
        ),
        # sphere against a unit box (sides 2): outside |x| - 1 - 0.5; inside the
        # depth to the nearest face, 1 - |x| + 0.5, with the sign
        (
            {"kind": "sphere", "radius": 0.5},
            ("box", [2.0, 2.0, 2.0]),
            lambda x: abs(x) - 1.5,
        ),
        # sphere against a cylinder along z of radius 1: the same along x
        ({"kind": "sphere", "radius": 0.5}, ("cylinder", 1.0, 4.0), lambda x: abs(x) - 1.5),
    ],
)
def test_primitive_distances_match_formulas(shape, obstacle, expected):
    arm = probe(shape)
    scene = Scene()
    kind, *args = obstacle
    if kind == "halfspace":
        scene.add_halfspace([1, 0, 0], -1.0)
    elif kind == "box":
        scene.add_box(args[0])
    else:
        getattr(scene, f"add_{kind}")(*args)
    d, pairs = arm.collision_distance(X, scene)
    want = np.array([expected(x) for x in X[:, 0]])
    np.testing.assert_allclose(d, want, atol=1e-9)
    assert pairs[0] == ("link1", "scene[0]")
    yes = arm.in_collision(X, scene)
    clear = np.abs(want) > 1e-9
    np.testing.assert_array_equal(yes[clear], want[clear] < 0)


def test_points_and_meshes_as_obstacles():
    arm = probe({"kind": "sphere", "radius": 0.1})
    pts = np.array([[1.0, 0.0, 0.0], [2.0, 0.5, 0.0]])
    scene = Scene().add_points(pts, radius=0.2)
    d, _ = arm.collision_distance([0.0], scene)
    assert d == pytest.approx(1.0 - 0.3, abs=1e-9)
    cube = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    scene = Scene().add_mesh(cube - 0.5, at(2, 0, 0))  # a unit cube from its vertices
    d, _ = arm.collision_distance([0.0], scene)
    assert d == pytest.approx(2.0 - 0.5 - 0.1, abs=1e-9)
    assert arm.in_collision([1.5], scene) and not arm.in_collision([1.3], scene)
    (o,) = scene.obstacles
    assert o.kind == "mesh" and o.points.shape == (8, 3) and o.source is None
    np.testing.assert_array_equal(o.pose, at(2, 0, 0))


def test_scene_records_what_was_added():
    s = Scene().add_box([1, 2, 3], [0, 0, 1]).add_halfspace([0, 0, 2], 1.0).add_capsule(0.1, 1.0)
    assert len(s) == 3 and "box, halfspace, capsule" in repr(s)
    box, half, cap = s.obstacles
    assert box.kind == "box" and box.size == [1, 2, 3] and box.pose[2, 3] == 1
    # the normal is normalised, the offset with it
    assert half.size == [0, 0, 1, 0.5]
    assert cap.size == [0.1, 1.0]


def test_paper_arm_with_capsules():
    arm = arm5dof.paper_arm().with_collision(radius=2.0)
    # a capsule per link of non-zero length; links that meet at a joint are
    # adjacent
    assert [s.link for s in arm.collisions] == ["link2", "link4", "link5"]
    assert ("link2", "link4", "Adjacent") in arm.disabled_collision_pairs
    assert not arm.in_collision(arm.qmid)
    # a floor 1 mm below the base is clear; one above it is not
    assert not arm.in_collision(arm.qmid, Scene().add_halfspace([0, 0, 1], -1.0 - 200))
    assert arm.in_collision(arm.qmid, Scene().add_halfspace([0, 0, 1], 5.0))
    m = arm.collision_matrix(samples=500)
    assert m.samples == 500 and len(m.pairs) == len(m.counts)
    assert "samples=500" in repr(m)


def test_batches_equal_single_calls_and_self_collision_can_be_off():
    arm = arm5dof.paper_arm().with_collision(radius=3.0)
    scene = Scene().add_sphere(40.0, [30, -80, 14])
    q = np.random.default_rng(1).uniform(arm.lower, arm.upper, (2000, 5))
    yes = arm.in_collision(q, scene)
    d, pairs = arm.collision_distance(q, scene)
    assert yes.any() and not yes.all()
    for k in range(0, 2000, 199):
        assert arm.in_collision(q[k], scene) == yes[k]
        assert arm.collision_distance(q[k], scene) == (d[k], pairs[k])
    off = arm.in_collision(q, scene, self_collision=False)
    assert np.all(off <= yes)


def test_panda_style_disabled_pairs_are_not_checked():
    arm = arm5dof.paper_arm().with_collision(radius=3.0)
    c = checker(arm)
    assert c.pairs == [("link2", "link5")]
    arm2 = arm._rebuilt(
        disabled_collision_pairs=list(arm.disabled_collision_pairs) + [("link5", "link2", "Never")]
    )
    assert checker(arm2).pairs == []
    assert arm2.collision_distance(arm.qmid) == (np.inf, None)


def test_bad_input_is_a_clear_error(tmp_path):
    arm = arm5dof.paper_arm().with_collision(radius=2.0)
    with pytest.raises(arm5dof.InputError, match=r"q\[1\]: expected a finite number"):
        arm.in_collision([0, np.nan, 0, 0, 0])
    with pytest.raises(arm5dof.InputError, match="meshes: expected 'hull' or 'as_given'"):
        arm.in_collision(arm.qmid, meshes="convex")
    with pytest.raises(arm5dof.InputTypeError, match="scene: expected an arm5dof.Scene"):
        arm.in_collision(arm.qmid, scene=[1, 2])
    with pytest.raises(arm5dof.InputError, match="normal"):
        Scene().add_halfspace([0, 0, 0], 1.0)
    with pytest.raises(arm5dof.InputError, match=r"add_box: size\[2\].*needs a volume"):
        Scene().add_box([1, 1, 0])
    with pytest.raises(arm5dof.InputError, match="no link named 'elbow'"):
        arm.with_collision({"elbow": 1.0})
    with pytest.raises(arm5dof.InputError, match="radius > 0"):
        arm.with_collision({2: -1.0})
    with pytest.raises(arm5dof.InputError, match="at least 1"):
        arm.collision_matrix(samples=0)
    # a missing mesh names the file and the link
    shape = arm5dof._core.LinkShape(
        link="link4", frame=4, origin=np.eye(4), kind="mesh", filename=str(tmp_path / "gone.stl")
    )
    broken = arm._rebuilt(collisions=[shape])
    with pytest.raises(arm5dof.ArmDefinitionError, match=r"link4.*gone\.stl.*not found"):
        broken.in_collision(arm.qmid)


def write_stl(path, triangles) -> None:
    """A binary STL of ``triangles`` (k, 3, 3)."""
    import struct

    with open(path, "wb") as f:
        f.write(b"\0" * 80 + struct.pack("<I", len(triangles)))
        for t in triangles:
            f.write(struct.pack("<12fH", 0, 0, 0, *np.ravel(t), 0))


def tetrahedron():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    return [v[[0, 2, 1]], v[[0, 1, 3]], v[[0, 3, 2]], v[[1, 2, 3]]]


def test_mesh_files_holes_degenerate_triangles_and_nan(tmp_path):
    arm = probe({"kind": "sphere", "radius": 0.1})
    # a tetrahedron with one face missing (a hole) and a degenerate triangle:
    # the hull is the whole tetrahedron; the degenerate triangle is dropped
    tris = tetrahedron()[:3] + [np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0]], float)]
    write_stl(tmp_path / "holey.stl", tris)
    scene = Scene().add_mesh(tmp_path / "holey.stl", at(2, 0, 0))
    d, _ = arm.collision_distance([0.0], scene)
    assert d == pytest.approx(2.0 - 0.1, abs=1e-6)
    as_given = Scene().add_mesh(tmp_path / "holey.stl", at(2, 0, 0), hull=False)
    d, _ = arm.collision_distance([0.0], as_given)
    assert d == pytest.approx(2.0 - 0.1, abs=1e-6)
    write_stl(tmp_path / "nan.stl", [np.array([[0, 0, 0], [1, np.nan, 0], [0, 1, 0]])])
    with pytest.raises(arm5dof.ArmDefinitionError, match=r"nan\.stl: vertex 1"):
        Scene().add_mesh(tmp_path / "nan.stl")
    with pytest.raises(arm5dof.ArmDefinitionError, match="not found"):
        Scene().add_mesh(tmp_path / "missing.obj")
    with pytest.raises(arm5dof.InputError, match="vertices"):
        Scene().add_mesh([[0, 0, np.inf], [1, 0, 0], [0, 1, 0], [0, 0, 1]])


def test_a_huge_mesh_is_refused_before_it_is_read(tmp_path):
    """A 100 MB binary STL (2 million triangles, sparse on disk) with a 200 MB
    memory budget: a MemoryLimitError naming the file before anything is read,
    in a subprocess with a timeout."""
    path = tmp_path / "huge.stl"
    with open(path, "wb") as f:
        f.write(b"\0" * 80 + (2_000_000).to_bytes(4, "little"))
        f.truncate(84 + 50 * 2_000_000)
    code = f"""
import arm5dof, arm5dof._memory as m
m.memory_budget = lambda: 200 << 20
try:
    arm5dof.Scene().add_mesh({str(path)!r})
except arm5dof.MemoryLimitError as e:
    print("refused:", e)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert "refused:" in out.stdout and "huge.stl" in out.stdout, out.stdout + out.stderr
