"""Deprecated: time-optimal and jerk-limited trajectories moved to
:mod:`arm5dof.trajectories`.

Every name of this module still works, with a :class:`DeprecationWarning` naming its
new place.
"""

from arm5dof._deprecated import moved_names

_HOME = "arm5dof.trajectories.time_optimal"

__getattr__ = moved_names(
    "arm5dof.timing",
    {
        "time_optimal": _HOME,
        "jerk_limited": _HOME,
        "geometric_path": _HOME,
        "ruckig_available": _HOME,
        "runnable_trajectories": _HOME,
        "TIME_OPTIMAL": _HOME,
        "JERK_STOP": _HOME,
        "JERK_THROUGH": _HOME,
        "JERK_PER_ACCEL": _HOME,
        "KNOT_SPEED_LEVELS": _HOME,
        "PATHS": _HOME,
        "t_size": _HOME,
        "Trajectory": _HOME,
    },
)
