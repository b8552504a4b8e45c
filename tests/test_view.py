"""The viewer without a browser: what it draws is what the library computes.

Scene nodes are checked against FK (their poses), the drag path against IK, the map
decimation against exact sums over the merged voxels, and bad input against the
error hierarchy. The page itself is checked in ``test_view_browser.py``.
"""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
import types

import numpy as np
import pytest

import arm5dof
from arm5dof import InputError, InputTypeError

pytest.importorskip("viser", reason='the viewer extra is missing: pip install "arm5dof[viewer]"')

from arm5dof.view import _colors  # noqa: E402
from arm5dof.view._geometry import (  # noqa: E402
    body_frames,
    matrix_from_quat,
    quat_from_matrix,
    quat_from_z,
    skeleton_points,
)
from arm5dof.view._maps import cloud_of, point_cloud  # noqa: E402


@pytest.fixture(scope="module")
def paper_viewer():
    v = arm5dof.view(arm5dof.paper_arm(), port=0)
    yield v
    v.close()


def test_import_arm5dof_stays_light():
    code = (
        "import sys, arm5dof; v = arm5dof.view; assert callable(v); "
        "heavy = [m for m in ('viser', 'trimesh', 'websockets') if m in sys.modules]; "
        "assert not heavy, heavy"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)


def test_the_module_is_the_function(paper_viewer):
    assert callable(arm5dof.view)
    assert arm5dof.view.view.__name__ == "view"
    assert type(paper_viewer).__name__ == "Viewer"
    assert paper_viewer.url.startswith("http://127.0.0.1:")


def test_nodes_are_where_fk_puts_them(paper_viewer):
    v, arm = paper_viewer, paper_viewer.arm
    q = arm.qmid + np.array([0.3, 50.0, -0.2, 0.3, -0.1])
    frames = v.set_q(q)
    np.testing.assert_allclose(frames, arm.fk_frames(q))
    s, d = v._scale, v.drawing
    tool = d.world_pose(d.tool_node)
    np.testing.assert_allclose(tool[:3, 3], arm.fk(q)[:3, 3] * s, atol=1e-12)
    np.testing.assert_allclose(tool[:3, :3], arm.fk(q)[:3, :3], atol=1e-9)
    # each link's cylinder runs from one skeleton point to the next
    pts = skeleton_points(arm, body_frames(arm, frames)) * s
    drawn = 0
    for k, (_, node) in d._links.items():
        if not node.visible:
            continue
        pose = d.world_pose(node)
        end = pose[:3, 3] + pose[:3, :3] @ [0.0, 0.0, node.scale[2]]
        np.testing.assert_allclose(pose[:3, 3], pts[k], atol=1e-12)
        np.testing.assert_allclose(end, pts[k + 1], atol=1e-9)
        drawn += 1
    assert drawn == 3  # the prismatic rod and the two wrist links
    # every joint marker lies along its joint's axis (z of the DH frame before it)
    for i, node in enumerate(d._joint_nodes):
        pose = d.world_pose(node)
        np.testing.assert_allclose(pose[:3, 3], frames[i, :3, 3] * s, atol=1e-12)
        np.testing.assert_allclose(pose[:3, 2], frames[i, :3, 2], atol=1e-9)
    # the gizmo sits on the tool, the sliders show q (degrees, millimetres)
    np.testing.assert_allclose(v.target.position, arm.fk(q)[:3, 3] * s, atol=1e-12)
    shown = [sl.value for sl in v.sliders]
    np.testing.assert_allclose(shown, [np.degrees(q[0]), q[1], *np.degrees(q[2:])], atol=1e-9)


def test_sliders_span_the_joint_limits_in_their_units(paper_viewer):
    v, arm = paper_viewer, paper_viewer.arm
    assert [sl.label for sl in v.sliders] == [
        "q1 (deg)", "q2 (mm)", "q3 (deg)", "q4 (deg)", "q5 (deg)",
    ]  # fmt: skip
    np.testing.assert_allclose([sl.min for sl in v.sliders], [0, 0, 0, 0, 0])
    np.testing.assert_allclose([sl.max for sl in v.sliders], [60, 200, 60, 45, 30], rtol=1e-12)
    # moving a slider moves that joint, in radians
    v.set_q(arm.qmid)
    v.sliders[2].value = 12.5
    assert v.q[2] == pytest.approx(np.radians(12.5))
    np.testing.assert_allclose(v.q[[0, 1, 3, 4]], arm.qmid[[0, 1, 3, 4]])


