"""Capability maps: the sample method on the paper arm, the IK method on a UR5.

Two workloads, one run each:

* the paper's arm, 1 deg / 1 mm grid (61*201*61*46*31 = 1.07 G configurations)
  binned into 1 mm voxels x 200 directions, timed side by side with the
  reachability map of the same grid (voxel counts only) in this process;
* a UR5 (its standard DH table below, mm) at 25 mm voxels x 200 directions by the
  IK method: every voxel centre x direction, position and approach axis
  constrained, roll free. By default a random subset of blocks of rows of
  voxels (the IK method's unit of work) is solved and the full map extrapolated from the
  measured checks/s (``--full`` runs it all). The Reuleaux-equivalent line converts that rate to the work of a ROS
  Reuleaux map of the same resolution (which solves the same per-pose problem
  with IKFast) on one core; it is an extrapolation, not a side-by-side run.

Memory does not depend on the number of samples: the bits are
``voxels x ceil(D/64) x 8`` bytes per worker thread, printed below.

Run (in an environment with arm5dof)::

    python benchmarks/bench_capability.py [--full] [--skip-paper] [--skip-ur5]
"""

from __future__ import annotations

import argparse
import os
import time

import _docs
import numpy as np

import arm5dof
from arm5dof import _core
from arm5dof.capability import _bits_count, capability_map

#: UR5 standard DH (Universal Robots' published table), lengths in mm:
#: (kind, theta [deg], d, a, alpha [deg]); joint limits +-360 deg.
UR5_DH = (
    ("R", 0.0, 89.159, 0.0, 90.0),
    ("R", 0.0, 0.0, -425.0, 0.0),
    ("R", 0.0, 0.0, -392.25, 0.0),
    ("R", 0.0, 109.15, 0.0, 90.0),
    ("R", 0.0, 94.65, 0.0, -90.0),
    ("R", 0.0, 82.3, 0.0, 0.0),
)


#: The issue's bound for the full UR5 map on this (2-core) machine, minutes.
TARGET_MIN = 30
#: Consecutive rows of voxels per block of the UR5 subset.
BLOCK_ROWS = 8


def ur5() -> arm5dof.Arm:
    return arm5dof.Arm.from_dh(
        UR5_DH,
        lower=[-360.0] * 6,
        upper=[360.0] * 6,
        degrees=True,
        name="UR5",
        length_unit="mm",
    )


