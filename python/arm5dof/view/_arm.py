"""The arm as named scene nodes, moved in place for every configuration.

A kinematic tree, as viser draws one: ``/arm/frame_K`` is link frame K (0 = base,
K = after joint K) at its world pose, and everything rigid in a link hangs under its
frame with a constant local pose: ``link_J`` (the skeleton's cylinders, for links
without visuals), ``joint_I`` (a marker along each joint's axis: round for
revolute, square for prismatic), ``visual_J`` (the link geometry of
:mod:`arm5dof.view._visuals`), ``base`` (a pedestal under frame 0) and ``tool`` (the
tool frame's axes, under the last frame). :meth:`ArmDrawing.update` therefore sends
n+1 frame poses, plus the skeleton pieces a prismatic joint stretches.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from arm5dof.view import _colors
from arm5dof.view._geometry import (
    body_frames,
    joints,
    quat_from_matrix,
    reach,
    segment_pose,
    skeleton_points,
    unit_cylinder,
)
from arm5dof.view._visuals import Visuals

#: Sizes relative to the arm's reach: link radius, joint marker radius and length.
LINK_RADIUS = 0.025
JOINT_RADIUS = 0.03
JOINT_LENGTH = 0.07


class ArmDrawing:
    """The arm's scene nodes on a viser scene (``server.scene``).

    Args:
        scene: the viser scene API.
        arm: the arm.
        scale: metres per length unit (:func:`arm5dof.view._geometry.display_scale`).
        visuals: the arm's link geometry (may be empty).
        prefix: scene-tree name of the arm's nodes.
        color: RGB of the links; opacity: 1 = solid (ghost arms are lighter).
    """

    def __init__(
        self,
        scene: Any,
        arm: Any,
        scale: float,
        visuals: Visuals,
        *,
        prefix: str = "/arm",
        color: tuple[int, int, int] = _colors.ARM,
        opacity: float | None = None,
    ) -> None:
        self.arm = arm
        self.scale = scale
        self.size = reach(arm) * scale  # metres
        self._visuals = Visuals()
        self._opacity = opacity
        self.frame_nodes = [
            scene.add_frame(f"{prefix}/frame_{k}", show_axes=False)
            for k in range(len(arm.fk_frames(arm.qmid)))  # one per link, mimic joints included
        ]
        self._cyl = unit_cylinder()
        self._add_links(scene, prefix, color)
        self._add_joints(scene, prefix)
        self._visual_nodes: list[Any] = []
        self.add_visuals(scene, visuals, prefix=prefix)
        self._add_base_and_tool(scene, prefix)

    # --- building ---

    def _add_links(self, scene: Any, prefix: str, color: tuple[int, int, int]) -> None:
        """One cylinder per skeleton piece, under the frame it is rigid in."""
        v, f = self._cyl
        r = LINK_RADIUS * self.size
        frames = np.asarray(self.arm.fk_frames(self.arm.qmid))
        n_pieces = len(skeleton_points(self.arm, body_frames(self.arm, frames))) - 1
        self._links: dict[int, tuple[int, Any]] = {}
        for k in range(n_pieces):
            parent = _piece_parent(self.arm, k)
            node = scene.add_mesh_simple(
                f"{prefix}/frame_{parent}/link_{k}", v * [r, r, 1.0], f, color=color,
                opacity=self._opacity, visible=False,
            )  # fmt: skip
            self._links[k] = (parent, node)
        self._local: dict[int, np.ndarray] = {}

    def _add_joints(self, scene: Any, prefix: str) -> None:
        jr, jl = JOINT_RADIUS * self.size, JOINT_LENGTH * self.size
        cyl, square = self._cyl, unit_cylinder(4)
        self._joint_nodes = []
        for i, j in enumerate(joints(self.arm)):
            v, f = cyl if j.kind == "R" else square
            _, wxyz, _ = segment_pose(np.zeros(3), j.axis)
            node = scene.add_mesh_simple(
                f"{prefix}/frame_{j.frame}/joint_{i + 1}", v * [jr, jr, jl] - [0.0, 0.0, jl / 2],
                f, color=_colors.JOINT, opacity=self._opacity, wxyz=wxyz,
            )  # fmt: skip
            self._joint_nodes.append(node)

    def add_visuals(self, scene: Any, visuals: Visuals, *, prefix: str = "/arm") -> None:
        """Adds link geometry (possibly after the first frame: meshes load in the
        background) and removes the skeleton pieces it replaces."""
        start = len(self._visual_nodes)
        self._visual_nodes += [
            self._add_visual(scene, f"{prefix}/frame_{sh.frame}/visual_{start + k}", sh)
            for k, sh in enumerate(visuals.shapes)
        ]
        self._visuals = Visuals(self._visuals.shapes + visuals.shapes, self._visuals.skipped)
        drawn = visuals.frames()
        for k in [k for k in self._links if _piece_link(self.arm, k) in drawn]:
            self._links.pop(k)[1].remove()

    def _add_visual(self, scene: Any, name: str, shape: Any) -> Any:
        pos, wxyz = shape.origin[:3, 3] * self.scale, quat_from_matrix(shape.origin[:3, :3])
        if shape.mesh is not None and self._opacity is None:
            mesh = shape.mesh.copy()
            mesh.apply_scale(self.scale)
            return scene.add_mesh_trimesh(name, mesh, position=pos, wxyz=wxyz)
        rgb = tuple(int(round(255 * c)) for c in shape.rgba[:3])
        alpha = shape.rgba[3] if self._opacity is None else self._opacity
        return scene.add_mesh_simple(
            name, shape.vertices * np.float32(self.scale), shape.faces, color=rgb,
            opacity=None if alpha >= 1 else alpha, position=pos, wxyz=wxyz,
        )  # fmt: skip

    def _add_base_and_tool(self, scene: Any, prefix: str) -> None:
        v, f = self._cyl
        base_r, base_h = 2.5 * LINK_RADIUS * self.size, 0.6 * LINK_RADIUS * self.size
        self.base_node = scene.add_mesh_simple(
            f"{prefix}/frame_0/base", v * [base_r, base_r, base_h] - [0.0, 0.0, base_h], f,
            color=_colors.BASE, opacity=self._opacity,
        )  # fmt: skip
        tool = np.asarray(self.arm.tool, dtype=float)
        self.tool_node = scene.add_frame(
            f"{prefix}/frame_{self.arm.dof}/tool",
            axes_length=0.15 * self.size,
            axes_radius=0.008 * self.size,
            origin_radius=0.012 * self.size,
            position=tool[:3, 3] * self.scale,
            wxyz=quat_from_matrix(tool[:3, :3]),
        )

    # --- moving ---

    def update(self, q: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Moves the arm to the configuration ``q``; returns its ``fk_frames``."""
        frames = np.asarray(self.arm.fk_frames(np.asarray(q, dtype=float)))
        body = body_frames(self.arm, frames)
        s = self.scale
        for node, pose in zip(self.frame_nodes, body):
            node.position, node.wxyz = pose[:3, 3] * s, quat_from_matrix(pose[:3, :3])
        if self._links:
            self._update_links(body)
        return frames

    def _update_links(self, body: npt.NDArray[np.float64]) -> None:
        """Re-poses the pieces whose ends moved in their frame (prismatic joints)."""
        pts = skeleton_points(self.arm, body)
        tol = 1e-12 * self.size / self.scale
        for k, (parent, node) in self._links.items():
            inv = np.linalg.inv(body[parent])
            ends = (inv[:3, :3] @ pts[k : k + 2].T).T + inv[:3, 3]
            old = self._local.get(k)
            if old is not None and np.abs(ends - old).max() <= tol:
                continue
            self._local[k] = ends
            pos, wxyz, length = segment_pose(ends[0] * self.scale, ends[1] * self.scale)
            if length > 1e-9 * self.size:
                node.position, node.wxyz, node.scale = pos, wxyz, (1.0, 1.0, length)
            node.visible = length > 1e-9 * self.size

    def world_pose(self, node: Any) -> npt.NDArray[np.float64]:
        """The world pose (4, 4, metres) of a node under one of the link frames."""
        parent = next(f for f in self.frame_nodes if node.name.startswith(f.name + "/"))
        return _pose(parent) @ _pose(node)


def _pose(node: Any) -> npt.NDArray[np.float64]:
    from arm5dof.view._geometry import matrix_from_quat

    t = np.eye(4)
    t[:3, :3] = matrix_from_quat(node.wxyz)
    t[:3, 3] = node.position
    return t


def _piece_link(arm: Any, k: int) -> int:
    """The link frame whose geometry skeleton piece ``k`` stands for: DH arms have
    two pieces per link (to and from the elbow), general chains one."""
    return k // 2 if arm.is_dh else k


def _piece_parent(arm: Any, k: int) -> int:
    """The frame piece ``k`` is rigid in (for revolute joints): standard DH, the
    piece along z_{i-1} in frame i-1 and the one along x_i in frame i; modified DH,
    along x_{i-1} in frame i-1, along z_i in frame i; a general chain, frame k."""
    return k // 2 + (k % 2) if arm.is_dh else k
