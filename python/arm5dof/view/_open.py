"""``arm5dof.view(...)``: the viewer's entry point, checked and opened."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy.typing as npt

if TYPE_CHECKING:
    from arm5dof.view._viewer import Viewer

#: How to get the viewer's dependencies.
INSTALL_HINT = 'pip install "arm5dof[viewer]"'


def view(
    arm: Any,
    q: npt.ArrayLike | None = None,
    *,
    scene: Any = None,
    maps: Any = (),
    trajectory: Any = None,
    paths: Any = (),
    knots: npt.ArrayLike | None = None,
    bases: Any = (),
    color_by: str | None = None,
    max_voxels: int | None = None,
    port: int | None = None,
    host: str = "127.0.0.1",
    open_browser: bool = False,
) -> Viewer:
    """Opens a 3-D viewer of ``arm`` on a local web server and returns it.

    The page shows the arm (its URDF visual meshes where it has them, else links
    drawn between the joint frames with each joint's axis), the tool frame, one
    slider per joint within its limits (degrees for revolute joints, the length
    unit for prismatic ones), the arm's named configurations as buttons, and a
    gizmo on the tool: dragging it solves the bounded IK from the configuration
    shown (position only, or the full pose: a toggle) and the arm follows; where
    the target is out of reach the arm stays at its closest configuration, the
    gizmo's marker turns red and the remaining error is shown.

    Args:
        arm: the :class:`arm5dof.Arm`.
        q: the configuration shown first, (n,) radians / length units, inside the
            limits; ``None``: the middle of the limits.
        scene: obstacles to draw: an ``arm5dof.Scene`` (see
            :mod:`arm5dof.view._layers` for the records read).
        maps: a :class:`~arm5dof.Workspace` (its tool positions as a point cloud),
            :class:`~arm5dof.ReachabilityMap` or :class:`~arm5dof.CapabilityMap`
            (coloured voxels with a legend), an (M, 3) array of points, or a list
            of them.
        trajectory: an :class:`arm5dof.Trajectory` played on a time slider, its
            tool path drawn.
        paths: (K, 3) positions (a spiral, any path), length units, or a list of them.
        knots: (N, n) joint configurations (IK solutions) drawn as dots at the tool.
        bases: :class:`~arm5dof.BasePlacement` candidates drawn as ghost bases.
        color_by: what colours the maps' voxels: ``"count"`` or
            ``"manipulability"`` (reachability maps), ``"index"`` or ``"count"``
            (capability maps); ``None``: count / index.
        max_voxels: most voxels (or points) of one map sent to the page; above it a
            map is merged onto coarser voxels (points: a random subset).
            ``None``: 200,000.
        port: the server's port; ``None``: 8080 or the next free one; 0: any free.
        host: the address served on; the default serves this machine only.
        open_browser: also open the page in the web browser.

    Returns:
        The :class:`Viewer`: :attr:`~Viewer.url`, :meth:`~Viewer.set_q`,
        :meth:`~Viewer.drag_to`, :meth:`~Viewer.save` (a self-contained HTML file
        that opens offline), :meth:`~Viewer.show` (inline in Jupyter),
        :meth:`~Viewer.close`.

    Raises:
        ImportError: viser is not installed (the message says how to install it).
        InputError: ``q`` outside the limits or of the wrong length, a bad
            ``port``, ``color_by`` or path shape.
        InputTypeError: ``arm`` is not an arm5dof arm.
    """
    cls = viewer_class()
    from arm5dof.view._maps import MAX_VOXELS

    v = cls(
        arm,
        q,
        scene=scene,
        maps=maps,
        trajectory=trajectory,
        paths=paths,
        knots=knots,
        bases=bases,
        color_by=color_by,
        max_voxels=MAX_VOXELS if max_voxels is None else _check_budget(max_voxels),
        port=port,
        host=host,
    )
    if open_browser:
        import webbrowser

        webbrowser.open(v.url)
    return v


def _check_budget(n: Any) -> int:
    from arm5dof import InputError, InputTypeError

    if isinstance(n, bool) or not isinstance(n, int):
        raise InputTypeError(f"max_voxels: expected an integer, got {type(n).__name__}")
    if n < 1:
        raise InputError(f"max_voxels: expected at least 1, got {n}")
    return n


def viewer_class() -> type[Viewer]:
    try:
        import viser  # noqa: F401
    except ImportError as exc:
        raise ImportError(
            f"arm5dof.view needs viser, which is not installed: {INSTALL_HINT}"
        ) from exc
    from arm5dof.view._viewer import Viewer

    return Viewer
