"""Workspace enumeration and reachability maps: arm5dof against peers, one run.

Workloads on the paper's arm (section 2.2):

* the step-2 grid (2 deg / 2 mm: 31*101*31*23*16 = 35.7 M configurations), tool
  positions materialised (857 MB), against the machine's memory bandwidth (a large
  numpy copy) and, for the first call, against numpy first-touching as much memory;
* a reachability map of the 1 deg / 1 mm grid (61*201*61*46*31 = 1.07 G
  configurations) at 1 mm voxels;
* maps without a peer, against their targets: a sampled map (uniform samples of
  the joint box) and maps with manipulability (step-2 grid and samples), 1 mm voxels,
  and the sampled map's occupied voxels against independent numpy samples of the
  same budget (10^7).

Peers (none offers workspace enumeration, so each gets the obvious loop):

* numpy: the tool origin carried from the last frame to the base joint by joint
  (the closed form of ``A_1 ... A_n [0 0 0 1]^T``), vectorised over chunks of
  configurations; the map by ``np.bincount`` of voxel indices;
* Robotics Toolbox: ``ETS.eval`` of a batch of configurations (C inside);
* Pinocchio: a Python loop of ``forwardKinematics``.

Peers that would take minutes are timed on a subset and extrapolated linearly
(marked in the table). Peer results are checked against arm5dof on the subset.

Run (in an environment with arm5dof and benchmarks/requirements.txt)::

    python benchmarks/bench_workspace.py
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import time
import warnings

import _docs
import numpy as np

import arm5dof

DEG = math.pi / 180


def memory_bandwidth(nbytes, repeat):
    """Read+write bandwidth of a numpy copy of ``nbytes`` between faulted-in arrays."""
    src = np.ones(nbytes // 8)
    dst = np.zeros_like(src)
    dst[:] = 2.0
    t, _, _ = best_of(lambda: np.copyto(dst, src), repeat)
    return 2 * src.nbytes / t


def first_touch(nbytes):
    """Seconds for numpy to allocate ``nbytes`` and write them once (page faults)."""
    t = time.perf_counter()
    a = np.empty(nbytes // 8)
    a[:] = 1.0
    return time.perf_counter() - t


FRESH_CODE = {
    "numpy": "import numpy as np, time; t = time.perf_counter(); a = np.empty({n}); "
    "a[:] = 1.0; print(time.perf_counter() - t)",
    "arm5dof": "import arm5dof, time; arm = arm5dof.paper_arm(); t = time.perf_counter(); "
    "ws = arm5dof.workspace_grid(arm, 2, degrees=True); print(time.perf_counter() - t)",
}


def fresh_process_firsts(nbytes, repeat):
    """Best over ``repeat`` fresh processes, alternating, of numpy allocating and
    writing ``nbytes`` and of arm5dof's first step-2 grid, s. A fresh process gets
    memory the kernel may have handed back to the hypervisor (virtio-balloon free
    page reporting), so its first touch can cost far more than a warm one."""
    best = dict.fromkeys(FRESH_CODE, float("inf"))
    for _ in range(repeat):
        for k, code in FRESH_CODE.items():
            out = subprocess.run(
                [sys.executable, "-c", code.format(n=nbytes // 8)],
                capture_output=True,
                text=True,
                check=True,
            )
            best[k] = min(best[k], float(out.stdout))
    return best


def best_of(f, repeat):
    times = []
    out = None
    for _ in range(repeat):
        t = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t)
        if _ < repeat - 1:
            del out
            out = None
    return min(times), times, out


# --- peers ----------------------------------------------------------------------


def numpy_positions(arm, q):
    """Tool positions (N, 3) of configurations q (N, n): numpy, joint by joint."""
    dh = arm.dh
    x = np.zeros(len(q))
    y = np.zeros(len(q))
    z = np.zeros(len(q))
    for i in reversed(range(arm.dof)):
        theta, d, a, alpha = dh[i]
        if arm.kinds[i] == "R":
            th = theta + q[:, i]
            ct, st, dd = np.cos(th), np.sin(th), d
        else:
            ct, st, dd = math.cos(theta), math.sin(theta), d + q[:, i]
        ca, sa = math.cos(alpha), math.sin(alpha)
        w0 = x + a
        w1 = ca * y - sa * z
        w2 = sa * y + ca * z + dd
        x, y, z = ct * w0 - st * w1, st * w0 + ct * w1, w2
    return np.stack([x, y, z], axis=1)


def grid_configs(axes, start, stop):
    idx = np.unravel_index(np.arange(start, stop), [len(a) for a in axes])
    return np.stack([a[k] for a, k in zip(axes, idx)], axis=1)


def numpy_grid(arm, axes, count, chunk=2_000_000):
    """Positions of the whole grid and the seconds spent in the FK alone."""
    out = np.empty((count, 3))
    t_fk = 0.0
    for a in range(0, count, chunk):
        b = min(a + chunk, count)
        q = grid_configs(axes, a, b)
        t = time.perf_counter()
        out[a:b] = numpy_positions(arm, q)
        t_fk += time.perf_counter() - t
    return out, t_fk


def numpy_map(arm, axes, start, stop, origin, voxel, dims, chunk=2_000_000):
    counts = np.zeros(int(np.prod(dims)), dtype=np.int64)
    for a in range(start, stop, chunk):
        b = min(a + chunk, stop)
        p = numpy_positions(arm, grid_configs(axes, a, b))
        ijk = np.clip(np.floor((p - origin) / voxel).astype(np.int64), 0, np.array(dims) - 1)
        flat = (ijk[:, 0] * dims[1] + ijk[:, 1]) * dims[2] + ijk[:, 2]
        counts += np.bincount(flat, minlength=len(counts))
    return counts


def rtb_model():
    import roboticstoolbox as rtb

    links = [
        rtb.RevoluteDH(alpha=math.pi / 2),
        rtb.PrismaticDH(theta=math.pi / 2),
        rtb.RevoluteDH(alpha=-math.pi / 2),
        rtb.RevoluteDH(a=10, alpha=-math.pi / 2),
        rtb.RevoluteDH(a=8, alpha=-math.pi / 2),
    ]
    return rtb.DHRobot(links).ets()


def rtb_positions(ets, q, chunk=100_000):
    out = np.empty((len(q), 3))
    for a in range(0, len(q), chunk):
        out[a : a + chunk] = ets.eval(q[a : a + chunk])[:, :3, 3]
    return out


def pin_model(arm):
    """The DH chain as a Pinocchio model: A_i = J_i(q) F_i, J = Rz(q) or Tz(q)."""
    import pinocchio as pin

    def fixed(theta, d, a, alpha):
        rz = pin.SE3(pin.utils.rotate("z", theta), np.zeros(3))
        tz = pin.SE3(np.eye(3), np.array([0, 0, d]))
        tx = pin.SE3(np.eye(3), np.array([a, 0, 0]))
        rx = pin.SE3(pin.utils.rotate("x", alpha), np.zeros(3))
        return rz * tz * tx * rx

    model = pin.Model()
    parent = 0
    placement = pin.SE3.Identity()
    for i, kind in enumerate(arm.kinds):
        theta, d, a, alpha = arm.dh[i]
        joint = pin.JointModelRZ() if kind == "R" else pin.JointModelPZ()
        parent = model.addJoint(parent, joint, placement, f"j{i}")
        placement = fixed(theta, d, a, alpha)
    tool = placement
    return model, model.createData(), tool


def pin_positions(model, data, tool, q):
    import pinocchio as pin

    out = np.empty((len(q), 3))
    n = model.njoints - 1
    for k in range(len(q)):
        pin.forwardKinematics(model, data, q[k])
        out[k] = (data.oMi[n] * tool).translation
    return out


# --- table ----------------------------------------------------------------------


def fmt_t(t):
    return f"{t * 1e3:.0f} ms" if t < 1 else f"{t:.2f} s"


def table(title, rows, ref):
    print(f"\n### {title}\n")
    print("| implementation | time | configs/s | vs arm5dof | how measured |")
    print("|---|---:|---:|---:|---|")
    for name, t, n, how in rows:
        print(f"| {name} | {fmt_t(t)} | {n / t / 1e6:.1f} M | {t / ref:.0f}x | {how} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--rtb-subset", type=int, default=400_000)
    ap.add_argument("--pin-subset", type=int, default=100_000)
    ap.add_argument("--numpy-map-subset", type=int, default=40_000_000)
    ap.add_argument("--skip-map", action="store_true")
    ap.add_argument("--samples", type=int, default=100_000_000)
    ap.add_argument(
        "--write-docs",
        action="store_true",
        help="also write the printout into this script's block of docs/performance.md",
    )
    args = ap.parse_args()
    warnings.filterwarnings("ignore")

    arm = arm5dof.paper_arm()
    print(f"machine: {os.cpu_count()} logical CPUs; load average {os.getloadavg()[0]:.2f}")

    # --- step-2 grid, positions materialised -------------------------------------
    grid = arm5dof._core.Grid(arm, 2, degrees=True)
    axes = grid.axes
    m = grid.count
    print(f"step-2 grid: {'x'.join(map(str, grid.shape))} = {m:,} configurations")
    t = time.perf_counter()
    ws = arm5dof.workspace_grid(arm, 2, degrees=True)
    t_first = time.perf_counter() - t
    del ws
    t_ours, all_t, ws = best_of(lambda: arm5dof.workspace_grid(arm, 2, degrees=True), args.repeat)
    print(
        f"arm5dof runs: first call in the process {fmt_t(t_first)}, then "
        + ", ".join(fmt_t(t) for t in all_t)
    )
    nbytes = ws.points.nbytes
    bw = memory_bandwidth(nbytes, args.repeat)
    t_touch = min(first_touch(nbytes) for _ in range(args.repeat))
    t_bound = nbytes / bw
    print(
        f"memory bandwidth (numpy copy of {nbytes / 1e6:.0f} MB, read+write, best of "
        f"{args.repeat}): {bw / 1e9:.1f} GB/s; writing the grid's {nbytes / 1e6:.0f} MB at "
        f"that rate: {fmt_t(t_bound)}; numpy allocating and first-touching as much: "
        f"{fmt_t(t_touch)}"
    )
    print(
        f"grid vs targets: best {fmt_t(t_ours)} (target <= 0.15 s: {0.15 / t_ours:.2f}x), "
        f"{t_bound / t_ours:.0%} of the bandwidth bound; first call {fmt_t(t_first)} "
        f"({t_first / t_touch:.2f}x numpy's first-touch time of the same bytes)"
    )
    fresh = fresh_process_firsts(nbytes, args.repeat)
    print(
        f"fresh processes (best of {args.repeat}, alternating): arm5dof's first grid "
        f"{fmt_t(fresh['arm5dof'])} (target <= 0.15 s: {0.15 / fresh['arm5dof']:.2f}x), numpy "
        f"allocating and writing {nbytes / 1e6:.0f} MB {fmt_t(fresh['numpy'])} "
        f"(arm5dof / numpy {fresh['arm5dof'] / fresh['numpy']:.2f}x)"
    )
    rows = [("arm5dof `workspace_grid`", t_ours, m, f"full grid, best of {args.repeat}")]

    t = time.perf_counter()
    ref, t_np_fk = numpy_grid(arm, axes, m)
    t_np = time.perf_counter() - t
    err_np = np.abs(ref - ws.points).max()
    del ref
    rows.append(
        (
            "numpy, vectorised closed form",
            t_np,
            m,
            f"full grid incl. building q per chunk (max diff {err_np:.1e})",
        )
    )
    rows.append(("numpy, FK part only", t_np_fk, m, "same run, q-building time excluded"))

    rng = np.random.default_rng(0)
    sub = np.sort(rng.choice(m, args.rtb_subset, replace=False))
    q_sub = ws.q(sub)
    try:
        ets = rtb_model()
        t = time.perf_counter()
        p_rtb = rtb_positions(ets, q_sub)
        t_rtb = (time.perf_counter() - t) * m / len(sub)
        err = np.abs(p_rtb - ws.points[sub]).max()
        rows.append(
            (
                "Robotics Toolbox `ETS.eval` (batched)",
                t_rtb,
                m,
                f"**extrapolated** from {len(sub):,} configs (max diff {err:.1e})",
            )
        )
    except ImportError as exc:
        print(f"Robotics Toolbox not available: {exc}")
        t_rtb = None
    try:
        model, data, tool = pin_model(arm)
        q_pin = q_sub[: args.pin_subset]
        t = time.perf_counter()
        p_pin = pin_positions(model, data, tool, q_pin)
        t_pin = (time.perf_counter() - t) * m / len(q_pin)
        err = np.abs(p_pin - ws.points[sub[: args.pin_subset]]).max()
        rows.append(
            (
                "Pinocchio `forwardKinematics` loop",
                t_pin,
                m,
                f"**extrapolated** from {len(q_pin):,} configs (max diff {err:.1e})",
            )
        )
    except ImportError as exc:
        print(f"Pinocchio not available: {exc}")
        t_pin = None
    del ws
    table(f"Step-2 grid of the paper arm, {m:,} tool positions (target <= 0.15 s)", rows, t_ours)

    if args.skip_map:
        targets(arm, grid, args.samples)
        return
    # --- 1 deg / 1 mm reachability map at 1 mm voxels ------------------------------
    g1 = arm5dof._core.Grid(arm, 1, degrees=True)
    m1 = g1.count
    print(f"\n1 deg / 1 mm grid: {'x'.join(map(str, g1.shape))} = {m1:,} configurations")
    t = time.perf_counter()
    rmap = arm5dof.reachability_map(arm, step=1, degrees=True, voxel=1.0)
    t_map = time.perf_counter() - t
    print(f"arm5dof map: {rmap}")
    blo, bhi = g1.bounds_estimate()
    nvox = int(np.prod(np.floor(bhi / 1.0) - np.floor(blo / 1.0) + 1))
    print(
        f"voxel counters while counting: {nvox:,} voxels (box of the bound pass) x 4 B x "
        f"{os.cpu_count()} threads = {nvox * 4 * os.cpu_count() / 1e6:.1f} MB, "
        "independent of the number of configurations"
    )
    rows = [("arm5dof `reachability_map`", t_map, m1, "full grid, one run")]
    # numpy: same voxel box as ours (a peer would need a bound pass too; not timed).
    n_sub = min(args.numpy_map_subset, m1)
    lo, _ = rmap.bounds()
    t = time.perf_counter()
    c = numpy_map(arm, g1.axes, 0, n_sub, lo, 1.0, rmap.counts.shape)
    t_npm = (time.perf_counter() - t) * m1 / n_sub
    assert c.sum() == n_sub
    rows.append(
        (
            "numpy closed form + `bincount`",
            t_npm,
            m1,
            f"**extrapolated** from the first {n_sub:,} configs",
        )
    )
    if t_rtb is not None:
        rows.append(
            (
                "Robotics Toolbox `ETS.eval` (FK only)",
                t_rtb * m1 / m,
                m1,
                "**extrapolated** from the FK rate above; histogram not included",
            )
        )
    if t_pin is not None:
        rows.append(
            (
                "Pinocchio loop (FK only)",
                t_pin * m1 / m,
                m1,
                "**extrapolated** from the FK rate above; histogram not included",
            )
        )
    table(
        f"Reachability map of the 1 deg / 1 mm grid, {m1:,} configurations, 1 mm voxels "
        "(target <= 10 s)",
        rows,
        t_map,
    )
    targets(arm, grid, args.samples)


def targets(arm, grid, samples):
    """Maps without a peer, each against its target (configurations per second)."""
    runs = [
        ("sampled map", dict(samples=samples), samples, 200e6),
        (
            "sampled map, 5 mm voxels (counters fit in L2: compute rate, not the target's)",
            dict(samples=samples, voxel=5.0),
            samples,
            200e6,
        ),
        (
            "sampled map, manipulability",
            dict(samples=samples // 4, manipulability=True),
            samples // 4,
            150e6,
        ),
        (
            "step-2 grid map, manipulability",
            dict(step=2, degrees=True, manipulability=True),
            grid.count,
            150e6,
        ),
    ]
    print(
        "\n### Maps against their targets (1 mm voxels unless marked; one run each)\n\n"
        "At 1 mm the sampled map's per-thread counters (about 1.1 M voxels x 4 B) exceed\n"
        "the L2 cache; the 5 mm row (about 9 k voxels) shows the rate without that bound.\n"
    )
    print("| map | configurations | time | configs/s | target | vs target |")
    print("|---|---:|---:|---:|---:|---:|")
    for name, kw, count, target in runs:
        t = time.perf_counter()
        kw = {"voxel": 1.0, **kw}
        rmap = arm5dof.reachability_map(arm, **kw)
        t = time.perf_counter() - t
        assert rmap.total == count
        rate = count / t
        print(
            f"| {name} | {count:,} | {fmt_t(t)} | {rate / 1e6:.0f} M | >= {target / 1e6:.0f} M "
            f"| {rate / target:.2f}x |"
        )
    sample_coverage(arm, 10**7)


def occupied_iid(arm, samples, voxel, chunk=2_000_000):
    """Voxels occupied by independent uniform samples of the joint box (numpy)."""
    rng = np.random.default_rng(0)
    keys = []
    for a in range(0, samples, chunk):
        q = rng.uniform(arm.lower, arm.upper, (min(chunk, samples - a), arm.dof))
        ijk = np.floor(numpy_positions(arm, q) * (1.0 / voxel)).astype(np.int64)
        keys.append(np.unique((ijk[:, 0] << 42) + (ijk[:, 1] << 21) + ijk[:, 2]))
    return len(np.unique(np.concatenate(keys)))


def sample_coverage(arm, samples):
    """The sampled map's tails (32 samples sharing joints 2..n, joint 1 stratified)
    against independent samples of the same budget: occupied voxels."""
    print(
        f"\nCoverage at equal budgets ({samples:,} samples): occupied voxels of the "
        "sampled map vs independent uniform samples drawn by numpy\n"
    )
    print("| voxel | sampled map | independent samples | ratio |")
    print("|---:|---:|---:|---:|")
    for voxel in (1.0, 5.0):
        ours = arm5dof.reachability_map(arm, samples=samples, voxel=voxel).occupied
        iid = occupied_iid(arm, samples, voxel)
        print(f"| {voxel:g} mm | {ours:,} | {iid:,} | {ours / iid:.4f} |")


if __name__ == "__main__":
    with _docs.section("bench_workspace", "python benchmarks/bench_workspace.py"):
        main()
