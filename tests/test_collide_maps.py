"""Issue 22, the maps, placement, trajectories and scene files with collisions.

Every number is checked against an independent computation: the maps against
``arm.in_collision`` on the map's own configurations (and a numpy count of their
voxels), the removed counts recounted, trajectory checks against dense
``in_collision`` on sampled configurations, placement's links against the scene
moved into the arm's frame, scene files by round trips.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import arm5dof
from arm5dof import _core

DEG = math.pi / 180
#: The paper grid's steps (10 deg, 10 mm).
STEP = [10.0 * DEG, 10.0, 10.0 * DEG, 10.0 * DEG, 10.0 * DEG]


@pytest.fixture(scope="module")
def arm():
    return arm5dof.paper_arm().with_collision(radius=4.0)


@pytest.fixture(scope="module")
def table():
    """A floor and a plate that some of the paper grid's configurations reach into."""
    return arm5dof.Scene().add_halfspace([0, 0, 1], -40.0).add_box([120, 80, 10], [60, -90, 0])


def _grid_free(arm, scene, self_collision):
    """The grid's configurations and which are collision-free (the reference)."""
    ws = arm5dof.workspace_grid(arm, STEP)
    q = ws.q(np.arange(ws.count))
    return ws, q, ~np.asarray(arm.in_collision(q, scene, self_collision=self_collision))


def _voxel_counts(points, voxel, base, shape):
    """Configurations per voxel of ``points``, counted in numpy (as the core bins)."""
    idx = np.floor(points * (1.0 / voxel)).astype(np.int64) - np.asarray(base)
    counts = np.zeros(shape, dtype=np.int64)
    np.add.at(counts, tuple(idx.T), 1)
    return counts


@pytest.mark.parametrize("self_collision", [False, True])
@pytest.mark.parametrize("manip", [False, True])
def test_grid_map_counts_exactly_the_free_configurations(arm, table, self_collision, manip):
    ws, q, free = _grid_free(arm, table, self_collision)
    assert 0 < free.sum() < len(free)  # the scene removes some, not all
    rm = arm5dof.reachability_map(
        arm,
        step=STEP,
        voxel=10.0,
        manipulability=manip,
        scene=table,
        self_collision=self_collision,
    )
    assert rm.total == free.sum() == rm.counts.sum()
    assert rm.removed_in_collision == (~free).sum()
    assert rm.collision_free_fraction == pytest.approx(free.mean())
    want = _voxel_counts(ws.points[free], 10.0, rm.base, rm.counts.shape)
    np.testing.assert_array_equal(rm.counts, want)
    assert "removed in collision" in repr(rm)


def test_map_without_a_check_is_unchanged(arm):
    a = arm5dof.reachability_map(arm, step=STEP, voxel=10.0)
    b = arm5dof.reachability_map(arm, step=STEP, voxel=10.0, scene=None, self_collision=False)
    np.testing.assert_array_equal(a.counts, b.counts)
    assert b.removed_in_collision == 0 and b.collision_free_fraction == 1.0


def test_sample_map_removes_the_colliding_samples(arm, table):
    n = 20_000
    q = np.asarray(_core.sample_configs(arm, 0, n, seed=3))
    hit = np.asarray(arm.in_collision(q, table, self_collision=False))
    assert 0 < hit.sum() < n
    blind = arm5dof.reachability_map(arm, samples=n, voxel=10.0, seed=3)
    rm = arm5dof.reachability_map(arm, samples=n, voxel=10.0, seed=3, scene=table)
    assert rm.removed_in_collision == hit.sum()
    assert rm.total == n - hit.sum() == rm.counts.sum()
    # the free samples' voxels: the blind map's counts minus those of the colliding ones
    pts = np.asarray(arm.position(q[~hit]))
    want = _voxel_counts(pts, 10.0, rm.base, rm.counts.shape)
    assert np.abs(rm.counts - want).sum() <= 2  # M_k v vs FK: a point on a voxel face
    assert blind.total == n


