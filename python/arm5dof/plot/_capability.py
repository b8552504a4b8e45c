"""Capability-map figures: slices and 3-D views coloured by the reachability index,
and base-placement candidates drawn over the task poses."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from arm5dof._errors import InputError, InputTypeError
from arm5dof.plot._style import FIGSIZE_3D, axis_label, new_figure, voxel_image

if TYPE_CHECKING:
    from arm5dof.capability import CapabilityMap
    from arm5dof.placement import BasePlacement

__all__ = ["capability"]


def _slice(cmap: CapabilityMap, a: int, index: int | None) -> tuple[np.ndarray, str]:
    """The index image along axis ``a``: one slice, or the best along the axis."""
    idx = cmap.index
    n = idx.shape[a]
    if index is None:
        return idx.max(axis=a), f"best along {'xyz'[a]}"
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)):
        raise InputTypeError(f"index: expected an int, got {index!r}")
    if not -n <= index < n:
        raise InputError(f"index: expected -{n} <= index < {n} along {'xyz'[a]}, got {index}")
    i = int(index) % n
    centre = cmap.origin[a] + (i + 0.5) * cmap.voxel
    return np.take(idx, i, axis=a), f"slice {'xyz'[a]} = {centre:.4g}"


def _draw_placement(
    ax: Any, placement: Sequence[BasePlacement], tasks: Any, plane: list[int]
) -> None:
    """Task positions and the candidate bases (position and x axis) in ``plane``,
    all in the frame of the best candidate's base (the map's frame)."""
    inv = np.linalg.inv(np.asarray(placement[0].base)) if placement else np.eye(4)
    if tasks is not None:
        t = np.asarray(tasks, dtype=np.float64)
        pts = t[:, :3, 3] if t.ndim == 3 else t
        pts = pts @ inv[:3, :3].T + inv[:3, 3]
        ax.scatter(pts[:, plane[0]], pts[:, plane[1]], s=12, c="k", marker="x", label="tasks")
    scale = 0.05 * max(np.ptp(ax.get_xlim()), np.ptp(ax.get_ylim()))
    for rank, cand in enumerate(placement):
        b = inv @ np.asarray(cand.base)
        p, x = b[:3, 3], b[:3, 0]
        colour = "tab:red" if rank == 0 else "tab:orange"
        ax.plot(p[plane[0]], p[plane[1]], "o", color=colour, ms=8 if rank == 0 else 5)
        ax.annotate(
            "",
            xy=(p[plane[0]] + scale * x[plane[0]], p[plane[1]] + scale * x[plane[1]]),
            xytext=(p[plane[0]], p[plane[1]]),
            arrowprops={"arrowstyle": "->", "color": colour},
        )
        if rank == 0:
            ax.text(p[plane[0]], p[plane[1]], f"  best {cand.fraction:.0%}", color=colour)


def capability(
    cmap: CapabilityMap,
    *,
    ax: Any = None,
    view: str = "slice",
    axis: str = "z",
    index: int | None = None,
    placement: Sequence[BasePlacement] | None = None,
    tasks: Any = None,
    max_points: int = 20_000,
    colormap: str = "viridis",
    title: str | None = None,
) -> Any:
    """A view of a capability map coloured by the reachability index.

    Args:
        cmap: a :class:`arm5dof.CapabilityMap`.
        ax: axes to draw into (3-D axes for ``view="3d"``); default a new figure.
        view: ``"slice"`` (an image along ``axis``: the slice ``index``, or the best
            index along the axis when ``index`` is None) or ``"3d"`` (the occupied
            voxel centres, at most ``max_points`` of them, the best-reached kept).
        axis: the axis looked along for ``view="slice"``: ``"x"``, ``"y"``, ``"z"``.
        index: voxel index of the slice along ``axis`` (negative from the end).
        placement: candidates of :func:`arm5dof.base_placement` to draw, the best
            in red; they and ``tasks`` are drawn in the best candidate's base frame,
            the frame of the map, so the tasks appear where that base reaches them.
        tasks: task poses (N, 4, 4) or points (N, 3) drawn as crosses.
        max_points: ``view="3d"``: the most voxels drawn.
        colormap: matplotlib colormap name.
        title: replaces the default title.

    Returns:
        The matplotlib ``Figure``.
    """
    from arm5dof.capability import CapabilityMap

    if not isinstance(cmap, CapabilityMap):
        raise InputTypeError(f"cmap: expected an arm5dof.CapabilityMap, got {type(cmap).__name__}")
    if view not in ("slice", "3d"):
        raise InputError(f"view: expected 'slice' or '3d', got {view!r}")
    if axis not in ("x", "y", "z"):
        raise InputError(f"axis: expected 'x', 'y' or 'z', got {axis!r}")
    unit = cmap.length_unit
    u = f" {unit}" if unit else ""
    info = f"{len(cmap.directions)} directions, voxel {cmap.voxel:g}{u} ({cmap.method})"
    if view == "3d":
        fig, ax = new_figure(ax, three_d=True, figsize=FIGSIZE_3D)
        occ = np.argwhere(cmap.counts > 0)
        val = cmap.index[tuple(occ.T)]
        if len(occ) > max_points:
            keep = np.argsort(-val, kind="stable")[:max_points]
            occ, val = occ[keep], val[keep]
        c = cmap.origin + cmap.voxel * (occ + 0.5)
        sc = ax.scatter(c[:, 0], c[:, 1], c[:, 2], c=val, cmap=colormap, s=4, vmin=0, vmax=1)
        for name in "xyz":
            getattr(ax, f"set_{name}label")(axis_label(name, unit))
        fig.colorbar(sc, ax=ax, label="reachability index", shrink=0.7)
        ax.set_title(title or f"Capability map: {info}")
        return fig
    a = "xyz".index(axis)
    img, where = _slice(cmap, a, index)
    img = np.where(img > 0, img, np.nan)
    fig, ax, im, plane = voxel_image(ax, cmap, a, img, cmap=colormap, vmin=0, vmax=1)
    fig.colorbar(im, ax=ax, label="reachability index (fraction of directions)")
    if placement is not None or tasks is not None:
        _draw_placement(ax, placement or [], tasks, plane)
    ax.set_title(title or f"Capability, {where}\n{info}")
    return fig
