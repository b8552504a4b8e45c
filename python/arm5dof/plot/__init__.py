"""Matplotlib figures of arm5dof (matplotlib is imported lazily, inside each function).

Every function returns a :class:`matplotlib.figure.Figure`; save it with
``fig.savefig("name.png", dpi=100)``. Figures 3–7 of the paper:
:func:`desired_path` (3), :func:`joint_solutions` (4), :func:`ik_check` (5),
:func:`interpolation` (6), :func:`tool_trajectory` (7); plus :func:`joint_profiles`,
:func:`arm_pose` and :func:`animate` (GIF).
"""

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

__all__ = [
    "desired_path",
    "joint_solutions",
    "ik_check",
    "interpolation",
    "tool_trajectory",
    "joint_profiles",
    "arm_pose",
    "animate",
]