def test_workspace_grid_keeps_the_free_configurations(arm, table):
    ws, q, free = _grid_free(arm, table, True)
    got = arm5dof.workspace_grid(arm, STEP, frames=True, scene=table, self_collision=True)
    np.testing.assert_array_equal(got.index, np.flatnonzero(free))
    np.testing.assert_array_equal(got.points, ws.points[free])
    np.testing.assert_array_equal(got.q(got.index), q[free])
    assert got.joint_points.shape == (free.sum(), arm.dof + 1, 3)
    assert got.removed_in_collision == (~free).sum()
    assert got.collision_free_fraction == pytest.approx(free.mean())


def test_capability_grid_sets_only_free_bits(arm, table):
    ws, q, free = _grid_free(arm, table, False)
    kw = dict(voxel=20.0, step=STEP, directions=50)
    blind = arm5dof.capability_map(arm, **kw)
    cm = arm5dof.capability_map(arm, **kw, scene=table)
    assert cm.removed_in_collision == (~free).sum()
    assert cm.collision_free_fraction == pytest.approx(free.mean())
    # the free configurations' voxels and directions, binned in numpy
    poses = np.asarray(arm.fk(q[free]))
    idx = np.floor(poses[:, :3, 3] / 20.0).astype(np.int64) - cm.base
    d = cm.nearest_direction(poses[:, :3, 2])
    want = np.zeros(cm.bits.shape[:3] + (len(cm.directions),), dtype=bool)
    want[idx[:, 0], idx[:, 1], idx[:, 2], d] = True
    got = np.unpackbits(cm.bits.view(np.uint8), axis=-1, bitorder="little")
    np.testing.assert_array_equal(got[..., : len(cm.directions)].astype(bool), want)
    assert blind.counts.sum() > cm.counts.sum()


#: A 6-DOF arm with a spherical wrist (mm, +-180 deg), as tests/test_capability.py's.
SIX_DOF = [
    ("R", 0, 0, 0, 90),
    ("R", 0, 0, 100, 0),
    ("R", 90, 0, 0, 90),
    ("R", 0, 100, 0, -90),
    ("R", 0, 0, 0, 90),
    ("R", 0, 30, 0, 0),
]


def test_capability_ik_claims_only_free_solutions():
    arm = arm5dof.Arm.from_dh(SIX_DOF, lower=[-180] * 6, upper=[180] * 6, degrees=True)
    arm = arm.with_collision(radius=5.0)
    floor = arm5dof.Scene().add_halfspace([0, 0, 1], -60.0)
    kw = dict(voxel=80.0, directions=12, method="ik")
    cm = arm5dof.capability_map(arm, **kw)
    base, dims = _core.arm_frame(arm, 80.0)
    acc = _core.CapabilityAccumulator(base, dims, 80.0, cm.directions, per_thread=False)
    blind = _core.CapabilityAccumulator(base, dims, 80.0, cm.directions, per_thread=False)
    acc.set_filter(arm, floor)
    rows = range(dims[0] * dims[1])
    q = np.concatenate([acc.ik_row(arm, r)[2] for r in rows])
    blind_q = np.concatenate([blind.ik_row(arm, r)[2] for r in rows])
    assert len(q) and not np.asarray(arm.in_collision(q, floor, self_collision=False)).any()
    assert np.asarray(arm.in_collision(blind_q, floor, self_collision=False)).any()
    assert acc.removed > 0
    free = arm5dof.capability_map(arm, **kw, scene=floor)
    assert free.removed_in_collision > 0 and 0 < free.collision_free_fraction < 1
    assert 0 < free.counts.sum() < cm.counts.sum()
    assert free.counts.sum() == len(q)  # the map's claims are the rows' claims


def _small_map(arm):
    return arm5dof.capability_map(arm, voxel=20.0, samples=50_000, directions=50)


def _tasks(arm, k):
    """Points the arm reaches from its own base."""
    return np.asarray(arm.position(np.asarray(_core.sample_configs(arm, 0, k, seed=5))))


