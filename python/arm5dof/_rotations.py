"""Rotations as unit quaternions: conversion from and to matrices, and SLERP.

Quaternions are ``(w, x, y, z)`` with ``w >= 0`` where it matters. The conversion
from a matrix is Shepperd's (J. Guidance and Control 1(3), 1978): it divides by the
largest of the four candidates, so it is accurate for every rotation, including
half turns. SLERP is Shoemake's (SIGGRAPH 1985): the geodesic of SO(3) at constant
angular speed, through the shorter of the two arcs.
"""

from __future__ import annotations

import numpy as np


def quat_from_matrix(r: np.ndarray) -> np.ndarray:
    """``(..., 3, 3)`` rotation matrices to ``(..., 4)`` unit quaternions, ``w >= 0``."""
    r = np.asarray(r, dtype=float)
    m00, m11, m22 = r[..., 0, 0], r[..., 1, 1], r[..., 2, 2]
    # 4 w^2, 4 x^2, 4 y^2, 4 z^2 (each >= 0 up to rounding for a rotation)
    cand = np.stack(
        [1 + m00 + m11 + m22, 1 + m00 - m11 - m22, 1 - m00 + m11 - m22, 1 - m00 - m11 + m22],
        axis=-1,
    )
    k = np.argmax(cand, axis=-1)
    big = np.sqrt(np.maximum(np.take_along_axis(cand, k[..., None], -1)[..., 0], 0.0))
    d21, d02, d10 = (
        r[..., 2, 1] - r[..., 1, 2],
        r[..., 0, 2] - r[..., 2, 0],
        r[..., 1, 0] - r[..., 0, 1],
    )
    s21, s02, s10 = (
        r[..., 2, 1] + r[..., 1, 2],
        r[..., 0, 2] + r[..., 2, 0],
        r[..., 1, 0] + r[..., 0, 1],
    )
    rows = [
        np.stack([big * big, d21, d02, d10], axis=-1),  # w largest
        np.stack([d21, big * big, s10, s02], axis=-1),  # x largest
        np.stack([d02, s10, big * big, s21], axis=-1),  # y largest
        np.stack([d10, s02, s21, big * big], axis=-1),  # z largest
    ]
    q = np.choose(k[..., None], rows) / (2.0 * big[..., None])
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0, -q, q)


def matrix_from_quat(q: np.ndarray) -> np.ndarray:
    """``(..., 4)`` unit quaternions ``(w, x, y, z)`` to ``(..., 3, 3)`` rotation matrices."""
    w, x, y, z = np.moveaxis(np.asarray(q, dtype=float), -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=-2,
    )


def rotation_angle(r0: np.ndarray, r1: np.ndarray) -> np.ndarray:
    """Geodesic angle between rotations ``r0`` and ``r1`` (``(..., 3, 3)``), radians in [0, pi]."""
    q0, q1 = quat_from_matrix(r0), quat_from_matrix(r1)
    c = np.abs(np.sum(q0 * q1, axis=-1))
    return 2.0 * np.arccos(np.minimum(c, 1.0))


def slerp(r0: np.ndarray, r1: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Rotations a fraction ``u`` (``(n,)``, 0 to 1) of the way from ``r0`` to ``r1``.

    Returns ``(n, 3, 3)``: the geodesic of SO(3) at constant angular speed, so the
    rotation at ``u`` is ``u * angle`` from ``r0`` and ``(1 - u) * angle`` from ``r1``.
    """
    q0, q1 = quat_from_matrix(r0), quat_from_matrix(r1)
    c = float(np.dot(q0, q1))
    if c < 0.0:  # q and -q are the same rotation: take the shorter arc
        q1, c = -q1, -c
    theta = float(np.arccos(min(c, 1.0)))
    u = np.asarray(u, dtype=float)[:, None]
    if theta < 1e-9:  # sin(theta) ~ theta: the linear blend is exact to rounding
        a, b = 1.0 - u, u
    else:
        a, b = np.sin((1.0 - u) * theta) / np.sin(theta), np.sin(u * theta) / np.sin(theta)
    q = a * q0 + b * q1
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    return matrix_from_quat(q)
