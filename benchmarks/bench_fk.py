"""Forward kinematics of the paper's arm and of a URDF Panda: arm5dof beside its peers.

Run (peers installed from benchmarks/requirements.txt in a separate environment)::

    python benchmarks/bench_fk.py [--n 1000000] [--only paper|panda]

The second table times a 7-joint URDF arm (Franka Panda of ``example-robot-data``,
base link to ``panda_hand_tcp``) against Pinocchio's URDF model in a Python loop and
Robotics Toolbox's URDF robot (``ETS.eval``), and the paper's arm as DH rows beside
the same arm as general joints (the URDF model's code path).

Prints a markdown table: single-call latency and batch throughput of arm5dof, a
vectorised numpy DH reference, Robotics Toolbox (``ETS.eval``, its fastest path),
Pinocchio (``forwardKinematics`` + ``updateFramePlacement`` in a Python loop) and
ikpy, with ratios to arm5dof. Peers whose full batch would take long are timed on a
subset and extrapolated (the table says so). Every peer's poses are checked against
arm5dof's first. A benchmark, not a test: nothing here decides CI.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
import timeit
from math import nan

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import _docs  # noqa: E402
import _peers  # noqa: E402

import arm5dof  # noqa: E402


def per_call(fn, *, number: int, repeat: int = 7) -> float:
    """Median over `repeat` runs of the mean time of one call, in seconds."""
    return statistics.median(timeit.repeat(fn, number=number, repeat=repeat)) / number


def best_of(fn, repeat: int = 3) -> float:
    """Best wall time of ``repeat`` calls of ``fn``, s (:func:`_peers.best_time`)."""
    return _peers.best_time(fn, repeat)[0]


def one_thread_rates(n: int, seed: int) -> dict[str, float]:
    """Batch rates of arm5dof on one thread (a child process: the pool size is fixed at
    start), with a fresh output (``fk``, ``position``), with ``out=`` (``fk_out``...) and
    on 2^13 rows that stay in the cache (``fk_cache``...)."""
    code = f"""
import time, numpy as np, arm5dof
arm = arm5dof.paper_arm()
Q = np.random.default_rng({seed}).uniform(arm.lower, arm.upper, ({n}, arm.dof))
for name, shape in (("fk", ({n}, 4, 4)), ("position", ({n}, 3))):
    f = getattr(arm, name)
    buf = np.empty(shape)
    for label, kw in ((name, {{}}), (name + "_out", {{"out": buf}})):
        ts = []
        for _ in range(3):
            t0 = time.perf_counter(); f(Q, **kw); ts.append(time.perf_counter() - t0)
        print(label, {n} / min(ts))
    # 2^13 rows, whose input and output (1.3 MB for fk) stay in the L2 cache
    q, small = Q[:8192], buf[:8192]
    ts = []
    for _ in range(200):
        t0 = time.perf_counter(); f(q, out=small); ts.append(time.perf_counter() - t0)
    print(name + "_cache", 8192 / min(ts))
