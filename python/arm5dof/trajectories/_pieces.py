"""Piecewise polynomials in SciPy's ``PPoly`` layout, evaluated with numpy alone.

The time-optimal trajectory and its geometric path are built and sampled with this
small evaluator, so that a process's first :func:`arm5dof.time_optimal` does not
pay for importing ``scipy.interpolate`` (most of a second to two seconds: it pulls
in ``scipy.special``, ``scipy.optimize`` and the array-API layer). ``to_ppoly()``
gives the SciPy object for anything more.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    from scipy.interpolate import PPoly

__all__ = ["Pieces", "hermite"]


class Pieces:
    """``f(x)`` as polynomial pieces: ``c`` of shape ``(k, m, ...)`` (highest power
    first) in the local variable ``x - x[i]`` on ``[x[i], x[i + 1]]``, as SciPy's
    :class:`~scipy.interpolate.PPoly`; NaN outside ``[x[0], x[-1]]`` (no
    extrapolation). A breakpoint belongs to the piece that starts there (the last
    one to the last piece)."""

    extrapolate = False

    def __init__(self, c: np.ndarray, x: np.ndarray) -> None:
        self.c = np.asarray(c, dtype=float)
        self.x = np.asarray(x, dtype=float)

    def __call__(self, x: npt.ArrayLike, nu: int = 0) -> np.ndarray:
        """Values (or the ``nu``-th derivative) at ``x``: shape ``x.shape + c.shape[2:]``."""
        p = self if nu == 0 else self.derivative(nu)
        xx = np.asarray(x, dtype=float)
        flat = xx.ravel()
        m = p.x.size - 1
        i = np.clip(np.searchsorted(p.x, flat, side="right") - 1, 0, m - 1)
        tau = (flat - p.x[i]).reshape((-1,) + (1,) * (p.c.ndim - 2))
        out = np.array(p.c[0][i])
        for row in p.c[1:]:
            out *= tau
            out += row[i]
        out[~((flat >= p.x[0]) & (flat <= p.x[-1]))] = np.nan
        return out.reshape(xx.shape + p.c.shape[2:])

    def derivative(self, nu: int = 1) -> Pieces:
        """The ``nu``-th derivative, as pieces of lower degree."""
        c = self.c
        for _ in range(nu):
            k = c.shape[0]
            if k == 1:
                c = np.zeros_like(c)
                break
            powers = np.arange(k - 1, 0, -1, dtype=float).reshape((-1,) + (1,) * (c.ndim - 1))
            c = c[:-1] * powers
        return Pieces(c, self.x)

    def to_ppoly(self) -> PPoly:
        """The same pieces as SciPy's :class:`~scipy.interpolate.PPoly`."""
        from scipy.interpolate import PPoly

        return PPoly(self.c, self.x, extrapolate=False)


def hermite(s: np.ndarray, q: np.ndarray, d: np.ndarray) -> Pieces:
    """The cubic Hermite pieces through ``q`` (``(N, n)``) with slopes ``d`` at the
    breakpoints ``s`` (``(N,)``), as SciPy's
    :class:`~scipy.interpolate.CubicHermiteSpline`."""
    h = np.diff(s)[:, None]
    m = np.diff(q, axis=0) / h
    d0, d1 = d[:-1], d[1:]
    c = np.stack([(d0 + d1 - 2 * m) / h**2, (3 * m - 2 * d0 - d1) / h, d0, q[:-1]])
    return Pieces(c, s)