def paper(directions: int) -> None:
    arm = arm5dof.paper_arm()
    grid = _core.Grid(arm, 1, degrees=True)
    print(f"paper arm, 1 deg / 1 mm grid: {grid.count:,} configurations")
    t = time.perf_counter()
    r = arm5dof.reachability_map(arm, step=1, degrees=True, voxel=1.0)
    t_reach = time.perf_counter() - t
    t = time.perf_counter()
    m = capability_map(arm, step=1, degrees=True, voxel=1.0, directions=directions)
    t_cap = time.perf_counter() - t
    words = -(-directions // 64)
    base, dims = _core.grid_frame(grid, 1.0)
    per_thread = int(np.prod(dims)) * words * 8
    print(
        f"  reachability_map (counts)          {t_reach:7.2f} s  {grid.count / t_reach:.3g} cfg/s"
    )
    print(
        f"  capability_map ({directions} directions)   {t_cap:7.2f} s  {grid.count / t_cap:.3g} cfg/s"
    )
    print(f"  ratio capability / reachability    {t_cap / t_reach:7.2f}")
    print(f"  bits: {per_thread / 2**20:.1f} MiB per thread ({dims} voxels x {words} words)")
    print(f"  {m!r}")
    assert m.occupied == r.occupied, "every reached voxel has a direction"


def ur5_ik(directions: int, voxel: float, fraction: float, restarts: int, seed: int) -> None:
    arm = ur5()
    d = arm5dof.capability.fibonacci_directions(directions)
    base, dims = _core.arm_frame(arm, voxel)
    nvox = int(np.prod(dims))
    print(f"UR5, {voxel:g} mm voxels x {directions} directions, IK method ({restarts} restarts)")
    print(f"  box {dims} = {nvox:,} voxels, {nvox * directions:,} voxel-direction pairs")
    if fraction >= 1.0:
        t = time.perf_counter()
        m = capability_map(arm, voxel=voxel, directions=d, method="ik", restarts=restarts)
        wall = time.perf_counter() - t
        rate = nvox * directions / wall
        verdict = "meets" if wall <= TARGET_MIN * 60 else "MISSES"
        print(f"  full map: {wall / 60:.1f} min wall, {rate:,.0f} checks/s; {m!r}")
        print(
            f"  {int(m.counts.sum()):,} reachable pairs; target <= {TARGET_MIN} min: {verdict} it"
        )
        reuleaux(nvox * directions, rate / (os.cpu_count() or 1))
        return
    # Blocks of BLOCK_ROWS consecutive rows of voxels along z (the IK method's
    # unit of work), drawn at random over the box and solved with the same engine,
    # a block per call as capability_map hands out pieces.
    nz = dims[2]
    nrows = nvox // nz
    nblocks = nrows // BLOCK_ROWS
    rng = np.random.default_rng(seed)
    pick = np.sort(rng.choice(nblocks, size=max(1, int(fraction * nblocks)), replace=False))
    rows = (pick[:, None] * BLOCK_ROWS + np.arange(BLOCK_ROWS)).ravel()
    acc = _core.CapabilityAccumulator(base, dims, voxel, d, per_thread=False)
    t = time.perf_counter()
    for b in pick:
        start = int(b) * BLOCK_ROWS * nz
        acc.add_ik(arm, start, start + BLOCK_ROWS * nz, restarts=restarts)
    wall = time.perf_counter() - t
    bits = np.asarray(acc.finish())
    set_bits = int(_bits_count(bits.reshape(-1, bits.shape[-1])).sum())
    checked = len(rows) * nz
    pairs = checked * directions
    rate = pairs / wall
    full = nvox * directions / rate
    cores = os.cpu_count() or 1
    print(
        f"  subset: {len(pick)} random blocks of {BLOCK_ROWS} rows of {nz} voxels "
        f"({len(rows) / nrows:.1%} of the box, seed {seed}) x {directions} = {pairs:,} checks "
        f"in {wall:.1f} s"
    )
    print(
        f"  {rate:,.0f} checks/s on {cores} cores ({rate / cores:,.0f} per core); "
        f"{set_bits:,} reachable pairs"
    )
    verdict = "meets" if full <= TARGET_MIN * 60 else "MISSES"
    print(
        f"  extrapolated full map: {full / 60:.1f} min on {cores} cores; target "
        f"<= {TARGET_MIN} min: {verdict} it (ratio {full / 60 / TARGET_MIN:.2f})"
    )
    reuleaux(nvox * directions, rate / cores)


def reuleaux(checks: int, per_core: float) -> None:
    """The Reuleaux-equivalent line: the same pose checks on one core."""
    days = checks / per_core / 86400
    print(
        f"  Reuleaux-equivalent: the same {checks:,} pose checks on one core would take "
        f"{days:.2f} days at this rate (users report ~100 days for a 25 mm Reuleaux map "
        f"of a Kinova arm on one core: {100 / days:,.0f}x; an extrapolation, not a "
        "side-by-side run)"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--directions", type=int, default=200)
    ap.add_argument("--voxel", type=float, default=25.0, help="UR5 voxel, mm")
    ap.add_argument(
        "--fraction", type=float, default=0.02, help="UR5 subset of blocks of voxel rows"
    )
    ap.add_argument("--full", action="store_true", help="the whole UR5 map")
    ap.add_argument("--restarts", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--skip-paper", action="store_true")
    ap.add_argument("--skip-ur5", action="store_true")
    ap.add_argument(
        "--write-docs",
        action="store_true",
        help="also write the printout into this script's block of docs/performance.md",
    )
    a = ap.parse_args()
    print(f"{os.cpu_count()} cores; load average {os.getloadavg()[0]:.1f} at start")
    if not a.skip_paper:
        paper(a.directions)
    if not a.skip_ur5:
        ur5_ik(a.directions, a.voxel, 1.0 if a.full else a.fraction, a.restarts, a.seed)
    print(f"load average {os.getloadavg()[0]:.1f} at the end (a shared machine)")


if __name__ == "__main__":
    with _docs.section("bench_capability", "python benchmarks/bench_capability.py"):
        main()
