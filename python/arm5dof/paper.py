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

and returns a JSON-ready summary dict (also written as ``summary.json``).
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np

from arm5dof.arm import Arm, paper_arm
from arm5dof.interpolate import (
    cartesian_deviation,
    compare,
    follow_path,
    smooth_spline,
    stop_and_go,
)
from arm5dof.paths import spiral, spiral_curve
from arm5dof.timing import runnable_trajectories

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
)

#: Joint values within this distance of a limit count as inside (rad / length unit).
LIMIT_TOL = 1e-9


def default_limits(arm: Arm) -> tuple[np.ndarray, np.ndarray]:
    """Illustrative velocity and acceleration limits used when none are given.

    Revolute joints: 1 rad/s and 2 rad/s^2; prismatic: 100 and 200 length units per
    s and s^2. The paper gives none; these only make the time-scaling comparison
    concrete.
    """
    rev = np.array([k == "R" for k in arm.kinds])
    return np.where(rev, 1.0, 100.0), np.where(rev, 2.0, 200.0)


def _violations(arm: Arm, q: np.ndarray) -> int:
    inside = np.asarray(arm.within_limits(q, tol=LIMIT_TOL))
    return int(np.count_nonzero(~inside))


@contextmanager
def _timed(timings: dict[str, float], name: str) -> Iterator[None]:
    t0 = time.perf_counter()
    yield
    timings[name] = time.perf_counter() - t0


def _workspace(arm: Arm, step: Any) -> Any:
    import arm5dof

    if step is None:
        return arm5dof.paper_grid(arm, frames=True)
    return arm5dof.workspace_grid(arm, step, frames=True)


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
    dpi: int = 100,
    gif: bool = False,
    progress: Callable[[str], None] | None = None,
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
        dpi: resolution of the PNG files.
        gif: also write ``arm.gif``, an animation of the arm along the path (slow).
        progress: called with the name of each step as it starts.

    Returns:
        The summary: point counts, IK errors, limit violations, Cartesian deviation
        before and after refinement, execution times, timings per step (s), files.
    """
    arm = paper_arm() if arm is None else arm
    unit = arm.length_unit or "length unit"
    timings: dict[str, float] = {}
    say = progress or (lambda _name: None)
    t_all = time.perf_counter()
    v_lim, a_lim = default_limits(arm)
    if vmax is not None:
        v_lim = np.broadcast_to(np.asarray(vmax, dtype=float), (arm.dof,)).copy()
    if amax is not None:
        a_lim = np.broadcast_to(np.asarray(amax, dtype=float), (arm.dof,)).copy()

    say("workspace")
    with _timed(timings, "workspace"):
        ws = _workspace(arm, workspace_step)
        lo, hi = (np.asarray(b, dtype=float) for b in ws.bounds())

    say("spiral")
    with _timed(timings, "spiral"):
        f = spiral_curve()
        s = np.linspace(0.0, 2.0, n)
        targets = spiral(n)

    say("ik")
    with _timed(timings, "ik"):
        ik = arm.ik_path(targets, q0=arm.qmid)
        q = np.asarray(ik.q, dtype=float)
        ik_err = np.asarray(ik.position_error, dtype=float)
        ik_ok = np.asarray(ik.success, dtype=bool)

    say("interpolation")
    with _timed(timings, "interpolation"):
        traj = stop_and_go(q, m=m)

    say("fk check")
    with _timed(timings, "fk_check"):
        fk_err = np.linalg.norm(np.asarray(arm.position(q)) - targets, axis=1)
        dev = cartesian_deviation(arm, traj, f, s)
        viol_knots = _violations(arm, q)
        viol_samples = _violations(arm, traj.q)

    refined: dict[str, Any] | None = None
    refined_curve: tuple[str, np.ndarray, np.ndarray] | None = None
    if tolerance is not None:
        say("refine")
        with _timed(timings, "refine"):
            plan = follow_path(arm, f, s, m=m, tolerance=tolerance, ik=ik)
            refined_curve = (
                f"{plan.s_knots.size} knots (tol {tolerance:g}): max "
                f"{plan.max_deviation_after:.3g} {unit}",
                _sample_parameters(plan.trajectory, plan.s_knots),
                plan.deviation,
            )
            refined = {
                "tolerance": tolerance,
                "knots": int(plan.s_knots.size),
                "inserted": plan.inserted,
                "rounds": plan.rounds,
                "max_deviation_before": plan.max_deviation_before,
                "max_deviation_after": plan.max_deviation_after,
                "ik_success": int(np.count_nonzero(plan.success)),
                "limit_violations": _violations(arm, plan.trajectory.q),
            }

    say("time scaling")
    with _timed(timings, "time_scaling"):
        cubic_t = stop_and_go(q, m=m, vmax=v_lim, amax=a_lim)
        quintic_t = stop_and_go(q, m=m, vmax=v_lim, amax=a_lim, profile="quintic")
        spline_t = smooth_spline(q, m=m, vmax=v_lim, amax=a_lim)
        runnable = runnable_trajectories(q, vmax=v_lim, amax=a_lim, arm=arm, m=m)
        timed_all = (cubic_t, quintic_t, spline_t, *runnable)
        rows = compare(*timed_all)
        for row, tr in zip(rows, timed_all):
            row["limit_violations"] = _violations(arm, tr.q)
            row["max_deviation"] = float(cartesian_deviation(arm, tr, f, s).max())

    files: list[str] = []
    if out is not None:
        say("figures")
        with _timed(timings, "figures"):
            files = _write_figures(
                os.fspath(out),
                arm,
                ws,
                targets,
                q,
                traj,
                dev,
                f,
                (cubic_t, spline_t, *runnable),
                _sample_parameters(traj, s),
                refined_curve,
                v_lim,
                a_lim,
                dpi,
                gif,
            )

    timings["total"] = time.perf_counter() - t_all
    summary: dict[str, Any] = {
        "arm": {"name": arm.name, "dof": arm.dof, "kinds": arm.kinds, "length_unit": unit},
        "workspace": {
            "configurations": int(ws.count),
            "bounds_min": lo.tolist(),
            "bounds_max": hi.tolist(),
        },
        "path": {"points": int(n), "turns": 2.0, "t_range": [0.0, 2.0]},
        "ik": {
            "points": int(q.shape[0]),
            "success": int(np.count_nonzero(ik_ok)),
            "max_error": float(ik_err.max()),
            "mean_error": float(ik_err.mean()),
            "max_fk_error": float(fk_err.max()),
            "jumps": int(np.count_nonzero(np.asarray(getattr(ik, "jump", []), dtype=bool))),
            "max_joint_step": np.abs(np.diff(q, axis=0)).max(axis=0).tolist(),
            "limit_violations": viol_knots,
        },
        "interpolation": {
            "kind": traj.kind,
            "m": int(m),
            "samples": int(traj.t.size),
            "limit_violations": viol_samples,
            "max_deviation": float(dev.max()),
            "mean_deviation": float(dev.mean()),
        },
        "refined": refined,
        "time_scaling": {
            "vmax": v_lim.tolist(),
            "amax": a_lim.tolist(),
            "note": "revolute: rad/s, rad/s^2; prismatic: length unit/s, /s^2",
            "trajectories": rows,
        },
        "timings_s": timings,
        "files": files,
    }
    if out is not None:
        path = os.path.join(os.fspath(out), "summary.json")
        with open(path, "w", encoding="utf-8") as fh:
            json.dump(summary, fh, indent=2, allow_nan=False, default=_json_default)
            fh.write("\n")
        summary["files"].append(path)
    return summary


def _sample_parameters(traj: Any, s_knots: np.ndarray) -> np.ndarray:
    """Path parameter of every sample: linear in time between the knots' parameters."""
    return np.interp(traj.t, traj.t_knots, s_knots)


