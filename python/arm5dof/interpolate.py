"""Deprecated: the joint-space interpolation moved to :mod:`arm5dof.trajectories`.

Every name of this module still works, with a :class:`DeprecationWarning` naming its
new place.
"""

from arm5dof._deprecated import moved_names

_OLD = moved_names(
    "arm5dof.interpolate",
    {
        "Trajectory": "arm5dof.trajectories.trajectory",
        "stop_and_go": "arm5dof.trajectories.rest_to_rest",
        "segment_durations": "arm5dof.trajectories.rest_to_rest",
        "smooth_spline": "arm5dof.trajectories.splines",
        "cartesian_deviation": "arm5dof.trajectories.cartesian",
        "PathPlan": "arm5dof.trajectories.cartesian",
        "follow_path": "arm5dof.trajectories.cartesian",
    },
    renamed={"compare": "arm5dof.trajectories.comparison.compare_trajectories"},
)
__getattr__ = _OLD
#: The old names, so that ``from arm5dof.interpolate import *`` still finds them (each warns).
__all__ = sorted(_OLD.names)  # type: ignore[attr-defined]
