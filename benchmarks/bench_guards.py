"""How fast the guards act: refusals before work, Ctrl-C, the IK time budget.

The unit tests check that each guard acts (nothing computed, nothing allocated, the
work stopped short); this script times them, which no test may do on a shared
machine. Each row is the best of a few runs.
"""

from __future__ import annotations

import _thread
import argparse
import signal
import threading
import time

import _docs

import arm5dof
from arm5dof.capability import capability_map


def best(fn, repeat: int = 5) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def refused(fn) -> None:
    try:
        fn()
    except arm5dof.Arm5dofError:
        return
    raise AssertionError("not refused")


def ctrl_c_latency(fn, after: float = 0.3) -> float:
    """Seconds from the interrupt to the call's return."""
    signal.signal(signal.SIGINT, signal.default_int_handler)
    sent = []
    timer = threading.Timer(
        after, lambda: (sent.append(time.perf_counter()), _thread.interrupt_main())
    )
    timer.start()
    try:
        fn()
    except KeyboardInterrupt:
        return time.perf_counter() - sent[0]
    finally:
        timer.cancel()
    raise AssertionError("the call ended before the interrupt")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--write-docs",
        action="store_true",
        help="also write the printout into this script's block of docs/performance.md",
    )
    ap.parse_args()
    arm = arm5dof.paper_arm()
    rows = [
        (
            "reachability_map, 9e16-configuration grid refused",
            best(lambda: refused(lambda: arm5dof.reachability_map(arm, step=1e-3, voxel=1.0))),
        ),
        (
            "capability_map, 1e15 samples refused",
            best(lambda: refused(lambda: capability_map(arm, voxel=10.0, samples=10**15))),
        ),
        (
            "workspace_grid, 154 GB of frames refused",
            best(
                lambda: refused(lambda: arm5dof.workspace_grid(arm, 1, degrees=True, frames=True))
            ),
        ),
        (
            "Ctrl-C in reachability_map, 1e9 configurations",
            ctrl_c_latency(lambda: arm5dof.reachability_map(arm, step=1, degrees=True, voxel=1.0)),
        ),
        (
            "Ctrl-C in ik_batch, 200,000 unreachable targets",
            ctrl_c_latency(lambda: arm.ik_batch([[400.0, 0.0, 0.0]] * 200_000)),
        ),
    ]
    t0 = time.perf_counter()
    r = arm.ik([100.0, 0.0, 120.0], restarts=10**9, tol=1e-300, timeout=0.05)
    rows.append(
        (
            f"ik with timeout=0.05 s, {r.restarts:,} restarts, reason {r.reason!r}",
            time.perf_counter() - t0,
        )
    )
    print("| guard | seconds |")
    print("|---|---:|")
    for what, seconds in rows:
        print(f"| {what} | {seconds:.4f} |")
    print()


if __name__ == "__main__":
    with _docs.section("bench_guards", "python benchmarks/bench_guards.py"):
        main()
