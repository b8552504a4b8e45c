"""Colours of the viewer: one palette for the arm, a colour map for values.

The colour map is viridis (perceptually uniform, readable in grey and by most
colour-blind readers), sampled at nine points from matplotlib's table and
interpolated linearly, so the viewer needs no matplotlib.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

#: RGB 0-255 of the parts of the arm and the target.
ARM = (230, 120, 30)  # links: an orange that stands out on the light background
JOINT = (95, 95, 110)
BASE = (110, 110, 120)
REACHED = (40, 170, 80)
UNREACHED = (220, 30, 30)
PATH = (30, 90, 220)
POINTS = (150, 185, 225)  # point sets (a workspace), lighter than the paths over them
TOOL_PATH = (200, 40, 160)
KNOT = (20, 20, 20)
GHOST = (120, 160, 220)
OBSTACLE = (150, 150, 150)

#: viridis at 0, 1/8, ..., 1 (matplotlib's ``viridis`` table).
_VIRIDIS = np.array(
    [
        [68, 1, 84],
        [71, 44, 122],
        [59, 81, 139],
        [44, 113, 142],
        [33, 144, 141],
        [39, 173, 129],
        [92, 200, 99],
        [170, 220, 50],
        [253, 231, 37],
    ],
    dtype=float,
)


def colormap(values: npt.ArrayLike, lo: float, hi: float) -> npt.NDArray[np.uint8]:
    """RGB (N, 3) uint8 of ``values`` on viridis between ``lo`` and ``hi`` (clipped;
    NaN as the low end; ``lo == hi`` gives the middle colour)."""
    v = np.asarray(values, dtype=float)
    span = hi - lo
    t = np.full(v.shape, 0.5) if span <= 0 else (v - lo) / span
    t = np.clip(np.nan_to_num(t, nan=0.0), 0.0, 1.0) * (len(_VIRIDIS) - 1)
    k = np.minimum(t.astype(np.int64), len(_VIRIDIS) - 2)
    f = (t - k)[..., None]
    rgb = _VIRIDIS[k] * (1.0 - f) + _VIRIDIS[k + 1] * f
    return np.rint(rgb).astype(np.uint8)


def gradient_css() -> str:
    """The colour map as a CSS ``linear-gradient`` (left = low), for the legend."""
    stops = ", ".join(f"rgb({r:.0f},{g:.0f},{b:.0f})" for r, g, b in _VIRIDIS)
    return f"linear-gradient(to right, {stops})"
