"""Type stubs of the Rust extension module ``arm5dof._core``."""

from collections.abc import Callable, Mapping, Sequence
from typing import Any, Literal, final, overload

import numpy as np
import numpy.typing as npt
from typing_extensions import disjoint_base

__version__: str
PAPER_DH_ROWS: tuple[tuple[str, float, float, float, float], ...]
PAPER_QMAX: tuple[float, ...]
#: The range every velocity, acceleration and jerk limit of a trajectory must lie in.
TRAJECTORY_LIMIT_RANGE: tuple[float, float]
__all__ = [
    "PAPER_DH_ROWS",
    "PAPER_QMAX",
    "TRAJECTORY_LIMIT_RANGE",
    "Arm",
    "Grid",
    "IKBatchResult",
    "IKPathResult",
    "IKResult",
    "__version__",
    "grid_shape",
    "ik_defaults",
    "reach_grid",
    "reach_samples",
    "read_urdf_arm",
    "LinkShape",
    "Scene",
    "Obstacle",
    "Collider",
    "sample_configs",
    "CapabilityAccumulator",
    "arm_frame",
    "fibonacci_directions",
    "grid_frame",
    "nearest_directions",
    "reach_grid_range",
    "reach_samples_range",
    "check_ik_options",
    "check_tasks",
    "time_optimal",
    "_panic_for_tests",
]

_F = npt.NDArray[np.float64]

