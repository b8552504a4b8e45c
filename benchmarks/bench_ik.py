"""Bounded IK of the paper arm: arm5dof against SciPy, Robotics Toolbox and ikpy.

Run in the peer environment with this worktree's build on the path::

    python benchmarks/bench_ik.py   # in an environment with benchmarks/requirements.txt

Same targets for everybody, in one run:

* ``spiral``: the paper's eq. (6), 145 points, each solve warm-started from the
  previous solution (eq. 5), the first from the middle of the limits;
* ``random``: 10,000 reachable targets (q uniform in the limits, target = FK(q),
  seed 42), each solved cold from the middle of the limits (q_max / 2). Slow peers
  get the first ``--subset-*`` of them (printed in the table).

Errors of every method are measured the same way: ``arm5dof`` forward kinematics of
the returned q (checked against a numpy implementation of the paper's A_i in the
test suite). A solve counts as a success at a threshold when its position error is
below it and its q lies within the joint limits (1e-9 slack); ``viol.`` counts
solutions outside the limits. Times are wall-clock per solve, from Python.

Peers and their settings:

* SciPy ``minimize(method="SLSQP")`` on the paper's e(q) = |p_hat - p(q)| with
  bounds, finite-difference gradient and default tolerances: the paper's fmincon
  method ported;
* SciPy ``least_squares(method="trf")`` on the residual p(q) - p_hat with bounds
  and the analytic Jacobian (from arm5dof), tolerances 1e-12;
* Robotics Toolbox ``DHRobot.ik_LM`` (C++), the paper arm as ``RevoluteDH`` /
  ``PrismaticDH`` with ``qlim``, position-only mask, ``joint_limits=True``, its
  random restarts (``slimit=100``); ``tol`` is its residual E = 1/2 |e|^2, so
  ``tol=5e-13`` aims at 1e-6 mm (the default 1e-6 aims at 1.4e-3 mm: both shown);
* ikpy 4 ``Chain.inverse_kinematics`` (SciPy least squares inside), the paper arm
  as URDF links with bounds.

A second table times ``unreachable`` targets (``--n-unreachable``, uniform in a
±400 mm cube, seed 8; none is reachable): arm5dof with every restart (its
default, ``unreachable_patience=0``) and with the opt-in early end of restarts for
provably unreachable targets (``unreachable_patience=3``), RTB ``ik_LM`` and SciPy trf from the middle of the limits.
"Farther" counts targets whose returned error exceeds the smallest error any
method found for that target by more than 1e-6 mm; "reported success" counts the
solver's own success flag (RTB's ``IKSolution.success``; must be 0).

``--pose`` runs the full-pose protocol of TRAC-IK's README instead, on Robotics
Toolbox's DH models of 6- and 7-joint arms (``roboticstoolbox.models.DH``: UR5,
UR3, UR10, Jaco, Mico, IRB140, Puma560, KR5, Panda, LWR4, Sawyer; flange, no tool;
RTB's ``qlim``, ±π where a model gives none): ``--n`` poses per arm = FK of q
uniform in the limits (seed 42), each solved from the middle of the limits;
success = position error ≤ 1e-5 m and rotation angle ≤ 1e-5 rad (measured by
arm5dof FK of the returned q, mapped through RTB's ``flip``) with q inside the
limits. arm5dof: default options but ``tol=orientation_tol=1e-5``; single calls
timed from Python (median, p99) and one ``ik_batch`` (solves/s, 2 cores). RTB
``ik_LM`` (C++) with ``joint_limits=True`` and ``tol=5e-11`` (its E = ½|e|²), its
default 100 restarts, on ``--subset-rtb`` poses. The analytic ``eaik`` (DH arms
with zero offsets, model checked against ours) and ``ik-geo`` (its own built-in
UR5, on targets from its own FK) are timed for speed only: they return every
branch and ignore joint limits. TRAC-IK's published figures (its README, 5 ms
budget, v1.5 as quoted in arm5dof issue 10) are printed beside them; its arms
differ (iiwa14 against LWR4, IRB120 against IRB140, Jaco2 against Jaco). The same
protocol then runs on URDF arms where their packages are installed
(``example-robot-data``: UR5 to ``tool0``, Panda to ``panda_hand_tcp``, Jaco 2, xArm 7;
``pybullet``: KUKA iiwa; arm5dof only, joints without limits sampled in ±π). Last,
the total joint motion (sum of span-normalised step norms) of ``ik_path`` with and
without ``minimal_motion`` on the paper spiral and on a pose circle of the Panda.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import sysconfig
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import _docs
import numpy as np
from _peers import best_time  # the script's directory is on sys.path

import arm5dof

ARM = arm5dof.paper_arm()
#: Repetitions of the ``ik_batch`` throughput run (best of): one run of 10,000 solves
#: is about 8 ms, so the VM's run-to-run noise (±30 % here) needs many.
BATCH_REPEAT = 20
LO, HI, MID = ARM.lower, ARM.upper, ARM.qmid


def spiral(n: int = 145) -> np.ndarray:
    t = np.linspace(0.0, 2.0, n)
    return np.column_stack(
        [
            75.0 + 50.0 * np.cos(2 * np.pi * t),
            -100.0 + 50.0 * np.sin(2 * np.pi * t),
            13.0 + 0.2 * np.pi * t,
        ]
    )


def best_cpu_time(fn: Callable[[], object], repeat: int) -> float:
    """Best process CPU time (s, every thread) of ``repeat`` calls of ``fn``."""
    best = math.inf
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def random_targets(n: int = 10_000) -> np.ndarray:
    rng = np.random.default_rng(42)
    q = LO + (HI - LO) * rng.random((n, 5))
    return ARM.position(q)


@dataclass
class Row:
    method: str
    case: str
    n: int
    q: np.ndarray
    times: np.ndarray  # seconds per solve
    targets: np.ndarray
    total: float | None = None  # seconds for the whole case, when measured as one call

    def errors(self) -> np.ndarray:
        return np.linalg.norm(ARM.position(self.q) - self.targets, axis=1)

    def violations(self) -> np.ndarray:
        return ((self.q < LO - 1e-9) | (self.q > HI + 1e-9)).any(axis=1)


# ------------------------------------------------------------------------ solvers
# A solver is solve(target, q0) -> q.


def arm5dof_solver() -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    def solve(p: np.ndarray, q0: np.ndarray) -> np.ndarray:
        return ARM.ik(p, q0=q0).q

    return solve


def slsqp_solver() -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    from scipy.optimize import minimize

    bounds = list(zip(LO, HI))

    def solve(p: np.ndarray, q0: np.ndarray) -> np.ndarray:
        def e(q: np.ndarray) -> float:
            return float(np.linalg.norm(p - ARM.position(q)))

        return minimize(e, q0, method="SLSQP", bounds=bounds).x

    return solve


def trf_solver() -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    from scipy.optimize import least_squares

    def solve(p: np.ndarray, q0: np.ndarray) -> np.ndarray:
        sol = least_squares(
            lambda q: ARM.position(q) - p,
            q0,
            jac=lambda q: ARM.jacobian(q)[:3],
            bounds=(LO, HI),
            method="trf",
            xtol=1e-12,
            ftol=1e-12,
            gtol=1e-12,
        )
        return sol.x

    return solve


def rtb_robot():
    import roboticstoolbox as rtb

    deg = math.pi / 180
    links = [
        rtb.RevoluteDH(d=0, a=0, alpha=90 * deg, qlim=[LO[0], HI[0]]),
        rtb.PrismaticDH(theta=90 * deg, a=0, alpha=0, qlim=[LO[1], HI[1]]),
        rtb.RevoluteDH(d=0, a=0, alpha=-90 * deg, qlim=[LO[2], HI[2]]),
        rtb.RevoluteDH(d=0, a=10, alpha=-90 * deg, qlim=[LO[3], HI[3]]),
        rtb.RevoluteDH(d=0, a=8, alpha=-90 * deg, qlim=[LO[4], HI[4]]),
    ]
    robot = rtb.DHRobot(links, name="paper")
    q = LO + 0.37 * (HI - LO)
    assert np.allclose(np.asarray(robot.fkine(q).A), ARM.fk(q), atol=1e-9), "RTB model differs"
    return robot


def rtb_solver(tol: float) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    robot = rtb_robot()
    mask = np.array([1.0, 1, 1, 0, 0, 0])

    def solve(p: np.ndarray, q0: np.ndarray) -> np.ndarray:
        tep = np.eye(4)
        tep[:3, 3] = p
        sol = robot.ik_LM(tep, q0=q0, mask=mask, joint_limits=True, tol=tol)
        return np.asarray(sol[0] if isinstance(sol, tuple) else sol.q, dtype=float)

    return solve


def _rpy(r: np.ndarray) -> np.ndarray:
    """URDF roll-pitch-yaw of a rotation matrix (R = Rz(y) Ry(p) Rx(r))."""
    pitch = math.atan2(-r[2, 0], math.hypot(r[0, 0], r[1, 0]))
    roll = math.atan2(r[2, 1], r[2, 2])
    yaw = math.atan2(r[1, 0], r[0, 0])
    return np.array([roll, pitch, yaw])


def ikpy_chain():
    from ikpy.chain import Chain
    from ikpy.link import OriginLink, URDFLink

    def tz(d):
        m = np.eye(4)
        m[2, 3] = d
        return m

    def rz(t):
        c, s = math.cos(t), math.sin(t)
        m = np.eye(4)
        m[:2, :2] = [[c, -s], [s, c]]
        return m

    def tx_rx(a, al):
        c, s = math.cos(al), math.sin(al)
        m = np.eye(4)
        m[0, 3] = a
        m[1:3, 1:3] = [[c, -s], [s, c]]
        return m

    links = [OriginLink()]
    after = np.eye(4)  # constant part after the previous joint: Tx(a) Rx(alpha)
    for i, (kind, (theta, d, a, alpha)) in enumerate(zip(ARM.kinds, ARM.dh)):
        origin = after @ rz(theta) @ tz(d)
        common = dict(
            name=f"j{i + 1}",
            origin_translation=origin[:3, 3],
            origin_orientation=_rpy(origin[:3, :3]),
            bounds=(LO[i], HI[i]),
        )
        if kind == "R":
            links.append(URDFLink(rotation=[0, 0, 1], joint_type="revolute", **common))
        else:
            links.append(URDFLink(translation=[0, 0, 1], joint_type="prismatic", **common))
        after = tx_rx(a, alpha)
    links.append(
        URDFLink(
            name="tool",
            origin_translation=after[:3, 3],
            origin_orientation=_rpy(after[:3, :3]),
            joint_type="fixed",
        )
    )
    mask = [False] + [True] * 5 + [False]
    chain = Chain(links, active_links_mask=mask)
    q = LO + 0.37 * (HI - LO)
    fk = chain.forward_kinematics([0.0, *q, 0.0])
    assert np.allclose(fk, ARM.fk(q), atol=1e-9), "ikpy model differs"
    return chain


def ikpy_solver() -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    chain = ikpy_chain()

    def solve(p: np.ndarray, q0: np.ndarray) -> np.ndarray:
        q = chain.inverse_kinematics(target_position=p, initial_position=[0.0, *q0, 0.0])
        return np.asarray(q[1:6], dtype=float)

    return solve


# ------------------------------------------------------------------------ running


def unreachable_targets(n: int) -> np.ndarray:
    return np.random.default_rng(8).uniform(-400.0, 400.0, size=(n, 3))


def unreachable_table(n: int, skip: list[str]) -> None:
    targets = unreachable_targets(n)
    runs: list[tuple[str, np.ndarray, np.ndarray, int]] = []  # name, q, times, reported ok

    def loop(name: str, solve) -> None:
        qs = np.empty((n, 5))
        times = np.empty(n)
        reported = 0
        for k, p in enumerate(targets):
            t0 = time.perf_counter()
            q, ok = solve(p)
            times[k] = time.perf_counter() - t0
            qs[k] = q
            reported += int(ok)
        runs.append((name, qs, times, reported))

    for patience in (0, 3):

        def ours(p, patience=patience):
            r = ARM.ik(p, unreachable_patience=patience)
            return r.q, r.success

        loop(f"arm5dof ik unreachable_patience={patience}", ours)
    t_batch, bres = best_time(lambda: ARM.ik_batch(targets), 3)
    runs.append(
        ("arm5dof ik_batch (default)", bres.q, np.full(n, t_batch / n), int(bres.success.sum()))
    )
    if "rtb" not in skip:
        try:
            robot = rtb_robot()
            mask = np.array([1.0, 1, 1, 0, 0, 0])

            def rtb(p):
                tep = np.eye(4)
                tep[:3, 3] = p
                sol = robot.ik_LM(tep, q0=MID, mask=mask, joint_limits=True, tol=1e-6)
                if isinstance(sol, tuple):
                    return np.asarray(sol[0], dtype=float), bool(sol[1])
                return np.asarray(sol.q, dtype=float), bool(sol.success)

            loop("RTB ik_LM tol=1e-6", rtb)
        except Exception as exc:
            print(f"skipping RTB: {exc}")
    if "trf" not in skip:
        trf = trf_solver()
        loop("SciPy least_squares trf (1 start)", lambda p: (trf(p, MID), False))

    errs = {name: np.linalg.norm(ARM.position(q) - targets, axis=1) for name, q, _, _ in runs}
    best = np.min(np.array(list(errs.values())), axis=0)
    print()
    print(
        "| unreachable targets | targets | median / solve | mean / solve | mean err (mm) "
        "| farther than best | limit viol. | reported success |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for name, q, times, reported in runs:
        err = errs[name]
        viol = ((q < LO - 1e-9) | (q > HI + 1e-9)).any(axis=1)
        farther = int((err > best + 1e-6).sum())
        print(
            f"| {name} | {n} | {fmt_time(float(np.median(times)))} "
            f"| {fmt_time(float(np.mean(times)))} | {err.mean():.3f} | {farther} "
            f"| {int(viol.sum())} | {reported} |"
        )


def run_cold(name: str, solve, targets: np.ndarray) -> Row:
    qs = np.empty((len(targets), 5))
    times = np.empty(len(targets))
    for k, p in enumerate(targets):
        t0 = time.perf_counter()
        qs[k] = solve(p, MID)
        times[k] = time.perf_counter() - t0
    return Row(name, "random (cold)", len(targets), qs, times, targets)


def run_path(name: str, solve, points: np.ndarray) -> Row:
    qs = np.empty((len(points), 5))
    times = np.empty(len(points))
    q = MID
    t_all = time.perf_counter()
    for k, p in enumerate(points):
        t0 = time.perf_counter()
        q = solve(p, q)
        times[k] = time.perf_counter() - t0
        qs[k] = q
    total = time.perf_counter() - t_all
    return Row(name, "spiral (warm)", len(points), qs, times, points, total)


def fmt_time(s: float) -> str:
    us = s * 1e6
    if us < 1000:
        return f"{us:.2f} µs"
    return f"{us / 1000:.2f} ms"


# ------------------------------------------------------------ full-pose protocol

POSE_ARMS = ["UR5", "UR3", "UR10", "Jaco", "Mico", "IRB140", "Puma560", "KR5"]
POSE_ARMS += ["Panda", "LWR4", "Sawyer"]
#: TRAC-IK's README (v1.5, 5 ms budget): solve rate and mean time, as quoted in
#: arm5dof issue 10.
TRAC_IK = {"Panda": (99.70, 0.38), "iiwa14": (99.84, 0.31)}
TRAC_IK |= {"IRB120": (99.91, 0.26), "Jaco2": (99.78, 0.41)}
POSE_TOL = 1e-5


#: URDF arms of the pose protocol: (label, package, path inside it, tip link).
URDF_ARMS = [
    ("UR5 (URDF)", "example-robot-data", "ur_description/urdf/ur5_robot.urdf", "tool0"),
    ("Panda (URDF)", "example-robot-data", "panda_description/urdf/panda.urdf", "panda_hand_tcp"),
    (
        "Jaco 2 (URDF)",
        "example-robot-data",
        "kinova_description/robots/kinova.urdf",
        "j2s6s200_end_effector",
    ),
    ("xArm 7 (URDF)", "example-robot-data", "xarm_description/urdf/xarm7.urdf", None),
    ("iiwa (URDF)", "pybullet", "kuka_iiwa/model.urdf", None),
]


def urdf_path(package: str, rel: str) -> str | None:
    """The file ``rel`` of an installed robot-description package, or None."""
    if package == "pybullet":
        try:
            import pybullet_data
        except ImportError:
            return None
        base = pybullet_data.getDataPath()
    else:
        purelib = sysconfig.get_paths()["purelib"]
        base = os.path.join(purelib, "cmeel.prefix", "share", "example-robot-data", "robots")
    path = os.path.join(base, rel)
    return path if os.path.exists(path) else None


def rtb_dh_arm(name: str):
    """RTB's DH model ``name`` (flange: tool and base reset) and the same arm in
    arm5dof, checked equal by FK; returns (robot, arm, flip signs)."""
    import roboticstoolbox as rtb
    from spatialmath import SE3

    robot = getattr(rtb.models.DH, name)()
    robot.tool, robot.base = SE3(), SE3()
    rows = [("R", L.offset, L.d, L.a, L.alpha) for L in robot.links]
    assert not any(L.isprismatic for L in robot.links)
    lo, hi = np.asarray(robot.qlim, dtype=float)
    arm = arm5dof.Arm.from_dh(rows, lower=lo, upper=hi, modified=bool(robot.mdh), name=name)
    sign = np.array([-1.0 if L.isflip else 1.0 for L in robot.links])
    q = lo + (hi - lo) * np.random.default_rng(3).random((20, arm.dof))
    for qi in q:
        assert np.allclose(robot.fkine(qi * sign).A, arm.fk(qi), atol=1e-12), name
    return robot, arm, sign


def pose_success(arm, q: np.ndarray, targets: np.ndarray) -> np.ndarray:
    t = arm.fk(q)
    pe = np.linalg.norm(t[:, :3, 3] - targets[:, :3, 3], axis=1)
    m = np.einsum("nji,njk->nik", targets[:, :3, :3], t[:, :3, :3])
    vee = np.stack([m[:, 2, 1] - m[:, 1, 2], m[:, 0, 2] - m[:, 2, 0], m[:, 1, 0] - m[:, 0, 1]])
    ang = np.arctan2(0.5 * np.linalg.norm(vee, axis=0), 0.5 * (np.trace(m, axis1=1, axis2=2) - 1))
    inside = ((q >= arm.lower - 1e-9) & (q <= arm.upper + 1e-9)).all(axis=1)
    return (pe <= POSE_TOL) & (ang <= POSE_TOL) & inside


def time_calls(fn, items) -> np.ndarray:
    times = np.empty(len(items))
    for k, x in enumerate(items):
        t0 = time.perf_counter()
        fn(x)
        times[k] = time.perf_counter() - t0
    return times


def pose_protocol(n: int, subset_rtb: int, skip: list[str]) -> None:
    print(
        "| arm | joints | method | poses | success | median / solve | p99 / solve "
        "| batch solves/s |"
    )
    print("|---|---:|---|---:|---:|---:|---:|---:|")
    for name in POSE_ARMS:
        pose_arm(name, n, subset_rtb, skip)
    for label, package, rel, tip in URDF_ARMS:
        path = urdf_path(package, rel)
        if path is None:
            print(f"skipping {label}: {package} is not installed (no {rel})")
            continue
        arm = arm5dof.Arm.from_urdf(path, tip_link=tip)
        ours_pose_row(label, arm, pose_targets(arm, n))
    if "ikgeo" not in skip:
        ikgeo_row(min(n, 2000))
    for arm_name, (rate, ms) in TRAC_IK.items():
        print(f"| {arm_name} | | TRAC-IK (published) | 10000 | {rate:.2f} % | mean {ms} ms | | |")


def timing_cells(times: np.ndarray) -> str:
    return f"| {fmt_time(float(np.median(times)))} | {fmt_time(float(np.percentile(times, 99)))} "


def pose_targets(arm, n: int) -> np.ndarray:
    """``n`` reachable poses: FK of q uniform in the limits (±π where a joint has
    none), seed 42."""
    lo = np.where(np.isfinite(arm.lower), arm.lower, -np.pi)
    hi = np.where(np.isfinite(arm.upper), arm.upper, np.pi)
    return arm.fk(lo + (hi - lo) * np.random.default_rng(42).random((n, arm.dof)))


def ours_pose_row(label: str, arm, targets: np.ndarray) -> None:
    """arm5dof's row: single calls timed from Python, one batch (best of 3)."""
    n = len(targets)
    tol = dict(tol=POSE_TOL, orientation_tol=POSE_TOL)
    qs = np.empty((n, arm.dof))

    def ours(k: int) -> None:
        qs[k] = arm.ik(targets[k], **tol).q

    times = time_calls(ours, range(n))
    t_batch, res = best_time(lambda: arm.ik_batch(targets, **tol), 3)
    assert np.array_equal(res.q, qs), "batch differs from single calls"
    ok = pose_success(arm, qs, targets)
    print(
        f"| {label} | {arm.dof} | arm5dof | {n} | {100 * ok.mean():.2f} % "
        f"{timing_cells(times)}| {n / t_batch:,.0f} |"
    )


