"""Tool limits in the time scaling (issue 23): tool speed, acceleration and angular
speed bounded along the path, checked at 1 kHz by FK differences (not by the
Jacobian the core uses), the arm's own velocity limits by default, the active
constraint named, and the duration against toppra on the same path and limits."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from test_urdf_peers import robot_path

import arm5dof
from arm5dof import InputError

UR5_Q0 = np.array([0.2, -1.2, 1.5, -1.8, -1.5, 0.3])
AMAX = 4.0  # rad/s^2


@pytest.fixture(scope="module")
def ur5():
    return arm5dof.Arm.from_urdf(
        robot_path("erd", "ur_description/urdf/ur5_robot.urdf"), tip_link="tool0"
    )


@pytest.fixture(scope="module")
def line(ur5):
    """IK knots of a 0.47 m straight line with a turn of the tool (UR5)."""
    ta, tb = ur5.fk(UR5_Q0), ur5.fk(UR5_Q0 + [0.5, 0.4, -0.5, 0.4, 0.3, 0.6])
    pp = arm5dof.pose_path(np.stack([ta, tb]), spacing=0.01, angular_spacing=0.02)
    plan = arm5dof.follow_pose_path(ur5, pp, q0=UR5_Q0)
    assert plan.success.all()
    return plan.q_knots


def fk_at_1khz(arm, tr):
    t = np.arange(0.0, tr.duration, 1e-3)
    return arm.fk(tr.at(t)[0])


def test_tool_speed_at_1khz_is_within_its_limit(ur5, line):
    free = arm5dof.time_optimal(line, arm=ur5, amax=AMAX)
    t = fk_at_1khz(ur5, free)
    fast = np.linalg.norm(np.diff(t[:, :3, 3], axis=0), axis=1).max() / 1e-3
    assert fast > 0.5  # the joint limits alone let the tool run past 0.25 m/s
    tr = arm5dof.time_optimal(line, arm=ur5, amax=AMAX, tool_speed=0.25)
    p = fk_at_1khz(ur5, tr)[:, :3, 3]
    # a chord over a step is the mean velocity there: never above the peak speed
    speed = np.linalg.norm(np.diff(p, axis=0), axis=1) / 1e-3
    assert speed.max() <= 0.25 * (1 + 1e-6)
    assert speed.max() >= 0.25 * 0.98  # and it does go that fast
    assert tr.scaling.peak_tool["tool_speed"] <= 0.25 * (1 + 1e-9)
    assert np.all(tr.peak_qd <= ur5.velocity_limits * (1 + 1e-9))
    assert np.all(tr.peak_qdd <= AMAX * (1 + 1e-9))
    share = tr.scaling.time_share()
    assert next(iter(share)) == "tool_speed" and share["tool_speed"] > 0.8 * tr.duration


def test_tool_acceleration_and_angular_speed_at_1khz(ur5, line):
    tr = arm5dof.time_optimal(
        line, arm=ur5, amax=AMAX, tool_acceleration=0.5, tool_angular_speed=0.4
    )
    dt = 1e-3
    t = fk_at_1khz(ur5, tr)
    # the second difference is a weighted mean of the acceleration over two steps
    acc = np.linalg.norm(np.diff(t[:, :3, 3], 2, axis=0), axis=1) / dt**2
    assert acc.max() <= 0.5 * (1 + 1e-3)
    rel = Rotation.from_matrix(t[:-1, :3, :3]).inv() * Rotation.from_matrix(t[1:, :3, :3])
    assert rel.magnitude().max() / dt <= 0.4 * (1 + 1e-6)
    assert set(tr.scaling.active) <= {"tool_acceleration", "tool_angular_speed"} | {
        f"{k}[{j}]" for k in ("vmax", "amax") for j in range(6)
    }
    assert {"tool_acceleration", "tool_angular_speed"} <= set(tr.scaling.active)


def test_the_arms_own_velocity_limits_by_default(ur5, line):
    tr = arm5dof.time_optimal(line, arm=ur5, amax=AMAX)
    assert tr.scaling.sources["vmax"] == "arm.velocity_limits"
    np.testing.assert_array_equal(tr.scaling.limits["vmax"], ur5.velocity_limits)
    assert np.all(tr.peak_qd <= ur5.velocity_limits * (1 + 1e-9))
    same = arm5dof.time_optimal(line, vmax=ur5.velocity_limits, amax=AMAX, arm=ur5)
    assert same.scaling.sources["vmax"] == "argument"
    assert same.duration == tr.duration
    assert tr.scaling.active_at([0.0, tr.duration]).shape == (2,)


def test_no_velocity_limits_in_the_arm_names_the_joints():
    arm = arm5dof.paper_arm()
    q = np.stack([arm.qmid, arm.qmid + 0.1])
    with pytest.raises(InputError, match="vmax: the arm has no velocity limit for joint"):
        arm5dof.time_optimal(q, arm=arm, amax=1.0)
    with pytest.raises(InputError, match="vmax: expected per-joint velocity limits"):
        arm5dof.time_optimal(q, amax=1.0)


def test_bad_tool_limits_name_the_argument(ur5, line):
    with pytest.raises(InputError, match="arm: tool_speed limit"):
        arm5dof.time_optimal(line, vmax=1.0, amax=1.0, tool_speed=0.1)
    with pytest.raises(InputError, match="tool_speed: expected a positive limit"):
        arm5dof.time_optimal(line, arm=ur5, amax=1.0, tool_speed=-0.1)
    with pytest.raises(InputError, match="tool_acceleration"):
        arm5dof.time_optimal(line, arm=ur5, amax=1.0, tool_acceleration=float("nan"))
    with pytest.raises(InputError, match="jerk-limited motion"):
        arm5dof.time_optimal(line, arm=ur5, amax=1.0, jmax=10.0, tool_speed=0.1)
    with pytest.raises(arm5dof.InputTypeError, match="tool_angular_speed"):
        arm5dof.time_optimal(line, arm=ur5, amax=1.0, tool_angular_speed="fast")


class _Path:
    """arm5dof's geometric path as a toppra path (the same q(s) for both)."""

    def __init__(self, s, spline):
        self.s, self.spline = s, spline

    def __call__(self, ss, order=0):
        return self.spline(np.asarray(ss, dtype=float), order)

    @property
    def dof(self):
        return self.spline.c.shape[-1]

    @property
    def path_interval(self):
        return np.array([self.s[0], self.s[-1]])


