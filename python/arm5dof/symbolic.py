"""Symbolic DH matrices (sympy), as the paper's MATLAB code prints them.

Needs the optional ``symbolic`` extra: ``pip install "arm5dof[symbolic]"``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable

import numpy as np

if TYPE_CHECKING:
    from arm5dof.arm import Arm

__all__ = ["SymbolicKinematics", "symbolic_kinematics"]


@dataclass(frozen=True, repr=False)
class SymbolicKinematics:
    """The symbolic kinematics of an arm.

    Attributes:
        q: the joint symbols ``q1 ... qn`` (radians for R, length units for P).
        A: the n link transforms ``A_i(q_i)`` (sympy 4x4 matrices).
        T: the n + 1 frames ``T_0 = I, T_1 = A_1, ..., T_n = T_{n-1} A_n``.
    """

    q: tuple[Any, ...]
    A: tuple[Any, ...]
    T: tuple[Any, ...]

    def __repr__(self) -> str:
        names = ", ".join(str(x) for x in self.q)
        return f"SymbolicKinematics(q=({names}), A: {len(self.A)} matrices, T: {len(self.T)})"

    def lambdify(self, i: int = -1) -> Callable[..., np.ndarray]:
        """``T_i`` as a numpy function of the n joint values (default: the tool)."""
        import sympy

        f = sympy.lambdify(self.q, self.T[i], modules="numpy")

        def fn(*q: float) -> np.ndarray:
            return np.asarray(f(*q), dtype=float)

        return fn


def _exact(x: float, *, angle: bool) -> Any:
    """A float as an exact sympy number when it is one (k*pi/m, a simple rational)."""
    import sympy

    if angle:
        r = sympy.nsimplify(x / np.pi, rational=True, tolerance=1e-12)
        if r.q <= 360:
            return r * sympy.pi
        return sympy.Float(x)
    r = sympy.nsimplify(x, rational=True, tolerance=1e-12)
    return r if r.q <= 1000 else sympy.Float(x)


def symbolic_kinematics(arm: Arm, *, names: Sequence[str] | None = None) -> SymbolicKinematics:
    """Builds ``A_i`` and ``T_i`` of ``arm`` as sympy matrices.

    Args:
        arm: any arm, standard or modified convention.
        names: the joint symbol names, default ``q1 ... qn``.

    Constant parameters that are simple multiples of pi (angles) or simple rationals
    (lengths) become exact, so ``cos(90 deg)`` is 0 as in the paper's printouts.
    """
    try:
        import sympy
    except ImportError:  # pragma: no cover - depends on the environment
        raise ImportError("Arm.symbolic() needs sympy: pip install 'arm5dof[symbolic]'") from None
    from arm5dof._errors import InputError

    if not arm.is_dh:
        raise InputError("arm: symbolic kinematics are built for DH arms, this is a general chain")
    n = arm.dof
    if names is None:
        names = [f"q{i + 1}" for i in range(n)]
    if len(names) != n:
        raise InputError(f"names: expected {n} names (one per joint), got {len(names)}")
    q = tuple(sympy.Symbol(s, real=True) for s in names)
    A = []
    for kind, (theta, d, a, alpha), qi in zip(arm.kinds, arm.dh, q):
        th = _exact(theta, angle=True) + (qi if kind == "R" else 0)
        dd = _exact(d, angle=False) + (qi if kind == "P" else 0)
        aa = _exact(a, angle=False)
        al = _exact(alpha, angle=True)
        ct, st, ca, sa = sympy.cos(th), sympy.sin(th), sympy.cos(al), sympy.sin(al)
        if arm.modified:
            Ai = sympy.Matrix(
                [
                    [ct, -st, 0, aa],
                    [st * ca, ct * ca, -sa, -sa * dd],
                    [st * sa, ct * sa, ca, ca * dd],
                    [0, 0, 0, 1],
                ]
            )
        else:
            Ai = sympy.Matrix(
                [
                    [ct, -st * ca, st * sa, aa * ct],
                    [st, ct * ca, -ct * sa, aa * st],
                    [0, sa, ca, dd],
                    [0, 0, 0, 1],
                ]
            )
        A.append(Ai)
    eye = np.eye(4)
    T = [sympy.eye(4) if np.array_equal(arm.base, eye) else sympy.Matrix(arm.base.tolist())]
    for Ai in A:
        T.append((T[-1] * Ai).applyfunc(sympy.expand))
    if not np.array_equal(arm.tool, eye):  # the last frame is the tool, as in fk_frames
        T[-1] = (T[-1] * sympy.Matrix(arm.tool.tolist())).applyfunc(sympy.expand)
    return SymbolicKinematics(q=q, A=tuple(A), T=tuple(T))