def pose_arm(name: str, n: int, subset_rtb: int, skip: list[str]) -> None:
    """The rows of one arm: arm5dof, RTB ik_LM, eaik."""
    robot, arm, sign = rtb_dh_arm(name)
    targets = pose_targets(arm, n)
    ours_pose_row(name, arm, targets)
    head = f"| {name} | {arm.dof} |"
    if "rtb" not in skip:
        m = min(n, subset_rtb)
        qr = np.empty((m, arm.dof))

        def peer(k: int) -> None:
            sol = robot.ik_LM(targets[k], q0=arm.qmid * sign, joint_limits=True, tol=5e-11)
            qr[k] = np.asarray(sol[0], dtype=float) * sign

        times = time_calls(peer, range(m))
        ok = pose_success(arm, qr, targets[:m])
        print(f"{head} RTB ik_LM | {m} | {100 * ok.mean():.2f} % {timing_cells(times)}| |")
    eaik_fits = arm.dof == 6 and not arm.modified and not np.any(np.asarray(arm.dh)[:, 0])
    if "eaik" not in skip and eaik_fits:
        eaik_row(arm, targets[: min(n, 2000)])


def eaik_row(arm, targets: np.ndarray) -> None:
    try:
        from eaik.IK_DH import DhRobot
    except ImportError as exc:
        print(f"skipping eaik: {exc}")
        return
    dh = np.asarray(arm.dh)
    bot = DhRobot(dh[:, 3], dh[:, 2], dh[:, 1])
    q = arm.qmid + 0.3
    if not np.allclose(bot.fwdKin(q), arm.fk(q), atol=1e-9):
        print(f"skipping eaik on {arm.name}: its model differs")
        return
    times = time_calls(bot.IK, targets)
    row = f"| {arm.name} | {arm.dof} | eaik (analytic, no limits) | {len(targets)} | speed only "
    print(
        row + f"| {fmt_time(float(np.median(times)))} "
        f"| {fmt_time(float(np.percentile(times, 99)))} | |"
    )


