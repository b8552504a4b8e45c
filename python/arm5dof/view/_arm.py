"""The arm as named scene nodes, moved in place for every configuration.

Nodes, under ``/arm``: ``base`` (a pedestal under the base frame), ``link_K`` (the
skeleton's cylinders, for links without visuals), ``joint_I`` (a marker along each
joint's axis: round for revolute, square for prismatic), ``visual_K`` (the link
geometry of :mod:`arm5dof.view._visuals`) and ``tool`` (the tool frame's axes).
:meth:`ArmDrawing.update` sets their poses from ``fk_frames``; nothing is re-sent
but poses (and a link's length when a prismatic joint stretches it).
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
        self._joints = joints(arm)
        self._visuals = visuals
        self._lengths: list[float] = []
        cyl_v, cyl_f = unit_cylinder()
        sq_v, sq_f = unit_cylinder(4)
        r = LINK_RADIUS * self.size
        frames = np.asarray(arm.fk_frames(arm.qmid))
        n_links = len(skeleton_points(arm, body_frames(arm, frames))) - 1
        drawn = visuals.frames()
        # the links after a frame with geometry are drawn by that geometry
        self._skeleton = [k for k in range(n_links) if not self._link_has_visual(k, drawn)]
        self._link_nodes = {
            k: scene.add_mesh_simple(
                f"{prefix}/link_{k}", cyl_v * [r, r, 1.0], cyl_f, color=color, opacity=opacity
            )
            for k in self._skeleton
        }
        jr, jl = JOINT_RADIUS * self.size, JOINT_LENGTH * self.size
        self._joint_nodes = []
        for i, j in enumerate(self._joints):
            v, f = (cyl_v, cyl_f) if j.kind == "R" else (sq_v, sq_f)
            verts = v * [jr, jr, jl] - [0.0, 0.0, jl / 2]
            node = scene.add_mesh_simple(
                f"{prefix}/joint_{i + 1}", verts, f, color=_colors.JOINT, opacity=opacity
            )
            self._joint_nodes.append(node)
        self._visual_nodes = [
            self._add_visual(scene, f"{prefix}/visual_{k}", s, opacity)
            for k, s in enumerate(visuals.shapes)
        ]
        base_r, base_h = 2.5 * r, 0.6 * r
        self.base_node = scene.add_mesh_simple(
            f"{prefix}/base",
            cyl_v * [base_r, base_r, base_h] - [0.0, 0.0, base_h],
            cyl_f,
            color=_colors.BASE,
            opacity=opacity,
        )
        self.tool_node = scene.add_frame(
            f"{prefix}/tool",
            axes_length=0.15 * self.size,
            axes_radius=0.008 * self.size,
            origin_radius=0.012 * self.size,
        )

    def _link_has_visual(self, k: int, drawn: set[int]) -> bool:
        # skeleton piece k lies in link frame k // 2 for DH (two pieces per link,
        # via the elbow), k for a general chain
        frame = k // 2 if self.arm.is_dh else k
        return frame in drawn

    def _add_visual(self, scene: Any, name: str, shape: Any, opacity: float | None) -> Any:
        verts = shape.vertices * np.float32(self.scale)
        if shape.mesh is not None and opacity is None:
            mesh = shape.mesh.copy()
            mesh.apply_scale(self.scale)
            return scene.add_mesh_trimesh(name, mesh)
        rgb = tuple(int(round(255 * c)) for c in shape.rgba[:3])
        alpha = shape.rgba[3] if opacity is None else opacity
        return scene.add_mesh_simple(
            name, verts, shape.faces, color=rgb, opacity=None if alpha >= 1 else alpha
        )

    def update(self, q: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Moves every node to the configuration ``q``; returns its ``fk_frames``."""
        frames = np.asarray(self.arm.fk_frames(np.asarray(q, dtype=float)))
        body = body_frames(self.arm, frames)
        s = self.scale
        pts = skeleton_points(self.arm, body) * s
        for k, node in self._link_nodes.items():
            pos, wxyz, length = segment_pose(pts[k], pts[k + 1])
            node.visible = length > 1e-9
            if node.visible:
                node.position, node.wxyz, node.scale = pos, wxyz, (1.0, 1.0, length)
        for j, node in zip(self._joints, self._joint_nodes):
            frame = body[j.frame]
            axis = frame[:3, :3] @ j.axis
            _, wxyz, _ = segment_pose(np.zeros(3), axis)
            node.position, node.wxyz = frame[:3, 3] * s, wxyz
        for shape, node in zip(self._visuals.shapes, self._visual_nodes):
            pose = body[shape.frame] @ shape.origin
            node.position, node.wxyz = pose[:3, 3] * s, quat_from_matrix(pose[:3, :3])
        self.base_node.position = frames[0, :3, 3] * s
        self.base_node.wxyz = quat_from_matrix(frames[0, :3, :3])
        self.tool_node.position = frames[-1, :3, 3] * s
        self.tool_node.wxyz = quat_from_matrix(frames[-1, :3, :3])
        return frames
