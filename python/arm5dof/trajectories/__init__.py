"""Joint trajectories through IK knots: interpolation and time scaling.

* :mod:`~arm5dof.trajectories.trajectory` — :class:`Trajectory`, what every function
  here returns.
* :mod:`~arm5dof.trajectories.rest_to_rest` — the paper's stop-and-go cubics
  (section 2.5, eqs. (7)–(12)) and quintics, and their limit-bound segment times.
* :mod:`~arm5dof.trajectories.splines` — a C² cubic spline through the knots.
* :mod:`~arm5dof.trajectories.time_scaling` — the time-optimal trajectory (TOPP-RA)
  along a shape-preserving path, and that path.
* :mod:`~arm5dof.trajectories.jerk` — jerk-limited motion (Ruckig, optional).
* :mod:`~arm5dof.trajectories.cartesian` — how far the tool strays from a Cartesian
  path, and adaptive IK knots until it stays within a tolerance.
* :mod:`~arm5dof.trajectories.pose_following` — IK along a pose path, its deviation
  in position and angle between knots, and knots until both are within tolerances.
* :mod:`~arm5dof.trajectories.comparison` — execution time and smoothness side by side.

Units: time in seconds; joint values in radians (revolute) and the arm's length unit
(prismatic); velocities per second, accelerations per second squared.
"""

from arm5dof.trajectories.cartesian import PathPlan, cartesian_deviation, follow_path
from arm5dof.trajectories.comparison import compare_trajectories, runnable_trajectories
from arm5dof.trajectories.jerk import jerk_limited, ruckig_available
from arm5dof.trajectories.limits import TimeScaling
from arm5dof.trajectories.pose_following import PosePlan, follow_pose_path, pose_deviation
from arm5dof.trajectories.rest_to_rest import segment_durations, stop_and_go
from arm5dof.trajectories.splines import smooth_spline
from arm5dof.trajectories.time_scaling import geometric_path, time_optimal
from arm5dof.trajectories.trajectory import Trajectory

__all__ = [
    "Trajectory",
    "TimeScaling",
    "stop_and_go",
    "segment_durations",
    "smooth_spline",
    "time_optimal",
    "geometric_path",
    "jerk_limited",
    "ruckig_available",
    "cartesian_deviation",
    "PathPlan",
    "follow_path",
    "PosePlan",
    "follow_pose_path",
    "pose_deviation",
    "compare_trajectories",
    "runnable_trajectories",
]
