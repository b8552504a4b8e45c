"""The core's time-optimal profile (TOPP-RA along a geometric path through the
knots): the one entry of the time-scaling modules into it."""

from __future__ import annotations

from typing import Any

import numpy as np

from arm5dof import _core
from arm5dof._errors import InputError
from arm5dof._progress import ProgressArg, reporter
from arm5dof._validate import check_int

__all__ = ["PATHS", "profile"]

#: The geometric paths of :func:`geometric_path`.
PATHS = ("spline", "pchip")


def profile(
    q: np.ndarray,
    vmax: np.ndarray,
    amax: np.ndarray,
    lo: np.ndarray | None,
    hi: np.ndarray | None,
    per_segment: int | None,
    path: str,
    progress: ProgressArg = None,
    tool: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The core's profile; ``tool``: ``arm`` and the tool limits (keyword arguments
    of ``_core.time_optimal``)."""
    # (the core refuses a grid beyond its size limit; beyond 64 bits is beyond it)
    if per_segment is not None:
        per_segment = min(check_int("per_segment", per_segment, 1), 2**63 - 1)
    if not isinstance(path, str) or path not in PATHS:
        raise InputError(f"path: expected one of {', '.join(map(repr, PATHS))}, got {path!r}")
    with reporter(progress, desc="time_optimal", unit="step") as report:
        return _core.time_optimal(
            q, vmax, amax, lo, hi, per_segment=per_segment, shape=path, progress=report,
            **(tool or {}),
        )  # fmt: skip