def ikgeo_row(m: int) -> None:
    try:
        import ik_geo
    except ImportError as exc:
        print(f"skipping ik-geo: {exc}")
        return
    bot = ik_geo.Robot.ur5()
    rng = np.random.default_rng(42)
    poses = [bot.forward_kinematics(list(q)) for q in rng.uniform(-np.pi, np.pi, (m, 6))]
    times = time_calls(lambda rt: bot.get_ik(rt[0], rt[1]), poses)
    row = f"| UR5 (ik-geo's own model) | 6 | ik-geo (analytic, no limits) | {m} | speed only "
    print(
        row + f"| {fmt_time(float(np.median(times)))} "
        f"| {fmt_time(float(np.percentile(times, 99)))} | |"
    )


def path_motion(start: np.ndarray, q: np.ndarray, span: np.ndarray) -> float:
    """Sum of span-normalised joint step norms from ``start`` through ``q``."""
    return float(np.linalg.norm(np.diff(np.vstack([start, q]), axis=0) / span, axis=1).sum())


def motion_rows(label: str, arm, targets: np.ndarray, q0: np.ndarray, **tol) -> None:
    """Total joint motion of one path with and without ``minimal_motion``."""
    span = arm.upper - arm.lower
    totals = []
    for mm in (False, True):
        t0 = time.perf_counter()
        res = arm.ik_path(targets, q0=q0, minimal_motion=mm, **tol)
        dt = time.perf_counter() - t0
        totals.append(path_motion(q0, res.q, span))
        print(
            f"{label}, ik_path(minimal_motion={mm}): total joint motion {totals[-1]:.4f} "
            f"(sum of span-normalised step norms), largest step "
            f"{res.max_joint_step.max():.4f}, {int(res.success.sum())}/{len(res)} solved, "
            f"{dt * 1e3:.1f} ms"
        )
    print(f"{label}: minimal_motion / plain = {totals[1] / totals[0]:.4f}")