def test_placement_moves_the_links_with_the_base(arm):
    tasks = _tasks(arm, 3) + [30.0, 20.0, 0.0]
    scene = arm5dof.Scene().add_box([400, 400, 10], [0, 0, -30])
    kw = dict(region=((-100, 100), (-100, 100)), step=50.0, yaw=4, candidates=3)
    kw["capability"] = _small_map(arm)
    got = arm5dof.base_placement(arm, tasks, **kw, scene=scene)
    blind = arm5dof.base_placement(arm, tasks, **kw)
    assert any(c.reached.any() for c in got)
    for c in got:
        placed = arm.with_base(c.base @ np.asarray(arm.base))
        q = c.q[c.reached]
        if len(q):
            assert not np.asarray(placed.in_collision(q, scene, self_collision=False)).any()
            # the placed arm's links are the arm's moved by the base
            f = np.asarray(placed.link_frames(q[0]))
            np.testing.assert_allclose(f, c.base @ np.asarray(arm.link_frames(q[0])), atol=1e-9)
        # the same check with the obstacle moved into the arm's frame instead
        inv = np.linalg.inv(c.base)
        local = arm5dof.Scene().add_box([400, 400, 10], inv @ _translation([0, 0, -30]))
        qs = np.nan_to_num(c.q)
        a = np.asarray(placed.in_collision(qs, scene, self_collision=False))
        b = np.asarray(arm.in_collision(qs, local, self_collision=False))
        np.testing.assert_array_equal(a, b)
    assert sum(c.removed_in_collision for c in got) >= 0
    assert len(got) == len(blind)


def _translation(p):
    t = np.eye(4)
    t[:3, 3] = p
    return t


def test_placement_counts_the_tasks_lost_to_collisions(arm):
    # a box right where the arm stands: every solution from a base there collides
    tasks = _tasks(arm, 2)
    scene = arm5dof.Scene().add_box([30, 30, 400], [0, 0, 0])
    kw = dict(region=((0, 0), (0, 0)), step=1.0, yaw=1, candidates=1)
    kw["capability"] = _small_map(arm)
    blind = arm5dof.base_placement(arm, tasks, **kw)[0]
    got = arm5dof.base_placement(arm, tasks, **kw, scene=scene)[0]
    assert got.removed_in_collision == int(blind.reached.sum()) > 0
    assert not got.reached.any() and got.collision_free_fraction == 0.0
    assert "removed in collision" in repr(got)


def _through_the_plate(arm):
    """A stop-and-go trajectory whose middle knot puts a link into a plate."""
    mid = np.asarray(arm.qmid, dtype=float)
    q = np.array([mid, mid + [0.5, 50.0, 0.3, 0.2, 0.1], mid + [1.0, 0.0, 0.5, 0.5, 0.5]])
    q = np.clip(q, arm.lower, arm.upper)
    p = np.asarray(arm.position(q[1]))
    plate = arm5dof.Scene().add_sphere(8.0, p)
    return arm5dof.stop_and_go(q, m=5), plate


def test_check_collisions_finds_the_first_colliding_instant(arm):
    traj, plate = _through_the_plate(arm)
    got = traj.check_collisions(arm, plate, self_collision=False, resolution=0.005)
    assert got.collides and got.pair is not None and "scene[0]" in got.pair
    assert bool(arm.in_collision(traj.poly(got.time), plate, self_collision=False))
    # the reference: a dense time grid; nothing collides before the reported time
    t = np.linspace(traj.t[0], traj.t[-1], 40_001)
    hit = np.asarray(arm.in_collision(traj.poly(t), plate, self_collision=False))
    first = t[np.argmax(hit)]
    step = 0.005 / np.max(np.asarray(traj.peak_qd) / 1.0)
    assert first - (t[1] - t[0]) <= got.time <= first + step
    far = arm5dof.Scene().add_sphere(1.0, [0, 0, -500])
    free = traj.check_collisions(arm, far, self_collision=False)
    assert not free.collides and free.time is None and free.checked > traj.t.size


