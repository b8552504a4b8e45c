"""Workspace figures: the paper's Figure 2 and reachability-map views."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from arm5dof._errors import InputError, InputTypeError
from arm5dof._validate import check_int
from arm5dof.plot._style import (
    FIGSIZE_GRID,
    axis_label,
    figure,
    joint_colors,
    length_unit,
    new_figure,
    voxel_image,
)

if TYPE_CHECKING:
    from arm5dof.workspace import ReachabilityMap, Workspace

__all__ = ["workspace", "reachability"]

_PLANES = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}
_NAMES = "xyz"


def _subset(ws: Workspace, max_points: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the points drawn and their frame origins (K, n+1, 3)."""
    m = ws.count
    if m > max_points:
        rng = np.random.default_rng(seed)
        idx = np.sort(rng.choice(m, size=max_points, replace=False))
    else:
        idx = np.arange(m)
    if ws.joint_points is not None:
        jp = ws.joint_points[idx]
    else:
        # Frames of the drawn configurations only: cheap even for a huge grid.
        jp = ws.arm.fk_frames(ws.q(idx))[:, :, :3, 3]
    return idx, jp


def _series(jp: np.ndarray) -> list[tuple[str, np.ndarray]]:
    """One (label, points) per distinct frame-origin cloud, base first, tool last.

    Frames whose origins coincide at every configuration (e.g. a joint with
    ``a = d = 0``) are drawn once, labelled with all their numbers; a frame that
    never moves is one point.
    """
    n1 = jp.shape[1]
    scale = 1e-9 * (1.0 + float(np.abs(jp).max()))
    groups: list[list[int]] = []
    for j in range(n1):
        for g in groups:
            if np.abs(jp[:, g[0]] - jp[:, j]).max() <= scale:
                g.append(j)
                break
        else:
            groups.append([j])
    out = []
    for g in groups:
        pts = jp[:, g[0]]
        names = ", ".join(str(j) for j in g)
        label = ("frames " if len(g) > 1 else "frame ") + names + " origin"
        if g[-1] == n1 - 1:
            label = f"tool ({label.replace(' origin', '')})"
        if np.ptp(pts, axis=0).max() <= scale:
            pts = pts[:1]
        out.append((label, pts))
    return out


def _in_series_order(ax: Any, series: list[tuple[str, np.ndarray]]) -> tuple[list, list]:
    """The legend's handles and labels of ``ax`` in frame order, base first, tool last
    (they are drawn in another order)."""
    handles, labels = ax.get_legend_handles_labels()
    rank = {label: k for k, (label, _) in enumerate(series)}
    order = sorted(range(len(labels)), key=lambda i: rank.get(labels[i], len(rank)))
    return [handles[i] for i in order], [labels[i] for i in order]


def _legend(leg: Any) -> None:
    for h in leg.legend_handles:
        if h is not None:
            h.set_alpha(1.0)
            if hasattr(h, "set_sizes"):
                h.set_sizes([25.0])


def _draw(
    ax: Any,
    series: list[tuple[str, np.ndarray]],
    plane: tuple[int, int] | None,
    unit: str,
    size: float,
    joints: bool,
) -> None:
    colors = joint_colors(len(series))
    # The tool cloud first, so that the joints' clouds are drawn over it, and a frame
    # that never moves (the base) last, a large edged marker on top of everything: in
    # 3-D too, where matplotlib would otherwise order the clouds by depth and hide it.
    if plane is None:
        ax.computed_zorder = False
    order = [len(series) - 1, *range(len(series) - 1)]
    order.sort(key=lambda j: len(series[j][1]) == 1)
    for j in order:
        label, pts = series[j]
        tool = j == len(series) - 1
        if not (joints or tool):
            continue
        cloud = len(pts) > 1
        kw: dict[str, Any] = dict(
            s=size if cloud else 70,
            color=colors[j],
            label=label,
            marker="o" if cloud else "s",
            linewidths=0 if cloud else 1.2,
            edgecolors="face" if cloud else "k",
            alpha=(0.35 if tool else 0.8) if cloud else 1.0,
            rasterized=len(pts) > 1000,
        )
        if plane is None:
            ax.scatter(pts[:, 0], pts[:, 1], pts[:, 2], depthshade=False, **kw)
        else:
            ax.scatter(pts[:, plane[0]], pts[:, plane[1]], **kw)
    allpts = np.concatenate([p for _, p in series])
    lo, hi = allpts.min(axis=0), allpts.max(axis=0)
    span = max(float((hi - lo).max()), 1e-9)
    if plane is None:
        mid = (lo + hi) / 2
        ax.set_xlim(mid[0] - span / 2, mid[0] + span / 2)
        ax.set_ylim(mid[1] - span / 2, mid[1] + span / 2)
        ax.set_zlim(mid[2] - span / 2, mid[2] + span / 2)
        ax.set_box_aspect((1, 1, 1))
        ax.set_xlabel(axis_label("x", unit))
        ax.set_ylabel(axis_label("y", unit))
        ax.set_zlabel(axis_label("z", unit))
    else:
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(axis_label(_NAMES[plane[0]], unit))
        ax.set_ylabel(axis_label(_NAMES[plane[1]], unit))
        ax.grid(True, alpha=0.3)


