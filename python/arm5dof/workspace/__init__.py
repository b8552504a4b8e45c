"""The workspace at scale: joint grids, streams and reachability maps.

* :mod:`arm5dof.workspace.grid` — the paper's grid of joint values (section 2.2),
  whole (:func:`workspace_grid`) or in chunks (:func:`iter_workspace`).
* :mod:`arm5dof.workspace.reachability` — tool positions counted per voxel
  (:func:`reachability_map`).

Capability maps and base placement build on these: :mod:`arm5dof.capability`,
:mod:`arm5dof.placement`.
"""

from arm5dof._memory import memory_budget
from arm5dof.workspace.grid import (
    Workspace,
    WorkspaceChunk,
    WorkspaceStream,
    iter_workspace,
    paper_grid,
    workspace_grid,
)
from arm5dof.workspace.reachability import ReachabilityMap, reachability_map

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
