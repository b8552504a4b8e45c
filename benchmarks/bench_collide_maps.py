"""Collision-free maps: the paper arm's 1 degree / 1 mm reachability map with
capsule links and a table, against the same map without the check.

The target of issue 22: the collision-free map within 3x of the collision-blind
one. Both maps count the same grid (61 x 201 x 61 x 46 x 31 configurations) at
1 mm voxels on every core; the check leaves out each configuration at which a
capsule link (radius 2 mm) touches the floor or the table top of
``arm5dof.paper.patient_table``.

Indicative only on a shared machine: the ratio, not the absolute figures.

Run::

    python benchmarks/bench_collide_maps.py [--step DEG] [--write-docs]
"""

from __future__ import annotations

import argparse
import os
import time

import _docs

import arm5dof
from arm5dof.paper import CAPSULE_RADIUS, patient_table


def bench_map(step: float) -> None:
    arm = arm5dof.paper_arm().with_collision(radius=CAPSULE_RADIUS)
    table = patient_table()
    kw = dict(step=[step] * arm.dof, degrees=True, voxel=1.0)  # degrees, and mm
    arm5dof.reachability_map(arm, step=[10.0] * 5, degrees=True, voxel=1.0, scene=table)
    t = time.perf_counter()
    blind = arm5dof.reachability_map(arm, **kw)
    t_blind = time.perf_counter() - t
    t = time.perf_counter()
    free = arm5dof.reachability_map(arm, **kw, scene=table)
    t_free = time.perf_counter() - t
    print("| map | configurations | counted | time (s) |")
    print("|---|---:|---:|---:|")
    print(f"| without collisions | {blind.total:,} | {blind.total:,} | {t_blind:.2f} |")
    print(
        f"| capsules (r = {CAPSULE_RADIUS:g} mm) and the patient table | "
        f"{free.total + free.removed_in_collision:,} | {free.total:,} | {t_free:.2f} |"
    )
    print(
        f"\nratio {t_free / t_blind:.2f}x (target: within 3x); the table removes "
        f"{1 - free.collision_free_fraction:.1%} of the configurations; "
        f"{os.cpu_count()} cores\n"
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--step", type=float, default=1.0, help="grid step, degrees and mm")
    p.add_argument("--write-docs", action="store_true")
    a = p.parse_args()
    bench_map(a.step)


if __name__ == "__main__":
    with _docs.section("bench_collide_maps", "python benchmarks/bench_collide_maps.py"):
        main()