@disjoint_base
class Arm:
    """A serial chain of revolute and prismatic joints with joint limits, a base and
    a tool transform: a DH table or a general list of joints (URDF)."""

    def __new__(
        cls,
        rows: Sequence[Sequence[Any]] | None = None,
        *,
        joints: Sequence[tuple[str, npt.ArrayLike, npt.ArrayLike]] | None = None,
        coupling: Sequence[tuple[int, float, float] | tuple[int, float, float, str | None]]
        | None = None,
        tip: npt.ArrayLike | None = None,
        base: npt.ArrayLike | None = None,
        tool: npt.ArrayLike | None = None,
        lower: npt.ArrayLike | None = None,
        upper: npt.ArrayLike | None = None,
        modified: bool | None = None,
        degrees: bool | None = None,
        name: str | None = None,
        length_unit: str | None = None,
        joint_names: Sequence[str] | None = None,
        link_names: Sequence[str] | None = None,
        visuals: Sequence[LinkShape] | None = None,
        collisions: Sequence[LinkShape] | None = None,
        velocity_limits: npt.ArrayLike | None = None,
        effort_limits: npt.ArrayLike | None = None,
        named_configurations: Mapping[str, npt.ArrayLike] | None = None,
        disabled_collision_pairs: Sequence[tuple[str, str, str]] | None = None,
    ) -> Arm: ...
    @property
    def link_names(self) -> list[str]: ...
    @property
    def mimic_joints(self) -> list[tuple[str, str, float, float]]: ...
    @property
    def visuals(self) -> list[LinkShape]: ...
    @property
    def collisions(self) -> list[LinkShape]: ...
    @property
    def velocity_limits(self) -> _F: ...
    @property
    def effort_limits(self) -> _F: ...
    @property
    def named_configurations(self) -> dict[str, _F]: ...
    @property
    def disabled_collision_pairs(self) -> tuple[tuple[str, str, str], ...]: ...
    def to_urdf(self) -> str: ...
    def link_frames(self, q: npt.ArrayLike) -> _F: ...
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
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def base(self) -> _F: ...
    @property
    def tool(self) -> _F: ...
    @property
    def tip(self) -> _F: ...
    @property
    def is_dh(self) -> bool: ...
    @property
    def joints(self) -> list[tuple[str, _F, _F]] | None: ...
    def __eq__(self, other: object, /) -> bool: ...
    def __getnewargs_ex__(self) -> tuple[tuple[Any, ...], dict[str, Any]]: ...
    def fk(self, q: npt.ArrayLike, *, out: _F | None = None) -> _F: ...
    def fk_frames(self, q: npt.ArrayLike, *, out: _F | None = None) -> _F: ...
    def position(self, q: npt.ArrayLike, *, out: _F | None = None) -> _F: ...
    def jacobian(self, q: npt.ArrayLike, *, out: _F | None = None) -> _F: ...
    @overload
    def within_limits(self, q: Sequence[float], *, tol: float | None = None) -> bool: ...
    @overload
    def within_limits(
        self, q: npt.ArrayLike, *, tol: float | None = None
    ) -> bool | npt.NDArray[np.bool_]: ...

    # --- inverse kinematics (rust/src/py/ik.rs) ---
    @property
    def ik_method(self) -> str: ...
    def ik(
        self,
        target: npt.ArrayLike,
        *,
        q0: npt.ArrayLike | None = None,
        tol: float | None = None,
        max_iter: int = 100,
        restarts: int = 100,
        seed: int = 0,
        weights: npt.ArrayLike | None = None,
        mask: npt.ArrayLike | None = None,
        orientation_tol: float = 1e-9,
        step_tol: float = 1e-12,
        unreachable_patience: int = 0,
        mask_frame: Literal["base", "target"] = "base",
        timeout: float | None = None,
        method: Literal["numeric", "analytic", "auto"] = "auto",
        scene: Scene | None = None,
        self_collision: bool = False,
    ) -> IKResult: ...
    def ik_solutions(
        self,
        target: npt.ArrayLike,
        *,
        q0: npt.ArrayLike | None = None,
        max_solutions: int = 16,
        min_distance: float = 1e-3,
        samples: int = 8,
        tol: float | None = None,
        max_iter: int = 100,
        restarts: int = 100,
        seed: int = 0,
        weights: npt.ArrayLike | None = None,
        mask: npt.ArrayLike | None = None,
        orientation_tol: float = 1e-9,
        step_tol: float = 1e-12,
        unreachable_patience: int = 0,
        mask_frame: Literal["base", "target"] = "base",
        timeout: float | None = None,
        method: Literal["numeric", "analytic", "auto"] = "auto",
        scene: Scene | None = None,
        self_collision: bool = False,
    ) -> IKBatchResult: ...
    def ik_batch(
        self,
        targets: npt.ArrayLike,
        *,
        q0: npt.ArrayLike | None = None,
        tol: float | None = None,
        max_iter: int = 100,
        restarts: int = 100,
        seed: int = 0,
        weights: npt.ArrayLike | None = None,
        mask: npt.ArrayLike | None = None,
        orientation_tol: float = 1e-9,
        step_tol: float = 1e-12,
        unreachable_patience: int = 0,
        mask_frame: Literal["base", "target"] = "base",
        timeout: float | None = None,
        method: Literal["numeric", "analytic", "auto"] = "auto",
        scene: Scene | None = None,
        self_collision: bool = False,
        progress: bool | Callable[[int, int], object] | None = None,
    ) -> IKBatchResult: ...
    def ik_path(
        self,
        targets: npt.ArrayLike,
        *,
        q0: npt.ArrayLike | None = None,
        tol: float | None = None,
        max_iter: int = 100,
        restarts: int = 100,
        seed: int = 0,
        weights: npt.ArrayLike | None = None,
        mask: npt.ArrayLike | None = None,
        orientation_tol: float = 1e-9,
        step_tol: float = 1e-12,
        unreachable_patience: int = 0,
        mask_frame: Literal["base", "target"] = "base",
        timeout: float | None = None,
        method: Literal["numeric", "analytic", "auto"] = "auto",
        scene: Scene | None = None,
        self_collision: bool = False,
        jump_tol: float = 0.25,
        minimal_motion: bool = False,
        progress: bool | Callable[[int, int], object] | None = None,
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
    @property
    def method(self) -> str: ...
    @property
    def singular(self) -> bool: ...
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
    @property
    def method(self) -> tuple[str, ...]: ...
    @property
    def singular(self) -> npt.NDArray[np.bool_]: ...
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

#: ``(counts, base, best manipulability or None, total, removed)``; ``base`` is
#: the lattice index of voxel (0, 0, 0), ``removed`` the configurations left out
#: in collision.
_MapParts = tuple[npt.NDArray[Any], list[int], npt.NDArray[np.float64] | None, int, int]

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
        memory_limit: int = ...,
    ) -> Grid: ...
    @property
    def count(self) -> int: ...
    @property
    def shape(self) -> tuple[int, ...]: ...
    @property
    def dof(self) -> int: ...
    @property
    def axes(self) -> list[_F]: ...
    def positions(
        self,
        start: int | None = None,
        stop: int | None = None,
        *,
        frames: bool = False,
        progress: Callable[[int, int], object] | None = None,
    ) -> _F: ...
    def collision_free(
        self,
        arm: Arm,
        scene: Scene | None = None,
        *,
        self_collision: bool = False,
        start: int | None = None,
        stop: int | None = None,
        progress: Callable[[int, int], object] | None = None,
    ) -> npt.NDArray[np.bool_]: ...
    def bounds_estimate(self) -> tuple[_F, _F]: ...

