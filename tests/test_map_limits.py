"""Maps under the process's limits and in forked children (issue 20, items 12, 16, 17,
18): no hang, no abort, the budget from the real limits, oversized work refused
before any allocation. Hangs and aborts run in subprocesses with timeouts."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import arm5dof
from arm5dof import InputError, MemoryLimitError, _memory
from arm5dof.capability import capability_map, fibonacci_directions


def _run(code: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    """``code`` in a fresh interpreter; a hang fails the test (TimeoutExpired)."""
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


# --- item 12: a forked child after parallel work --------------------------------------


def test_forked_child_builds_capability_maps_and_placements():
    # The reproducer: parallel FK in the parent, then the capability map and
    # the base placement in an os.fork() child (they hung forever: the direction
    # table and the accumulator ran rayon work outside the fork-safe pool).
    r = _run(
        """
        import os, signal
        import numpy as np
        import arm5dof

        arm = arm5dof.paper_arm()
        arm.fk(np.zeros((400_000, 5)))
        pid = os.fork()
        if pid == 0:
            signal.alarm(60)  # a hung child ends itself (no handler: the default kills it)
            try:
                m = arm5dof.capability_map(arm, voxel=10, samples=1000)
                d = arm5dof.capability.fibonacci_directions(5000)
                ik = arm5dof.capability_map(arm, voxel=40, directions=6, method="ik", restarts=0)
                out = arm5dof.base_placement(
                    arm, [[100.0, 20.0, 18.0]], capability=m, region=((-50, 50), (-50, 50)),
                    step=25, candidates=2, restarts=1,
                )
                ok = m.total == 1000 and len(d) == 5000 and ik.total > 0 and len(out) == 2
                os._exit(0 if ok else 3)
            except BaseException:
                os._exit(4)
        _, status = os.waitpid(pid, 0)
        print(os.waitstatus_to_exitcode(status))
        print(arm.fk(np.zeros((400_000, 5))).shape)  # the parent's pool still works
        """,
        timeout=90,
    )
    assert r.returncode == 0, r.stderr
    assert r.stdout.split("\n")[:2] == ["0", "(400000, 4, 4)"]


# --- item 16: the memory budget honours the process's limits ---------------------------


def test_capability_map_under_an_address_space_limit_raises_instead_of_aborting():
    # Under a 1 GiB RLIMIT_AS the default budget was 80 % of MemAvailable and the
    # bits' allocation aborted the interpreter (exit 134).
    r = _run(
        """
        import resource
        import arm5dof

        limit = 1 << 30
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
        assert arm5dof.workspace.memory_budget() < limit, arm5dof.workspace.memory_budget()
        try:
            arm5dof.capability_map(arm5dof.paper_arm(), voxel=0.5, samples=1000)
        except arm5dof.MemoryLimitError as e:
            print("MemoryLimitError", "memory budget" in str(e))
        """
    )
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["MemoryLimitError", "True"]


def test_rlimit_room_subtracts_what_the_process_maps(monkeypatch):
    import resource

    limits = {resource.RLIMIT_AS: (3 << 30, 3 << 30), resource.RLIMIT_DATA: (-1, -1)}
    monkeypatch.setattr(resource, "getrlimit", lambda which: limits[which])
    status = "Name:\tpython\nVmSize:\t  1048576 kB\nVmData:\t  2048 kB\n"
    assert _memory._rlimit_room(status) == (3 << 30) - (1 << 30)
    limits[resource.RLIMIT_DATA] = (1 << 30, 1 << 30)
    assert _memory._rlimit_room(status) == (1 << 30) - 2048 * 1024
    limits[resource.RLIMIT_AS] = limits[resource.RLIMIT_DATA] = (-1, -1)
    assert _memory._rlimit_room(status) is None


def _fake_proc(tmp_path, cgroup: str, mounts: list[tuple[str, str, str, str]]):
    proc = tmp_path / "proc"
    proc.mkdir(parents=True)
    (proc / "cgroup").write_text(cgroup)
    lines = [
        f"{30 + k} 1 0:{k} {root} {point} rw,relatime - {fs} {fs} {opts}"
        for k, (root, point, fs, opts) in enumerate(mounts)
    ]
    (proc / "mountinfo").write_text("\n".join(lines) + "\n")
    return str(proc)


def test_cgroup_v2_limits_of_the_group_and_its_ancestors(tmp_path):
    fs = tmp_path / "cg2"
    leaf = fs / "user.slice" / "job"
    leaf.mkdir(parents=True)
    (fs / "user.slice" / "memory.max").write_text("3000000000\n")
    (fs / "user.slice" / "memory.current").write_text("2000000000\n")
    (leaf / "memory.max").write_text("max\n")
    (leaf / "memory.current").write_text("5\n")
    proc = _fake_proc(tmp_path, "0::/user.slice/job\n", [("/", str(fs), "cgroup2", "rw")])
    assert _memory._cgroup_room(proc) == 1_000_000_000
    (leaf / "memory.max").write_text("500\n")
    assert _memory._cgroup_room(proc) == 495


def test_cgroup_v1_memory_controller_and_its_unlimited_value(tmp_path):
    fs = tmp_path / "memory"
    leaf = fs / "docker" / "abc"
    leaf.mkdir(parents=True)
    (fs / "memory.limit_in_bytes").write_text("9223372036854771712\n")  # no limit
    (fs / "memory.usage_in_bytes").write_text("123\n")
    (leaf / "memory.limit_in_bytes").write_text(str(2 << 30))
    (leaf / "memory.usage_in_bytes").write_text(str(1 << 30))
    cgroup = "5:cpu,cpuacct:/docker/abc\n4:memory:/docker/abc\n0::/\n"
    mounts = [("/", str(fs), "cgroup", "rw,memory"), ("/", str(tmp_path / "none"), "cgroup2", "")]
    proc = _fake_proc(tmp_path, cgroup, mounts)
    assert _memory._cgroup_room(proc) == 1 << 30
    # A container sees its own cgroup mounted as the root: the mounted part counts.
    mounts = [("/docker/abc", str(leaf), "cgroup", "rw,memory")]
    proc2 = _fake_proc(tmp_path / "container", cgroup, mounts)
    assert _memory._cgroup_room(proc2) == 1 << 30
    (leaf / "memory.limit_in_bytes").write_text("9223372036854771712\n")
    assert _memory._cgroup_room(proc2) is None


def test_budget_is_the_least_room_and_has_a_fallback(monkeypatch):
    monkeypatch.setattr(_memory, "_available", lambda: 10 << 30)
    monkeypatch.setattr(_memory, "_rlimit_room", lambda: 2 << 30)
    monkeypatch.setattr(_memory, "_cgroup_room", lambda: None)
    assert arm5dof.workspace.memory_budget() == int(0.8 * (2 << 30))
    monkeypatch.setattr(_memory, "_available", lambda: None)
    monkeypatch.setattr(_memory, "_rlimit_room", lambda: None)
    assert arm5dof.workspace.memory_budget() == 4 << 30


# --- item 17: oversized work refused before any allocation -----------------------------


def test_oversized_capability_work_is_refused_before_allocating():
    import tracemalloc

    arm = arm5dof.paper_arm()
    tracemalloc.start()
    with pytest.raises(InputError, match="max_configurations"):
        capability_map(arm, voxel=10.0, samples=10**15, progress=no_work)
    with pytest.raises(InputError, match=r"max_pairs"):
        capability_map(arm, voxel=0.05, method="ik", progress=no_work)
    with pytest.raises(InputError, match="max_configurations"):
        capability_map(arm, voxel=10.0, step=0.05, degrees=True, progress=no_work)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    # Before any work or allocation (the sample case built a list of 4.8e8 pieces and
    # was killed); how fast is timed in benchmarks/bench_guards.py.
    assert peak < 1 << 20, peak


def no_work(done, total):
    raise AssertionError(f"work started ({done} of {total}) before the refusal")


def test_lifting_the_guards_meets_the_memory_check_first():
    arm = arm5dof.paper_arm()
    with pytest.raises(MemoryLimitError, match="capability map"):
        capability_map(arm, voxel=0.05, method="ik", max_pairs=None)
    with pytest.raises(MemoryLimitError, match="capability map"):
        capability_map(arm, voxel=0.5, samples=10**15, max_configurations=None, memory_limit=10**6)


def test_huge_placement_region_is_refused_before_allocating():
    arm = arm5dof.paper_arm()
    m = capability_map(arm, voxel=20.0, samples=1000)
    with pytest.raises(InputError, match="max_bases"):
        arm5dof.base_placement(
            arm, [[100.0, 0.0, 18.0]], capability=m, region=((-1e4, 1e4), (-1e4, 1e4)), step=1
        )


# --- item 18: the direction table releases the GIL and is fast --------------------------


def test_fibonacci_directions_lets_other_threads_run():
    # fibonacci_directions(20000) held the GIL for ~10 s. A thread stamping the
    # clock must get to run in the middle of the call (no timing is asserted:
    # only that the stamps interleave with the call).
    stamps: list[float] = []
    stop = threading.Event()

    def stamp() -> None:
        while not stop.is_set():
            stamps.append(time.perf_counter())
            time.sleep(0.0005)

    t = threading.Thread(target=stamp)
    t.start()
    try:
        time.sleep(0.01)
        t0 = time.perf_counter()
        for _ in range(3):
            d = fibonacci_directions(20000)
        t1 = time.perf_counter()
    finally:
        stop.set()
        t.join()
    mid = [s for s in stamps if t0 + 0.25 * (t1 - t0) < s < t1 - 0.25 * (t1 - t0)]
    assert len(mid) > 0
    assert d.shape == (20000, 3) and np.allclose(np.linalg.norm(d, axis=1), 1.0)


@pytest.mark.parametrize("bad", [0, 20001, True, 2.0, "5"])
def test_fibonacci_directions_checks_its_count(bad):
    exc = arm5dof.InputTypeError if isinstance(bad, (bool, float, str)) else InputError
    with pytest.raises(exc, match="directions"):
        fibonacci_directions(bad)
