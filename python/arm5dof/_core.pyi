"""Type stubs of the Rust extension module ``arm5dof._core``."""

from collections.abc import Sequence
from typing import Any, final, overload

import numpy as np
import numpy.typing as npt
from typing_extensions import disjoint_base

__version__: str
__all__ = ["Arm", "__version__"]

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
    def fk(self, q: npt.ArrayLike) -> _F: ...
    def fk_frames(self, q: npt.ArrayLike) -> _F: ...
    def position(self, q: npt.ArrayLike) -> _F: ...
    def jacobian(self, q: npt.ArrayLike) -> _F: ...
    @overload
    def within_limits(self, q: Sequence[float], *, tol: float = 0.0) -> bool: ...
    @overload
    def within_limits(
        self, q: npt.ArrayLike, *, tol: float = 0.0
    ) -> bool | npt.NDArray[np.bool_]: ...

# --- workspace (rust/src/py/workspace.rs) ---------------------------------------

__all__ += ["Grid", "reach_grid", "reach_samples", "sample_configs"]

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
    grid: Grid, voxel: float, *, manipulability: bool = False, memory_limit: int = ...
) -> _MapParts: ...
def reach_samples(
    arm: Arm,
    samples: int,
    voxel: float,
    *,
    seed: int = 0,
    manipulability: bool = False,
    memory_limit: int = ...,
) -> _MapParts: ...
def sample_configs(arm: Arm, start: int, stop: int, *, seed: int = 0) -> _F: ...
