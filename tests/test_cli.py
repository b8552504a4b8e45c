"""The ``arm5dof`` command: the paper end to end, fk/ik/workspace, clear errors."""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

import arm5dof
from arm5dof.cli import main
from arm5dof.paper import FIGURES

# The installed console script: next to the interpreter in a venv, else on PATH.
SCRIPT = os.path.join(os.path.dirname(sys.executable), "arm5dof")
if not os.path.exists(SCRIPT):
    SCRIPT = shutil.which("arm5dof") or SCRIPT


def run(*args, cwd=None):
    return subprocess.run(
        [SCRIPT, *args], capture_output=True, text=True, cwd=cwd, timeout=120, check=False
    )


def one_error_line(stderr: str) -> str:
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    assert "Traceback" not in stderr
    assert lines[0].startswith("arm5dof")
    return lines[0]


def png_dpi(path) -> float:
    """The resolution a PNG file declares (its pHYs chunk, pixels per metre)."""
    data = path.read_bytes()
    at = data.index(b"pHYs") + 4
    return int.from_bytes(data[at : at + 4], "big") * 0.0254


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper") / "figs"
    res = run("paper", "--out", str(out))
    return out, res


def test_paper_writes_every_file(paper_run):
    out, res = paper_run
    assert res.returncode == 0, res.stderr
    assert res.stderr == ""  # no progress bar when not a terminal
    for name in (*FIGURES, "summary.json"):
        p = out / name
        assert p.is_file() and p.stat().st_size > 0, name
        if name.endswith(".png"):
            assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
            assert png_dpi(p) >= 150, name  # print resolution by default
    s = json.loads((out / "summary.json").read_text())
    assert s["path"]["points"] == 145
    assert s["interpolation"]["samples"] == 577
    assert s["ik"]["limit_violations"] == 0
    assert s["interpolation"]["limit_violations"] == 0
    assert s["ik"]["success"] == 145
    assert s["ik"]["max_error"] < 1e-3
    assert s["workspace"]["configurations"] > 0
    r = s["refined"]
    assert r["max_deviation_after"] <= r["tolerance"] < r["max_deviation_before"]
    assert r["limit_violations"] == 0
    kinds = [t["kind"] for t in s["time_scaling"]["trajectories"]]
    assert kinds[:4] == [
        "stop-and-go cubic",
        "stop-and-go quintic",
        "C2 cubic spline",
        "time-optimal (spline path, TOPP-RA)",
    ]
    for t in s["time_scaling"]["trajectories"]:
        assert t.get("limit_violations", 0) == 0 or t["kind"] == "C2 cubic spline"
    tm = s["timings_s"]
    steps = ["workspace", "spiral", "ik", "interpolation", "fk_check", "refine", "time_scaling"]
    assert list(tm) == [*steps, "collisions", "figures", "total"]  # every step timed, in order
    # beside the patient table: some of the grid removed, the spiral free (issue 22)
    c = s["collisions"]
    assert 0 < c["workspace_removed"] < c["workspace_configurations"] == 20_580
    assert c["spiral_collision_free"] and c["knots_in_collision"] == 0
    assert "workspace removed by the table" in res.stdout
    assert sum(v for k, v in tm.items() if k != "total") <= tm["total"]
    # the table on stdout
    assert "IK solved" in res.stdout and "145 / 145" in res.stdout
    assert "limit violations" in res.stdout


def test_paper_summary_is_independent_of_cli(paper_run):
    out, _ = paper_run
    s = json.loads((out / "summary.json").read_text())
    arm = arm5dof.paper_arm()
    q = arm.ik_path(arm5dof.spiral(), q0=arm.qmid).q
    err = np.linalg.norm(arm.position(q) - arm5dof.spiral(), axis=1)
    assert s["ik"]["max_fk_error"] == pytest.approx(err.max(), rel=1e-6, abs=1e-9)


def test_help_everywhere():
    res = run("--help")
    assert res.returncode == 0 and "paper" in res.stdout and "workspace" in res.stdout
    for cmd in ("paper", "workspace", "ik", "fk"):
        with pytest.raises(SystemExit) as e:
            main([cmd, "--help"])
        assert e.value.code == 0


