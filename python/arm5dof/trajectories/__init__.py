"""Joint trajectories through IK knots: interpolation and time scaling.

* :mod:`~arm5dof.trajectories.stop_and_go` — the paper's stop-and-go cubics
  (section 2.5), smooth splines, comparisons, Cartesian deviation.
* :mod:`~arm5dof.trajectories.time_optimal` — time-optimal (TOPP-RA) and
  jerk-limited (Ruckig) trajectories.

Units: time in seconds; joint values in radians (revolute) and the arm's length unit
(prismatic).
"""

from arm5dof.trajectories.stop_and_go import (
    PathPlan,
    Trajectory,
    cartesian_deviation,
    compare,
    follow_path,
    segment_durations,
    smooth_spline,
    stop_and_go,
)
from arm5dof.trajectories.time_optimal import (
    geometric_path,
    jerk_limited,
    ruckig_available,
    runnable_trajectories,
    time_optimal,
)

__all__ = [
    "Trajectory",
    "stop_and_go",
    "smooth_spline",
    "segment_durations",
    "compare",
    "cartesian_deviation",
    "PathPlan",
    "follow_path",
    "time_optimal",
    "jerk_limited",
    "geometric_path",
    "ruckig_available",
    "runnable_trajectories",
]
