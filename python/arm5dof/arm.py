"""The arm model: :class:`Arm` and the paper's arm, :func:`paper_arm`."""

from __future__ import annotations

import copyreg
import math
import os
import sys
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, Union

from arm5dof import _arm_io, _core
from arm5dof._errors import ArmDefinitionError, InputTypeError
from arm5dof._validate import check_bool

if TYPE_CHECKING:
    from arm5dof.symbolic import SymbolicKinematics

if sys.version_info >= (3, 11):
    pass
else:  # pragma: no cover - exercised on Python < 3.11 only
    pass

__all__ = ["Arm", "paper_arm", "PAPER_DH_ROWS", "PAPER_QLIM", "PAPER_QMAX_DEG"]

Row = Sequence[Union[str, float]]

#: Table 1 of the paper: (kind, theta [deg], d [mm], a [mm], alpha [deg]) (the
#: core's one copy, ``rust/src/dh.rs``).
PAPER_DH_ROWS: tuple[tuple[str, float, float, float, float], ...] = _core.PAPER_DH_ROWS
#: Eq. (1) of the paper as printed: q_max in degrees (revolute) and millimetres
#: (prismatic), for the paper's table; every computation takes radians
#: (:data:`PAPER_QLIM`).
PAPER_QMAX_DEG: tuple[float, ...] = _core.PAPER_QMAX
#: The joint limits of the paper's arm, ``(lower, upper)`` (shape (2, 5), as
#: Robotics Toolbox's ``qlim``): eq. (1), ``0 <= q <= q_max``, in radians (revolute)
#: and millimetres (prismatic), as :func:`paper_arm` takes them.
PAPER_QLIM: tuple[tuple[float, ...], tuple[float, ...]] = (
    (0.0,) * len(PAPER_QMAX_DEG),
    tuple(math.radians(v) if row[0] == "R" else v for row, v in zip(PAPER_DH_ROWS, PAPER_QMAX_DEG)),
)