def workspace(
    ws: Workspace,
    *,
    ax: Any = None,
    max_points: int = 30_000,
    projection: str | None = None,
    joints: bool = True,
    point_size: float = 2.0,
    seed: int = 0,
    title: str | None = None,
) -> Any:
    """The paper's Figure 2: the origin of every frame over the workspace grid.

    One colour per frame (frame 0 is the base, the last one the tool), equal aspect,
    axes labelled in the arm's length unit. Grids larger than ``max_points`` are
    drawn from a random subset of ``max_points`` configurations (the title says
    so), so a 35 M-point workspace plots in about a second; the frame origins of
    the subset are computed on the fly when ``ws`` was built without ``frames``.

    Args:
        ws: a :class:`arm5dof.Workspace`.
        ax: axes to draw into (3-D axes when ``projection`` is None); default a new
            figure.
        max_points: configurations drawn at most.
        projection: ``None`` (3-D), ``"xy"``, ``"xz"``, ``"yz"`` (a plane view), or
            ``"all"`` (a 2 x 2 figure: 3-D and the three planes; ``ax`` not allowed).
        joints: draw the intermediate frames too (else only the tool cloud).
        point_size: marker area of the joint clouds (points^2); the tool's is 3x.
        seed: random subset.
        title: replaces the default title.

    Returns:
        The matplotlib ``Figure``.
    """
    from arm5dof.workspace import Workspace

    if not isinstance(ws, Workspace):
        raise InputTypeError(f"ws: expected an arm5dof.Workspace, got {type(ws).__name__}")
    if projection not in (None, "xy", "xz", "yz", "all"):
        raise InputError(
            f"projection: expected None, 'xy', 'xz', 'yz' or 'all', got {projection!r}"
        )
    max_points = check_int("max_points", max_points, 1)
    unit = length_unit(ws.arm)
    idx, jp = _subset(ws, int(max_points), seed)
    series = _series(jp)
    name = ws.arm.name or "arm"
    if title is None:
        title = f"Workspace of {name}: {ws.count:,} configurations"
        if len(idx) < ws.count:
            title += f"\n(random subset of {len(idx):,} drawn)"
    if projection == "all":
        if ax is not None:
            raise InputError("ax: not supported with projection='all' (it makes 4 panels)")
        fig = figure(FIGSIZE_GRID)
        ax3 = fig.add_subplot(2, 2, 1, projection="3d")
        _draw(ax3, series, None, unit, point_size, joints)
        for k, plane in enumerate(("xy", "xz", "yz")):
            a = fig.add_subplot(2, 2, k + 2)
            _draw(a, series, _PLANES[plane], unit, point_size, joints)
            a.set_title(f"{plane} projection")
        handles, labels = _in_series_order(ax3, series)
        _legend(fig.legend(handles, labels, loc="outside lower center", ncols=min(len(labels), 4)))
        fig.suptitle(title)
        return fig
    fig, ax = new_figure(ax, three_d=projection is None)
    _draw(ax, series, None if projection is None else _PLANES[projection], unit, point_size, joints)
    handles, labels = _in_series_order(ax, series)
    _legend(
        ax.legend(
            handles, labels, loc="upper left" if projection is None else "best", fontsize="small"
        )
    )
    ax.set_title(title if projection is None else f"{title} — {projection} projection")
    return fig


