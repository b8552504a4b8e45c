"""Drag the tool, the arm follows: one bounded IK solve per move of the target.

Each move solves :meth:`arm5dof.Arm.ik` warm-started from the configuration on
screen, so the arm moves continuously and stays on its branch; a few seeded
restarts and a time budget keep a move within one frame of a 30 Hz update when the
warm start fails. The configuration shown is the solver's best, inside the joint
limits; when the target is out of reach it is the closest the arm gets, and the
result says how far it is. Viewer-independent: the viewer and
``benchmarks/bench_view.py`` call :meth:`ToolDrag.solve` the same way.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from arm5dof import IKResult
from arm5dof.view._geometry import reach

#: Time budget of one drag solve, s: a 30 Hz update leaves 33 ms for the solve and
#: the drawing.
SOLVE_TIMEOUT = 0.02
#: Restarts after a failed warm start (a drag that crosses out of reach and back).
RESTARTS = 8
#: Position tolerance of a drag solve relative to the arm's size (1 um on a 1 m arm),
#: and the orientation tolerance, rad: what a person dragging can tell apart.
RELATIVE_TOL = 1e-6
ORIENTATION_TOL = 1e-6


@dataclass(frozen=True)
class DragResult:
    """What one move of the dragged target gave.

    Attributes:
        q: (n,) the configuration shown: the solution, or the best one found when
            the target is out of reach (always inside the joint limits).
        reached: whether the target was reached within the tolerances.
        position_error: distance of the tool from the target, length units.
        orientation_error: angle to the target orientation, rad (``None`` when
            dragging the position only).
        reason: the solver's ``reason`` (``"converged"``, ``"unreachable"``, ...).
    """

    q: npt.NDArray[np.float64]
    reached: bool
    position_error: float
    orientation_error: float | None
    reason: str


class ToolDrag:
    """Solves the IK of a dragged tool target from the current configuration.

    Args:
        arm: the arm.
        full_pose: solve the full tool pose (position and orientation); ``False``:
            the position only (the paper's problem; the tool turns as it must).
    """

    def __init__(self, arm: Any, *, full_pose: bool = False) -> None:
        self.arm = arm
        self.full_pose = bool(full_pose)
        self._tol = RELATIVE_TOL * reach(arm)

    def solve(self, q: npt.ArrayLike, target: npt.ArrayLike) -> DragResult:
        """One move: the configuration nearest ``q`` that puts the tool on ``target``.

        Args:
            q: (n,) the configuration on screen, inside the limits.
            target: (4, 4) tool pose in the world frame, length units (only its
                position is used unless ``full_pose``).
        """
        pose = np.asarray(target, dtype=float)
        goal = pose if self.full_pose else pose[:3, 3]
        res: IKResult = self.arm.ik(
            goal,
            q0=np.asarray(q, dtype=float),
            tol=self._tol,
            orientation_tol=ORIENTATION_TOL,
            restarts=RESTARTS,
            unreachable_patience=2,
            timeout=SOLVE_TIMEOUT,
        )
        return DragResult(
            np.asarray(res.q, dtype=float),
            bool(res.success),
            float(res.position_error),
            None if res.orientation_error is None else float(res.orientation_error),
            str(res.reason),
        )
