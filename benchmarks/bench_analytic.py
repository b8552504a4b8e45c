"""Closed-form IK side by side with eaik and ik-geo, and against arm5dof's own
numeric solver, in one run.

* 6R arms with a decomposition (Robotics Toolbox's DH tables of UR3, UR5, UR10,
  Puma560, IRB140, KR5; limits +-pi): ``--n`` poses = FK of q uniform in the
  limits (seed 42). Per arm: the median and p99 of single ``Arm.ik`` calls
  (``method="auto"``: the in-limit branch nearest the middle of the limits) and
  of ``Arm.ik_solutions`` (every in-limit branch), and eaik's ``IK`` (every
  branch, no limits; model checked against ours) on the same poses; the branch
  counts of ``ik_solutions`` against eaik's exact solutions filtered by the
  limits (every pose, any difference printed). ik-geo runs on its own built-in
  UR5 on targets from its own FK (its model has other offsets).
* ``ik_batch`` poses/s on the UR5 (2 cores).
* 7R (Panda, modified DH with Franka's limits; iiwa, standard DH): median of
  single ``Arm.ik`` calls with ``method="auto"`` (the locked joint searched in
  closed form) against ``method="numeric"``, and their success (tolerances 1e-5 m,
  1e-5 rad, as the TRAC-IK protocol).
* The UR5 capability map of bench_capability.py (25 mm voxels x 200 directions,
  its arm and box): random blocks of voxel rows (``--map-fraction`` of the box,
  1 = the whole map) solved with ``ik_method="analytic"`` and with
  ``"numeric"`` (10 restarts, as bench_capability), the reachable pairs of
  both compared bit by bit, the full map's time extrapolated from each rate.

Timings on a shared machine are indicative only.

Run (an environment with arm5dof, eaik and ik-geo)::

    python benchmarks/bench_analytic.py [--n 2000] [--map-fraction 0.02] [--write-docs]
"""

from __future__ import annotations

import argparse
import time

import _docs  # the script's directory is on sys.path
import bench_capability
import numpy as np

import arm5dof
from arm5dof import _core
from arm5dof.capability import _bits_count, fibonacci_directions

H = np.pi / 2
UR = {
    "UR3": ([0.1519, 0, 0, 0.11235, 0.08535, 0.0819], [0, -0.24365, -0.21325, 0, 0, 0]),
    "UR5": ([0.089459, 0, 0, 0.10915, 0.09465, 0.0823], [0, -0.425, -0.39225, 0, 0, 0]),
    "UR10": ([0.1273, 0, 0, 0.163941, 0.1157, 0.0922], [0, -0.612, -0.5723, 0, 0, 0]),
}
DH6 = {
    name: [("R", 0.0, d[i], a[i], [H, 0, 0, H, -H, 0][i]) for i in range(6)]
    for name, (d, a) in UR.items()
}
DH6["Puma560"] = [
    ("R", 0, 0, 0, H),
    ("R", 0, 0, 0.4318, 0),
    ("R", 0, 0.15005, 0.0203, -H),
    ("R", 0, 0.4318, 0, H),
    ("R", 0, 0, 0, -H),
    ("R", 0, 0, 0, 0),
]
DH6["IRB140"] = [
    ("R", 0, 0.352, 0.070, -H),
    ("R", 0, 0, 0.360, 0),
    ("R", 0, 0, 0, H),
    ("R", 0, 0.380, 0, -H),
    ("R", 0, 0, 0, H),
    ("R", 0, 0.065, 0, 0),
]
DH6["KR5"] = [
    ("R", 0, 0.4, 0.18, H),
    ("R", 0, 0.135, 0.6, np.pi),
    ("R", 0, 0.135, 0.12, -H),
    ("R", 0, 0.62, 0, H),
    ("R", 0, 0, 0, -H),
    ("R", 0, 0.115, 0, np.pi),
]
PANDA = [
    ("R", 0, 0.333, 0, 0),
    ("R", 0, 0, 0, -H),
    ("R", 0, 0.316, 0, H),
    ("R", 0, 0, 0.0825, H),
    ("R", 0, 0.384, -0.0825, -H),
    ("R", 0, 0, 0, H),
    ("R", 0, 0.107, 0.088, H),
]
PANDA_LIMITS = (
    [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973],
    [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973],
)
IIWA = [
    ("R", 0, 0.36, 0, -H),
    ("R", 0, 0, 0, H),
    ("R", 0, 0.42, 0, H),
    ("R", 0, 0, 0, -H),
    ("R", 0, 0.4, 0, -H),
    ("R", 0, 0, 0, H),
    ("R", 0, 0.126, 0, 0),
]


