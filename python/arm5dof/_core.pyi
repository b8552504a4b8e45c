"""Type stubs of the Rust extension module ``arm5dof._core``."""

from collections.abc import Callable, Sequence
from typing import Any, final, overload

import numpy as np
import numpy.typing as npt
from typing_extensions import disjoint_base

__version__: str
__all__ = [
    "Arm",
    "Grid",
    "IKBatchResult",
    "IKPathResult",
    "IKResult",
    "__version__",
    "reach_grid",
    "reach_samples",
    "sample_configs",
]

_F = npt.NDArray[np.float64]

@disjoint_base
class Arm:
    """A serial DH chain of revolute and prismatic joints with joint limits."""

    def __new__(
        cls,
        rows: Sequence[Sequence[Any]],
        *,
        lower: npt.ArrayLike | None = None,
        upper: npt.ArrayLike | None = None,
        modified: bool = False,
        degrees: bool = False,
        name: str | None = None,
        length_unit: str | None = None,
    ) -> Arm: ...
    @property
    def dof(self) -> int: ...
    @property
    def kinds(self) -> str: ...
    @property
    def lower(self) -> _F: ...
    @property
    def upper(self) -> _F: ...
    @property
    def qmid(self) -> _F: ...
    @property
    def dh(self) -> _F: ...
    @property
    def modified(self) -> bool: ...
    @property
    def name(self) -> str: ...
    @property
    def length_unit(self) -> str: ...
    def __eq__(self, other: object, /) -> bool: ...
    def __getnewargs_ex__(self) -> tuple[tuple[Any, ...], dict[str, Any]]: ...
    def fk(self, q: npt.ArrayLike, *, out: _F | None = None) -> _F: ...
    def fk_frames(self, q: npt.ArrayLike, *, out: _F | None = None) -> _F: ...
    def position(self, q: npt.ArrayLike, *, out: _F | None = None) -> _F: ...
    def jacobian(self, q: npt.ArrayLike, *, out: _F | None = None) -> _F: ...
    @overload
    def within_limits(self, q: Sequence[float], *, tol: float = 0.0) -> bool: ...
    @overload
    def within_limits(
        self, q: npt.ArrayLike, *, tol: float = 0.0
    ) -> bool | npt.NDArray[np.bool_]: ...

    # --- inverse kinematics (rust/src/py/ik.rs) ---
    def ik(
        self,
        target: npt.ArrayLike,
        *,
        q0: npt.ArrayLike | None = None,
        tol: float = 1e-9,
        max_iter: int = 100,
        restarts: int = 20,
        seed: int = 0,
        weights: npt.ArrayLike | None = None,
        mask: npt.ArrayLike | None = None,
        orientation_tol: float = 1e-9,
        step_tol: float = 1e-12,
        unreachable_patience: int = 0,
    ) -> IKResult: ...
    def ik_batch(
        self,
        targets: npt.ArrayLike,
        *,
        q0: npt.ArrayLike | None = None,
        tol: float = 1e-9,
        max_iter: int = 100,
        restarts: int = 20,
        seed: int = 0,
        weights: npt.ArrayLike | None = None,
        mask: npt.ArrayLike | None = None,
        orientation_tol: float = 1e-9,
        step_tol: float = 1e-12,
        unreachable_patience: int = 0,
    ) -> IKBatchResult: ...
    def ik_path(
        self,
        targets: npt.ArrayLike,
        *,
        q0: npt.ArrayLike | None = None,
        tol: float = 1e-9,
        max_iter: int = 100,
        restarts: int = 20,
        seed: int = 0,
        weights: npt.ArrayLike | None = None,
        mask: npt.ArrayLike | None = None,
        orientation_tol: float = 1e-9,
        step_tol: float = 1e-12,
        unreachable_patience: int = 0,
        jump_tol: float = 0.25,
    ) -> IKPathResult: ...

@final
class IKResult:
    """The result of ``Arm.ik``."""

    @property
    def q(self) -> _F: ...
    @property
    def success(self) -> bool: ...
    @property
    def position_error(self) -> float: ...
    @property
    def orientation_error(self) -> float | None: ...
    @property
    def task_error(self) -> float: ...
    @property
    def iterations(self) -> int: ...
    @property
    def restarts(self) -> int: ...
    @property
    def reason(self) -> str: ...
    def __bool__(self) -> bool: ...

@disjoint_base
class IKBatchResult:
    """Per-target result arrays of ``Arm.ik_batch``."""

    @property
    def q(self) -> _F: ...
    @property
    def success(self) -> npt.NDArray[np.bool_]: ...
    @property
    def position_error(self) -> _F: ...
    @property
    def orientation_error(self) -> _F | None: ...
    @property
    def task_error(self) -> _F: ...
    @property
    def iterations(self) -> npt.NDArray[np.int64]: ...
    @property
    def restarts(self) -> npt.NDArray[np.int64]: ...
    @property
    def reason(self) -> tuple[str, ...]: ...
    def __len__(self) -> int: ...

@final
class IKPathResult(IKBatchResult):
    """The result of ``Arm.ik_path``: batch arrays plus the jump detector."""

    @property
    def joint_step(self) -> _F: ...
    @property
    def max_joint_step(self) -> _F: ...
    @property
    def jump(self) -> npt.NDArray[np.bool_]: ...
    @property
    def jump_tol(self) -> float: ...

# --- workspace (rust/src/py/workspace.rs) ---------------------------------------

_MapParts = tuple[npt.NDArray[Any], _F, npt.NDArray[np.float64] | None, int]

@final
class Grid:
    """A regular grid over the joint limits of an arm."""

    def __new__(
        cls,
        arm: Arm,
        step: npt.ArrayLike,
        *,
        include_upper: bool = False,
        degrees: bool = False,
    ) -> Grid: ...
    @property
    def count(self) -> int: ...
    @property
    def shape(self) -> tuple[int, ...]: ...
    @property
    def dof(self) -> int: ...
    @property
    def axes(self) -> list[_F]: ...
    def positions(self, start: int = 0, stop: int | None = None, *, frames: bool = False) -> _F: ...
    def bounds_estimate(self) -> tuple[_F, _F]: ...

def reach_grid(
    grid: Grid,
    voxel: float,
    *,
    manipulability: bool = False,
    memory_limit: int = ...,
    progress: Callable[[int, int], object] | None = None,
) -> _MapParts: ...
def reach_samples(
    arm: Arm,
    samples: int,
    voxel: float,
    *,
    seed: int = 0,
    manipulability: bool = False,
    memory_limit: int = ...,
    progress: Callable[[int, int], object] | None = None,
) -> _MapParts: ...
def sample_configs(arm: Arm, start: int, stop: int, *, seed: int = 0) -> _F: ...
