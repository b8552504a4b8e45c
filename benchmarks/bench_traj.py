"""Time-optimal trajectories through IK knots: arm5dof against TOPP-RA and stop-and-go.

Run in the peer environment with this worktree's build installed::

    python benchmarks/bench_traj.py   # needs toppra (and ruckig for the jerk rows)

Cases, all under the illustrative limits of ``arm5dof paper`` (1 rad/s, 2 rad/s^2;
100 mm/s, 200 mm/s^2 for the prismatic joint; jerk 5x the acceleration limits):

* ``spiral``: the paper's 145 IK knots along eq. (6);
* ``random``: ``--random`` knot sequences (3-30 knots, a random walk inside the
  limits) of random 2-6 joint arms with random limits (seed 42).

Methods:

* arm5dof ``time_optimal``: TOPP-RA in Rust (default grid: 32 steps per segment),
  limits verified between grid points, on the default spline path (C², PCHIP slopes
  where it would leave the limits) and on the PCHIP path;
* toppra (Pham & Pham's package) on the *same* paths (arm5dof's, wrapped as toppra
  geometric paths) and the same grid: the like-for-like durations;
* toppra on its own ``SplineInterpolator`` (SciPy's C² cubic spline through the
  knots, chord-length parameter) and its own default grid: the path the issue's
  7.76 s came from;
* the stop-and-go cubic of the paper (eqs. 7-12), time-scaled to the limits;
* Ruckig jerk-limited, stop-and-go and through the knots (``arm5dof.jerk_limited``).

The Cartesian pipeline (``--cartesian-only`` runs it alone): a 1,000-sample pose
path (a 0.4 m straight line of the UR5 of example-robot-data, turning the tool), its
IK (``ik_path``) and its time scaling with a tool-speed limit (``time_optimal(...,
tool_speed=0.25)``), each timed in a fresh process, so the first call of a process
is what is measured, then once more in the same process.

For every trajectory the largest ratio |qd| / vmax and |qdd| / amax on a dense time
sampling (64 samples per knot segment plus every polynomial breakpoint; toppra's
output spline evaluated the same way) and the joint-limit violations are reported.
Times are wall clock from Python, best of ``--repeat``.
"""

from __future__ import annotations

import argparse
import os

import _docs
import numpy as np
import toppra
import toppra.algorithm as algo
import toppra.constraint as constraint
from _peers import best_time

import arm5dof
from arm5dof.paper import default_limits


class OursPath(toppra.interpolator.AbstractGeometricPath):
    """arm5dof's geometric path as a toppra path."""

    def __init__(self, q, vmax, lower, upper, shape):
        self.s, self.path = arm5dof.geometric_path(
            q, vmax=vmax, path=shape, lower=lower, upper=upper
        )
        self.n = q.shape[1]

    def __call__(self, ss, order=0):
        return self.path(np.clip(ss, self.s[0], self.s[-1]), order)

    @property
    def dof(self):
        return self.n

    @property
    def path_interval(self):
        return np.array([self.s[0], self.s[-1]])


def toppra_run(path, vmax, amax, grid):
    cons = [
        constraint.JointVelocityConstraint(np.stack([-vmax, vmax], axis=1)),
        constraint.JointAccelerationConstraint(np.stack([-amax, amax], axis=1)),
    ]
    kw = {} if grid is None else {"gridpoints": grid}
    inst = algo.TOPPRA(cons, path, parametrizer="ParametrizeConstAccel", **kw)
    return inst.compute_trajectory(0, 0)


def segment_grid(s, per):
    u = np.arange(per) / per
    return np.concatenate([(s[:-1, None] + np.diff(s)[:, None] * u).ravel(), s[-1:]])


def dense_check(f, times, vmax, amax, lower, upper):
    """(max |qd|/vmax, max |qdd|/amax, samples outside the limits) of q(t) = f(t, order)."""
    qd, qdd, q = f(times, 1), f(times, 2), f(times, 0)
    out = np.count_nonzero(np.any((q < lower - 1e-9) | (q > upper + 1e-9), axis=1))
    return np.max(np.abs(qd) / vmax), np.max(np.abs(qdd) / amax), int(out)


def ours_times(tr):
    tk = tr.t_knots
    u = np.linspace(0, 1, 65)
    return np.unique(
        np.concatenate([(tk[:-1, None] + np.diff(tk)[:, None] * u).ravel(), tr.poly.x])
    )