def test_check_collisions_resolution_bounds_the_joint_steps(arm):
    from arm5dof.trajectories.collisions import dense_times

    traj, _ = _through_the_plate(arm)
    res = np.full(arm.dof, 0.02)
    t = dense_times(traj, res)
    q = np.asarray(traj.poly(t))
    assert np.all(np.abs(np.diff(q, axis=0)) <= res * (1 + 1e-9))
    assert np.isin(traj.t, t).all()
    with pytest.raises(arm5dof.InputError, match="resolution"):
        traj.check_collisions(arm, None, resolution=0.0)


def test_time_optimal_refuses_a_path_that_collides(arm):
    traj, plate = _through_the_plate(arm)
    v, a = np.full(arm.dof, 1.0), np.full(arm.dof, 2.0)
    with pytest.raises(arm5dof.InputError, match="collides at t ="):
        arm5dof.time_optimal(traj.q_knots, vmax=v, amax=a, arm=arm, scene=plate)
    with pytest.raises(arm5dof.InputError, match="pass arm="):
        arm5dof.time_optimal(traj.q_knots, vmax=v, amax=a, scene=plate)
    far = arm5dof.Scene().add_sphere(1.0, [0, 0, -500])
    tr = arm5dof.time_optimal(traj.q_knots, vmax=v, amax=a, arm=arm, scene=far)
    plain = arm5dof.time_optimal(traj.q_knots, vmax=v, amax=a, arm=arm)
    np.testing.assert_array_equal(tr.q, plain.q)


def test_jerk_limited_refuses_a_path_that_collides(arm):
    pytest.importorskip("ruckig")
    traj, plate = _through_the_plate(arm)
    v, a, j = np.full(arm.dof, 1.0), np.full(arm.dof, 2.0), np.full(arm.dof, 10.0)
    with pytest.raises(arm5dof.InputError, match="jerk_limited: the path collides"):
        arm5dof.jerk_limited(traj.q_knots, vmax=v, amax=a, jmax=j, arm=arm, scene=plate)


def _every_kind():
    pose = np.eye(4)
    pose[:3, :3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    pose[:3, 3] = [0.1, -2.5, 1e-17]
    tet = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    return (
        arm5dof.Scene()
        .add_box([1.0, 2.0, 3.0 + 1e-12], pose)
        .add_sphere(0.3, [1.0, 2.0, 3.0])
        .add_cylinder(0.2, 1.5, pose)
        .add_capsule(0.25, 0.75)
        .add_halfspace([0.0, 0.0, 1.0], -0.1)
        .add_halfspace([0.0, 3.0, 4.0], 1.0)
        .add_mesh(tet * 0.5, pose, faces=faces)
        .add_mesh(tet * 2.0, None, faces=faces, hull=False)
        .add_points([[0.0, 0.0, 1.0], [1.0 / 3, 0.5, 2.0]], 0.05)
    )


def _same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a.obstacles, b.obstacles):
        assert x.kind == y.kind and x.hull == y.hull
        np.testing.assert_array_equal(x.size, y.size)
        np.testing.assert_array_equal(x.pose, y.pose)
        np.testing.assert_array_equal(x.points, y.points)
        np.testing.assert_array_equal(x.faces, y.faces)


def test_scene_toml_round_trip_is_exact(tmp_path):
    scene = _every_kind()
    path = tmp_path / "scene.toml"
    scene.save(path)
    back = arm5dof.Scene.load(path)
    _same(scene, back)
    back.save(tmp_path / "again.toml")
    assert (tmp_path / "again.toml").read_text() == path.read_text()
    arm = arm5dof.paper_arm().with_collision(radius=4.0)
    q = np.asarray(_core.sample_configs(arm, 0, 2_000, seed=1))
    np.testing.assert_array_equal(arm.in_collision(q, scene), arm.in_collision(q, back))


