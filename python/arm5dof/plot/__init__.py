"""matplotlib figures of arm5dof results.

matplotlib is imported only when a plot function is called; ``import arm5dof``
never imports it. Every function returns the matplotlib ``Figure`` (drawn into
``ax`` when one is given). Shared sizes and labels: :mod:`arm5dof.plot._style`.
Figures of the paper: :func:`workspace` (2), :func:`desired_path` (3),
:func:`joint_solutions` (4), :func:`ik_check` (5), :func:`interpolation` (6),
:func:`tool_trajectory` (7); plus :func:`joint_profiles` (also named
:func:`profiles`: velocity, acceleration and jerk of trajectories against their
limits), :func:`arm_pose` and :func:`animate` (GIF); :func:`capability` (capability
maps, base placement); :func:`collision_scene` (the arm's collision shapes with
a scene's obstacles, links in contact highlighted).
"""

from arm5dof.plot._capability import capability
from arm5dof.plot._collision import collision_scene
from arm5dof.plot._paper import (
    animate,
    arm_pose,
    desired_path,
    ik_check,
    interpolation,
    joint_profiles,
    joint_solutions,
    tool_trajectory,
)
from arm5dof.plot._workspace import reachability, workspace

#: The trajectory-profile figure under the name the trajectory API uses.
profiles = joint_profiles

__all__ = [
    "workspace",
    "reachability",
    "capability",
    "collision_scene",
    "desired_path",
    "joint_solutions",
    "ik_check",
    "interpolation",
    "tool_trajectory",
    "joint_profiles",
    "profiles",
    "arm_pose",
    "animate",
]
