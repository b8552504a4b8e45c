"""Shared look of the package's figures: sizes, labels with units, colours.

Every plot module uses these so that figures in one report match. matplotlib is
not imported here.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "DPI",
    "FIGSIZE",
    "FIGSIZE_3D",
    "FIGSIZE_GRID",
    "FIGSIZE_PATH",
    "FIGSIZE_PATH_ERROR",
    "FIGSIZE_POSE",
    "FIGSIZE_ANIMATION",
    "figsize_rows",
    "release",
    "axis_label",
    "length_unit",
    "joint_colors",
    "figure",
    "new_figure",
]

#: Resolution of the PNG files the package writes (``arm5dof paper``, ``--plot``), dots
#: per inch: print quality, as journals ask for line art (>= 150).
DPI = 150
#: One-column figure of a report (inches).
FIGSIZE = (6.4, 4.8)
#: A single 3-D view.
FIGSIZE_3D = (7.0, 6.5)
#: A 2 x 2 panel figure.
FIGSIZE_GRID = (10.0, 9.0)
#: A 3-D path (Figure 3).
FIGSIZE_PATH = (6.4, 5.2)
#: A 3-D path above a panel of errors along it (Figures 5 and 7).
FIGSIZE_PATH_ERROR = (6.4, 6.8)
#: The arm drawn at a few configurations.
FIGSIZE_POSE = (6.4, 5.4)
#: One frame of an animation (kept small: a GIF stores every frame).
FIGSIZE_ANIMATION = (5.0, 4.6)


def figsize_rows(n: int, *, width: float = 7.0, extra: float = 1.0) -> tuple[float, float]:
    """A figure of ``n`` stacked per-joint panels: 1.45 in each plus ``extra`` (inches)."""
    return (width, 1.45 * n + extra)


def length_unit(obj: Any) -> str:
    """The length unit of an arm (or of anything with ``.arm`` or ``.length_unit``)."""
    unit = getattr(obj, "length_unit", None)
    if unit is None and hasattr(obj, "arm"):
        unit = getattr(obj.arm, "length_unit", "")
    return str(unit or "")


def axis_label(name: str, unit: str = "") -> str:
    """``"x [mm]"``, or just ``"x"`` when the unit is unknown."""
    return f"{name} [{unit}]" if unit else name


def joint_colors(n: int) -> list[Any]:
    """``n`` distinct colours (tab10, then tab20) for per-joint series."""
    import matplotlib as mpl

    cmap = mpl.colormaps["tab10" if n <= 10 else "tab20"]
    return [cmap(i % cmap.N) for i in range(n)]


def figure(figsize: Any = None) -> Any:
    """A new empty figure of ``figsize`` (default :data:`FIGSIZE`), constrained layout.

    When the caller has imported ``matplotlib.pyplot``, it is made by
    ``pyplot.figure`` (so ``plt.show()`` shows it); otherwise it is a plain
    ``matplotlib.figure.Figure`` that no global state holds on to (scripts, tests,
    servers): save it with ``fig.savefig``.
    """
    import sys

    size = figsize or FIGSIZE
    if "matplotlib.pyplot" in sys.modules:
        return sys.modules["matplotlib.pyplot"].figure(figsize=size, layout="constrained")
    from matplotlib.figure import Figure

    return Figure(figsize=size, layout="constrained")


def release(fig: Any) -> None:
    """Drops ``fig`` from pyplot's list of open figures (a no-op for plain figures):
    call it after saving a figure nobody will show, so loops do not pile them up."""
    import sys

    plt = sys.modules.get("matplotlib.pyplot")
    if plt is not None and getattr(fig.canvas, "manager", None) is not None:
        plt.close(fig)


def new_figure(ax: Any = None, *, three_d: bool = False, figsize: Any = None) -> tuple[Any, Any]:
    """``(figure, axes)``: ``ax``'s figure when given, else a new :func:`figure` with
    one (3-D when ``three_d``) axes."""
    if ax is not None:
        return ax.figure, ax
    fig = figure(figsize or (FIGSIZE_3D if three_d else FIGSIZE))
    axes = fig.add_subplot(projection="3d") if three_d else fig.add_subplot()
    return fig, axes


def voxel_image(
    ax: Any, vmap: Any, axis: int, img: Any, **imshow: Any
) -> tuple[Any, Any, Any, list[int]]:
    """``img`` (a 2-D slice or projection of the voxel map ``vmap`` across ``axis``)
    drawn over the map's box with axis labels: ``(fig, ax, image, plane)``, where
    ``plane`` are the two axes shown."""
    plane = [k for k in range(3) if k != axis]
    lo, hi = vmap.bounds()
    fig, ax = new_figure(ax, figsize=FIGSIZE)
    im = ax.imshow(
        img.T,
        origin="lower",
        extent=(lo[plane[0]], hi[plane[0]], lo[plane[1]], hi[plane[1]]),
        interpolation="nearest",
        aspect="equal",
        **imshow,
    )
    ax.set_xlabel(axis_label("xyz"[plane[0]], vmap.length_unit))
    ax.set_ylabel(axis_label("xyz"[plane[1]], vmap.length_unit))
    return fig, ax, im, plane
