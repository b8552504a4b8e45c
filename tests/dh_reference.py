"""An independent plain-numpy kinematics reference, written for the tests only.

It multiplies the paper's A_i matrices (section 2.1) literally, one 4x4 product per
joint, sharing no code with the library. The modified convention is
Rx(alpha) Tx(a) Rz(theta) Tz(d) (Craig, eq. 3.6), built from elementary matrices.
General chains (URDF's model) are ``origin @ Rot(axis, q)`` (Rodrigues' formula)
or ``origin @ Trans(axis * q)`` per joint; base and tool multiply either end.
"""

from __future__ import annotations

import numpy as np


def a_standard(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def _rx(alpha: float) -> np.ndarray:
    c, s = np.cos(alpha), np.sin(alpha)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def _rz(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def _tx(a: float) -> np.ndarray:
    m = np.eye(4)
    m[0, 3] = a
    return m


def _tz(d: float) -> np.ndarray:
    m = np.eye(4)
    m[2, 3] = d
    return m


def a_modified(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    return _rx(alpha) @ _tx(a) @ _rz(theta) @ _tz(d)


def frames(rows, q, *, modified: bool = False) -> list[np.ndarray]:
    """T_0 = I, T_1, ..., T_n for DH rows (kind, theta, d, a, alpha), angles in radians."""
    link = a_modified if modified else a_standard
    out = [np.eye(4)]
    for (kind, theta, d, a, alpha), qi in zip(rows, q):
        if kind == "R":
            A = link(theta + qi, d, a, alpha)
        else:
            A = link(theta, d + qi, a, alpha)
        out.append(out[-1] @ A)
    return out


def fk(rows, q, *, modified: bool = False) -> np.ndarray:
    return frames(rows, q, modified=modified)[-1]


def frames_many(rows, Q, *, modified: bool = False) -> np.ndarray:
    """Vectorised over configurations: (N, n+1, 4, 4), T_0 = I ... T_n, the same
    products as :func:`frames`, batched (numpy's matmul over the first axis)."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    T = np.broadcast_to(np.eye(4), (len(Q), 4, 4)).copy()
    out = [T]
    for j, (kind, theta, d, a, alpha) in enumerate(rows):
        th = theta + Q[:, j] if kind == "R" else np.full(len(Q), theta)
        dd = d + Q[:, j] if kind == "P" else np.full(len(Q), d)
        ct, st = np.cos(th), np.sin(th)
        ca, sa = np.cos(alpha), np.sin(alpha)
        A = np.zeros((len(Q), 4, 4))
        if modified:
            A[:, 0] = np.stack([ct, -st, np.zeros_like(ct), np.full_like(ct, a)], -1)
            A[:, 1] = np.stack([st * ca, ct * ca, np.full_like(ct, -sa), -sa * dd], -1)
            A[:, 2] = np.stack([st * sa, ct * sa, np.full_like(ct, ca), ca * dd], -1)
        else:
            A[:, 0] = np.stack([ct, -st * ca, st * sa, a * ct], -1)
            A[:, 1] = np.stack([st, ct * ca, -ct * sa, a * st], -1)
            A[:, 2] = np.stack(
                [np.zeros_like(ct), np.full_like(ct, sa), np.full_like(ct, ca), dd], -1
            )
        A[:, 3, 3] = 1.0
        T = T @ A
        out.append(T)
    return np.stack(out, axis=1)


def fk_many(rows, Q, *, modified: bool = False) -> np.ndarray:
    """Tool poses (N, 4, 4) of the configurations Q (N, n)."""
    return frames_many(rows, Q, modified=modified)[:, -1]


def rows_of(arm) -> list[tuple]:
    """An arm's DH parameters as rows (kind, theta, d, a, alpha), radians: the numbers
    only, so that the products above stay independent of the library."""
    return [(k, *map(float, r)) for k, r in zip(arm.kinds, arm.dh)]


def origins(arm, Q) -> np.ndarray:
    """Frame origins (N, n+1, 3) of ``arm`` at the configurations Q (N, n)."""
    return frames_many(rows_of(arm), Q, modified=arm.modified)[:, :, :3, 3]


PAPER_ROWS_RAD = [
    ("R", 0.0, 0.0, 0.0, np.pi / 2),
    ("P", np.pi / 2, 0.0, 0.0, 0.0),
    ("R", 0.0, 0.0, 0.0, -np.pi / 2),
    ("R", 0.0, 0.0, 10.0, -np.pi / 2),
    ("R", 0.0, 0.0, 8.0, -np.pi / 2),
]
PAPER_QMAX = np.array([np.pi / 3, 200.0, np.pi / 3, np.pi / 4, np.pi / 6])


def random_chain(
    rng: np.random.Generator,
    n: int,
    *,
    scale: float = 50.0,
    revolute_span: tuple[float, float] = (0.5, 2 * np.pi),
    prismatic_span: tuple[float, float] = (10.0, 100.0),
):
    """Random DH rows (radians), at least one R and one P joint (n >= 2), with finite
    limits: a revolute range of ``revolute_span`` rad, a prismatic one of
    ``prismatic_span``; lengths up to ``scale``. Returns ``(rows, lower, upper)``."""
    kinds = ["R" if rng.random() < 0.65 else "P" for _ in range(n)]
    if n >= 2 and len(set(kinds)) == 1:
        kinds[rng.integers(n)] = "P" if kinds[0] == "R" else "R"
    rows = []
    lower, upper = [], []
    for kind in kinds:
        rows.append(
            (
                kind,
                float(rng.uniform(-np.pi, np.pi)),
                float(rng.uniform(-0.4, 0.4) * scale),
                float(rng.uniform(0, scale)),
                float(rng.choice([0.0, np.pi / 2, -np.pi / 2, rng.uniform(-np.pi, np.pi)])),
            )
        )
        if kind == "R":
            lo = rng.uniform(-np.pi, 0)
            lower.append(lo)
            upper.append(lo + rng.uniform(*revolute_span))
        else:
            lo = rng.uniform(-scale, 0)
            lower.append(lo)
            upper.append(lo + rng.uniform(*prismatic_span))
    return rows, np.array(lower), np.array(upper)


def rpy_matrix(xyz, rpy) -> np.ndarray:
    """URDF <origin>: Trans(xyz) Rz(yaw) Ry(pitch) Rx(roll), from elementary rotations."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    m = np.eye(4)
    m[:3, :3] = rz @ ry @ rx
    m[:3, 3] = xyz
    return m


def joint_motion(kind: str, axis, q: float) -> np.ndarray:
    """Rot(axis, q) by Rodrigues' formula, or Trans(axis q); the axis is normalised."""
    u = np.asarray(axis, dtype=float)
    u = u / np.linalg.norm(u)
    m = np.eye(4)
    if kind == "R":
        k = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
        m[:3, :3] = np.eye(3) + np.sin(q) * k + (1 - np.cos(q)) * (k @ k)
    else:
        m[:3, 3] = u * q
    return m


def general_frames(joints, q, *, tip=None, base=None, tool=None) -> list[np.ndarray]:
    """base, base A_1, ..., base A_1...A_n tip tool for joints (kind, origin 4x4, axis)."""
    out = [np.eye(4) if base is None else np.asarray(base, dtype=float)]
    for (kind, origin, axis), qi in zip(joints, q):
        out.append(out[-1] @ np.asarray(origin, dtype=float) @ joint_motion(kind, axis, qi))
    for m in (tip, tool):
        if m is not None:
            out[-1] = out[-1] @ np.asarray(m, dtype=float)
    return out


def random_transform(rng: np.random.Generator, scale: float = 1.0) -> np.ndarray:
    return rpy_matrix(rng.uniform(-scale, scale, 3), rng.uniform(-np.pi, np.pi, 3))


def random_general_chain(rng: np.random.Generator, n: int):
    """Random joints (kind, origin, axis), limits: random origins and axes, some
    coordinate axes and some identity origins (what fixed joints fold into)."""
    joints, lower, upper = [], [], []
    for _ in range(n):
        kind = "R" if rng.random() < 0.7 else "P"
        origin = random_transform(rng) if rng.random() < 0.8 else np.eye(4)
        if rng.random() < 0.5:
            axis = np.eye(3)[rng.integers(3)] * rng.choice([-1.0, 1.0])
        else:
            axis = rng.normal(size=3)
        joints.append((kind, origin, axis))
        lo = rng.uniform(-np.pi, 0) if kind == "R" else rng.uniform(-1, 0)
        lower.append(lo)
        upper.append(lo + (rng.uniform(0.5, 2 * np.pi) if kind == "R" else rng.uniform(0.1, 2)))
    return joints, np.array(lower), np.array(upper)


def numeric_jacobian(fk, q, h: float = 1e-6) -> np.ndarray:
    """Central differences of a 4x4-valued fk: linear velocity of the tool point and
    the angular velocity from dR R^T, world frame."""
    q = np.asarray(q, dtype=float)
    t0 = fk(q)
    jac = np.zeros((6, len(q)))
    for i in range(len(q)):
        dq = np.zeros_like(q)
        dq[i] = h
        tp, tm = fk(q + dq), fk(q - dq)
        jac[:3, i] = (tp[:3, 3] - tm[:3, 3]) / (2 * h)
        w = (tp[:3, :3] - tm[:3, :3]) / (2 * h) @ t0[:3, :3].T
        jac[3:, i] = [w[2, 1], w[0, 2], w[1, 0]]
    return jac