def test_python_m():
    res = subprocess.run(
        [sys.executable, "-m", "arm5dof", "fk", "0", "0", "0", "0", "0"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert res.returncode == 0, res.stderr
    assert "position: 0 0 18 mm" in res.stdout


def test_fk_degrees(capsys):
    assert main(["fk", "--degrees", "30", "100", "30", "22.5", "15", "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    arm = arm5dof.paper_arm()
    q = np.array([math.radians(30), 100, math.radians(30), math.radians(22.5), math.radians(15)])
    np.testing.assert_allclose(got["position"], arm.position(q), atol=1e-12)
    np.testing.assert_allclose(got["pose"], arm.fk(q), atol=1e-12)
    assert got["within_limits"] is True


def test_fk_custom_arm(tmp_path, capsys):
    f = tmp_path / "planar.toml"
    f.write_text(
        'angle_unit = "deg"\nlength_unit = "m"\nrows = [["R", 0, 0, 1, 0], ["R", 0, 0, 1, 0]]\n'
    )
    assert main(["fk", "--arm", str(f), "--degrees", "90", "0"]) == 0
    out = capsys.readouterr().out
    x, y, z = (float(v) for v in out.splitlines()[0].split()[1:4])
    np.testing.assert_allclose([x, y, z], [0, 2, 0], atol=1e-12)


def test_ik_roundtrip(capsys):
    target = arm5dof.paper_arm().position([0.4, 120, 0.3, 0.2, 0.1])
    assert main(["ik", *map(str, target), "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["success"] is True
    arm = arm5dof.paper_arm()
    np.testing.assert_allclose(arm.position(got["q"]), target, atol=1e-3)
    assert arm.within_limits(got["q"])


def test_ik_degrees_and_q0(capsys):
    arm = arm5dof.paper_arm()
    q_true = np.array([0.5, 80.0, 0.4, 0.3, 0.2])
    target = arm.position(q_true)
    q0 = ["30", "100", "30", "20", "15"]  # degrees for R, mm for P
    rc = main(["ik", *map(str, target), "--degrees", "--q0", *q0])
    assert rc == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].endswith(" deg") and lines[1].endswith(" mm")
    q = np.array([float(ln.split("=")[1].split()[0]) for ln in lines[:5]])
    q[[0, 2, 3, 4]] = np.radians(q[[0, 2, 3, 4]])
    np.testing.assert_allclose(arm.position(q), target, atol=1e-4)  # 6 printed digits


def test_ik_unreachable_exit_1(capsys):
    assert main(["ik", "1000", "0", "0"]) == 1
    assert "success: False" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, code",
    [
        (["fk", "1", "2"], 2),
        (["fk", "1", "2", "x", "4", "5"], 2),
        (["fk", "nan", "0", "0", "0", "0"], 2),
        (["paper"], 2),
        (["nonsense"], 2),
        (["ik", "1", "2"], 2),
        (["ik", "1", "2", "3", "--q0", "1", "2"], 2),
        (["fk", "--arm", "/no/such/arm.toml", "0", "0"], 2),
        (["workspace", "--reach", "--out", "x.npz"], 2),
        (["workspace", "--out", "x.txt"], 2),
        (["workspace", "--step", "-1", "--out", "x.npz"], 2),
        (["paper", "--out", "o", "--n", "0"], 2),
    ],
)
def test_bad_arguments_one_line(argv, code, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    try:
        rc = main(argv)
    except SystemExit as e:  # argparse
        rc = e.code
    assert rc == code
    one_error_line(capsys.readouterr().err)


def test_bad_toml_file_subprocess(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("rows = [[")
    res = run("fk", "--arm", str(bad), "0")
    assert res.returncode == 2
    line = one_error_line(res.stderr)
    assert "bad.toml" in line
    bad.write_text('rows = [["X", 0, 0, 0, 0]]')
    res = run("fk", "--arm", str(bad), "0")
    assert res.returncode == 2
    one_error_line(res.stderr)
    res = run("fk", "0", "0")
    assert res.returncode == 2
    assert "expected 5 values" in one_error_line(res.stderr)


def test_workspace_command(tmp_path, capsys):
    out = tmp_path / "ws.npz"
    argv = ["workspace", "--degrees", "--step", "30", "100", "30", "45", "30", "--out", str(out)]
    assert main(argv) == 0
    arm = arm5dof.paper_arm()
    with np.load(out) as z:
        pts, axes = z["points"], [z[f"axis{i}"] for i in range(1, 6)]
    np.testing.assert_allclose(axes[0], np.radians([0, 30, 60]))
    np.testing.assert_allclose(axes[1], [0, 100, 200])
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 5)  # C order
    np.testing.assert_allclose(pts, arm.position(grid), atol=1e-9)
    assert f"{len(grid):,} configurations" in capsys.readouterr().out


def test_workspace_reach(tmp_path, capsys):
    out = tmp_path / "reach.npz"
    assert main(["workspace", "--reach", "--voxel", "20", "--out", str(out)]) == 0
    with np.load(out) as z:
        counts, origin = z["counts"], z["origin"]
    assert counts.sum() == 20580  # the paper's grid, one count per configuration
    r = np.remainder(origin, 20.0)
    np.testing.assert_allclose(np.minimum(r, 20.0 - r), 0.0, atol=1e-9)  # faces on multiples
    pts = arm5dof.paper_grid().points
    rel = (pts - origin) / 20.0
    inner = np.all(np.abs(rel - np.round(rel)) > 1e-6, axis=1)  # not on a voxel face
    idx = np.floor(rel[inner]).astype(int)
    want = np.zeros_like(counts)
    np.add.at(want, tuple(idx.T), 1)
    assert np.all(counts[want > 0] >= want[want > 0])
    assert inner.sum() > 10_000


def test_paper_other_arm_unreachable_spiral(tmp_path):
    arm = tmp_path / "planar.toml"
    arm.write_text(
        'angle_unit = "deg"\nlength_unit = "mm"\n'
        'rows = [["R", 0, 0, 80, 0], ["R", 0, 0, 60, 0], ["R", 0, 0, 30, 0]]\n'
        "lower = [-90, -120, -120]\nupper = [90, 120, 120]\n"
    )
    out = tmp_path / "o"
    assert main(["paper", "--arm", str(arm), "--out", str(out), "--quiet", "--n", "37"]) == 1
    s = json.loads((out / "summary.json").read_text())
    assert s["ik"]["success"] == 0  # the spiral (z = 13..14 mm) is off this planar arm's plane
    assert s["refined"]["inserted"] == 0
    # the patient table is the paper arm's: no collision analysis, no figure of it
    assert "skipped" in s["collisions"] and not (out / "collisions.png").exists()
    assert all((out / f).is_file() for f in FIGURES if f != "collisions.png")


def test_vmax_count_message(tmp_path, capsys):
    assert main(["paper", "--out", str(tmp_path / "o"), "--vmax", "1", "2"]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert "--vmax: expected 1 value (for every joint) or 5 (one per joint), got 2" in line


def test_closed_stdout_is_not_a_traceback():
    # `arm5dof fk ... | head -0`: the reader is gone before anything is written.
    proc = subprocess.Popen(
        [SCRIPT, "fk", "0", "0", "0", "0", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    proc.stdout.close()
    err = proc.stderr.read().decode()
    proc.stderr.close()
    assert proc.wait(timeout=60) == 141
    assert err == ""


def test_workspace_step_in_radians_warns_and_counts(tmp_path, capsys):
    out = tmp_path / "ws.npz"
    assert main(["workspace", "--step", "2", "--out", str(out)]) == 0
    cap = capsys.readouterr()
    # 2 rad exceeds the 60, 60, 45 and 30 deg ranges; the 200 mm rail gets 101 values
    assert "values per joint 1 x 101 x 1 x 1 x 1" in cap.out
    assert "exceeds the range of joint(s) 1 (1.0472 rad), 3 (1.0472 rad)" in cap.err
    assert "radians unless --degrees" in cap.err
    with np.load(out) as z:
        np.testing.assert_array_equal(z["shape"], [1, 101, 1, 1, 1])
        np.testing.assert_allclose(z["axis2"], np.arange(0.0, 201.0, 2.0))


def test_workspace_npz_is_uncompressed_and_plot_uses_the_stream(tmp_path, capsys, monkeypatch):
    import zipfile

    calls = []
    real = arm5dof.workspace_grid
    monkeypatch.setattr(arm5dof, "workspace_grid", lambda *a, **k: calls.append(a) or real(*a, **k))
    out, png = tmp_path / "ws.npz", tmp_path / "ws.png"
    assert main(["workspace", "--out", str(out), "--plot", str(png)]) == 0
    assert calls == []  # the plot is drawn from the streamed points
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with zipfile.ZipFile(out) as zf:
        assert {i.compress_type for i in zf.infolist()} == {zipfile.ZIP_STORED}
    with np.load(out) as z:
        np.testing.assert_array_equal(z["points"], arm5dof.paper_grid().points)
    assert "20,580 configurations: values per joint 7 x 21 x 7 x 5 x 4" in capsys.readouterr().out


def test_ik_help_shows_defaults(capsys):
    with pytest.raises(SystemExit):
        main(["ik", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    defaults = arm5dof._core.ik_defaults()
    assert f"(default {defaults['tol']:g})" in text
    assert f"(default {defaults['restarts']})" in text


@pytest.mark.parametrize("reach", [True, False])
def test_workspace_progress_bars(tmp_path, capsys, monkeypatch, reach):
    import arm5dof.cli as cli

    monkeypatch.setattr(cli._progress, "shown", lambda args: True)  # as on a terminal
    argv = ["workspace", "--degrees", "--step", "4", "--out", str(tmp_path / "w.npz")]
    assert main([*argv, "--reach", "--voxel", "5"] if reach else argv) == 0
    err = capsys.readouterr().err
    assert "| 1.25M/1.25M [" in err and "cfg/s]" in err, err  # all 1,253,376 configurations


def test_paper_without_ruckig_prints_the_jerk_rows_as_skipped(tmp_path):
    """Without the [jerk] extra the two jerk-limited rows say why they are empty and
    how to get them, in the table and in summary.json, instead of vanishing."""
    out = tmp_path / "o"
    code = (
        "import sys; sys.modules['ruckig'] = None\n"  # import ruckig now fails
        "from arm5dof.cli import main\n"
        f"sys.exit(main(['paper', '--out', {str(out)!r}, '--n', '19', '--tolerance', '0']))"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    hint = 'skipped: needs Ruckig: pip install "arm5dof[jerk]"'
    for kind in ("jerk-limited stop-and-go (Ruckig)", "jerk-limited through knots (Ruckig)"):
        (line,) = [ln for ln in res.stdout.splitlines() if kind in ln]
        assert line.startswith("execution time,") and line.endswith(hint), line
    rows = json.loads((out / "summary.json").read_text())["time_scaling"]["trajectories"]
    assert [r["kind"] for r in rows if "skipped" in r] == [
        "jerk-limited stop-and-go (Ruckig)",
        "jerk-limited through knots (Ruckig)",
    ]


def test_workspace_reach_plot_draws_the_map(tmp_path, capsys, monkeypatch):
    """--reach --plot draws the reachability map (it was refused with exit 2)."""
    import matplotlib.figure

    drawn = []
    real = arm5dof.plot.reachability
    monkeypatch.setattr(arm5dof.plot, "reachability", lambda m, **k: drawn.append(m) or real(m))
    out, png = tmp_path / "r.npz", tmp_path / "r.png"
    argv = ["workspace", "--reach", "--voxel", "20", "--out", str(out), "--plot", str(png)]
    assert main(argv) == 0, capsys.readouterr().err
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    (rmap,) = drawn
    assert isinstance(rmap, arm5dof.ReachabilityMap) and rmap.total == 20580
    assert isinstance(matplotlib.figure.Figure, type)


def pose_of(q):
    return arm5dof.paper_arm().fk(q)


def nums(values) -> list[str]:
    """Numbers as typed on a command line, every digit kept."""
    return [repr(float(v)) for v in np.ravel(values)]


Q_POSE = [0.4, 120.0, 0.3, 0.2, 0.1]  # a pose the 5-joint paper arm can reach


def test_ik_pose_rpy_and_pose_file(tmp_path, capsys):
    """--pose X Y Z RX RY RZ (URDF's fixed-axis roll, pitch, yaw) and --pose-file (a
    4x4 as text or .npy) solve the full pose."""
    from scipy.spatial.transform import Rotation

    arm, T = arm5dof.paper_arm(), pose_of(Q_POSE)
    rpy = np.degrees(Rotation.from_matrix(T[:3, :3]).as_euler("xyz"))  # extrinsic x, y, z
    text, npy = tmp_path / "T.txt", tmp_path / "T.npy"
    np.savetxt(text, T)
    np.save(npy, T)
    for argv in (
        ["--pose", *nums(T[:3, 3]), *nums(rpy), "--degrees"],
        ["--pose", *nums(T[:3, 3]), *nums(np.radians(rpy))],
        ["--pose-file", str(text)],
        ["--pose-file", str(npy)],
    ):
        assert main(["ik", *argv, "--json"]) == 0, argv
        got = json.loads(capsys.readouterr().out)
        assert got["success"] and got["orientation_error"] < 1e-6, (argv, got)
        np.testing.assert_allclose(arm.fk(got["q"]), T, atol=1e-6)


def test_ik_approach_axis_leaves_the_roll_free(capsys):
    """X Y Z --approach D holds the position and points the tool's --axis along D."""
    arm, T = arm5dof.paper_arm(), pose_of(Q_POSE)
    for axis, column, sign in (("z", 2, 1.0), ("-z", 2, -1.0), ("x", 0, 1.0)):
        d = sign * T[:3, column] * 3.0  # any length
        argv = ["ik", *nums(T[:3, 3]), "--approach", *nums(d), f"--axis={axis}"]
        assert main([*argv, "--json"]) == 0, axis
        got = json.loads(capsys.readouterr().out)
        assert got["success"] and got["approach_error"] < 1e-6, (axis, got)
        F = arm.fk(got["q"])
        np.testing.assert_allclose(F[:3, 3], T[:3, 3], atol=1e-6)
        np.testing.assert_allclose(sign * F[:3, column], d / 3.0, atol=1e-6)
    assert main(["ik", *nums(T[:3, 3]), "--approach", "0", "0", "-1", "--degrees"]) == 1
    line = capsys.readouterr().out.splitlines()[-1]
    assert re.search(r"approach axis error [0-9.e+-]+ deg,", line), line


def test_tool_option_on_every_command(tmp_path, capsys):
    """--tool X Y Z [RX RY RZ] replaces the arm's tool transform, for every command."""
    arm = arm5dof.paper_arm()
    tool = np.eye(4)
    tool[:3, :3] = [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]  # Ry(90 deg)
    tool[:3, 3] = [1.0, 2.0, 10.0]
    mounted = arm.with_tool(tool)
    q = ["0.4", "120", "0.3", "0.2", "0.1"]
    assert main(["fk", *q, "--tool", "1", "2", "10", "0", "90", "0", "--degrees", "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    q_rad = [np.radians(0.4), 120, np.radians(0.3), np.radians(0.2), np.radians(0.1)]
    np.testing.assert_allclose(got["pose"], mounted.fk(q_rad), atol=1e-9)
    target = mounted.position(np.asarray(Q_POSE))
    assert (
        main(
            [
                "ik",
                *nums(target),
                "--tool",
                "1",
                "2",
                "10",
                "0",
                "1.5707963267948966",
                "0",
                "--json",
            ]
        )
        == 0
    )
    got = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(mounted.position(got["q"]), target, atol=1e-6)
    out = tmp_path / "w.npz"
    assert main(["workspace", "--tool", "0", "0", "10", "--out", str(out), "--quiet"]) == 0
    with np.load(out) as z:
        np.testing.assert_allclose(
            z["points"],
            arm5dof.paper_grid(
                arm.with_tool(np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 10], [0, 0, 0, 1.0]]))
            ).points,
            atol=1e-9,
        )
    for cmd in ("paper", "workspace", "ik", "fk", "capability"):
        with pytest.raises(SystemExit):
            main([cmd, "--help"])
        assert "--tool" in capsys.readouterr().out, cmd


@pytest.mark.parametrize(
    "argv, message",
    [
        (
            ["fk", "0", "0", "0", "0", "0", "--tool", "1", "2"],
            "--tool: expected X Y Z or X Y Z RX RY RZ",
        ),
        (["ik", "1", "2", "3", "--pose", "1", "2", "3", "0", "0", "0"], "give the target as X Y Z"),
        (["ik"], "give the target as X Y Z"),
        (["ik", "1", "2", "3", "4"], "X Y Z: expected 3 numbers, got 4"),
        (
            ["ik", "--pose", "1", "2", "3", "0", "0", "0", "--approach", "0", "0", "1"],
            "--approach: only with a position",
        ),
        (
            ["ik", "1", "2", "3", "--approach", "0", "0", "0"],
            "--approach: expected a non-zero direction",
        ),
        (["ik", "--pose-file", "missing.txt"], "--pose-file: cannot read a 4x4 transform"),
    ],
)
def test_ik_and_tool_bad_arguments(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    assert message in one_error_line(capsys.readouterr().err)


def test_pose_file_of_the_wrong_shape(tmp_path, capsys):
    f = tmp_path / "T.txt"
    np.savetxt(f, np.eye(3))
    assert main(["ik", "--pose-file", str(f)]) == 2
    assert "expected a 4x4 transform" in one_error_line(capsys.readouterr().err)


@pytest.mark.parametrize("cmd", ["workspace", "capability"])
def test_outputs_that_cannot_be_written_exit_2_before_the_work(cmd, tmp_path, capsys, monkeypatch):
    """--out and --plot are tried before the work; one that cannot be written is bad
    input (exit 2), not a failure after minutes of work (exit 1)."""
    import arm5dof.capability

    def work(*a, **k):
        raise AssertionError("the work ran")

    monkeypatch.setattr(arm5dof, "iter_workspace", work)
    monkeypatch.setattr(arm5dof.capability, "capability_map", work)
    taken = tmp_path / "taken.npz"
    taken.mkdir()
    (tmp_path / "taken.png").mkdir()
    base = [cmd, "--voxel", "20"] if cmd == "capability" else [cmd]
    cases = [
        (["--out", str(taken)], "is a directory"),
        (
            ["--out", str(tmp_path / "ok.npz"), "--plot", str(tmp_path / "taken.png")],
            "is a directory",
        ),
        (
            ["--out", str(tmp_path / "ok.npz"), "--plot", str(tmp_path / "p.nope")],
            "--plot: expected an image file",
        ),
    ]
    if os.path.isdir("/proc/self"):  # a directory nobody can create files in, root included
        cases += [
            (["--out", "/proc/self/arm5dof.npz"], "--out: cannot write"),
            (
                ["--out", str(tmp_path / "ok.npz"), "--plot", "/proc/self/a.png"],
                "--plot: cannot write",
            ),
        ]
    for extra, message in cases:
        assert main([*base, *extra]) == 2, extra
        assert message in one_error_line(capsys.readouterr().err), extra
    assert not (tmp_path / "ok.npz").exists()


def test_paper_out_that_cannot_be_made_exits_2(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("")
    assert main(["paper", "--out", str(f / "sub")]) == 2
    assert "is not a directory" in one_error_line(capsys.readouterr().err)
    if os.path.isdir("/proc/self"):
        assert main(["paper", "--out", "/proc/self/figures"]) == 2
        assert "--out: cannot write in" in one_error_line(capsys.readouterr().err)


def test_paper_too_large_exits_2_before_allocating(tmp_path):
    """paper --n 10**12 asked numpy for 7.28 TiB and exited 1; the estimate refuses it
    first, in a subprocess under a 2 GiB address-space limit (the old path raised a
    bare MemoryError there), and makes no directory."""
    out = tmp_path / "o"
    code = (
        "import resource, sys; resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))\n"
        "from arm5dof.cli import main\n"
        f"sys.exit(main(['paper', '--out', {str(out)!r}, '--n', str(10**12)]))"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert res.returncode == 2, res.stderr
    line = one_error_line(res.stderr)
    assert "n=1,000,000,000,000" in line and "GiB, over the memory budget" in line, line
    assert not out.exists()


def test_fk_with_the_wrong_number_of_values_names_the_joints(capsys):
    assert main(["fk", "0", "0"]) == 2
    assert "Q: expected 5 values, one per joint (q1 q2 q3 q4 q5), got 2" in capsys.readouterr().err


@pytest.mark.parametrize(
    "command, flag",
    [("workspace", "--voxel"), ("capability", "--voxel"), ("ik", "--tol"), ("ik", "position")],
)
def test_length_flags_state_the_unit(command, flag):
    from arm5dof.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command" or a.choices)
    action = next(a for a in sub.choices[command]._actions if flag in (a.dest, *a.option_strings))
    assert "metres for URDF arms, millimetres for the paper's arm" in action.help


def test_the_cli_guides_urdf_commands_run_verbatim(tmp_path, monkeypatch, capsys):
    import shlex
    from pathlib import Path

    guide = Path(__file__).resolve().parent.parent / "docs" / "guides" / "cli.md"
    if not guide.is_file():
        pytest.skip("the documents are not beside the tests")
    text = guide.read_text(encoding="utf-8")
    block = text.split("## URDF arms and URDF out", 1)[1].split("```bash\n", 1)[1]
    commands = [line.split("#")[0] for line in block.split("```", 1)[0].splitlines()]
    monkeypatch.chdir(tmp_path)
    assert len(commands) == 4
    for line in commands:
        argv = shlex.split(line)
        assert argv[0] == "arm5dof" and main(argv[1:]) == 0, line
    capsys.readouterr()
