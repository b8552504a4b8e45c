"""``arm5dof trajectory`` (issue 23): poses from CSV, the trajectory CSV and plot."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from test_urdf_peers import robot_path

from arm5dof.cli import main

ROWS = [  # x y z (m), rotation vector (rad)
    [0.40, 0.10, 0.30, np.pi, 0.0, 0.0],
    [0.40, -0.20, 0.30, np.pi, 0.0, 0.3],
]


@pytest.fixture(scope="module")
def urdf():
    return robot_path("erd", "ur_description/urdf/ur5_robot.urdf")


def write(path, rows):
    path.write_text("# x, y, z, rx, ry, rz\n" + "\n".join(", ".join(map(str, r)) for r in rows))
    return str(path)


def test_trajectory_csv_and_plot(tmp_path, urdf, capsys):
    poses = write(tmp_path / "poses.csv", ROWS)
    out, png = tmp_path / "traj.csv", tmp_path / "traj.png"
    args = ["trajectory", "--arm", urdf, "--tip", "tool0", "--poses", poses]
    assert main([*args, "--tool-speed", "0.25", "--out", str(out), "--plot", str(png)]) == 0
    assert "active: tool_speed" in capsys.readouterr().out
    header = out.read_text().splitlines()[0].split(",")
    assert header[0] == "t" and header[-4:] == ["x", "y", "z", "tool_speed"]
    assert len(header) == 1 + 6 + 4
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    np.testing.assert_allclose(np.diff(data[:, 0])[:-1], 0.01)
    # on the straight line x = 0.4, z = 0.3, and never faster than the limit
    np.testing.assert_allclose(data[:, [7, 9]], [[0.4, 0.3]] * len(data), atol=1e-4)
    step = np.linalg.norm(np.diff(data[:, 7:10], axis=0), axis=1) / np.diff(data[:, 0])
    assert step.max() <= 0.25 * (1 + 1e-6) and data[:, 10].max() <= 0.25 * (1 + 1e-6)
    assert png.stat().st_size > 10_000
    # the same poses as 16 values a row
    mats = np.tile(np.eye(4), (2, 1, 1))
    mats[:, :3, 3] = np.array(ROWS)[:, :3]
    mats[:, :3, :3] = Rotation.from_rotvec(np.array(ROWS)[:, 3:]).as_matrix()
    out16 = tmp_path / "traj16.csv"
    poses16 = write(tmp_path / "p16.csv", mats.reshape(2, 16).tolist())
    assert main([*args[:-1], poses16, "--tool-speed", "0.25", "--out", str(out16), "-q"]) == 0
    np.testing.assert_allclose(np.loadtxt(out16, delimiter=",", skiprows=1), data, atol=1e-7)


def test_trajectory_bad_poses_file(tmp_path, urdf, capsys):
    args = ["trajectory", "--arm", urdf, "--tip", "tool0", "--poses"]
    assert main([*args, write(tmp_path / "short.csv", [[0, 0, 0, 0, 0]])]) == 2
    assert "--poses: expected at least 2 rows of 6" in capsys.readouterr().err
    assert main([*args, str(tmp_path / "missing.csv")]) == 2
    assert "--poses: cannot read poses" in capsys.readouterr().err
    good = write(tmp_path / "poses.csv", ROWS)
    assert main([*args, good, "--tool-speed", "-1"]) == 2
    assert "tool_speed: expected a positive limit" in capsys.readouterr().err


def test_paper_arm_needs_limits(tmp_path, capsys):
    poses = write(tmp_path / "p.csv", [[100, -50, 10, 0, 0, 0], [100, -60, 10, 0, 0, 0]])
    assert main(["trajectory", "--poses", poses]) == 2
    assert "--amax: the arm gives no velocity limits" in capsys.readouterr().err
