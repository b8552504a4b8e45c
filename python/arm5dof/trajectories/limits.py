"""Which limits a time-optimal trajectory obeys, where they came from, and which one
holds it back where: :class:`TimeScaling`, ``Trajectory.scaling`` of
:func:`arm5dof.time_optimal`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

__all__ = ["TOOL_LIMITS", "TimeScaling", "constraint_names"]

#: The tool limits of :func:`arm5dof.time_optimal`, in the core's order.
TOOL_LIMITS = ("tool_speed", "tool_acceleration", "tool_angular_speed")


def constraint_names(n: int) -> np.ndarray:
    """``(2n + 3,)`` names of the core's constraint codes: ``vmax[j]``, ``amax[j]``,
    then the tool limits."""
    return np.array(
        [f"vmax[{j}]" for j in range(n)] + [f"amax[{j}]" for j in range(n)] + list(TOOL_LIMITS)
    )


@dataclass(frozen=True, eq=False, repr=False)
class TimeScaling:
    """The limits of a time-optimal trajectory and the one that binds where.

    Attributes:
        limits: every limit applied, by name: ``"vmax"`` and ``"amax"`` (``(n,)``, per
            joint, rad or length unit per s and s²), and any of ``"tool_speed"``
            (length unit/s), ``"tool_acceleration"`` (length unit/s²),
            ``"tool_angular_speed"`` (rad/s) that was given.
        sources: where each came from: ``"argument"``, or ``"arm.velocity_limits"``
            for ``vmax`` read from the arm (the URDF's ``<limit velocity=...>``).
        t_grid: ``(M + 1,)`` times of the TOPP-RA grid, s.
        active: ``(M,)`` per grid interval, the name of the constraint nearest its
            limit there (``"vmax[j]"``, ``"amax[j]"``, ``"tool_speed"``, ...).
        active_ratio: ``(M,)`` that constraint's peak over its limit (1: at it).
        peak_tool: peak tool speed, acceleration and angular speed by name (at
            every grid point and the middle of every interval), for the tool limits
            that were given.
    """

    limits: dict[str, np.ndarray | float]
    sources: dict[str, str]
    t_grid: np.ndarray
    active: np.ndarray
    active_ratio: np.ndarray
    peak_tool: dict[str, float]

    def __repr__(self) -> str:
        share = ", ".join(f"{k}: {v:.3g} s" for k, v in self.time_share().items())
        return f"TimeScaling(limits={sorted(self.limits)}, active: {share})"

    def active_at(self, t: npt.ArrayLike) -> np.ndarray:
        """The active constraint's name at the times ``t``.

        Args:
            t: times, s (clipped to the trajectory's span): a number or an array.
        """
        tt = np.asarray(t, dtype=float)
        i = np.clip(np.searchsorted(self.t_grid, tt, side="right") - 1, 0, self.active.size - 1)
        return self.active[i]

    def time_share(self) -> dict[str, float]:
        """Seconds of the trajectory spent with each constraint active, largest first."""
        dt = np.diff(self.t_grid)
        names, idx = np.unique(self.active, return_inverse=True)
        total = np.bincount(idx, weights=dt, minlength=names.size)
        order = np.argsort(-total, kind="stable")
        return {str(names[k]): float(total[k]) for k in order}