def grid_shape(
    arm: Arm, step: npt.ArrayLike, *, include_upper: bool = False, degrees: bool = False
) -> tuple[int, ...]: ...
def reach_grid(
    grid: Grid,
    voxel: float,
    *,
    manipulability: bool = False,
    memory_limit: int = ...,
    progress: Callable[[int, int], object] | None = None,
    arm: Arm | None = None,
    scene: Scene | None = None,
    self_collision: bool = False,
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
    scene: Scene | None = None,
    self_collision: bool = False,
) -> _MapParts: ...
def sample_configs(arm: Arm, start: int, stop: int, *, seed: int | None = None) -> _F: ...

@final
class LinkShape:
    """One visual or collision shape of an arm link: immutable."""

    def __new__(
        cls,
        *,
        link: str,
        frame: int,
        origin: npt.ArrayLike,
        kind: str,
        size: npt.ArrayLike | None = None,
        radius: float | None = None,
        length: float | None = None,
        filename: str | None = None,
        scale: npt.ArrayLike | None = None,
        rgba: npt.ArrayLike | None = None,
        name: str | None = None,
    ) -> LinkShape: ...
    @property
    def link(self) -> str: ...
    @property
    def frame(self) -> int: ...
    @property
    def origin(self) -> _F: ...
    @property
    def kind(self) -> str: ...
    @property
    def size(self) -> _F | None: ...
    @property
    def radius(self) -> float | None: ...
    @property
    def length(self) -> float | None: ...
    @property
    def filename(self) -> str | None: ...
    @property
    def scale(self) -> _F | None: ...
    @property
    def rgba(self) -> tuple[float, float, float, float] | None: ...
    @property
    def name(self) -> str | None: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

def read_urdf_arm(
    xml: str,
    *,
    base_link: str | None = None,
    tip_link: str | None = None,
    folder: str | None = None,
    package_dirs: Sequence[str] | None = None,
    srdf: str | None = None,
    group: str | None = None,
) -> dict[str, Any]: ...

# --- capability maps and range pieces (rust/src/py/capability.rs) ---

def fibonacci_directions(n: int) -> _F: ...
def nearest_directions(
    directions: npt.ArrayLike, vectors: npt.ArrayLike
) -> npt.NDArray[np.int64]: ...
def grid_frame(grid: Grid, voxel: float) -> tuple[list[int], list[int]]: ...
def arm_frame(arm: Arm, voxel: float) -> tuple[list[int], list[int]]: ...
def reach_grid_range(
    grid: Grid,
    voxel: float,
    start: int,
    stop: int,
    *,
    manipulability: bool = False,
    memory_limit: int = ...,
) -> _MapParts: ...
def reach_samples_range(
    arm: Arm,
    voxel: float,
    start: int,
    stop: int,
    *,
    seed: int = 0,
    manipulability: bool = False,
    memory_limit: int = ...,
) -> _MapParts: ...

@final
class CapabilityAccumulator:
    """Capability bits over a fixed voxel box, filled range by range."""

    def __new__(
        cls,
        base: Sequence[int],
        dims: Sequence[int],
        voxel: float,
        directions: npt.ArrayLike,
        *,
        approach_axis: str = "z",
        per_thread: bool = True,
        memory_limit: int = ...,
    ) -> CapabilityAccumulator: ...
    @property
    def total(self) -> int: ...
    @property
    def removed(self) -> int: ...
    def set_filter(
        self, arm: Arm, scene: Scene | None = None, *, self_collision: bool = False
    ) -> None: ...
    def add_grid(self, grid: Grid, start: int, stop: int) -> None: ...
    def add_samples(self, arm: Arm, start: int, stop: int, *, seed: int = 0) -> None: ...
    def add_ik(
        self,
        arm: Arm,
        start: int,
        stop: int,
        *,
        restarts: int | None = None,
        max_iter: int | None = None,
        tol: float | None = None,
        orientation_tol: float | None = None,
        seed: int | None = None,
        ik_method: str | None = None,
    ) -> None: ...
    def ik_row(
        self,
        arm: Arm,
        row: int,
        *,
        restarts: int | None = None,
        max_iter: int | None = None,
        tol: float | None = None,
        orientation_tol: float | None = None,
        seed: int | None = None,
        ik_method: str | None = None,
    ) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64], npt.NDArray[np.float64]]: ...
    def or_bits(self, bits: npt.NDArray[np.uint64], total: int) -> None: ...
    def finish(self) -> npt.NDArray[np.uint64]: ...
    def finish_cropped(self) -> tuple[npt.NDArray[np.uint64], list[int]]: ...