def test_a_drag_solves_ik_from_the_shown_configuration(paper_viewer):
    v, arm = paper_viewer, paper_viewer.arm
    v.set_q(arm.qmid)
    goal = arm.position(arm.qmid + np.array([0.05, 5.0, 0.02, -0.02, 0.01]))
    res = v.drag_to(goal)
    assert res.reached and res.reason == "converged"
    # within the drag tolerance, 1e-6 of the arm's reach (218 mm)
    assert np.linalg.norm(arm.position(v.q) - goal) <= 1e-6 * 220
    # warm-started: a small move gives a nearby configuration
    assert np.abs(v.q - arm.qmid)[[0, 2, 3, 4]].max() < 0.3
    assert tuple(v.target_marker.color) == _colors.REACHED
    assert not v.error_line.visible


def test_an_unreachable_drag_stops_at_the_best_configuration_and_says_so(paper_viewer):
    v, arm = paper_viewer, paper_viewer.arm
    v.set_q(arm.qmid)
    far = np.array([400.0, 0.0, 0.0])  # beyond the 218 mm reach
    res = v.drag_to(far)
    assert not res.reached and res.reason == "unreachable"
    assert np.all(arm.within_limits(v.q))
    assert res.position_error == pytest.approx(np.linalg.norm(arm.position(v.q) - far))
    assert tuple(v.target_marker.color) == _colors.UNREACHED
    assert v.error_line.visible
    np.testing.assert_allclose(v.error_line.points[0, 1], far * v._scale, rtol=1e-6)
    assert "Out of reach" in v.status.content and "mm" in v.status.content


def test_full_pose_drag_reaches_a_pose_of_a_six_joint_arm():
    arm = arm5dof.Arm.from_dh(
        [("R", 0, 0.3, 0, 90), ("R", 0, 0, 0.4, 0), ("R", 90, 0, 0, 90),
         ("R", 0, 0.35, 0, -90), ("R", 0, 0, 0, 90), ("R", 0, 0.08, 0, 0)],
        degrees=True, length_unit="m",
    )  # fmt: skip
    with arm5dof.view(arm, port=0) as v:
        v.full_pose.value = True
        goal = arm.fk(arm.qmid + 0.1)
        res = v.drag_to(goal)
        assert res.reached and res.orientation_error is not None
        np.testing.assert_allclose(arm.fk(v.q), goal, atol=1e-5)


def test_moves_that_arrive_during_a_solve_are_merged_into_the_newest():
    arm = arm5dof.paper_arm()
    with arm5dof.view(arm, port=0) as v:
        solved = []
        real = v._apply_drag

        def counting(target):
            solved.append(target[:3, 3].copy())
            if len(solved) == 1:  # while the first solve runs, three more moves arrive
                for dz in (1.0, 2.0, 3.0):
                    t = target.copy()
                    t[2, 3] += dz
                    v._submit(t)
            return real(target)

        v._apply_drag = counting
        first = np.asarray(arm.fk(arm.qmid))
        v._submit(first)
        assert len(solved) == 2  # the first, then only the newest of the three
        assert solved[1][2] == pytest.approx(first[2, 3] + 3.0)


def test_bad_input_is_refused_with_the_argument_named():
    arm = arm5dof.paper_arm()
    with pytest.raises(InputTypeError, match="arm: expected an arm5dof.Arm, got list"):
        arm5dof.view([1, 2, 3], port=0)
    with pytest.raises(
        InputError, match=r"q\[1\]: expected a value within the joint limits \[0, 200\], got 250"
    ):
        arm5dof.view(arm, [0.1, 250.0, 0.1, 0.1, 0.1], port=0)
    with pytest.raises(InputError, match="q"):
        arm5dof.view(arm, [0.1, 0.2], port=0)
    with pytest.raises(InputError, match="port: expected 0 .* to 65535, got 70000"):
        arm5dof.view(arm, port=70000)
    with pytest.raises(InputTypeError, match="port: expected an integer, got str"):
        arm5dof.view(arm, port="80")
    with pytest.raises(InputError, match="max_voxels: expected at least 1, got 0"):
        arm5dof.view(arm, max_voxels=0, port=0)
    with pytest.raises(InputError, match=r"paths: expected \(K, 3\) positions"):
        arm5dof.view(arm, paths=np.zeros((4, 2)), port=0)


