"""The paper's scene in the viewer (``arm5dof paper --view``): the workspace grid's
tool positions (section 2.2), the spiral of eq. (6), the IK solutions along it as
knots (eqs. 4-5) and the stop-and-go cubic through them (eqs. 7-12) on the time
slider, computed with the same calls as :func:`arm5dof.paper.run_paper`."""

from __future__ import annotations

from typing import Any

import numpy as np

import arm5dof
from arm5dof.view._open import view


def paper_view(
    arm: Any = None, *, n: int = 145, m: int = 5, port: int | None = None, **kwargs: Any
) -> Any:
    """Opens the viewer on the paper's scene and returns it.

    Args:
        arm: the arm; default :func:`arm5dof.paper_arm`.
        n: spiral points (the paper's 145).
        m: samples per segment including both knots (the paper's 5).
        port: as for :func:`arm5dof.view.view`; other keywords are passed on to it.
    """
    arm = arm5dof.paper_arm() if arm is None else arm
    workspace = arm5dof.paper_grid(arm)
    targets = arm5dof.spiral(n)
    ik = arm.ik_path(targets, q0=arm.qmid)
    q = np.asarray(ik.q, dtype=float)
    trajectory = arm5dof.stop_and_go(q, m=m)
    return view(
        arm,
        q[0],
        maps=workspace,
        paths=targets,
        knots=q,
        trajectory=trajectory,
        port=port,
        **kwargs,
    )