def check_ik_options(
    *,
    restarts: int | None = None,
    max_iter: int | None = None,
    tol: float | None = None,
    orientation_tol: float | None = None,
    seed: int | None = None,
    ik_method: str | None = None,
    arm: Arm | None = None,
) -> None: ...
def check_tasks(tasks: npt.ArrayLike) -> bool: ...
def time_optimal(
    q_knots: npt.ArrayLike,
    vmax: npt.ArrayLike,
    amax: npt.ArrayLike,
    lower: npt.ArrayLike | None = None,
    upper: npt.ArrayLike | None = None,
    *,
    per_segment: int | None = None,
    repair_rounds: int = 8,
    shape: str = "spline",
    progress: Callable[[int, int], object] | None = None,
    arm: Arm | None = None,
    tool_speed: float | None = None,
    tool_acceleration: float | None = None,
    tool_angular_speed: float | None = None,
) -> dict[str, Any]: ...
def ik_defaults(arm: Arm | None = None) -> dict[str, float | int]: ...
def _panic_for_tests(in_pool: bool) -> None:
    """Panics on the calling thread or inside a batch: the test suite checks that a
    caught panic is an ``InternalError``."""

@final
class Obstacle:
    """One static obstacle of a Scene: read-only."""

    @property
    def kind(self) -> str: ...
    @property
    def size(self) -> list[float]: ...
    @property
    def pose(self) -> _F: ...
    @property
    def points(self) -> _F: ...
    @property
    def faces(self) -> npt.NDArray[np.int64]: ...
    @property
    def source(self) -> str | None: ...
    @property
    def hull(self) -> bool | None: ...

@disjoint_base
class Scene:
    """Static obstacles in the world frame."""

    def __new__(cls) -> Scene: ...
    def add_box(self, size: npt.ArrayLike, pose: npt.ArrayLike | None = None) -> Scene: ...
    def add_sphere(self, radius: float, pose: npt.ArrayLike | None = None) -> Scene: ...
    def add_cylinder(
        self, radius: float, length: float, pose: npt.ArrayLike | None = None
    ) -> Scene: ...
    def add_capsule(
        self, radius: float, length: float, pose: npt.ArrayLike | None = None
    ) -> Scene: ...
    def add_halfspace(self, normal: npt.ArrayLike, offset: float) -> Scene: ...
    def add_mesh(
        self,
        path_or_vertices: Any,
        pose: npt.ArrayLike | None = None,
        *,
        faces: npt.ArrayLike | None = None,
        scale: npt.ArrayLike | None = None,
        hull: bool = True,
    ) -> Scene: ...
    def add_points(self, points: npt.ArrayLike, radius: float = 0.0) -> Scene: ...
    @property
    def obstacles(self) -> list[Obstacle]: ...
    def __len__(self) -> int: ...

@final
class Collider:
    """An arm's collision check in a scene."""

    def __new__(
        cls,
        arm: Arm,
        scene: Scene | None = None,
        *,
        self_collision: bool = True,
        meshes: str = "hull",
        disabled_pairs: Sequence[tuple[str, str]] | None = None,
    ) -> Collider: ...
    @property
    def pairs(self) -> list[tuple[str, str]]: ...
    @property
    def solid_count(self) -> int: ...
    def in_collision(self, q: npt.ArrayLike) -> bool | npt.NDArray[np.bool_]: ...
    def distance(self, q: npt.ArrayLike) -> tuple[Any, Any]: ...
    def self_contacts(self, q: npt.ArrayLike) -> npt.NDArray[np.bool_]: ...