def per_call(fn, items) -> np.ndarray:
    times = np.empty(len(items))
    for k, x in enumerate(items):
        t0 = time.perf_counter()
        fn(x)
        times[k] = time.perf_counter() - t0
    return times


def us(t: np.ndarray) -> str:
    return f"{1e6 * np.median(t):7.1f} µs (p99 {1e6 * np.percentile(t, 99):7.1f})"


def poses(arm: arm5dof.Arm, n: int) -> np.ndarray:
    rng = np.random.default_rng(42)
    q = arm.lower + (arm.upper - arm.lower) * rng.random((n, arm.dof))
    return arm.fk(q)


def six(name: str, n: int) -> None:
    arm = arm5dof.Arm.from_dh(DH6[name], lower=[-np.pi] * 6, upper=[np.pi] * 6)
    targets = poses(arm, n)
    t_ik = per_call(arm.ik, targets)
    t_all = per_call(lambda t: arm.ik_solutions(t, max_solutions=64), targets)
    print(f"{name:8s} {arm.ik_method}")
    print(f"  arm5dof ik           {us(t_ik)}")
    print(f"  arm5dof ik_solutions {us(t_all)}")
    try:
        from eaik.IK_DH import DhRobot
    except ImportError as exc:
        print(f"  eaik: skipped ({exc})")
        return
    dh = np.asarray(arm.dh)
    bot = DhRobot(dh[:, 3], dh[:, 2], dh[:, 1])
    if not np.allclose(bot.fwdKin(arm.qmid + 0.3), arm.fk(arm.qmid + 0.3), atol=1e-9):
        print("  eaik: its model differs, skipped")
        return
    t_e = per_call(bot.IK, targets)
    print(
        f"  eaik IK              {us(t_e)}   ratio ik/eaik {np.median(t_ik) / np.median(t_e):.2f}"
    )
    diff = 0
    for t in targets:
        sol = bot.IK(t)
        qs = np.asarray(sol.Q)[~np.asarray(sol.is_LS, dtype=bool)]
        inside = [
            q
            for q in qs
            if np.abs(arm.fk(q) - t).max() <= 1e-8 and ((q >= arm.lower) & (q <= arm.upper)).all()
        ]
        ours = len(arm.ik_solutions(t, max_solutions=64))
        if ours != len(inside):
            diff += 1
            if diff <= 5:
                print(f"    count differs: arm5dof {ours}, eaik {len(inside)} in limits")
    print(f"  branch counts: {len(targets) - diff}/{len(targets)} poses equal to eaik's")


def ikgeo(n: int) -> None:
    try:
        import ik_geo
    except ImportError as exc:
        print(f"ik-geo: skipped ({exc})")
        return
    bot = ik_geo.Robot.ur5()
    rng = np.random.default_rng(42)
    ps = [bot.forward_kinematics(list(q)) for q in rng.uniform(-np.pi, np.pi, (n, 6))]
    t = per_call(lambda rt: bot.get_ik(rt[0], rt[1]), ps)
    print(f"ik-geo UR5 (its own model) get_ik {us(t)}")