def poly_f(tr):
    return lambda tt, k: tr.poly.derivative(k)(tt) if k else tr.poly(tt)


def case(q, v, a, lo, hi, repeat, jerk):
    rows = []
    for shape in ("spline", "pchip"):
        t_ours, tr = best_time(
            lambda shape=shape: arm5dof.time_optimal(
                q, vmax=v, amax=a, lower=lo, upper=hi, path=shape
            ),
            repeat,
        )
        check = dense_check(poly_f(tr), ours_times(tr), v, a, lo, hi)
        rows.append((f"arm5dof time_optimal, {shape} path", tr.duration, t_ours, check))
        path = OursPath(q, v, lo, hi, shape)
        grid = segment_grid(path.s, 32)
        t_tp, jt = best_time(lambda path=path, grid=grid: toppra_run(path, v, a, grid), repeat)
        tt = np.linspace(0, jt.duration, 64 * (len(q) - 1) + 1)
        rows.append(
            (
                f"toppra, same {shape} path + grid",
                jt.duration,
                t_tp,
                dense_check(jt, tt, v, a, lo, hi),
            )
        )
    sp = toppra.SplineInterpolator(
        np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(q, axis=0) / v, axis=1))]), q
    )
    t_sp, js = best_time(lambda: toppra_run(sp, v, a, None), repeat)
    tt = np.linspace(0, js.duration, 64 * (len(q) - 1) + 1)
    rows.append(
        (
            "toppra, its own cubic spline + grid",
            js.duration,
            t_sp,
            dense_check(js, tt, v, a, lo, hi),
        )
    )
    t_sg, sg = best_time(lambda: arm5dof.stop_and_go(q, vmax=v, amax=a), repeat)
    rows.append(
        (
            "stop-and-go cubic (eqs. 7-12)",
            sg.duration,
            t_sg,
            dense_check(poly_f(sg), ours_times(sg), v, a, lo, hi),
        )
    )
    if jerk:
        for through in (False, True):
            t_j, tj = best_time(
                lambda through=through: arm5dof.jerk_limited(
                    q, vmax=v, amax=a, jmax=5 * a, lower=lo, upper=hi, through=through
                ),
                max(1, repeat // 5),
            )
            name = "Ruckig jerk-limited, " + ("through knots" if through else "stop-and-go")
            rows.append(
                (name, tj.duration, t_j, dense_check(poly_f(tj), ours_times(tj), v, a, lo, hi))
            )
    return rows


def random_case(rng):
    n = int(rng.integers(2, 7))
    kinds = rng.choice(["R", "P"], n)
    rows = [(k, *rng.uniform(-1, 1, 4)) for k in kinds]
    lo = np.where(kinds == "R", -rng.uniform(0.5, 3, n), 0.0)
    hi = np.where(kinds == "R", rng.uniform(0.5, 3, n), rng.uniform(50, 300, n))
    arm = arm5dof.Arm.from_dh(rows, lower=lo, upper=hi)
    v, a = default_limits(arm)
    v, a = v * rng.uniform(0.3, 3, n), a * rng.uniform(0.3, 3, n)
    q = [rng.uniform(lo, hi)]
    for _ in range(int(rng.integers(3, 31)) - 1):
        q.append(np.clip(q[-1] + rng.normal(scale=0.1 * (hi - lo)), lo, hi))
    return np.array(q), v, a, lo, hi


#: The Cartesian pipeline, run by a fresh interpreter: prints one JSON line of times.
_PIPELINE = r"""
import json, os, sys, sysconfig, time
t0 = time.perf_counter()
import numpy as np
import arm5dof
t_import = time.perf_counter() - t0
urdf = os.path.join(sysconfig.get_paths()["purelib"], "cmeel.prefix", "share",
                    "example-robot-data", "robots", "ur_description", "urdf", "ur5_robot.urdf")
arm = arm5dof.Arm.from_urdf(urdf, tip_link="tool0")
q0 = np.array([0.2, -1.2, 1.5, -1.8, -1.5, 0.3])
ends = arm.fk(np.stack([q0, q0 + [0.5, 0.4, -0.5, 0.4, 0.3, 0.6]]))
length = float(np.linalg.norm(ends[1, :3, 3] - ends[0, :3, 3]))
out = {"import": t_import}
for run in ("first", "second"):
    t = time.perf_counter()
    pp = arm5dof.pose_path(ends, spacing=length / 999, angular_spacing=1.0)
    t1 = time.perf_counter()
    ik = arm.ik_path(pp.poses, q0=q0)
    t2 = time.perf_counter()
    tr = arm5dof.time_optimal(ik.q, arm=arm, amax=4.0, tool_speed=0.25)
    t3 = time.perf_counter()
    out[run] = {"samples": len(pp), "path": t1 - t, "ik": t2 - t1, "time_optimal": t3 - t2,
                "total": t3 - t, "success": bool(np.all(ik.success)),
                "duration": tr.duration, "scipy.interpolate imported":
                "scipy.interpolate" in sys.modules}
print(json.dumps(out))
"""


def cartesian_pipeline() -> None:
    """Prints the Cartesian pipeline's times (a fresh process, then the same again)."""
    import json
    import subprocess
    import sys

    res = subprocess.run(
        [sys.executable, "-c", _PIPELINE], capture_output=True, text=True, check=False
    )
    print("\n### Cartesian pipeline: 1,000-sample pose path, IK, time scaling (UR5)\n")
    if res.returncode != 0:
        print(f"not run: {res.stderr.strip().splitlines()[-1]}")
        return
    out = json.loads(res.stdout)
    print(f"import arm5dof: {out['import'] * 1e3:.0f} ms (not counted below)\n")
    print(
        "| call | samples | pose_path (ms) | ik_path (ms) | time_optimal (ms) | total (ms) | scipy.interpolate loaded |"
    )
    print("|---|---:|---:|---:|---:|---:|---|")
    for run in ("first", "second"):
        r = out[run]
        print(
            f"| {run} in the process | {r['samples']} | {r['path'] * 1e3:.1f} | {r['ik'] * 1e3:.1f} | "
            f"{r['time_optimal'] * 1e3:.1f} | {r['total'] * 1e3:.1f} | {r['scipy.interpolate imported']} |"
        )


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--cartesian-only", action="store_true", help="run the Cartesian pipeline alone"
    )
    ap.add_argument("--random", type=int, default=50)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument(
        "--write-docs",
        action="store_true",
        help="also write the printout into this script's block of docs/performance.md",
    )
    args = ap.parse_args()
    jerk = arm5dof.trajectories.ruckig_available()
    print(f"machine: {os.cpu_count()} logical CPUs; load average {os.getloadavg()[0]:.2f}")
    cartesian_pipeline()
    if args.cartesian_only:
        return
    arm = arm5dof.paper_arm()
    q = np.asarray(arm.ik_path(arm5dof.spiral(), q0=arm.qmid).q)
    v, a = default_limits(arm)
    print("\n### Spiral, 145 IK knots of the paper arm\n")
    print(
        "| method | duration (s) | compute (ms) | max \\|qd\\|/vmax | max \\|qdd\\|/amax | samples outside limits |"
    )
    print("|---|---:|---:|---:|---:|---:|")
    for name, dur, t, (rv, ra, out) in case(
        q, v, a, np.asarray(arm.lower), np.asarray(arm.upper), args.repeat, jerk
    ):
        print(f"| {name} | {dur:.3f} | {t * 1e3:.1f} | {rv:.4f} | {ra:.4f} | {out} |")

    rng = np.random.default_rng(42)
    res = {}
    for _ in range(args.random):
        for name, dur, t, (rv, ra, out) in case(*random_case(rng), 1, False):
            res.setdefault(name, []).append((dur, t, max(rv, ra), out))
    base = np.array([d for d, *_ in res["toppra, same spline path + grid"]])
    print(f"\n### {args.random} random knot sequences of random arms\n")
    print(
        "| method | duration / toppra on the spline path: median | min | max | median compute (ms) | worst limit ratio | paths with samples outside |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|")
    for name, vals in res.items():
        d = np.array([x[0] for x in vals]) / base
        print(
            f"| {name} | {np.median(d):.4f} | {d.min():.4f} | {d.max():.4f} | "
            f"{np.median([x[1] for x in vals]) * 1e3:.1f} | {max(x[2] for x in vals):.4f} | "
            f"{sum(x[3] > 0 for x in vals)} |"
        )


if __name__ == "__main__":
    with _docs.section("bench_traj", "python benchmarks/bench_traj.py"):
        main()