def test_duration_within_2_percent_of_toppra(ur5, line):
    pytest.importorskip("toppra")
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    vmax, speed = ur5.velocity_limits, 0.25
    s, spline = arm5dof.geometric_path(line, vmax=vmax, arm=ur5)
    path = _Path(s, spline)

    # toppra has no Cartesian velocity class: |J q'(s)| s' <= V is the joint-velocity
    # bound |q'_j| s' <= V |q'_j| / |J q'| on every joint (the tightest of them is it)
    def vlim(si):
        dq = path(si, 1)
        tool = np.linalg.norm(ur5.jacobian(path(si))[:3] @ dq)
        v = np.minimum(vmax, speed * (np.abs(dq) + 1e-12) / max(tool, 1e-300))
        return np.stack([-v, v], axis=1)

    cons = [
        constraint.JointVelocityConstraintVarying(vlim),
        constraint.JointAccelerationConstraint(np.full(6, AMAX)),
    ]
    grid = np.linspace(s[0], s[-1], 8 * (s.size - 1) + 1)
    solver = algo.TOPPRA(cons, path, gridpoints=grid, parametrizer="ParametrizeConstAccel")
    ref = solver.compute_trajectory(0.0, 0.0)
    assert ref is not None
    ours = arm5dof.time_optimal(line, arm=ur5, amax=AMAX, tool_speed=speed)
    assert abs(ours.duration - ref.duration) <= 0.02 * ref.duration, (ours.duration, ref.duration)


def test_tool_trajectory_plot_shows_speed_and_orientation(ur5, line):
    pytest.importorskip("matplotlib")
    from arm5dof import plot

    tr = arm5dof.time_optimal(line, arm=ur5, amax=AMAX, tool_speed=0.25)
    ang = np.linspace(0.0, 1e-5, tr.t.size)
    fig = plot.tool_trajectory(ur5, tr, ur5.fk(line), speed_limit=0.25, angle_deviation=ang)
    ax3, speed, angle = fig.axes
    assert ax3.get_title() == "tool trajectory"  # no "Figure 7" outside the paper
    assert [f.get_useOffset() for f in (ax3.xaxis.get_major_formatter(),
                                        ax3.zaxis.get_major_formatter())] == [False, False]  # fmt: skip
    assert (
        speed.get_title() == "tool speed"
        and "limit 0.25" in speed.get_legend_handles_labels()[1][1]
    )
    v = speed.lines[0].get_ydata()
    assert 0.24 < v.max() <= 0.25 * (1 + 1e-6)
    assert angle.get_ylabel() == "angle [deg]"
    import matplotlib.pyplot as plt

    plt.close(fig)
