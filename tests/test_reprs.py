"""Every result class prints as one short line (arrays are summarised, not dumped)."""

from __future__ import annotations

import numpy as np
import pytest

import arm5dof


def results():
    arm = arm5dof.paper_arm()
    ik = arm.ik_path(arm5dof.spiral())
    tr = arm5dof.stop_and_go(ik.q)
    plan = arm5dof.follow_path(arm, arm5dof.spiral_curve(), np.linspace(0, 2, 145), ik=ik)
    stream = arm5dof.iter_workspace(arm, 10, degrees=True)
    return {
        "IKResult": arm.ik([60, -90, 15]),
        "IKPathResult": ik,
        "IKBatchResult": arm.ik_batch(arm5dof.spiral()),
        "Trajectory": tr,
        "PathPlan": plan,
        "Workspace": arm5dof.paper_grid(arm),
        "WorkspaceStream": stream,
        "WorkspaceChunk": next(iter(stream)),
        "ReachabilityMap": arm5dof.reachability_map(arm, step=20, degrees=True, voxel=20),
    }


@pytest.mark.parametrize("name, obj", results().items())
def test_repr_is_one_short_line(name, obj):
    text = repr(obj)
    assert "\n" not in text and len(text) < 250, text
    assert text.lstrip("<").startswith(name), text


def test_symbolic_repr():
    pytest.importorskip("sympy")
    text = repr(arm5dof.paper_arm().symbolic())
    assert text == "SymbolicKinematics(q=(q1, q2, q3, q4, q5), A: 5 matrices, T: 6)"
