"""The paper's whole analysis in one call: what ``arm5dof paper`` runs.

:func:`run_paper` does, for the paper's arm (or any arm):

1. the workspace grid (section 2.2, Figure 2),
2. the spiral of eq. (6) (Figure 3),
3. IK along it, each solution seeding the next (eqs. (4)–(5), Figures 4 and 5),
4. stop-and-go cubic interpolation, eqs. (7)–(12) (Figure 6),
5. the FK check of the interpolated path against the desired one (Figure 7),
6. what the paper's conclusion asks for: IK knots inserted where the tool strays more
   than ``tolerance`` from the path, and time-scaled stop-and-go / quintic / C² spline
   trajectories under velocity and acceleration limits, compared,
7. collisions: the arm with capsule links beside a patient table (a floor and a
   table top, illustrative sizes: :func:`patient_table`): the fraction of the
   workspace grid the table removes, and whether the spiral's motion stays
   collision-free,

and returns a JSON-ready summary dict (also written as ``summary.json``).
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from arm5dof._errors import MemoryLimitError
from arm5dof._validate import check_int
from arm5dof.arm import Arm, paper_arm
from arm5dof.paths import spiral, spiral_curve
from arm5dof.plot._style import DPI
from arm5dof.trajectories import (
    cartesian_deviation,
    compare_trajectories,
    follow_path,
    smooth_spline,
    stop_and_go,
)
from arm5dof.trajectories.comparison import runnable_trajectories
from arm5dof.trajectories.jerk import JERK_STOP, JERK_THROUGH, ruckig_available

__all__ = ["run_paper", "default_limits", "format_summary", "FIGURES"]

#: File names written by :func:`run_paper`, in order.
FIGURES = (
    "fig2_workspace.png",
    "fig3_spiral.png",
    "fig4_joints.png",
    "fig5_ik_check.png",
    "fig6_interpolation.png",
    "fig7_tool_path.png",
    "profiles.png",
    "arm.png",
    "collisions.png",
)

#: Joint values within this distance of a limit count as inside (rad / length unit).
LIMIT_TOL = 1e-9

#: Bounds of the memory the analysis takes per spiral point and per interpolated
#: sample, bytes (with margin over what a run takes: the time-optimal grid, the
#: refinement and the figures grow with the points, the sampled curves with both).
BYTES_PER_POINT = 64 << 10
BYTES_PER_SAMPLE = 8 << 10

#: Why the jerk-limited rows are skipped without Ruckig, and how to get them.
JERK_SKIPPED = 'needs Ruckig: pip install "arm5dof[jerk]"'

#: The collision analysis's capsule links: radius, mm (illustrative; the links are
#: 10 and 8 mm long, so much thicker capsules would touch each other).
CAPSULE_RADIUS = 2.0
#: The patient table beside the paper's arm, in its base frame, mm (illustrative
#: sizes; the paper gives none): the floor, the half-space z <= FLOOR_Z ...
FLOOR_Z = -20.0
#: ... and the table top, a box of these full sides ...
TABLE_SIZE = (300.0, 100.0, 30.0)
#: ... centred here: at the rail's height, its near edge 185 mm from the base
#: along -y, where the fully extended rail reaches (the spiral stays within
#: 150 mm).
TABLE_CENTER = (0.0, -235.0, 0.0)
#: Why the collision analysis is skipped for an arm other than the paper's.
COLLISIONS_SKIPPED = "the patient table is sized for the paper's arm (mm); pass scene="


def patient_table() -> Any:
    """The scene of the collision analysis: a floor (:data:`FLOOR_Z`) and a table
    top (:data:`TABLE_SIZE` centred at :data:`TABLE_CENTER`), illustrative sizes in
    mm in the paper arm's base frame.

    Returns:
        An :class:`arm5dof.Scene`.
    """
    from arm5dof.collide import Scene

    return Scene().add_halfspace([0.0, 0.0, 1.0], FLOOR_Z).add_box(TABLE_SIZE, TABLE_CENTER)


def default_limits(arm: Arm) -> tuple[np.ndarray, np.ndarray]:
    """Illustrative velocity and acceleration limits used when none are given.

    Revolute joints: 1 rad/s and 2 rad/s^2; prismatic: 100 and 200 length units per
    s and s^2. The paper gives none; these only make the time-scaling comparison
    concrete.

    Args:
        arm: the arm (its joint kinds).

    Returns:
        ``(vmax, amax)``, two ``(n,)`` arrays.
    """
    rev = np.array([k == "R" for k in arm.kinds])
    return np.where(rev, 1.0, 100.0), np.where(rev, 2.0, 200.0)


def _violations(arm: Arm, q: np.ndarray) -> int:
    inside = np.asarray(arm.within_limits(q, tol=LIMIT_TOL))
    return int(np.count_nonzero(~inside))


def _workspace(arm: Arm, step: Any) -> Any:
    import arm5dof

    if step is None:
        return arm5dof.paper_grid(arm, frames=True)
    return arm5dof.workspace_grid(arm, step, frames=True)


@dataclass
class _Analysis:
    """Everything :func:`run_paper` computes, named, for the summary and the figures."""

    arm: Arm
    ws: Any
    path: Callable[[np.ndarray], np.ndarray]  # the spiral of eq. (6), s -> (len(s), 3)
    s: np.ndarray  # (n,) path parameter of every spiral point
    targets: np.ndarray  # (n, 3) the spiral points
    ik: Any  # IKPathResult along the spiral
    q: np.ndarray  # (n, dof) its joint values, the knots
    traj: Any  # the stop-and-go cubic of eqs. (7)-(12)
    fk_error: np.ndarray  # (n,) |FK(q) - target|
    deviation: np.ndarray  # (samples,) distance of the interpolated tool from the path
    tolerance: float | None  # of the refinement, length units
    plan: Any  # PathPlan with inserted knots, or None
    v_lim: np.ndarray
    a_lim: np.ndarray
    timed: dict[str, Any] = field(default_factory=dict)  # time-scaled trajectories by key
    collisions: dict[str, Any] | None = None  # the summary's "collisions" (step 7)
    collider: tuple[Any, Any] | None = None  # (arm with capsules, scene) of step 7


def run_paper(
    out: str | os.PathLike[str] | None = None,
    *,
    arm: Arm | None = None,
    n: int = 145,
    m: int = 5,
    workspace_step: Any = None,
    tolerance: float | None = 0.01,
    vmax: Any = None,
    amax: Any = None,
    dpi: int = DPI,
    gif: bool = False,
    progress: Callable[[str], None] | None = None,
    scene: Any = None,
    capsule_radius: float = CAPSULE_RADIUS,
) -> dict[str, Any]:
    """Runs the paper's analysis; writes the figures and ``summary.json`` into ``out``.

    Args:
        out: output directory (created); ``None``: compute only, write nothing.
        arm: the arm; default :func:`arm5dof.paper_arm`. The spiral's defaults are
            the paper's, so for another arm it may not be reachable (the summary says).
        n: number of spiral points (the paper's 145).
        m: samples per segment including both knots (the paper's 5).
        workspace_step: joint step of the workspace grid (rad / length unit, one
            number or one per joint); ``None``: the paper's 10 deg / 10 mm grid.
        tolerance: largest Cartesian deviation accepted when inserting IK knots,
            length units; ``None`` skips the refinement.
        vmax, amax: per-joint limits for the time-scaling comparison;
            ``None``: :func:`default_limits`.
        dpi: resolution of the PNG files, dots per inch.
        gif: also write ``arm.gif``, an animation of the arm along the path (slow).
        progress: called with the name of each step as it starts.
        scene: the obstacles of the collision analysis (an :class:`arm5dof.Scene`
            in the arm's base frame); ``None``: :func:`patient_table` for the
            paper's arm, no analysis for another arm (the summary says why).
        capsule_radius: the radius of the capsule links given to an arm
            without collision shapes, length units.

    Returns:
        The summary: point counts, IK errors, limit violations, Cartesian deviation
        before and after refinement, execution times, timings per step (s), files.
        Without Ruckig the two jerk-limited trajectories are rows with a ``skipped``
        reason (and the install hint) instead of figures. ``collisions``: the
        table's sizes, the workspace fraction it removes and whether the spiral
        stays free (or ``skipped``).
    """
    if scene is None and arm is None:
        scene = patient_table()
    arm = paper_arm() if arm is None else arm
    _check_memory(n, m)
    timings: dict[str, float] = {}
    t_all = time.perf_counter()
    step = _stepper(timings, progress)
    r = _analyse(arm, n, m, workspace_step, tolerance, *_limits(arm, vmax, amax), step)
    with step("time scaling", "time_scaling"):
        rows = _time_scaling(r, m)
    with step("collisions", "collisions"):
        _collisions(r, scene, capsule_radius, workspace_step)
    files: list[str] = []
    if out is not None:
        with step("figures", "figures"):
            files = _write_figures(os.fspath(out), r, dpi=dpi, gif=gif)
    timings["total"] = time.perf_counter() - t_all
    summary = _summary(r, m, rows, timings, files)
    if out is not None:
        path = os.path.join(os.fspath(out), "summary.json")
        with open(path, "w", encoding="utf-8") as fh:
            json.dump(summary, fh, indent=2, allow_nan=False, default=_json_default)
            fh.write("\n")
        summary["files"].append(path)
    return summary


def _check_memory(n: int, m: int) -> None:
    """Refuses, before any work, ``n`` and ``m`` whose analysis cannot fit the memory
    budget (``arm5dof paper --n 1000000000000`` asked numpy for 7.28 TiB)."""
    from arm5dof.workspace import memory_budget

    n, m = check_int("n", n, 2), check_int("m", m, 2)
    need = n * BYTES_PER_POINT + (n - 1) * (m - 1) * BYTES_PER_SAMPLE
    budget = memory_budget()
    if need > budget:
        raise MemoryLimitError(
            f"n={n:,}, m={m}: the analysis of {n:,} spiral points needs about "
            f"{need / 2**30:,.1f} GiB, over the memory budget of {budget / 2**30:.1f} GiB; "
            "use fewer points (n) or samples per segment (m)"
        )


def _limits(arm: Arm, vmax: Any, amax: Any) -> tuple[np.ndarray, np.ndarray]:
    """``vmax``, ``amax`` broadcast to one per joint; :func:`default_limits` for ``None``."""
    limits = []
    for given, default in zip((vmax, amax), default_limits(arm)):
        limits.append(
            default
            if given is None
            else np.broadcast_to(np.asarray(given, dtype=float), (arm.dof,)).copy()
        )
    return limits[0], limits[1]


def _stepper(
    timings: dict[str, float], progress: Callable[[str], None] | None
) -> Callable[[str, str], Any]:
    """``with step(name, key):`` reports ``name`` to ``progress`` and times the block
    into ``timings[key]``."""

    @contextmanager
    def step(name: str, key: str) -> Iterator[None]:
        if progress is not None:
            progress(name)
        t0 = time.perf_counter()
        yield
        timings[key] = time.perf_counter() - t0

    return step


def _analyse(
    arm: Arm,
    n: int,
    m: int,
    workspace_step: Any,
    tolerance: float | None,
    v_lim: np.ndarray,
    a_lim: np.ndarray,
    step: Callable[[str, str], Any],
) -> _Analysis:
    """Steps 1-6 of the module docstring (all but the time scaling and figures)."""
    with step("workspace", "workspace"):
        ws = _workspace(arm, workspace_step)
    with step("spiral", "spiral"):
        f = spiral_curve()
        s = np.linspace(0.0, 2.0, n)
        targets = spiral(n)
    with step("ik", "ik"):
        ik = arm.ik_path(targets, q0=arm.qmid)
        q = np.asarray(ik.q, dtype=float)
    with step("interpolation", "interpolation"):
        traj = stop_and_go(q, m=m)
    with step("fk check", "fk_check"):
        fk_err = np.linalg.norm(np.asarray(arm.position(q)) - targets, axis=1)
        dev = cartesian_deviation(arm, traj, f, s)
    plan = None
    if tolerance is not None:
        with step("refine", "refine"):
            plan = follow_path(arm, f, s, m=m, tolerance=tolerance, ik=ik)
    return _Analysis(
        arm, ws, f, s, targets, ik, q, traj, fk_err, dev, tolerance, plan, v_lim, a_lim
    )


def _time_scaling(r: _Analysis, m: int) -> list[dict[str, Any]]:
    """Time-scaled trajectories through the knots (kept in ``r.timed``), compared."""
    v, a = r.v_lim, r.a_lim
    r.timed = {
        "cubic": stop_and_go(r.q, m=m, vmax=v, amax=a),
        "quintic": stop_and_go(r.q, m=m, vmax=v, amax=a, profile="quintic"),
        "spline": smooth_spline(r.q, m=m, vmax=v, amax=a),
    }
    for k, tr in enumerate(runnable_trajectories(r.q, vmax=v, amax=a, arm=r.arm, m=m)):
        r.timed[f"runnable{k}"] = tr
    rows = compare_trajectories(*r.timed.values())
    for row, tr in zip(rows, r.timed.values()):
        row["limit_violations"] = _violations(r.arm, tr.q)
        row["max_deviation"] = float(cartesian_deviation(r.arm, tr, r.path, r.s).max())
    if not ruckig_available():  # the rows are there, saying why they are empty
        rows += [{"kind": kind, "skipped": JERK_SKIPPED} for kind in (JERK_STOP, JERK_THROUGH)]
    return rows


def _summary(
    r: _Analysis,
    m: int,
    rows: list[dict[str, Any]],
    timings: dict[str, float],
    files: list[str],
) -> dict[str, Any]:
    arm, q, traj, dev = r.arm, r.q, r.traj, r.deviation
    ik_err = np.asarray(r.ik.position_error, dtype=float)
    lo, hi = (np.asarray(b, dtype=float) for b in r.ws.bounds())
    return {
        "arm": {
            "name": arm.name,
            "dof": arm.dof,
            "kinds": arm.kinds,
            "length_unit": arm.length_unit or "length unit",
        },
        "workspace": {
            "configurations": int(r.ws.count),
            "bounds_min": lo.tolist(),
            "bounds_max": hi.tolist(),
        },
        "path": {"points": int(len(r.targets)), "turns": 2.0, "t_range": [0.0, 2.0]},
        "ik": {
            "points": int(q.shape[0]),
            "success": int(np.count_nonzero(r.ik.success)),
            "max_error": float(ik_err.max()),
            "mean_error": float(ik_err.mean()),
            "max_fk_error": float(r.fk_error.max()),
            "jumps": int(np.count_nonzero(r.ik.jump)),
            "max_joint_step": np.abs(np.diff(q, axis=0)).max(axis=0).tolist(),
            "limit_violations": _violations(arm, q),
        },
        "interpolation": {
            "kind": traj.kind,
            "m": int(m),
            "samples": int(traj.t.size),
            "limit_violations": _violations(arm, traj.q),
            "max_deviation": float(dev.max()),
            "mean_deviation": float(dev.mean()),
        },
        "refined": None if r.plan is None else _refined(arm, r.plan, r.tolerance),
        "time_scaling": {
            "vmax": r.v_lim.tolist(),
            "amax": r.a_lim.tolist(),
            "note": "revolute: rad/s, rad/s^2; prismatic: length unit/s, /s^2",
            "trajectories": rows,
        },
        "collisions": r.collisions or {"skipped": COLLISIONS_SKIPPED},
        "timings_s": timings,
        "files": files,
    }


def _collisions(r: _Analysis, scene: Any, radius: float, workspace_step: Any) -> None:
    """Step 7 into ``r.collisions``: the workspace grid's configurations the
    scene removes (the grid of step 1) and the spiral's stop-and-go motion
    checked densely (:meth:`arm5dof.Trajectory.check_collisions`), the links
    against the scene and each other."""
    if scene is None:
        return
    arm = r.arm if r.arm.collisions else r.arm.with_collision(radius=radius)
    step = workspace_step
    if step is None:
        step = [10.0 if k == "P" else np.radians(10.0) for k in arm.kinds]
    import arm5dof

    ws = arm5dof.workspace_grid(arm, step, scene=scene)
    check = r.traj.check_collisions(arm, scene, self_collision=True)
    knots = np.asarray(arm.in_collision(r.q, scene, self_collision=True))
    r.collider = (arm, scene)
    r.collisions = {
        "capsule_radius": None if r.arm.collisions else radius,
        "scene": [_obstacle(o) for o in scene.obstacles],
        "note": "illustrative sizes (the paper gives none), the arm's base frame",
        "workspace_configurations": int(ws.count),
        "workspace_removed": int(ws.removed_in_collision),
        "workspace_removed_fraction": 1.0 - ws.collision_free_fraction,
        "spiral_collision_free": not check.collides,
        "spiral_instants_checked": int(check.checked),
        "spiral_first_collision_s": check.time,
        "spiral_pair": None if check.pair is None else list(check.pair),
        "knots_in_collision": int(np.count_nonzero(knots)),
    }


def _obstacle(o: Any) -> dict[str, Any]:
    """An obstacle of the summary: its kind, sizes and position."""
    if o.kind == "halfspace":
        return {"kind": o.kind, "normal": list(o.size[:3]), "offset": o.size[3]}
    return {"kind": o.kind, "size": list(o.size), "at": np.asarray(o.pose)[:3, 3].tolist()}


def _refined(arm: Arm, plan: Any, tolerance: Any) -> dict[str, Any]:
    return {
        "tolerance": tolerance,
        "knots": int(plan.s_knots.size),
        "inserted": plan.inserted,
        "rounds": plan.rounds,
        "max_deviation_before": plan.max_deviation_before,
        "max_deviation_after": plan.max_deviation_after,
        "ik_success": int(np.count_nonzero(plan.success)),
        "limit_violations": _violations(arm, plan.trajectory.q),
    }


def _sample_parameters(traj: Any, s_knots: np.ndarray) -> np.ndarray:
    """Path parameter of every sample: linear in time between the knots' parameters."""
    return np.interp(traj.t, traj.t_knots, s_knots)


def _json_default(x: Any) -> Any:
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")


def _tool_path(P: Any, r: _Analysis) -> Any:
    """Figure 7, with the refined plan's deviation as a second curve."""
    others = []
    plan = r.plan
    if plan is not None:
        unit = r.arm.length_unit or "length unit"
        label = (
            f"{plan.s_knots.size} knots (tol {r.tolerance:g}): max "
            f"{plan.max_deviation_after:.3g} {unit}"
        )
        others.append((label, _sample_parameters(plan.trajectory, plan.s_knots), plan.deviation))
    return P.tool_trajectory(
        r.arm,
        r.traj,
        r.path(np.linspace(0.0, 2.0, 1441)),
        deviation=r.deviation,
        s=_sample_parameters(r.traj, r.s),
        s_label="spiral parameter t of eq. (6) [turns]",
        others=others,
        title="Figure 7: resulting tool trajectory",
    )


def _arm_pose(P: Any, r: _Analysis) -> Any:
    picks = (0, len(r.q) // 4, len(r.q) // 2)
    return P.arm_pose(
        r.arm, r.q[list(picks)], path=r.targets, labels=[f"path point {k + 1}" for k in picks]
    )


#: How each file of :data:`FIGURES` is drawn from the analysis (``P`` is arm5dof.plot).
_DRAW: dict[str, Callable[[Any, _Analysis], Any]] = {
    "fig2_workspace.png": lambda P, r: P.workspace(
        r.ws,
        title=f"Figure 2: workspace, {r.ws.count:,} configurations of {r.arm.name or 'the arm'}",
    ),
    "fig3_spiral.png": lambda P, r: P.desired_path(r.targets, unit=r.arm.length_unit),
    "fig4_joints.png": lambda P, r: P.joint_solutions(r.arm, r.q),
    "fig5_ik_check.png": lambda P, r: P.ik_check(r.arm, r.q, r.targets),
    "fig6_interpolation.png": lambda P, r: P.interpolation(r.arm, r.traj),
    "fig7_tool_path.png": _tool_path,
    "profiles.png": lambda P, r: P.joint_profiles(
        r.arm, *(tr for k, tr in r.timed.items() if k != "quintic"), vmax=r.v_lim, amax=r.a_lim
    ),
    "arm.png": _arm_pose,
    "collisions.png": lambda P, r: _collision_figure(P, r),
}


def _collision_figure(P: Any, r: _Analysis) -> Any:
    """The arm's capsules beside the table at the spiral's first point, links in
    contact in red."""
    assert r.collider is not None
    arm, scene = r.collider
    c = r.collisions or {}
    removed = c.get("workspace_removed_fraction", 0.0)
    free = "stays collision-free" if c.get("spiral_collision_free") else "collides"
    return P.collision_scene(
        arm,
        r.q[0],
        scene,
        title=f"the table removes {removed:.1%} of the workspace grid; the spiral {free}",
    )


def _write_figures(out: str, r: _Analysis, *, dpi: int, gif: bool) -> list[str]:
    import arm5dof.plot as P
    from arm5dof.plot._style import release

    os.makedirs(out, exist_ok=True)
    files = []
    for name in FIGURES:
        if name == "collisions.png" and r.collider is None:
            continue
        p = os.path.join(out, name)
        fig = _DRAW[name](P, r)
        fig.savefig(p, dpi=dpi)
        release(fig)
        files.append(p)
    if gif:
        p = os.path.join(out, "arm.gif")
        release(P.animate(r.arm, r.traj.q, p, path=r.targets))
        files.append(p)
    return files


def format_summary(summary: dict[str, Any]) -> str:
    """A short human-readable table of a :func:`run_paper` summary.

    Args:
        summary: the dict :func:`run_paper` returns.
    """
    u = summary["arm"]["length_unit"]
    ik = summary["ik"]
    it = summary["interpolation"]
    rows = [
        ("workspace configurations", f"{summary['workspace']['configurations']}"),
        ("spiral points", f"{summary['path']['points']}"),
        ("IK solved", f"{ik['success']} / {ik['points']} ({ik.get('jumps', 0)} branch jumps)"),
        ("IK error max / mean", f"{ik['max_error']:.3g} / {ik['mean_error']:.3g} {u}"),
        (
            "limit violations (knots, samples)",
            f"{ik['limit_violations']}, {it['limit_violations']}",
        ),
        (f"interpolated samples (m = {it['m']})", f"{it['samples']}"),
        ("max deviation of interpolated path", f"{it['max_deviation']:.3g} {u}"),
    ]
    c = summary.get("collisions") or {}
    if "workspace_removed_fraction" in c:
        free = "collision-free" if c["spiral_collision_free"] else "collides"
        rows.append(
            (
                "workspace removed by the table",
                f"{c['workspace_removed_fraction']:.1%} "
                f"({c['workspace_removed']:,} of {c['workspace_configurations']:,})",
            )
        )
        rows.append(("spiral motion beside the table", free))
    r = summary.get("refined")
    if r:
        rows.append(
            (
                f"after inserting {r['inserted']} knots (tol {r['tolerance']:g})",
                f"{r['max_deviation_after']:.3g} {u} ({r['knots']} knots)",
            )
        )
    for t in summary["time_scaling"]["trajectories"]:
        if "skipped" in t:
            rows.append((f"execution time, {t['kind']}", f"skipped: {t['skipped']}"))
            continue
        note = (
            f" ({t['limit_violations']} samples outside the joint limits)"
            if t.get("limit_violations")
            else ""
        )
        dev = f", {t['max_deviation']:.2g} {u} off the path" if "max_deviation" in t else ""
        rows.append((f"execution time, {t['kind']}", f"{t['duration']:.3g} s{dev}{note}"))
    tm = summary["timings_s"]
    rows.append(
        (
            "time per step",
            ", ".join(f"{k} {v:.2f}" for k, v in tm.items() if k != "total") + " s",
        )
    )
    rows.append(("total time", f"{tm['total']:.2f} s"))
    w = max(len(a) for a, _ in rows)
    lines = [f"{a:<{w}}  {b}" for a, b in rows]
    return "\n".join(lines)