def _json_default(x: Any) -> Any:
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")


def _write_figures(
    out: str,
    arm: Arm,
    ws: Any,
    targets: np.ndarray,
    q: np.ndarray,
    traj: Any,
    dev: np.ndarray,
    f: Any,
    timed: Any,
    s_samples: np.ndarray,
    refined_curve: Any,
    v_lim: np.ndarray,
    a_lim: np.ndarray,
    dpi: int,
    gif: bool,
) -> list[str]:
    import arm5dof.plot as P

    os.makedirs(out, exist_ok=True)
    dense = f(np.linspace(0.0, 2.0, 1441))
    figs = [
        P.workspace(ws),
        P.desired_path(targets, unit=arm.length_unit or "length unit"),
        P.joint_solutions(arm, q),
        P.ik_check(arm, q, targets),
        P.interpolation(arm, traj),
        P.tool_trajectory(
            arm,
            traj,
            dense,
            deviation=dev,
            s=s_samples,
            s_label="spiral parameter t of eq. (6) [turns]",
            others=[refined_curve] if refined_curve else [],
        ),
        P.joint_profiles(arm, *timed, vmax=v_lim, amax=a_lim),
        P.arm_pose(
            arm,
            q[[0, len(q) // 4, len(q) // 2]],
            path=targets,
            labels=[f"path point {k + 1}" for k in (0, len(q) // 4, len(q) // 2)],
        ),
    ]
    files = []
    for name, fig in zip(FIGURES, figs):
        p = os.path.join(out, name)
        fig.savefig(p, dpi=dpi)
        files.append(p)
    if gif:
        p = os.path.join(out, "arm.gif")
        P.animate(arm, traj.q, p, path=targets)
        files.append(p)
    return files


def format_summary(summary: dict[str, Any]) -> str:
    """A short human-readable table of a :func:`run_paper` summary."""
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
    r = summary.get("refined")
    if r:
        rows.append(
            (
                f"after inserting {r['inserted']} knots (tol {r['tolerance']:g})",
                f"{r['max_deviation_after']:.3g} {u} ({r['knots']} knots)",
            )
        )
    for t in summary["time_scaling"]["trajectories"]:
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
