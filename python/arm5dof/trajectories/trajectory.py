"""The trajectory every interpolation and time scaling returns, and its sampling."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from arm5dof._errors import MemoryLimitError
from arm5dof.trajectories.collisions import DEFAULT_RESOLUTION, CollisionCheck, check_collisions

if TYPE_CHECKING:
    from scipy.interpolate import PPoly

    from arm5dof._core import Scene
    from arm5dof.arm import Arm
    from arm5dof.trajectories._pieces import Pieces
    from arm5dof.trajectories.limits import TimeScaling


__all__ = ["Trajectory", "sample_times", "t_size", "sampled"]


@dataclass(frozen=True, eq=False, repr=False)
class Trajectory:
    """A sampled joint trajectory with its exact piecewise-polynomial form.

    Immutable: the arrays are read-only (copy them to modify).

    Attributes:
        t: ``(M,)`` sample times, s; ``M = (N - 1) * (m - 1) + 1`` for ``N`` knots.
        q: ``(M, n)`` joint values at ``t`` (rad / length unit).
        qd: ``(M, n)`` joint velocities at ``t`` (per s).
        qdd: ``(M, n)`` joint accelerations at ``t`` (per s^2); at a knot of a
            stop-and-go cubic, where the acceleration jumps, the value of the
            segment that starts there (the last knot: of the segment that ends there).
        knot_index: ``(N,)`` index into ``t`` of every knot, ``k * (m - 1)``.
        t_knots: ``(N,)`` knot times, s.
        q_knots: ``(N, n)`` knots (the IK solutions).
        m: samples per segment including both knots.
        kind: ``"stop-and-go cubic"``, ``"stop-and-go quintic"``, ``"C2 cubic spline"``
            or one of the time-scaled kinds (time-optimal, jerk-limited).
        peak_qd: ``(n,)`` exact peak |velocity| per joint over the whole trajectory.
        peak_qdd: ``(n,)`` exact peak |acceleration| per joint.
        poly: ``q(t)`` as piecewise polynomials in SciPy's
            :class:`~scipy.interpolate.PPoly` layout (vector valued): a ``PPoly``, or
            for :func:`arm5dof.time_optimal` the numpy evaluator with the same
            ``x``, ``c``, ``poly(t, nu)`` and ``derivative()`` (``to_ppoly()`` gives
            the SciPy object); ``poly.derivative()`` gives the velocity.
        scaling: for :func:`arm5dof.time_optimal`, the limits applied, where they
            came from and which binds where (:class:`arm5dof.TimeScaling`); ``None``
            for the other kinds.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    knot_index: np.ndarray
    t_knots: np.ndarray
    q_knots: np.ndarray
    m: int
    kind: str
    peak_qd: np.ndarray
    peak_qdd: np.ndarray
    poly: PPoly | Pieces = field(repr=False)
    scaling: TimeScaling | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        for name in (
            "t",
            "q",
            "qd",
            "qdd",
            "knot_index",
            "t_knots",
            "q_knots",
            "peak_qd",
            "peak_qdd",
        ):
            getattr(self, name).flags.writeable = False

    def __repr__(self) -> str:
        return (
            f"Trajectory(kind={self.kind!r}, knots={self.t_knots.size}, m={self.m}, "
            f"samples={self.t.size}, dof={self.q.shape[1]}, duration={self.duration:.4g} s)"
        )

    @property
    def duration(self) -> float:
        """Total execution time, s."""
        return float(self.t_knots[-1] - self.t_knots[0])

    @property
    def n_segments(self) -> int:
        """Number of segments (knots - 1)."""
        return int(self.t_knots.size - 1)

    def at(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint values, velocities and accelerations at the times ``t``.

        NaN outside ``[t_knots[0], t_knots[-1]]`` (no extrapolation).

        Args:
            t: times, s: a number or an array (M,).
        """
        tt = np.asarray(t, dtype=float)
        return (
            self.poly(tt),
            self.poly.derivative(1)(tt),
            self.poly.derivative(2)(tt),
        )

    def check_collisions(
        self,
        arm: Arm,
        scene: Scene | None = None,
        *,
        self_collision: bool = True,
        resolution: npt.ArrayLike = DEFAULT_RESOLUTION,
    ) -> CollisionCheck:
        """Whether ``arm`` collides anywhere along this trajectory.

        The exact polynomial ``poly`` is checked at every sample time ``t`` and
        on a uniform time grid fine enough that no joint moves more than
        ``resolution`` between two checked instants (the step is
        ``min_j resolution_j / peak_qd_j``; the peaks are exact), each instant
        with :meth:`arm5dof.Arm.in_collision` (batches on every core).

        Args:
            arm: the arm that moves (its collision shapes, ``arm.collisions``).
            scene: an :class:`arm5dof.Scene` of obstacles (world frame), or
                ``None``.
            self_collision: check the links against each other too.
            resolution: the largest change of any joint between two checked
                instants, a joint-space distance (rad for revolute joints,
                length units for prismatic ones): a number or one per joint.
                Default 0.01.

        Returns:
            A :class:`arm5dof.trajectories.collisions.CollisionCheck`:
            ``collides``, the first colliding ``time`` (s), the closest ``pair``
            there and its configuration ``q``, and how many instants were checked.

        Raises:
            InputError: a resolution that is not > 0, an arm of another number
                of joints.
            InputTypeError: ``scene`` not a Scene, ``self_collision`` not a bool.
        """
        return check_collisions(
            self, arm, scene, self_collision=self_collision, resolution=resolution
        )

    def jerk(self, t: npt.ArrayLike) -> np.ndarray:
        """Joint jerks (per s^3) at the times ``t``, from the polynomial; NaN outside.

        At a breakpoint where the acceleration jumps (stop-and-go cubic knots, the grid
        of :func:`arm5dof.time_optimal`) the jerk is unbounded; this is the value
        of the piece that starts there.

        Args:
            t: times, s: a number or an array (M,).
        """
        return self.poly.derivative(3)(np.asarray(t, dtype=float))


def sample_times(t_knots: np.ndarray, m: int) -> np.ndarray:
    u = np.linspace(0.0, 1.0, m)[:-1]
    t0 = t_knots[:-1, None]
    h = np.diff(t_knots)[:, None]
    return np.concatenate([(t0 + h * u).ravel(), t_knots[-1:]])


def t_size(tk: np.ndarray, m: int) -> int:
    """Samples of a trajectory of knot times ``tk`` and ``m`` per segment."""
    return (tk.size - 1) * (m - 1) + 1


def sampled(
    poly: PPoly | Pieces,
    q: np.ndarray,
    tk: np.ndarray,
    m: int,
    kind: str,
    peaks: tuple[np.ndarray, np.ndarray],
    scaling: TimeScaling | None = None,
) -> Trajectory:
    """The :class:`Trajectory` of kind ``kind`` that samples ``poly`` ``m`` times per
    segment between the knot times ``tk``, exactly ``q`` at the knots; ``peaks`` are
    its exact peak |velocity| and |acceleration| per joint."""
    try:
        t = sample_times(tk, m)
        knot_index = np.arange(q.shape[0]) * (m - 1)
        qs = poly(t)
        qs[knot_index] = q
        # derivatives evaluated in place: no second copy of the pieces
        qd, qdd = poly(t, 1), poly(t, 2)
    except MemoryError:
        raise MemoryLimitError(
            f"{kind}: {t_size(tk, m)} samples of {q.shape[1]} joints do not fit in memory; lower m"
        ) from None
    return Trajectory(
        t=t,
        q=qs,
        qd=qd,
        qdd=qdd,
        knot_index=knot_index,
        t_knots=tk,
        q_knots=q.copy(),
        m=m,
        kind=kind,
        peak_qd=peaks[0],
        peak_qdd=peaks[1],
        poly=poly,
        scaling=scaling,
    )
