"""An independent plain-numpy DH reference, written for the tests only.

It multiplies the paper's A_i matrices (section 2.1) literally, one 4x4 product per
joint, sharing no code with the library. The modified convention is
Rx(alpha) Tx(a) Rz(theta) Tz(d) (Craig, eq. 3.6), built from elementary matrices.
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