def spiral_motion() -> None:
    """Total joint motion of the paper spiral, and of a pose circle of RTB's Panda
    (40 poses, radius 0.15 m, fixed orientation, from the middle of the limits),
    with and without minimal_motion."""
    motion_rows("paper spiral", ARM, spiral(), MID)
    try:
        _, panda, _ = rtb_dh_arm("Panda")
    except ImportError as exc:
        print(f"skipping the Panda circle: {exc}")
        return
    t0 = panda.fk(np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8]))
    t = np.linspace(0.0, 2 * np.pi, 40)
    poses = np.repeat(t0[None], len(t), axis=0)
    poses[:, 0, 3] += 0.15 * (np.cos(t) - 1.0)
    poses[:, 1, 3] += 0.15 * np.sin(t)
    motion_rows("Panda pose circle", panda, poses, panda.qmid, tol=1e-9, orientation_tol=1e-9)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=10_000, help="random targets")
    ap.add_argument("--subset-scipy", type=int, default=1000)
    ap.add_argument("--subset-rtb", type=int, default=10_000)
    ap.add_argument("--subset-ikpy", type=int, default=200)
    ap.add_argument("--n-unreachable", type=int, default=500)
    ap.add_argument(
        "--skip", nargs="*", default=[], help="peers to skip: slsqp trf rtb ikpy eaik ikgeo"
    )
    ap.add_argument("--pose", action="store_true", help="the full-pose protocol only")
    ap.add_argument(
        "--write-docs",
        action="store_true",
        help="also write the printout into this script's block of docs/performance.md",
    )
    args = ap.parse_args()
    if args.pose:
        warnings.filterwarnings("ignore")
        pose_protocol(args.n, args.subset_rtb, args.skip)
        spiral_motion()
        return

    warnings.filterwarnings("ignore")
    targets = random_targets(args.n)
    path = spiral()
    rows: list[Row] = []

    # arm5dof: single calls from Python, a batch, and the one-call path
    ours = arm5dof_solver()
    for p in targets[:200]:  # warm caches
        ours(p, MID)
    rows.append(run_cold("arm5dof ik", ours, targets))
    rows.append(run_path("arm5dof ik (loop)", ours, path))
    t_path, res = best_time(lambda: ARM.ik_path(path), 50)
    rows.append(
        Row(
            "arm5dof ik_path",
            "spiral (warm)",
            len(path),
            res.q,
            np.full(len(path), t_path / len(path)),
            path,
            t_path,
        )
    )
    t_batch, bres = best_time(lambda: ARM.ik_batch(targets), BATCH_REPEAT)
    cpu_batch = best_cpu_time(lambda: ARM.ik_batch(targets), BATCH_REPEAT)
    rows.append(
        Row(
            "arm5dof ik_batch",
            "random (cold)",
            len(targets),
            bres.q,
            np.full(len(targets), t_batch / len(targets)),
            targets,
            t_batch,
        )
    )

    peers = [
        ("slsqp", "SciPy SLSQP e(q)", slsqp_solver, args.subset_scipy),
        ("trf", "SciPy least_squares trf", trf_solver, args.subset_scipy),
        ("rtb", "RTB ik_LM tol=5e-13", lambda: rtb_solver(5e-13), args.subset_rtb),
        ("rtb", "RTB ik_LM tol=1e-6", lambda: rtb_solver(1e-6), args.subset_rtb),
        ("ikpy", "ikpy", ikpy_solver, args.subset_ikpy),
    ]
    for key, name, make, subset in peers:
        if key in args.skip:
            continue
        try:
            solve = make()
        except Exception as exc:  # a missing peer must not stop the run
            print(f"skipping {name}: {exc}")
            continue
        rows.append(run_path(name, solve, path))
        rows.append(run_cold(name, solve, targets[:subset]))

    ref = {r.case: r for r in rows if r.method == "arm5dof ik"}
    ref["spiral (warm)"] = next(r for r in rows if r.method == "arm5dof ik_path")
    print()
    print(
        "| case | method | targets | success ≤1e-6 mm | success ≤1e-3 mm | median / solve "
        "| p99 / solve | max err (mm) | limit viol. | median vs arm5dof |"
    )
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for case in ("spiral (warm)", "random (cold)"):
        base = float(np.median(ref[case].times))
        for r in (r for r in rows if r.case == case):
            err = r.errors()
            viol = r.violations()
            ok6 = ((err <= 1e-6) & ~viol).mean() * 100
            ok3 = ((err <= 1e-3) & ~viol).mean() * 100
            med = float(np.median(r.times))
            p99 = float(np.percentile(r.times, 99))
            print(
                f"| {case} | {r.method} | {r.n} | {ok6:.2f} % | {ok3:.2f} % | {fmt_time(med)} "
                f"| {fmt_time(p99)} | {err.max():.2e} | {int(viol.sum())} | {med / base:.1f}× |"
            )
    print()
    print(
        f"arm5dof ik_path, whole 145-point spiral: {t_path * 1e3:.3f} ms "
        f"({t_path / len(path) * 1e6:.2f} µs a point, best of 50)"
    )
    rate = len(targets) / t_batch
    print(
        f"arm5dof ik_batch, {len(targets)} random targets: {t_batch * 1e3:.1f} ms = "
        f"{rate:,.0f} solves/s (best of {BATCH_REPEAT}, {os.cpu_count()} cores; target >= 1.5 M/s on 2 "
        f"cores: {rate / 1.5e6:.2f}x of it); process CPU time "
        f"{cpu_batch / len(targets) * 1e6:.3f} µs a solve (best of {BATCH_REPEAT}: less sensitive "
        "to other processes on the machine than the wall clock)"
    )
    cold = ref["random (cold)"]
    print(
        f"arm5dof ik cold from Python: median {fmt_time(float(np.median(cold.times)))}, "
        f"p99 {fmt_time(float(np.percentile(cold.times, 99)))}"
    )
    print(
        "ik_path jumps (max joint step > 0.25 of a range): "
        f"{int(res.jump.sum())}; largest step {res.max_joint_step.max():.3f} of a range"
    )
    unreachable_table(args.n_unreachable, args.skip)


if __name__ == "__main__":
    with _docs.section(
        "bench_ik_pose" if "--pose" in sys.argv else "bench_ik",
        "python benchmarks/bench_ik.py" + (" --pose" if "--pose" in sys.argv else ""),
    ):
        main()
