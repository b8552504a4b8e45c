"""Deprecated: time-optimal and jerk-limited trajectories moved to
:mod:`arm5dof.trajectories`.

Every name of this module still works, with a :class:`DeprecationWarning` naming its
new place.
"""

from arm5dof._deprecated import moved_names

_OLD = moved_names(
    "arm5dof.timing",
    {
        "time_optimal": "arm5dof.trajectories.time_scaling",
        "geometric_path": "arm5dof.trajectories.time_scaling",
        "TIME_OPTIMAL": "arm5dof.trajectories.time_scaling",
        "PATHS": "arm5dof.trajectories.time_scaling",
        "jerk_limited": "arm5dof.trajectories.jerk",
        "ruckig_available": "arm5dof.trajectories.jerk",
        "JERK_STOP": "arm5dof.trajectories.jerk",
        "JERK_THROUGH": "arm5dof.trajectories.jerk",
        "KNOT_SPEED_LEVELS": "arm5dof.trajectories.jerk",
        "runnable_trajectories": "arm5dof.trajectories.comparison",
        "JERK_PER_ACCEL": "arm5dof.trajectories.comparison",
        "t_size": "arm5dof.trajectories.trajectory",
        "Trajectory": "arm5dof.trajectories.trajectory",
    },
)
__getattr__ = _OLD
#: The old names, so that ``from arm5dof.timing import *`` still finds them (each warns).
__all__ = sorted(_OLD.names)  # type: ignore[attr-defined]