@pytest.mark.parametrize(
    "text, match",
    [
        ("format = 'arm5dof scene 1'\n[[obstacles]]\nkind = 'cone'\n", r"obstacles\[0\]: kind"),
        ("format = 'arm5dof scene 1'\n[[obstacles]]\nkind = 'sphere'\n", "needs radius"),
        (
            "format = 'arm5dof scene 1'\n[[obstacles]]\nkind = 'box'\nsize = [1, 2]\n",
            r"obstacles\[0\]: size",
        ),
        (
            "format = 'arm5dof scene 1'\n[[obstacles]]\nkind = 'sphere'\nradius = 1\ncolour = 2\n",
            "unknown key",
        ),
        ("format = 'something else'\n", "format"),
        ("this is = = not toml", "not a valid TOML"),
    ],
)
def test_bad_scene_files_name_the_file_and_the_obstacle(tmp_path, text, match):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(arm5dof.InputError, match=match) as info:
        arm5dof.Scene.load(path)
    assert str(path) in str(info.value)


def test_collision_plot_draws_links_obstacles_and_hits(arm):
    from arm5dof.plot._collision import HIT_COLOR, LINK_COLOR

    q = np.asarray(arm.qmid, dtype=float)
    frames = np.asarray(arm.link_frames(q))
    shape = arm.collisions[-1]
    end = frames[shape.frame] @ np.asarray(shape.origin)
    center = end[:3, 3]
    tip = center + end[:3, 2] * (shape.length / 2 + shape.radius + 0.5)  # beyond its cap
    scene = arm5dof.Scene().add_sphere(3.0, center + [0, 0, 50.0]).add_sphere(1.0, tip)
    fig = arm5dof.plot.collision_scene(arm, q, scene, self_collision=False)
    ax = fig.axes[0]
    artists = {a.get_gid(): a for a in ax.collections if a.get_gid()}
    for s in arm.collisions:
        assert f"link:{s.link}" in artists
    assert {"scene[0]", "scene[1]"} <= set(artists)
    # the far sphere's facets lie on it
    verts = _vertices(artists["scene[0]"])
    np.testing.assert_allclose(
        np.linalg.norm(verts - (center + [0, 0, 50.0]), axis=1), 3.0, rtol=1e-9
    )
    # the capsule's facets lie at its radius from its segment
    verts = _vertices(artists[f"link:{shape.link}"])
    half = shape.length / 2
    a, b = (end @ [0, 0, -half, 1.0])[:3], (end @ [0, 0, half, 1.0])[:3]
    u = np.clip((verts - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
    dist = np.linalg.norm(verts - (a + u[:, None] * (b - a)), axis=1)
    np.testing.assert_allclose(dist, shape.radius, rtol=1e-6)
    import matplotlib.colors as mc

    hit = arm5dof.collide.links_in_contact(arm, q, scene, self_collision=False)
    assert hit == [shape.link]
    for s in arm.collisions:
        color = HIT_COLOR if s.link in hit else LINK_COLOR
        got = artists[f"link:{s.link}"].get_facecolor()[0][:3]
        np.testing.assert_allclose(got, mc.to_rgb(color))


def _vertices(collection):
    """The 3-D vertices of a surface (a Poly3DCollection: matplotlib keeps its
    polygons, padded, in ``_faces``), (k, 3)."""
    faces = np.ma.asarray(collection._faces)
    return np.ma.compress_rows(faces.reshape(-1, 3))


def test_cli_workspace_with_a_scene_file(tmp_path, table):
    from arm5dof.cli import main

    path = tmp_path / "table.toml"
    table.save(path)
    out = tmp_path / "free.npz"
    step = ["--degrees", "--step", "10"]
    args = ["workspace", *step, "--scene", str(path), "--capsules", "4", "--out", str(out), "-q"]
    assert main(args) == 0
    got = np.load(out)
    arm = arm5dof.paper_arm().with_collision(radius=4.0)
    _, q, free = _grid_free(arm, table, False)
    np.testing.assert_array_equal(got["index"], np.flatnonzero(free))
    assert main(["workspace", *step, "--scene", str(path), "--out", str(out), "-q"]) == 2