def test_missing_viser_says_how_to_install_it():
    code = (
        "import sys; sys.modules['viser'] = None\n"
        "import arm5dof\n"
        "try:\n"
        "    arm5dof.view(arm5dof.paper_arm())\n"
        "except ImportError as e:\n"
        "    assert 'pip install \"arm5dof[viewer]\"' in str(e), e\n"
        "else:\n"
        "    raise SystemExit('no ImportError')\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)


# --- maps ---


def _reach_map(counts, manip=None):
    return arm5dof.ReachabilityMap(
        np.asarray(counts, dtype=np.uint32), None, 2.0, base=[-3, 5, 0],
        manipulability=manip, length_unit="mm",
    )  # fmt: skip


def test_a_map_sends_only_its_occupied_voxels_at_their_centres():
    rng = np.random.default_rng(42)
    counts = rng.integers(0, 3, size=(6, 5, 4)) * (rng.random((6, 5, 4)) < 0.4)
    m = _reach_map(counts)
    c = cloud_of(m)
    assert len(c.points) == np.count_nonzero(counts) and c.size == 2.0 and c.note == ""
    for p, val in zip(c.points, c.values):
        i, j, k = m.voxel_index(p)
        assert counts[i, j, k] == val > 0
        np.testing.assert_allclose(p, (m.base + [i, j, k] + 0.5) * m.voxel)


def test_a_map_above_the_budget_is_merged_exactly_onto_coarser_voxels():
    rng = np.random.default_rng(42)
    counts = rng.integers(0, 5, size=(20, 20, 20))
    manip = np.where(counts > 0, rng.random(counts.shape), np.nan)
    m = _reach_map(counts, manip)
    c = cloud_of(m, max_voxels=1000)
    assert len(c.points) <= 1000 and c.size in (4.0, 8.0, 16.0)
    assert c.values.sum() == counts.sum()  # no configuration lost or counted twice
    assert "merged" in c.note and f"{c.size:g} mm" in c.note
    f = int(c.size / m.voxel)
    cells = np.floor(c.points / c.size).astype(int)
    for cell, val in zip(cells[:50], c.values[:50]):
        lo = cell * f - m.base
        block = counts[
            max(lo[0], 0) : lo[0] + f, max(lo[1], 0) : lo[1] + f, max(lo[2], 0) : lo[2] + f
        ]
        assert block.sum() == val
    best = cloud_of(m, color_by="manipulability", max_voxels=1000)
    assert np.nanmax(best.values) == pytest.approx(np.nanmax(manip))


def test_a_million_voxel_map_fits_the_budget():
    counts = np.ones((100, 100, 100), dtype=np.uint32)
    c = cloud_of(_reach_map(counts))
    assert len(c.points) <= 200_000
    assert c.values.sum() == 1_000_000 and c.size == 4.0


def test_a_capability_map_is_coloured_by_its_reachability_index():
    dirs = arm5dof.capability.fibonacci_directions(70)  # two words of bits
    rng = np.random.default_rng(42)
    bits = rng.integers(0, 2**63, size=(4, 4, 4, 2), dtype=np.uint64)
    bits[..., 1] &= np.uint64(2**6 - 1)  # directions 64..69 only
    bits[0, 0, 0] = 0
    m = arm5dof.CapabilityMap(bits, dirs, None, 1.0, base=[0, 0, 0])
    c = cloud_of(m)
    idx = np.asarray(m.index)
    assert sorted(c.values) == pytest.approx(sorted(idx[idx > 0]))
    assert (c.lo, c.hi) == (0.0, 1.0)
    merged = cloud_of(m, max_voxels=8)  # the union of the directions of 8 voxels
    union = np.bitwise_or.reduce(bits[:2, :2, :2].reshape(-1, 2), axis=0)
    n_union = sum(bin(int(w)).count("1") for w in union)
    assert len(merged.values) == 8 and np.isclose(merged.values, n_union / 70).any()
    with pytest.raises(InputError, match="color_by: expected one of 'index', 'count'"):
        cloud_of(m, color_by="manipulability")


def test_point_sets_above_the_budget_are_a_seeded_subset():
    pts = np.random.default_rng(42).normal(size=(5000, 3))
    c = point_cloud(pts, max_points=1000)
    assert len(c.points) == 1000 and "1,000 of 5,000" in c.note
    assert np.isin(c.points, pts).all()
    np.testing.assert_array_equal(c.points, point_cloud(pts, max_points=1000).points)
    with pytest.raises(InputError, match=r"points: expected an \(M, 3\) array"):
        point_cloud(np.zeros((3, 2)))
    with pytest.raises(InputError, match="color_by: only for maps"):
        cloud_of(pts, color_by="count")


def test_the_colour_map_runs_from_dark_to_light():
    rgb = _colors.colormap([0.0, 0.5, 1.0, np.nan], 0.0, 1.0)
    assert tuple(rgb[0]) == (68, 1, 84) and tuple(rgb[2]) == (253, 231, 37)
    assert tuple(rgb[3]) == tuple(rgb[0])
    assert rgb[:3].sum(axis=1).tolist() == sorted(rgb[:3].sum(axis=1).tolist())


# --- the paper's scene, trajectories, obstacles, visuals ---


def test_the_paper_scene_shows_workspace_spiral_knots_and_trajectory():
    from arm5dof.view import paper_view

    with paper_view(n=20, port=0) as v:
        assert {"map 0", "path 0", "knots"} <= set(v.layers)
        traj = v.playback.trajectory
        t = 0.37 * traj.duration
        q = v.playback.show(t)
        np.testing.assert_allclose(q, traj.at(t)[0])
        tool = v.drawing.world_pose(v.drawing.tool_node)
        np.testing.assert_allclose(tool[:3, 3], arm5dof.paper_arm().fk(q)[:3, 3] * 1e-3)
        assert "outside" not in v.playback.status.content


def test_a_trajectory_sample_outside_the_limits_is_shown_as_it_is_and_named():
    arm = arm5dof.paper_arm()
    q_knots = np.array([arm.qmid, arm.qmid + [0, 150.0, 0, 0, 0]])  # q2 = 250 > 200 mm
    traj = arm5dof.stop_and_go(q_knots, m=5)
    with arm5dof.view(arm, trajectory=traj, port=0) as v:
        q = v.playback.show(traj.duration)
        assert q[1] == pytest.approx(250.0)
        assert (
            "outside the limits" in v.playback.status.content and "q2" in v.playback.status.content
        )


class _StandInScene:
    """The records an ``arm5dof.Scene`` exposes (issue 22): kind, size, pose."""

    def __init__(self):
        pose = np.eye(4)
        pose[:3, 3] = [100.0, 0.0, 0.0]
        self.obstacles = [
            types.SimpleNamespace(kind="box", size=(50.0, 40.0, 10.0), pose=pose),
            ("sphere", (20.0,), np.eye(4)),
            {"kind": "capsule", "size": (5.0, 30.0), "pose": np.eye(4)},
            ("halfspace", (), np.eye(4)),
            ("torus", (1.0, 2.0), np.eye(4)),
        ]


def test_scene_obstacles_are_drawn_and_unknown_kinds_named():
    with arm5dof.view(arm5dof.paper_arm(), scene=_StandInScene(), port=0) as v:
        names = {f"/scene/obstacle_{k}" for k in range(4)}
        assert all(v.server.scene.get_handle_by_name(n) is not None for n in names)
        box = v.server.scene.get_handle_by_name("/scene/obstacle_0")
        np.testing.assert_allclose(box.position, [0.1, 0.0, 0.0])
        np.testing.assert_allclose(np.ptp(box.vertices, axis=0), [0.05, 0.04, 0.01], rtol=1e-6)
        assert v.notes == ["obstacle 4: kind 'torus' not drawn"]
    with pytest.raises(InputError, match="scene: expected an arm5dof.Scene"):
        arm5dof.view(arm5dof.paper_arm(), scene=3.0, port=0)


def test_ghost_bases_of_base_placement_candidates():
    arm = arm5dof.paper_arm()
    pose = np.eye(4)
    pose[:3, 3] = [300.0, 100.0, 0.0]
    cand = arm5dof.BasePlacement(pose, 0.75, np.ones(4, bool), np.zeros((4, 5)), 0.8)
    with arm5dof.view(arm, bases=[cand], port=0) as v:
        pedestal, axes, label = v.layers["base 0"]
        np.testing.assert_allclose(pedestal.position, [0.3, 0.1, 0.0])
        assert label.text == "75% verified"


class _ArmWithVisuals:
    """An arm with hand-made link geometry records (the fields the URDF reader keeps,
    without ``frame``: placed by link name), delegating the kinematics to a real arm."""

    def __init__(self, arm, visuals, link_names):
        self._arm, self.visuals, self.link_names = arm, visuals, link_names

    def __getattr__(self, name):
        return getattr(self._arm, name)


def test_link_visuals_follow_their_link_frames(tmp_path):
    import trimesh

    from arm5dof.view._arm import ArmDrawing
    from arm5dof.view._visuals import arm_visuals

    arm = arm5dof.Arm.from_dh(
        [("R", 0, 0.2, 0, 90), ("R", 0, 0, 0.3, 0), ("R", 0, 0, 0.25, 0)],
        degrees=True, length_unit="m",
    )  # fmt: skip
    stl = tmp_path / "link2.stl"
    trimesh.creation.box(extents=(1.0, 1.0, 1.0)).export(stl)
    origin = np.eye(4)
    origin[:3, 3] = [0.1, 0.0, 0.0]
    rec = types.SimpleNamespace
    visuals = [
        rec(link="l1", origin=origin, kind="cylinder", radius=0.03, length=0.3, rgba=(1, 0, 0, 1)),
        rec(link="l2", origin=np.eye(4), kind="mesh", filename=str(stl), scale=(0.1, 0.2, 0.3)),
        rec(link="l3", origin=np.eye(4), kind="mesh", filename=str(tmp_path / "missing.stl")),
        rec(link="not_in_chain", origin=np.eye(4), kind="sphere", radius=1.0),
    ]
    stand_in = _ArmWithVisuals(arm, visuals, ["base", "l1", "l2", "l3"])
    found = arm_visuals(stand_in)
    assert [s.frame for s in found.shapes] == [1, 2]
    assert len(found.skipped) == 1 and "missing.stl" in found.skipped[0]
    np.testing.assert_allclose(np.ptp(found.shapes[1].vertices, axis=0), [0.1, 0.2, 0.3], rtol=1e-6)
    import viser

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        from arm5dof.view._visuals import Visuals

        drawing = ArmDrawing(server.scene, stand_in, 1.0, Visuals())
        assert len(drawing._links) == 6  # the skeleton first
        drawing.add_visuals(server.scene, found)  # then the meshes, once read
        q = np.array([0.3, -0.4, 0.5])
        drawing.update(q)
        frames = arm.fk_frames(q)
        cyl, mesh = drawing._visual_nodes
        np.testing.assert_allclose(drawing.world_pose(cyl), frames[1] @ origin, atol=1e-12)
        np.testing.assert_allclose(drawing.world_pose(mesh), frames[2], atol=1e-12)
        # links with geometry are not drawn twice; the others keep their skeleton
        assert sorted(drawing._links) == [0, 1]  # the base link's two pieces
    finally:
        server.stop()


ERD = os.path.join(
    sysconfig.get_paths()["purelib"], "cmeel.prefix", "share", "example-robot-data", "robots"
)


def _erd_panda():
    urdf = os.path.join(ERD, "panda_description", "urdf", "panda.urdf")
    if not os.path.exists(urdf):
        pytest.skip("example-robot-data (test extra) is not installed")
    srdf = os.path.join(ERD, "panda_description", "srdf", "panda.srdf")
    return arm5dof.Arm.from_urdf(
        urdf, srdf=srdf, group="arm", package_dirs=[os.path.dirname(os.path.dirname(ERD))]
    )


def test_every_visual_of_a_urdf_arm_is_drawn_on_its_frame_fixed_links_included():
    """The Panda's hand hangs on a fixed joint after link 8: it moves with frame 7,
    at the offset the reader folded into its origin, and is drawn like any link."""
    from arm5dof.view._arm import ArmDrawing
    from arm5dof.view._visuals import arm_visuals

    arm = _erd_panda()
    found = arm_visuals(arm)
    assert found.skipped == []
    assert [s.frame for s in found.shapes] == [v.frame for v in arm.visuals]
    hand = next(k for k, v in enumerate(arm.visuals) if v.link == "panda_hand")
    assert found.shapes[hand].frame == arm.dof
    import viser

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        drawing = ArmDrawing(server.scene, arm, 1.0, found)
        q = arm.named_configurations["default"]
        drawing.update(q)
        frames = arm.fk_frames(q)
        for node, rec in zip(drawing._visual_nodes, arm.visuals):
            np.testing.assert_allclose(
                drawing.world_pose(node), frames[rec.frame] @ rec.origin, atol=1e-12
            )
    finally:
        server.stop()


def test_named_configurations_are_buttons_that_show_them():
    """One button per SRDF group state (clicked in a real page in test_view_browser)."""
    arm = _erd_panda()
    with arm5dof.view(arm, port=0) as v:
        assert list(v.named_buttons) == list(arm.named_configurations)
        v.show_named("default")
        np.testing.assert_array_equal(v.q, arm.named_configurations["default"])
        with pytest.raises(InputError, match="name.*'nope'.*default"):
            v.show_named("nope")


# --- output ---


def test_the_html_export_is_self_contained(paper_viewer, tmp_path):
    path = paper_viewer.save(tmp_path / "arm.html")
    with open(path, encoding="utf-8") as fh:
        text = fh.read()
    assert "__VISER_EMBED_DATA__" in text
    assert "http://" not in text.replace("http://www.w3.org", "")
    assert "https://" not in text.replace("https://www.w3.org", "")
    assert paper_viewer._repr_html_().startswith(f'<iframe src="{paper_viewer.url}"')


# --- geometry ---


def test_quaternions_round_trip():
    rng = np.random.default_rng(42)
    for _ in range(50):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        q *= np.sign(q[0])
        back = quat_from_matrix(matrix_from_quat(q))
        assert abs(float(back @ q)) == pytest.approx(1.0, abs=1e-12)  # q and -q: one rotation
    for u in ([0, 0, 1.0], [0, 0, -1.0], [1.0, 0, 0], [0.6, 0, 0.8]):
        np.testing.assert_allclose(
            matrix_from_quat(quat_from_z(np.array(u))) @ [0, 0, 1], u, atol=1e-12
        )


@pytest.mark.skipif(os.name != "posix", reason="a server process")
def test_close_frees_the_port():
    v = arm5dof.view(arm5dof.paper_arm(), port=0)
    port = v.server.get_port()
    v.close()
    v.close()  # twice is fine
    assert "closed" in repr(v)
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", port))


# --- the command line ---


def test_cli_view_saves_the_scene_with_a_map(tmp_path, capsys):
    from arm5dof.cli import main

    arm = arm5dof.paper_arm()
    m = arm5dof.reachability_map(arm, samples=20_000, voxel=5.0)
    m.save(tmp_path / "reach.npz")
    out = tmp_path / "arm.html"
    args = ["view", "--q", "10", "50", "10", "10", "10", "--degrees"]
    assert main([*args, "--map", str(tmp_path / "reach.npz"), "--save", str(out)]) == 0
    assert capsys.readouterr().out.strip() == f"wrote {out}"
    with open(out, encoding="utf-8") as fh:
        assert "__VISER_EMBED_DATA__" in fh.read()


def test_cli_view_refuses_bad_arguments_before_serving(tmp_path, capsys):
    from arm5dof.cli import main

    assert main(["view", "--q", "1", "2", "--save", str(tmp_path / "x.html")]) == 2
    assert (
        "--q: expected 5 values, one per joint (q1 q2 q3 q4 q5), got 2" in capsys.readouterr().err
    )
    assert main(["view", "--save", str(tmp_path / "no" / "x.html")]) == 2
    assert "--save: directory" in capsys.readouterr().err
    assert main(["paper"]) == 2
    assert "--out DIR is required (or --view)" in capsys.readouterr().err


@pytest.mark.skipif(os.name != "posix", reason="SIGINT to a child process")
def test_cli_paper_view_serves_until_ctrl_c():
    import signal

    proc = subprocess.Popen(
        [sys.executable, "-m", "arm5dof", "paper", "--view", "--n", "20", "--port", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = proc.stdout.readline()
        assert "viewer at http://127.0.0.1:" in line, (line, proc.stderr.read())
        proc.send_signal(signal.SIGINT)
        # communicate() drains both pipes, so a chatty child cannot block on a full one
        out, err = proc.communicate(timeout=180)  # a loaded machine: seconds, not minutes
        assert proc.returncode == 0, (out, err)
    finally:
        proc.kill()
        proc.wait()
        proc.stdout.close()
        proc.stderr.close()