def batch(n: int) -> None:
    arm = arm5dof.Arm.from_dh(DH6["UR5"], lower=[-np.pi] * 6, upper=[np.pi] * 6)
    targets = poses(arm, n)
    arm.ik_batch(targets[:1000])
    t0 = time.perf_counter()
    res = arm.ik_batch(targets)
    dt = time.perf_counter() - t0
    print(f"UR5 ik_batch: {n / dt:,.0f} poses/s, success {100 * res.success.mean():.2f} %")


def seven(name: str, n: int) -> None:
    if name == "Panda":
        arm = arm5dof.Arm.from_dh(
            PANDA, lower=PANDA_LIMITS[0], upper=PANDA_LIMITS[1], modified=True
        )
    else:
        lim = np.radians([170, 120, 170, 120, 170, 120, 175])
        arm = arm5dof.Arm.from_dh(IIWA, lower=-lim, upper=lim)
    targets = poses(arm, n)
    tol = dict(tol=1e-5, orientation_tol=1e-5)
    print(f"{name:8s} {arm.ik_method}")
    for method in ("auto", "numeric"):
        ok: list[bool] = []

        def solve(x, ok=ok, method=method) -> None:
            ok.append(arm.ik(x, method=method, **tol).success)

        t = per_call(solve, targets)
        print(f"  ik method={method:8s} {us(t)}  success {100 * np.mean(ok):.2f} %")


def capability(fraction: float, directions: int = 200, voxel: float = 25.0) -> None:
    arm = bench_capability.ur5()
    d = fibonacci_directions(directions)
    base, dims = _core.arm_frame(arm, voxel)
    nvox, nz = int(np.prod(dims)), dims[2]
    rows = bench_capability.BLOCK_ROWS
    nblocks = nvox // nz // rows
    rng = np.random.default_rng(0)
    count = max(1, round(fraction * nblocks))
    pick = np.sort(rng.choice(nblocks, size=min(count, nblocks), replace=False))
    print(
        f"UR5 capability map, {voxel:g} mm x {directions} directions "
        f"({nvox * directions:,} pairs): {len(pick)}/{nblocks} blocks of {rows} voxel rows"
    )
    found = {}
    for method in ("analytic", "numeric"):
        acc = _core.CapabilityAccumulator(base, dims, voxel, d, per_thread=False)
        t0 = time.perf_counter()
        for b in pick:
            start = int(b) * rows * nz
            acc.add_ik(arm, start, start + rows * nz, restarts=10, ik_method=method)
        wall = time.perf_counter() - t0
        bits = np.asarray(acc.finish())
        bits = bits.reshape(-1, bits.shape[-1])
        found[method] = bits
        full = wall * nblocks / len(pick)
        pairs = int(_bits_count(bits).sum())
        print(
            f"  ik_method={method:8s} {wall:7.1f} s, full map {full / 60:6.1f} min, "
            f"{pairs:,} reachable pairs"
        )
    lost = int(_bits_count(found["numeric"] & ~found["analytic"]).sum())
    gained = int(_bits_count(found["analytic"] & ~found["numeric"]).sum())
    print(f"  pairs numeric only: {lost:,}; analytic only: {gained:,}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=2000, help="poses per arm")
    ap.add_argument(
        "--write-docs",
        action="store_true",
        help="also write the printout into this script's block of docs/performance.md",
    )
    ap.add_argument(
        "--map-fraction",
        type=float,
        default=0.02,
        help="UR5 capability map: fraction of the box's blocks solved by both methods",
    )
    a = ap.parse_args()
    for name in DH6:
        six(name, a.n)
    ikgeo(a.n)
    batch(max(a.n, 100_000))
    for name in ("Panda", "iiwa"):
        seven(name, min(a.n, 1000))
    capability(a.map_fraction)


if __name__ == "__main__":
    with _docs.section("bench_analytic", "python benchmarks/bench_analytic.py"):
        main()
