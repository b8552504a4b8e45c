"""Deprecated: the joint-space interpolation moved to :mod:`arm5dof.trajectories`.

Every name of this module still works, with a :class:`DeprecationWarning` naming its
new place.
"""

from arm5dof._deprecated import moved_names

_HOME = "arm5dof.trajectories.stop_and_go"

__getattr__ = moved_names(
    "arm5dof.interpolate",
    {
        "Trajectory": _HOME,
        "stop_and_go": _HOME,
        "smooth_spline": _HOME,
        "segment_durations": _HOME,
        "compare": _HOME,
        "cartesian_deviation": _HOME,
        "PathPlan": _HOME,
        "follow_path": _HOME,
    },
)