def reachability(
    rmap: ReachabilityMap,
    *,
    ax: Any = None,
    axis: str = "z",
    value: str = "count",
    index: int | None = None,
    cmap: str = "viridis",
    title: str | None = None,
) -> Any:
    """A view of a reachability map along one axis.

    Args:
        rmap: a :class:`arm5dof.ReachabilityMap`.
        ax: 2-D axes to draw into; default a new figure.
        axis: the axis looked along, ``"x"``, ``"y"`` or ``"z"``.
        value: ``"count"`` (configurations: summed along ``axis``, or in the slice),
            ``"occupancy"`` (number of reached voxels along ``axis``, or 0/1 in a
            slice) or ``"manipulability"`` (best along ``axis`` or in the slice;
            needs a map built with ``manipulability=True``).
        index: draw the slice of voxel index ``index`` along ``axis`` instead of the
            projection (negative counts from the end).
        cmap: matplotlib colormap name.
        title: replaces the default title.

    Returns:
        The matplotlib ``Figure``; empty voxels are blank.
    """
    from arm5dof.workspace import ReachabilityMap

    if not isinstance(rmap, ReachabilityMap):
        raise InputTypeError(
            f"rmap: expected an arm5dof.ReachabilityMap, got {type(rmap).__name__}"
        )
    if axis not in ("x", "y", "z"):
        raise InputError(f"axis: expected 'x', 'y' or 'z', got {axis!r}")
    if value not in ("count", "occupancy", "manipulability"):
        raise InputError(f"value: expected 'count', 'occupancy' or 'manipulability', got {value!r}")
    if value == "manipulability" and rmap.manipulability is None:
        raise InputError(
            "value='manipulability': the map has none; build it with manipulability=True"
        )
    a = "xyz".index(axis)
    n = rmap.counts.shape[a]
    counts = rmap.counts.astype(np.float64)
    with np.errstate(invalid="ignore"):
        if index is not None:
            if isinstance(index, bool) or not isinstance(index, (int, np.integer)):
                raise InputTypeError(f"index: expected an int, got {index!r}")
            if not -n <= index < n:
                raise InputError(f"index: expected -{n} <= index < {n} along {axis}, got {index}")
            i = int(index) % n
            c = np.take(counts, i, axis=a)
            if value == "count":
                img = c
            elif value == "occupancy":
                img = (c > 0).astype(np.float64)
            else:
                assert rmap.manipulability is not None
                img = np.take(rmap.manipulability, i, axis=a)
            centre = rmap.origin[a] + (i + 0.5) * rmap.voxel
            where = f"slice {axis} = {centre:.4g}"
        else:
            if value == "count":
                img = counts.sum(axis=a)
            elif value == "occupancy":
                img = (counts > 0).sum(axis=a).astype(np.float64)
            else:
                assert rmap.manipulability is not None
                m = rmap.manipulability
                img = np.where(
                    np.isnan(m).all(axis=a), np.nan, np.nanmax(np.nan_to_num(m, nan=-1.0), axis=a)
                )
            where = f"projection along {axis}"
    if value != "manipulability":
        img = np.where(img > 0, img, np.nan)
    unit = rmap.length_unit
    fig, ax, im, _ = voxel_image(ax, rmap, a, img, cmap=cmap)
    labels = {
        "count": "configurations" + (" per voxel" if index is not None else f" (sum along {axis})"),
        "occupancy": "reached" if index is not None else f"reached voxels along {axis}",
        "manipulability": "best manipulability sqrt(det(Jv Jv^T))",
    }
    fig.colorbar(im, ax=ax, label=labels[value])
    u = f" {unit}" if unit else ""
    ax.set_title(
        title
        or f"Reachability, {value}: {where}\n{rmap.total:,} configurations, voxel {rmap.voxel:g}{u}"
    )
    return fig
