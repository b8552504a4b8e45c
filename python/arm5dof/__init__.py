"""arm5dof: kinematics of serial robot arms with a Rust core.

Denavit-Hartenberg forward kinematics, frames and Jacobians of any serial chain of
revolute and prismatic joints, with the 5-DOF medical arm of the paper built in.

Units: joint values in radians (revolute) and the arm's length unit (prismatic;
millimetres for :func:`paper_arm`). Degrees only where a person types numbers
(``degrees=True``, the command line).

``arm5dof.plot`` (matplotlib figures) is imported on first use, and matplotlib only
when a figure is drawn; so is ``arm5dof.view`` (the browser viewer, callable as
``arm5dof.view(arm)``), and viser only when a viewer is opened.
"""

from typing import Any

from arm5dof._core import IKBatchResult, IKPathResult, IKResult, __version__
from arm5dof._errors import (
    Arm5dofError,
    ArmDefinitionError,
    InputError,
    InputTypeError,
    InternalError,
    MemoryLimitError,
)
from arm5dof.arm import PAPER_DH_ROWS, PAPER_QLIM, PAPER_QMAX_DEG, Arm, paper_arm
from arm5dof.capability import CapabilityMap, capability_map
from arm5dof.collide import CollisionMatrix, Obstacle, Scene
from arm5dof.paths import (
    PosePath,
    arc_path,
    line_path,
    polyline,
    pose_path,
    sample_path,
    spiral,
    spiral_curve,
)
from arm5dof.placement import BasePlacement, base_placement
from arm5dof.trajectories import (
    PathPlan,
    PosePlan,
    TimeScaling,
    Trajectory,
    cartesian_deviation,
    compare_trajectories,
    follow_path,
    follow_pose_path,
    geometric_path,
    jerk_limited,
    pose_deviation,
    segment_durations,
    smooth_spline,
    stop_and_go,
    time_optimal,
)
from arm5dof.workspace import (
    ReachabilityMap,
    Workspace,
    WorkspaceChunk,
    WorkspaceStream,
    iter_workspace,
    paper_grid,
    reachability_map,
    workspace_grid,
)

__all__ = [
    "__version__",
    "Arm",
    "paper_arm",
    "PAPER_DH_ROWS",
    "PAPER_QLIM",
    "PAPER_QMAX_DEG",
    "IKResult",
    "IKBatchResult",
    "IKPathResult",
    "Arm5dofError",
    "ArmDefinitionError",
    "InputError",
    "InputTypeError",
    "InternalError",
    "MemoryLimitError",
    "spiral",
    "spiral_curve",
    "sample_path",
    "polyline",
    "line_path",
    "PosePath",
    "pose_path",
    "arc_path",
    "Trajectory",
    "stop_and_go",
    "smooth_spline",
    "segment_durations",
    "compare_trajectories",
    "cartesian_deviation",
    "PathPlan",
    "follow_path",
    "PosePlan",
    "TimeScaling",
    "follow_pose_path",
    "pose_deviation",
    "time_optimal",
    "jerk_limited",
    "geometric_path",
    "Workspace",
    "WorkspaceChunk",
    "WorkspaceStream",
    "ReachabilityMap",
    "workspace_grid",
    "paper_grid",
    "iter_workspace",
    "reachability_map",
    "CapabilityMap",
    "capability_map",
    "BasePlacement",
    "base_placement",
    "Scene",
    "Obstacle",
    "CollisionMatrix",
]


#: Old top-level names: each access warns and names the new one.
_RENAMED = {
    "compare": ("arm5dof.compare", "arm5dof.compare_trajectories", "compare_trajectories"),
    "PAPER_QMAX": (
        "arm5dof.PAPER_QMAX (degrees)",
        "arm5dof.PAPER_QMAX_DEG for the paper's degrees, or arm5dof.PAPER_QLIM[1] in radians",
        "PAPER_QMAX_DEG",
    ),
}


def __getattr__(name: str) -> Any:
    """``arm5dof.plot`` and ``arm5dof.view``, imported on first access (PEP 562), and
    the old names."""
    if name in ("plot", "view"):
        import importlib

        return importlib.import_module(f"arm5dof.{name}")
    if name in _RENAMED:
        from arm5dof._deprecated import warn

        old, new, attr = _RENAMED[name]
        warn(old, new)
        return globals()[attr]
    raise AttributeError(f"module 'arm5dof' has no attribute {name!r}")
