"""The workspace at scale: joint grids, streams and reachability maps.

See :mod:`arm5dof.workspace.grid`.
"""

from arm5dof._memory import memory_budget
from arm5dof.workspace.grid import (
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
    "Workspace",
    "WorkspaceChunk",
    "WorkspaceStream",
    "ReachabilityMap",
    "workspace_grid",
    "paper_grid",
    "iter_workspace",
    "reachability_map",
    "memory_budget",
]
