"""Figures 3-7, profiles, arm drawing and GIF build on Agg with labelled axes."""

from __future__ import annotations

import os
import re
import sys

import numpy as np
import pytest

import arm5dof
import arm5dof.plot as P

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")

UNIT = re.compile(r"\[.+\]")  # every label carries a unit in brackets


def check_axes(fig, *, legend=True):
    axes = fig.get_axes()
    assert axes
    for ax in axes:
        if not ax.get_visible():
            continue
        labels = [ax.get_ylabel()]
        if ax.get_xlabel() or ax.get_subplotspec().is_last_row():
            labels.append(ax.get_xlabel())
        if hasattr(ax, "get_zlabel"):
            labels.append(ax.get_zlabel())
        for lab in labels:
            assert UNIT.search(lab), f"axis label without unit: {lab!r}"
    if legend:
        assert fig.legends or any(ax.get_legend() is not None for ax in axes)
    fig.canvas.draw()  # renders without error


@pytest.fixture(scope="module")
def data():
    arm = arm5dof.paper_arm()
    rng = np.random.default_rng(42)
    q = np.sort(rng.uniform(arm.lower, arm.upper, size=(12, 5)), axis=0)
    tr = arm5dof.stop_and_go(q, m=5)
    return arm, q, tr


def test_lazy_matplotlib():
    import subprocess

    code = (
        "import sys, arm5dof; before = 'arm5dof.plot' in sys.modules; "
        "arm5dof.plot.workspace; print(before, 'matplotlib' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]  # plot on first access, no matplotlib


# Run in a fresh interpreter: importing pyplot here would make every later figure a
# pyplot figure of this test session.
PYPLOT_SCRIPT = """
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import arm5dof, arm5dof.plot as P
from arm5dof.plot._style import release

arm = arm5dof.paper_arm()
q = arm.ik_path(arm5dof.spiral(9)).q
tr = arm5dof.stop_and_go(q, m=3)
ws = arm5dof.paper_grid(arm)
figs = {
    "workspace": P.workspace(ws),
    "reachability": P.reachability(arm5dof.reachability_map(arm, step=20, degrees=True, voxel=20)),
    "desired_path": P.desired_path(arm5dof.spiral(9)),
    "joint_solutions": P.joint_solutions(arm, q),
    "ik_check": P.ik_check(arm, q, arm5dof.spiral(9)),
    "interpolation": P.interpolation(arm, tr),
    "tool_trajectory": P.tool_trajectory(arm, tr, arm5dof.spiral(50)),
    "joint_profiles": P.joint_profiles(arm, tr),
    "profiles": P.profiles(arm, tr),
    "capability": P.capability(arm5dof.capability_map(arm, voxel=20, samples=20_000)),
    "arm_pose": P.arm_pose(arm, q[:2]),
    "animate": P.animate(arm, q),
    "collision_scene": P.collision_scene(
        arm.with_collision(radius=2.0), q[0], arm5dof.Scene().add_sphere(5.0, [0, 0, -50])
    ),
}
assert sorted(figs) == sorted(P.__all__), sorted(set(P.__all__) ^ set(figs))
for name, fig in figs.items():
    assert fig.canvas.manager is not None and fig.number in plt.get_fignums(), name
for fig in figs.values():
    release(fig)  # what run_paper does after saving each figure
assert plt.get_fignums() == [], plt.get_fignums()
print("ok")
"""


def test_every_plot_is_a_pyplot_figure_when_pyplot_is_imported():
    # so that plt.show() in a script (and Jupyter's inline display) shows them
    import subprocess

    out = subprocess.run(
        [sys.executable, "-c", PYPLOT_SCRIPT], capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


def test_figure3_desired_path():
    fig = P.desired_path(arm5dof.spiral())
    check_axes(fig)
    ax = fig.get_axes()[0]
    assert ax.get_xlabel() == "x [mm]" and ax.get_zlabel() == "z [mm]"
    line = ax.get_lines()[0]
    np.testing.assert_allclose(line.get_data_3d()[2], arm5dof.spiral()[:, 2])


def test_figure4_limits_as_red_lines(data):
    arm, q, _ = data
    fig = P.joint_solutions(arm, q)
    check_axes(fig)
    axes = fig.get_axes()
    assert len(axes) == 5
    assert axes[0].get_ylabel() == "q1 [deg]" and axes[1].get_ylabel() == "q2 [mm]"
    for j, ax in enumerate(axes):
        red = [ln for ln in ax.get_lines() if ln.get_color() == "red"]
        assert len(red) == 2
        scale = 1 if arm.kinds[j] == "P" else 180 / np.pi
        got = sorted(ln.get_ydata()[0] for ln in red)
        np.testing.assert_allclose(got, [arm.lower[j] * scale, arm.upper[j] * scale])
    fig = P.joint_solutions(arm, q, degrees=False)
    assert fig.get_axes()[0].get_ylabel() == "q1 [rad]"


def test_figure5_and_7(data):
    arm, q, tr = data
    fig = P.ik_check(arm, q, arm.position(q))
    check_axes(fig)
    dense = arm.position(tr.q)
    fig = P.tool_trajectory(arm, tr, dense, deviation=np.zeros(tr.t.size))
    check_axes(fig)
    assert fig.get_axes()[1].get_ylabel() == "deviation [mm]"
    check_axes(P.tool_trajectory(arm, tr, dense))


def test_figure6_and_profiles(data):
    arm, q, tr = data
    fig = P.interpolation(arm, tr)
    check_axes(fig)
    assert fig.get_axes()[-1].get_xlabel() == "time t [s]"
    fig = P.joint_profiles(arm, arm5dof.stop_and_go(q, vmax=1, amax=2), vmax=1, amax=2)
    check_axes(fig)
    assert len(fig.get_axes()) == 10
    assert "deg/s" in fig.get_axes()[0].get_ylabel()


def test_arm_pose_and_gif(data, tmp_path):
    arm, q, _ = data
    fig = P.arm_pose(arm, q[[0, 5]], path=arm.position(q))
    check_axes(fig)
    ax = fig.get_axes()[0]
    links = [ln for ln in ax.get_lines() if ln.get_marker() == "o"]
    origins = arm.fk_frames(q[0])[:, :3, 3]
    np.testing.assert_allclose(np.array(links[0].get_data_3d()).T, origins)
    out = tmp_path / "arm.gif"
    P.animate(arm, q, out, fps=5, max_frames=4, dpi=40)
    assert out.read_bytes()[:6] == b"GIF89a"


def test_bad_input(data):
    arm, q, tr = data
    with pytest.raises(arm5dof.InputError):
        P.joint_solutions(arm, q[:, :3])
    with pytest.raises(arm5dof.InputError):
        P.ik_check(arm, q, np.zeros((3, 3)))
    with pytest.raises(arm5dof.InputError):
        P.tool_trajectory(arm, tr, np.zeros((4, 3)), deviation=np.zeros(3))


def test_run_paper_figures_titled_and_at_print_resolution(tmp_path, monkeypatch):
    """Figures 2-7 carry their number in a title, and every PNG is written at >= 150
    dpi by default (the files themselves are checked in test_cli's paper run)."""
    from matplotlib.figure import Figure

    from arm5dof.paper import FIGURES, run_paper

    saved = {}

    def record(fig, path, **kw):
        titles = [ax.get_title() for ax in fig.get_axes()]
        titles.append(fig._suptitle.get_text() if fig._suptitle else "")
        saved[os.path.basename(path)] = (titles, kw.get("dpi"))

    monkeypatch.setattr(Figure, "savefig", record)
    run_paper(tmp_path, n=19, tolerance=None)
    assert sorted(saved) == sorted(FIGURES)
    for k in range(2, 8):
        (name,) = [f for f in FIGURES if f.startswith(f"fig{k}_")]
        assert any(t.startswith(f"Figure {k}") for t in saved[name][0]), (name, saved[name][0])
    assert {dpi for _, dpi in saved.values()} == {150}


def test_figure2_base_marker_drawn_on_top():
    """The base's origin (one point: frames 0 and 1 of the paper arm) is a large edged
    square drawn after the clouds, also in 3-D (no depth sorting that hides it)."""
    ws = arm5dof.paper_grid()
    fig = P.workspace(ws)
    ax = fig.get_axes()[0]
    assert ax.computed_zorder is False
    base = ax.collections[-1]
    assert base.get_label() == "frames 0, 1 origin"
    assert base.get_sizes()[0] >= 60 and tuple(base.get_edgecolor()[0][:3]) == (0, 0, 0)
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert texts[0] == "frames 0, 1 origin" and texts[-1].startswith("tool")  # frame order


def test_arm_pose_legend_explains_the_tool_stars(data):
    arm, q, _ = data
    fig = P.arm_pose(arm, q[[0, 5]])
    ax = fig.get_axes()[0]
    stars = [c for c in ax.collections if c.get_paths() and len(c.get_offsets()) == 1]
    assert len(stars) >= 2  # one tool point per configuration
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "tool point (last frame)" in texts


def test_profiles_draw_a_dense_stop_and_go_as_its_range_per_segment():
    """On the paper's 145 knots the stop-and-go cubic's segments are ~1/150 of the time
    axis: its curves are drawn as bands between each segment's extremes (as lines the
    acceleration ramps filled a solid band), whose outer edge is the exact peak; a
    smooth curve through the same knots stays a line."""
    from matplotlib.collections import PolyCollection

    arm = arm5dof.paper_arm()
    q = np.asarray(arm.ik_path(arm5dof.spiral(145)).q)
    cubic = arm5dof.stop_and_go(q, vmax=1, amax=2)
    spline = arm5dof.smooth_spline(q, vmax=1, amax=2)
    fig = P.joint_profiles(arm, cubic, spline, degrees=False, vmax=1, amax=2)
    axs = np.array(fig.get_axes()).reshape(arm.dof, 2)
    for j in range(arm.dof):
        for col, peak in ((0, cubic.peak_qd[j]), (1, cubic.peak_qdd[j])):
            ax = axs[j, col]
            (band,) = [c for c in ax.collections if isinstance(c, PolyCollection)]
            y = np.concatenate([p.vertices[:, 1] for p in band.get_paths()])
            np.testing.assert_allclose(np.abs(y).max(), peak, rtol=1e-6)
            lines = [ln for ln in ax.get_lines() if ln.get_color() != "red"]
            assert len(lines) == 1  # the spline
    short = arm5dof.stop_and_go(q[::24], vmax=1, amax=2)  # 6 wide segments: lines
    fig = P.joint_profiles(arm, short)
    assert not [c for c in fig.get_axes()[1].collections if isinstance(c, PolyCollection)]