class Arm(_core.Arm):
    """A serial chain of revolute (R) and prismatic (P) joints.

    Described by a DH table (:meth:`from_dh`) or by general joints — a constant
    transform, then a motion about or along a unit axis — read from URDF
    (:meth:`from_urdf`) or given directly (:meth:`from_joints`); mounted at
    :attr:`base` (world <- chain base) with a :attr:`tool` (flange -> tool point),
    both identity by default and included in every result (FK, frames, Jacobian,
    IK, workspace, plots).

    Joint values are radians (R) and the arm's length unit (P). Arms are immutable
    and safe to share between threads; they compare equal when their description,
    limits, base, tool, names and unit are equal, and they pickle.
    """

    __slots__ = ()

    @classmethod
    def from_dh(
        cls,
        rows: Sequence[Row],
        *,
        lower: Any = None,
        upper: Any = None,
        modified: bool = False,
        degrees: bool = False,
        name: str = "",
        length_unit: str = "",
        base: Any = None,
        tool: Any = None,
    ) -> Arm:
        """Builds an arm from a DH table.

        Args:
            rows: one ``(kind, theta, d, a, alpha)`` per joint. ``kind`` is ``"R"``
                (the joint variable adds to ``theta``) or ``"P"`` (it adds to ``d``);
                ``theta`` and ``d`` are the constant offsets. The paper's row 10 is
                ``("P", 90, 0, 0, 0)`` with ``degrees=True``.
            lower, upper: joint limits, shape (n,); ``None`` means unbounded
                (``-inf``/``+inf``). Radians (R) or length units (P).
            modified: use the modified (Craig) convention
                ``Rx(alpha) Tx(a) Rz(theta) Tz(d)`` instead of the standard
                ``Rz(theta) Tz(d) Tx(a) Rx(alpha)``.
            degrees: ``theta``, ``alpha`` and the revolute limits are given in degrees
                (they are stored in radians). Lengths are never converted.
            name: free text shown in ``repr`` and plots.
            length_unit: unit of every length, e.g. ``"mm"``; used in plot labels.
            base, tool: 4x4 rigid transforms (identity when ``None``): world <-
                chain base, and last DH frame -> tool point.

        Raises:
            ArmDefinitionError: no joints, a kind other than R/P, a row of the wrong
                length, a non-finite number, limits of the wrong length,
                ``lower > upper`` or both limits the same infinity, a base or tool
                that is not a rigid transform; the message names the row and field.
        """
        return cls(
            rows,
            lower=lower,
            upper=upper,
            modified=modified,
            degrees=degrees,
            name=name,
            length_unit=length_unit,
            base=base,
            tool=tool,
        )

    @classmethod
    def from_joints(
        cls,
        joints: Sequence[Mapping[str, Any]],
        *,
        tip: Any = None,
        base: Any = None,
        tool: Any = None,
        degrees: bool = False,
        name: str = "",
        length_unit: str = "",
    ) -> Arm:
        """Builds a general serial chain, the model :meth:`from_urdf` builds.

        Args:
            joints: one mapping per movable joint, base to tip, with keys
                ``kind`` (``"R"`` or ``"P"``), ``axis`` (the direction of motion in
                the joint's frame, normalised), the joint's frame relative to the
                previous one (or to the base) as ``origin`` (4x4) or ``xyz`` and
                ``rpy`` (URDF's fixed-axis roll-pitch-yaw, each default zero), and
                optionally ``lower``/``upper`` (default unbounded) and ``name``
                (default ``q1``, ``q2``, ...).
            tip: 4x4 constant transform from the last joint's frame to the flange.
            base, tool: 4x4 rigid transforms, as in :meth:`from_dh`.
            degrees: ``rpy`` and the revolute limits are in degrees.
            name, length_unit: as in :meth:`from_dh`.

        Raises:
            ArmDefinitionError: a missing or unknown key, a bad kind, an axis that
                is zero, an origin that is not a rigid transform, bad limits.
        """
        degrees = check_bool("degrees", degrees)
        specs, names = [], []
        lower: list[float] = []
        upper: list[float] = []
        for i, j in enumerate(joints):
            specs.append(_arm_io.joint_spec(i, j, degrees, {"lower", "upper", "name"}))
            lim = math.pi / 180.0 if degrees and str(j["kind"]).strip().upper() == "R" else 1.0
            for key, out, default in (("lower", lower, -math.inf), ("upper", upper, math.inf)):
                value = _arm_io.float_array(j.get(key, default), f"joints[{i}].{key}")
                if value.ndim != 0:
                    raise ArmDefinitionError(
                        f"joints[{i}].{key}: expected a number, got {value.tolist()}"
                    )
                out.append(float(value) * lim)
            joint_name = j.get("name", f"q{i + 1}")
            if not isinstance(joint_name, str):
                raise InputTypeError(
                    f"joints[{i}].name: expected a string, got {type(joint_name).__name__}"
                )
            names.append(joint_name)
        return cls(
            joints=specs,
            tip=tip,
            base=base,
            tool=tool,
            lower=lower,
            upper=upper,
            name=name,
            length_unit=length_unit,
            joint_names=names,
        )

    @classmethod
    def from_urdf(
        cls,
        source: str | os.PathLike[str],
        *,
        base_link: str | None = None,
        tip_link: str | None = None,
        base: Any = None,
        tool: Any = None,
        name: str | None = None,
        package_dirs: str | os.PathLike[str] | Sequence[str | os.PathLike[str]] | None = None,
        xacro_args: Mapping[str, Any] | None = None,
        srdf: str | os.PathLike[str] | None = None,
        group: str | None = None,
        collision: bool = False,
    ) -> Arm:
        """Reads the serial chain of a URDF (or xacro) robot description.

        Args:
            source: a path to a ``.urdf`` (or ``.urdf.xacro``, ``.xacro``) file, or
                the URDF XML text itself.
            base_link: the link the chain starts at (default: the root link).
            tip_link: the link it ends at (default: the single leaf below
                ``base_link``; with several leaves the error lists them).
            base, tool: 4x4 rigid transforms (world <- ``base_link``, and
                ``tip_link`` -> tool point); identity when ``None``.
            name: the arm's name (default: the URDF ``<robot name>``).
            package_dirs: folders holding ROS packages, where ``package://``
                mesh URIs (and xacro's ``$(find pkg)``) are looked up, as
                Pinocchio's ``package_dirs``; also searched: ``ROS_PACKAGE_PATH``
                and the file's own folder and its parents.
            xacro_args: xacro's ``name:=value`` arguments for a ``.xacro`` file,
                which is expanded with ``xacrodoc`` (the ``xacro`` extra).
            srdf: an SRDF file (or its text): its ``group_state`` elements become
                :attr:`named_configurations`, its ``disable_collisions`` pairs
                :attr:`disabled_collision_pairs`.
            group: an SRDF planning group that chooses the chain (its ``<chain>``,
                or the links its joints span), instead of ``base_link`` and
                ``tip_link``.
            collision: read the collision meshes now (as convex hulls, the
                default of :meth:`in_collision`), so that a missing or broken mesh
                is an error here rather than at the first collision query.

        Fixed joints fold into the constant transforms between movable joints;
        ``revolute`` and ``prismatic`` joints take their ``<limit>``,
        ``continuous`` joints are unbounded (``-inf``/``+inf``: IK and sampling
        treat them as angles, grids enumerate one turn). A missing ``<axis>`` is
        URDF's default ``(1, 0, 0)``. A ``<limit>`` without ``lower`` or
        ``upper`` takes 0 for it (unbounded from URDF 1.2, as urdfdom reads it);
        ``lower == upper`` is a locked joint; ``velocity`` and ``effort`` become
        :attr:`velocity_limits` and :attr:`effort_limits` (NaN where absent).
        Lengths are metres (:attr:`length_unit` ``"m"``); :attr:`joint_names` are
        the URDF joint names, :attr:`link_names` the base link and each joint's
        child link. Each link's ``<visual>`` and ``<collision>`` shapes are kept
        as data (:attr:`visuals`, :attr:`collisions`: mesh files are found, not
        loaded). Materials, textures, inertials, ``<gazebo>``, transmissions,
        comments and unknown elements are skipped, however deeply they nest.
        Text in UTF-8, UTF-16 or the encoding its XML declaration names, with or
        without a byte-order mark, is read.

        Raises:
            ArmDefinitionError: the file cannot be read, is unexpanded xacro or not
                URDF, its links and joints do not form a tree (duplicate link or
                joint names, a link with two parent joints, joints that form a
                loop), or the chain cannot be built (unknown links, several
                leaves, mimic, planar or floating joints on the chain, missing
                limits, malformed numbers), the SRDF or its group is unusable, or
                a xacro file without the ``xacro`` extra; the message names the
                file, the element and its line.
            InputTypeError: ``source`` is not a path or a string, or
                ``base_link``/``tip_link``/``name`` is not a string.
        """
        arm = _arm_io.arm_from_urdf(
            cls,
            source,
            base_link=base_link,
            tip_link=tip_link,
            base=base,
            tool=tool,
            name=name,
            package_dirs=package_dirs,
            xacro_args=xacro_args,
            srdf=srdf,
            group=group,
        )
        if check_bool("collision", collision):
            from arm5dof.collide import checker

            checker(arm)
        return arm

    @classmethod
    def from_mjcf(
        cls,
        source: str | os.PathLike[str],
        *,
        base_body: str | None = None,
        tip_body: str | None = None,
        tip_site: str | None = None,
        base: Any = None,
        tool: Any = None,
        name: str | None = None,
    ) -> Arm:
        """Reads the serial chain of a MuJoCo model (MJCF) with MuJoCo's compiler.

        Defaults classes, ``<include>``, ``compiler angle=`` and ``eulerseq`` are
        read as MuJoCo reads them (the ``mjcf`` extra installs ``mujoco``); the
        arm's ``q`` is MuJoCo's ``qpos`` of the chain's hinge and slide joints (see
        :mod:`arm5dof.mjcf`).

        Args:
            source: a path to an MJCF (``.xml``) file, the MJCF text, or a
                compiled ``mujoco.MjModel``.
            base_body: the body the chain starts at (default: the world body).
            tip_body: the body it ends at (default: the only leaf body below the
                base that a joint moves).
            tip_site: a site whose frame is the chain's tip (instead of
                ``tip_body``).
            base, tool: 4x4 rigid transforms (world <- ``base_body``, and the tip
                -> tool point); identity when ``None``.
            name: the arm's name (default: the model's ``<mujoco model>``).

        Raises:
            ArmDefinitionError: ``mujoco`` is missing, the model does not compile,
                unknown bodies or sites, a tip not below the base, several moving
                leaves and no tip, or a ball or free joint on the chain.
        """
        from arm5dof.mjcf import arm_from_mjcf

        return arm_from_mjcf(
            source,
            base_body=base_body,
            tip_body=tip_body,
            tip_site=tip_site,
            base=base,
            tool=tool,
            name=name,
            cls=cls,
        )

    def _rebuilt(self, **changes: Any) -> Arm:
        args, kwargs = self.__getnewargs_ex__()
        kwargs.update(changes)
        return type(self)(*args, **kwargs)

    def with_base(self, base: Any) -> Arm:
        """The same arm mounted at ``base``.

        Args:
            base: the base transform, 4x4 homogeneous (world <- chain base), length
                units.
        """
        return self._rebuilt(base=base)

    def with_tool(self, tool: Any) -> Arm:
        """The same arm with the tool ``tool``.

        Args:
            tool: the tool transform, 4x4 homogeneous (flange -> tool point), length
                units.
        """
        return self._rebuilt(tool=tool)

    def with_collision(
        self, shapes: Mapping[Any, Any] | None = None, *, radius: float | None = None
    ) -> Arm:
        """The same arm with collision shapes on its links (for DH and TOML arms).

        Args:
            shapes: per link (a name of :attr:`link_names` or a frame number, 0 the
                base): a radius (a capsule of that radius from the previous
                link frame's origin to this one's), a dict of
                :class:`LinkShape` fields (``kind``, ``size``/``radius``/``length``,
                ``origin``), or a :class:`LinkShape`.
            radius: a capsule of this radius on every link (length units); entries
                of ``shapes`` replace it for their links.

        A capsule lies on the frame in which its segment does not move with its
        joint; a prismatic joint's capsule is the sliding part, its whole stroke
        back from its frame's origin. A link of zero length has no capsule.
        Capsules that meet at a joint in every configuration are added to
        :attr:`disabled_collision_pairs` (reason ``"Adjacent"``).

        Raises:
            InputError: an unknown link, a radius that is not > 0, or neither
                argument given.
        """
        from arm5dof.collide import with_collision

        return with_collision(self, shapes, radius=radius)

    def in_collision(
        self, q: Any, scene: Any = None, *, self_collision: bool = True, meshes: str = "hull"
    ) -> Any:
        """Whether configuration ``q`` puts the arm in contact with itself or ``scene``.

        Args:
            q: joint values, shape (n,) or (N, n), radians / length units.
            scene: an :class:`arm5dof.Scene` of obstacles (world frame, length
                units), or ``None``.
            self_collision: check the links against each other (adjacent links,
                links on one frame and :attr:`disabled_collision_pairs` never).
            meshes: ``"hull"`` (meshes as convex hulls) or ``"as_given"``.

        Returns:
            A bool for one configuration, a bool array (N,) for a batch (computed
            on every core, equal to single calls).

        Raises:
            InputError: ``q`` of the wrong shape or not finite; an unknown
                ``meshes``.
            ArmDefinitionError: a collision shape that cannot be built (a missing
                or unreadable mesh, a shape without volume); the message names it.
        """
        from arm5dof.collide import in_collision

        return in_collision(self, q, scene, self_collision=self_collision, meshes=meshes)

    def collision_distance(
        self, q: Any, scene: Any = None, *, self_collision: bool = True, meshes: str = "hull"
    ) -> Any:
        """The signed distance of the closest pair at ``q`` and which pair it is.

        Args:
            q, scene, self_collision, meshes: as for :meth:`in_collision`.

        Returns:
            ``(distance, (part, part))`` for one configuration: the distance in
            length units (negative: the depth of an overlap of convex solids; 0
            for overlaps of meshes used as given), the parts named by link
            name or ``"scene[k]"`` for obstacle ``k`` (``(inf, None)`` when no
            pair is checked); for a batch ``(distances (N,), list of pairs)``.
        """
        from arm5dof.collide import collision_distance

        return collision_distance(self, q, scene, self_collision=self_collision, meshes=meshes)

    def collision_matrix(
        self, *, samples: int = 10_000, seed: int = 0, meshes: str = "hull"
    ) -> Any:
        """Link pairs always or never in contact over random configurations.

        MoveIt Setup Assistant's method: ``samples`` configurations drawn
        uniformly within the joint limits (unbounded joints over one turn); a pair
        in contact in at least 95 % of them is "always" in contact (to disable),
        one never in contact "never" (a candidate to disable, at the risk of the
        configurations not drawn).

        Args:
            samples: the number of configurations to check.
            seed: the seed of the random configurations (numpy's default_rng).
            meshes: ``"hull"`` or ``"as_given"``, as for :meth:`in_collision`.

        Returns:
            :class:`arm5dof.collide.CollisionMatrix` (``samples``, ``pairs``,
            ``counts``, ``always``, ``never``).
        """
        from arm5dof.collide import collision_matrix

        return collision_matrix(self, samples=samples, seed=seed, meshes=meshes)

    @classmethod
    def from_toml(cls, path: str | os.PathLike[str]) -> Arm:
        """Reads an arm from a TOML file.

        Args:
            path: the ``.toml`` file.

        A DH arm holds the same description as :meth:`from_dh`::

            name = "paper arm"
            convention = "standard"     # or "modified"
            angle_unit = "deg"          # or "rad" (default): theta, alpha, rpy, limits
            length_unit = "mm"          # free text, used in labels
            rows = [                    # kind, theta, d, a, alpha
              ["R", 0, 0, 0, 90],
              ["P", 90, 0, 0, 0],
            ]
            lower = [0, 0]              # optional; omitted = unbounded
            upper = [60, 200]
            base = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]  # optional
            tool = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 50], [0, 0, 0, 1]]  # optional
            velocity_limits = [60, 50, 60, 90, 120]  # optional; deg/s or rad/s (angle_unit), unit/s
            effort_limits = [10, 100, 5, 5, 2]       # optional; N m, N; nan: not known

        A general chain (:meth:`from_joints`) has ``[[joints]]`` tables instead of
        ``rows``, each with ``kind``, ``axis`` and ``origin`` (4x4) or ``xyz`` /
        ``rpy``, plus an optional ``tip`` (4x4) and ``joint_names``.
        :meth:`to_toml` writes radians with every digit, so a file it wrote
        reads back to an equal arm, bit for bit.

        Raises:
            ArmDefinitionError: the file is missing, not UTF-8 TOML, or describes
                no valid arm; the message names the file and the key.
        """
        return _arm_io.arm_from_toml(cls, path)

    def to_toml(self) -> str:
        """The arm as TOML text that :meth:`from_toml` reads back to an equal arm.

        Every number is written exactly (radians, shortest round-trip ``repr``).
        """
        return _arm_io.to_toml(self)

    def __reduce__(self) -> tuple[Any, ...]:
        # The constructor's arguments for every pickle protocol (0 and 1 too, which
        # would otherwise call ``__new__`` with the object itself).
        args, kwargs = self.__getnewargs_ex__()
        return (copyreg.__newobj_ex__, (type(self), args, kwargs))  # type: ignore[attr-defined]

    def symbolic(self, *, names: Sequence[str] | None = None) -> SymbolicKinematics:
        """The A_i and T_i matrices as sympy expressions in the joint symbols.

        As the paper's MATLAB code prints them. Needs the ``symbolic`` extra (sympy).
        See :func:`arm5dof.symbolic.symbolic_kinematics`.

        Args:
            names: the joint symbol names, one per joint; default ``q1 ... qn``.
        """
        from arm5dof.symbolic import symbolic_kinematics

        return symbolic_kinematics(self, names=names)


def paper_arm() -> Arm:
    """The paper's 5-DOF medical arm (``RPRRR``): Table 1 with the limits of eq. (1).

    Millimetres and radians: ``0 <= q <= [60 deg, 200 mm, 60 deg, 45 deg, 30 deg]``.
    At ``q = 0`` the tool is at (0, 0, 18) mm.
    """
    return Arm.from_dh(
        PAPER_DH_ROWS,
        lower=[0.0] * 5,
        upper=list(PAPER_QMAX_DEG),
        degrees=True,
        name="5-DOF medical arm (paper)",
        length_unit="mm",
    )


def __getattr__(name: str) -> Any:
    """The old name ``PAPER_QMAX`` (degrees), with a :class:`DeprecationWarning`."""
    if name == "PAPER_QMAX":
        from arm5dof._deprecated import warn

        warn(
            "arm5dof.arm.PAPER_QMAX (degrees)",
            "arm5dof.PAPER_QMAX_DEG for the paper's degrees, or arm5dof.PAPER_QLIM[1] in radians",
        )
        return PAPER_QMAX_DEG
    raise AttributeError(f"module 'arm5dof.arm' has no attribute {name!r}")