"""
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    return {k: float(v) for k, v in (line.split() for line in out.stdout.splitlines())}


def peer_rates(rows: list) -> dict[str, float]:
    """Each peer library's batch rate in a table's rows (the rows with a rate)."""
    return {r[0]: r[3] for r in rows if not r[0].startswith("arm5dof") and np.isfinite(r[3])}


def print_targets(checks: list[tuple[str, float, float, str]]) -> None:
    """The issues' targets beside this run's figures: (what, measured, target, unit)."""
    print("| target | measured | required | met |")
    print("|---|---:|---:|---|")
    for what, got, want, unit in checks:
        met = "yes" if np.isfinite(got) and got >= want else "no"
        print(f"| {what} | {got:,.2f}{unit} | ≥ {want:g}{unit} | {met} |")
    print()


def print_table(title: str, rows: list, ours_fk_rate: float) -> None:
    print(title + "\n")
    print(
        "| library | call | single call (µs) | batch (M configs/s) | arm5dof `fk` batch is | "
        "max abs diff vs arm5dof | note |"
    )
    print("|---|---|---:|---:|---:|---:|---|")
    for lib, call, t1, rate, note, e in rows:
        ratio = ours_fk_rate / rate if np.isfinite(rate) else float("nan")
        ratio_s = (
            "—" if lib.startswith("arm5dof") or not np.isfinite(ratio) else f"{ratio:,.1f}× faster"
        )
        rate_s = f"{rate / 1e6:.2f}" if np.isfinite(rate) else "—"
        t1_s = f"{t1 * 1e6:.2f}" if np.isfinite(t1) else "—"
        print(f"| {lib} | {call} | {t1_s} | {rate_s} | {ratio_s} | {e:.1e} | {note} |")
    print()


def urdf_table(n: int, seed: int) -> None:
    """The Panda from URDF, and the paper arm as DH rows and as general joints."""
    path = _peers.example_robot_urdf("panda_description/urdf/panda.urdf")
    tip = "panda_hand_tcp"
    arm = arm5dof.Arm.from_urdf(path, tip_link=tip)
    rng = np.random.default_rng(seed)
    Q = rng.uniform(arm.lower, arm.upper, (n, arm.dof))
    q = Q[0].copy()
    ours = arm.fk(Q[:2000])
    rows = []
    t1 = per_call(lambda: arm.fk(q), number=20000)
    tb = best_of(lambda: arm.fk(Q))
    rows.append(("arm5dof", "`Arm.fk`, Panda from URDF", t1, n / tb, "", 0.0))
    ours_rate = rows[0][3]
    t1 = per_call(lambda: arm.position(q), number=20000)
    tb = best_of(lambda: arm.position(Q))
    rows.append(("arm5dof", "`Arm.position`, Panda from URDF", t1, n / tb, "", 0.0))
    paper = arm5dof.paper_arm()
    general = _peers.as_general(paper)
    Qp = rng.uniform(paper.lower, paper.upper, (n, paper.dof))
    err = np.abs(general.fk(Qp[:2000]) - paper.fk(Qp[:2000])).max()
    for label, a, e in (("DH rows", paper, 0.0), ("general joints", general, err)):
        t1 = per_call(lambda a=a: a.fk(Qp[0]), number=20000)
        tb = best_of(lambda a=a: a.fk(Qp))
        rows.append(("arm5dof", f"`Arm.fk`, paper arm as {label}", t1, n / tb, "", e))
    try:
        import pinocchio as pin

        model = pin.buildModelFromUrdf(path)
        data = model.createData()
        fid = model.getFrameId(tip)
        idx = [model.joints[model.getJointId(j)].idx_q for j in arm.joint_names]

        def pin_fk(qq):
            qp = pin.neutral(model)
            qp[idx] = qq
            pin.forwardKinematics(model, data, qp)
            pin.updateFramePlacement(model, data, fid)
            return data.oMf[fid].homogeneous

        err = max(np.abs(pin_fk(Q[k]) - ours[k]).max() for k in range(0, 2000, 10))
        qp0 = pin.neutral(model)
        qp0[idx] = q

        def pin_single():
            pin.forwardKinematics(model, data, qp0)
            pin.updateFramePlacement(model, data, fid)
            return data.oMf[fid].homogeneous

        t1 = per_call(pin_single, number=20000)
        m = min(n, 100_000)
        tb = best_of(lambda: [pin_fk(Q[k]) for k in range(m)], repeat=2)
        note = f"loop over {m:,} extrapolated" if m < n else "Python loop"
        rows.append(
            ("Pinocchio", "`buildModelFromUrdf`, FK + frame placement", t1, m / tb, note, err)
        )
    except Exception as exc:
        rows.append(("Pinocchio", f"failed: {exc}", float("nan"), float("nan"), "", np.nan))
    try:
        import roboticstoolbox as rtb
        from xacrodoc import packages

        # RTB reads URDF through xacrodoc, which resolves package:// mesh paths
        package_root = path.split(os.sep + "robots" + os.sep)[0]
        packages.update_package_cache({"example-robot-data": package_root})
        robot = rtb.Robot.URDF(path)
        ets = robot.ets(end=tip)
        err = np.abs(np.asarray(ets.eval(Q[:2000])) - ours).max()
        t1 = per_call(lambda: ets.eval(q), number=5000)
        tb = best_of(lambda: ets.eval(Q), repeat=2)
        rows.append(("Robotics Toolbox", "`Robot.URDF` → `ETS.eval` (C++)", t1, n / tb, "", err))
    except Exception as exc:
        rows.append(("Robotics Toolbox", f"failed: {exc}", float("nan"), float("nan"), "", np.nan))
    print_table(
        f"Forward kinematics of a URDF Panda (7 joints), N = {n:,} random configurations, "
        f"{os.cpu_count()} cores, arm5dof {arm5dof.__version__}",
        rows,
        ours_rate,
    )
    rate = peer_rates(rows)
    print_targets(
        [
            ("Panda batch `fk` / Pinocchio loop", ours_rate / rate.get("Pinocchio", nan), 20, "×"),
            (
                "Panda batch `fk` / RTB `ETS.eval`",
                ours_rate / rate.get("Robotics Toolbox", nan),
                5,
                "×",
            ),
            ("1 µs / Panda single `fk` call", 1e-6 / rows[0][2], 1, "×"),
        ]
    )


def memory_bandwidth(mib: int = 512) -> float:
    """Bytes per second of a large numpy copy (read + write), best of three."""
    src = np.ones(mib << 17)
    dst = np.empty_like(src)
    t = best_of(lambda: np.copyto(dst, src))
    return 2 * src.nbytes / t


def print_roofline(arm: arm5dof.Arm, rows: list, one: dict[str, float]) -> None:
    """Each batch kernel's memory-bandwidth bound (input + output bytes per
    configuration at the measured copy bandwidth), the best rate of this run, and the
    ratio; one-thread rates beside it, also on rows that stay in the cache: a kernel
    that runs no faster there is compute bound, not bandwidth bound."""
    bw = memory_bandwidth()
    best = {r[1]: r[3] for r in rows if r[0] == "arm5dof"}
    print(f"Roofline: a 512 MiB numpy copy moves {bw / 1e9:.1f} GB/s (read + write)\n")
    print(
        "| kernel | bound on this machine | reached | of bound | 1 thread | "
        "1 thread, 2^13 rows in cache | 2 threads / 1 |"
    )
    print("|---|---|---:|---:|---:|---:|---:|")
    for name, out_bytes in (("position", 24), ("fk", 128)):
        per = 8 * arm.dof + out_bytes
        bound = bw / per
        fresh, reuse = best[f"`Arm.{name}`"], best[f"`Arm.{name}(Q, out=buf)`"]
        reached = max(fresh, reuse)
        how = f"{bound / 1e6:.0f} M/s (bandwidth: {per} B at {bw / 1e9:.1f} GB/s)"
        print(
            f"| `{name}`, paper arm, 10^6, best of fresh / `out=` | {how} | "
            f"{reached / 1e6:.1f} M/s | {reached / bound:.0%} | "
            f"{max(one[name], one[name + '_out']) / 1e6:.1f} M/s | "
            f"{one[name + '_cache'] / 1e6:.1f} M/s | "
            f"{reuse / one[name + '_out']:.2f}× |"
        )
    print()


def interleaved_best(fns: dict, repeat: int) -> dict:
    """Best wall time of each of ``fns``, s, the calls interleaved (round robin) so
    that a load change on the shared machine hits every variant alike."""
    best = dict.fromkeys(fns, float("inf"))
    for _ in range(repeat):
        for k, f in fns.items():
            t = time.perf_counter()
            f()
            best[k] = min(best[k], time.perf_counter() - t)
    return best


def output_allocation(arm: arm5dof.Arm, seed: int) -> list[tuple[str, float, float, str]]:
    """What the uninitialised output of a fresh batch call buys: ``fk`` and
    ``position`` into a fresh array (arm5dof allocates it uninitialised) against the
    same call into ``np.zeros`` (a zeroed allocation, as ``PyArray::zeros`` makes,
    allocation timed) and into a reused array, interleaved, best of many."""
    rng = np.random.default_rng(seed)
    print("Fresh outputs: uninitialised (arm5dof) against a zeroed allocation\n")
    print(
        "| call | N | uninitialised | zeroed (`np.zeros` + `out=`) | reused `out=` | zeroed / uninit |"
    )
    print("|---|---:|---:|---:|---:|---:|")
    gains = []
    for name, inner in (("fk", (4, 4)), ("position", (3,))):
        f = getattr(arm, name)
        for n, repeat in ((1_000, 2001), (100_000, 61), (1_000_000, 15)):
            Q = rng.uniform(arm.lower, arm.upper, (n, arm.dof))
            shape = (n, *inner)
            buf = np.empty(shape)
            t = interleaved_best(
                {
                    "uninit": lambda f=f, Q=Q: f(Q),
                    "zeroed": lambda f=f, Q=Q, s=shape: f(Q, out=np.zeros(s)),
                    "reused": lambda f=f, Q=Q, b=buf: f(Q, out=b),
                },
                repeat,
            )
            ratio = t["zeroed"] / t["uninit"]
            gains.append(ratio)
            print(
                f"| `{name}` | {n:,} | {t['uninit'] * 1e6:,.0f} µs | {t['zeroed'] * 1e6:,.0f} µs | "
                f"{t['reused'] * 1e6:,.0f} µs | {ratio:.2f}× |"
            )
    print()
    # The gain is where malloc recycles memory (small and mid-size outputs): large
    # ones are fresh zero pages either way.
    return [("uninitialised output: zeroed / uninit time, best size", max(gains), 1.02, "×")]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000, help="batch size (configurations)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--only", choices=["paper", "panda"], help="print one table only")
    ap.add_argument(
        "--write-docs",
        action="store_true",
        help="also write the printout into this script's block of docs/performance.md",
    )
    args = ap.parse_args()
    if args.only != "paper":
        urdf_table(args.n, args.seed)
    if args.only == "panda":
        return

    arm = arm5dof.paper_arm()
    rng = np.random.default_rng(args.seed)
    Q = rng.uniform(arm.lower, arm.upper, (args.n, arm.dof))
    q = Q[0].copy()
    ours = arm.fk(Q[:2000])

    rows = []  # (library, call, single s, batch configs/s, note, max error)

    # --- arm5dof ---
    t1 = per_call(lambda: arm.fk(q), number=20000)
    tb = best_of(lambda: arm.fk(Q))
    rows.append(("arm5dof", "`Arm.fk`", t1, args.n / tb, "", 0.0))
    t1 = per_call(lambda: arm.position(q), number=20000)
    tb = best_of(lambda: arm.position(Q))
    rows.append(("arm5dof", "`Arm.position`", t1, args.n / tb, "", 0.0))
    out_fk, out_pos = np.empty((args.n, 4, 4)), np.empty((args.n, 3))
    tb = best_of(lambda: arm.fk(Q, out=out_fk))
    rows.append(
        ("arm5dof", "`Arm.fk(Q, out=buf)`", float("nan"), args.n / tb, "reused output", 0.0)
    )
    tb = best_of(lambda: arm.position(Q, out=out_pos))
    rows.append(
        ("arm5dof", "`Arm.position(Q, out=buf)`", float("nan"), args.n / tb, "reused output", 0.0)
    )
    ours_fk_rate = rows[0][3]
    one = one_thread_rates(args.n, args.seed)
    rows.append(
        ("arm5dof, 1 thread", "`Arm.fk`", float("nan"), one["fk"], "RAYON_NUM_THREADS=1", 0.0)
    )
    rows.append(
        (
            "arm5dof, 1 thread",
            "`Arm.position`",
            float("nan"),
            one["position"],
            "RAYON_NUM_THREADS=1",
            0.0,
        )
    )

    # --- numpy reference ---
    err = np.abs(_peers.numpy_fk(arm, Q[:2000]) - ours).max()
    t1 = per_call(lambda: _peers.numpy_fk(arm, q[None]), number=2000)
    tb = best_of(lambda: _peers.numpy_fk(arm, Q), repeat=2)
    rows.append(
        ("numpy", "vectorised DH, a batched 4×4 product per joint", t1, args.n / tb, "", err)
    )

    # --- Robotics Toolbox ---
    try:
        robot = _peers.rtb_robot(arm)
        ets = robot.ets()
        err = np.abs(np.asarray(ets.eval(Q[:2000])) - ours).max()
        t1 = per_call(lambda: ets.eval(q), number=5000)
        tb = best_of(lambda: ets.eval(Q), repeat=2)
        rows.append(
            ("Robotics Toolbox", "`ETS.eval` (C++), (N, 5) array", t1, args.n / tb, "", err)
        )
        t1 = per_call(lambda: robot.fkine(q), number=500)
        rows.append(("Robotics Toolbox", "`DHRobot.fkine` (SE3)", t1, float("nan"), "", err))
    except Exception as exc:  # the table reports a peer that fails to run
        rows.append(("Robotics Toolbox", f"failed: {exc}", float("nan"), float("nan"), "", np.nan))

    # --- Pinocchio ---
    try:
        import pinocchio as pin

        model, data, fid = _peers.pinocchio_model(arm)

        def pin_fk(qq):
            pin.forwardKinematics(model, data, qq)
            pin.updateFramePlacement(model, data, fid)
            return data.oMf[fid].homogeneous

        err = max(np.abs(pin_fk(Q[k]) - ours[k]).max() for k in range(0, 2000, 10))
        t1 = per_call(lambda: pin_fk(q), number=20000)
        m = min(args.n, 100_000)
        tb = best_of(lambda: [pin_fk(Q[k]) for k in range(m)], repeat=2)
        note = f"loop over {m:,} extrapolated" if m < args.n else "Python loop"
        rows.append(
            ("Pinocchio", "`forwardKinematics` + `updateFramePlacement`", t1, m / tb, note, err)
        )
    except Exception as exc:
        rows.append(("Pinocchio", f"failed: {exc}", float("nan"), float("nan"), "", np.nan))

    # --- ikpy ---
    try:
        chain = _peers.ikpy_chain(arm)
        err = max(
            np.abs(chain.forward_kinematics(_peers.ikpy_q(Q[k])) - ours[k]).max()
            for k in range(0, 2000, 50)
        )
        t1 = per_call(lambda: chain.forward_kinematics(_peers.ikpy_q(q)), number=500)
        m = min(args.n, 3000)
        tb = best_of(lambda: [chain.forward_kinematics(_peers.ikpy_q(Q[k])) for k in range(m)], 1)
        rows.append(
            ("ikpy", "`Chain.forward_kinematics`", t1, m / tb, f"loop over {m:,} extrapolated", err)
        )
    except Exception as exc:
        rows.append(("ikpy", f"failed: {exc}", float("nan"), float("nan"), "", np.nan))

    print_table(
        f"Forward kinematics of the paper arm, N = {args.n:,} random configurations, "
        f"{os.cpu_count()} cores, arm5dof {arm5dof.__version__}",
        rows,
        ours_fk_rate,
    )
    print_roofline(arm, rows, one)
    allocation = output_allocation(arm, args.seed)
    rate = peer_rates(rows)
    best = {r[1]: r[3] for r in rows if r[0] == "arm5dof"}
    pos = max(best["`Arm.position`"], best["`Arm.position(Q, out=buf)`"])
    fk = max(best["`Arm.fk`"], best["`Arm.fk(Q, out=buf)`"])
    print_targets(
        [
            ("batch `position`", pos / 1e6, 100, " M/s"),
            ("batch `fk`", fk / 1e6, 40, " M/s"),
            ("`position` / numpy DH", pos / rate.get("numpy", nan), 100, "×"),
            ("`fk` / numpy DH", fk / rate.get("numpy", nan), 100, "×"),
            ("`position` / RTB `ETS.eval`", pos / rate.get("Robotics Toolbox", nan), 50, "×"),
            ("`fk` / RTB `ETS.eval`", fk / rate.get("Robotics Toolbox", nan), 50, "×"),
            (
                "`position`, 2 threads / 1 (`out=`)",
                best["`Arm.position(Q, out=buf)`"] / one["position_out"],
                1.7,
                "×",
            ),
            (
                "`fk`, 2 threads / 1 (`out=`)",
                best["`Arm.fk(Q, out=buf)`"] / one["fk_out"],
                1.7,
                "×",
            ),
            *allocation,
        ]
    )


if __name__ == "__main__":
    with _docs.section("bench_fk", "python benchmarks/bench_fk.py"):
        main()
