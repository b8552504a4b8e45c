"""The boundary under adversarial use: fork, memory estimates and guards, and the
errors that must name what went wrong (issue 8)."""

from __future__ import annotations

import pickle
import subprocess
import sys
import textwrap
import threading

import numpy as np
import pytest

import arm5dof
from arm5dof import ArmDefinitionError, InputError, InputTypeError, MemoryLimitError
from arm5dof.cli import main


def _run(code: str, timeout: float = 60) -> str:
    """Runs ``code`` in a fresh interpreter; a hang fails the test instead of CI."""
    r = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert r.returncode == 0, r.stderr
    return r.stdout


# --- fork --------------------------------------------------------------------------


def test_forked_children_after_parallel_work_do_not_hang():
    out = _run(
        """
        import multiprocessing as mp
        import numpy as np
        import arm5dof

        arm = arm5dof.paper_arm()
        q = np.random.default_rng(0).uniform(arm.lower, arm.upper, (4096, 5))
        ref = arm.fk(q)                          # parallel batch in the parent
        arm.ik_batch(arm.position(q[:64]), restarts=1)

        def work(i):
            m = arm5dof.reachability_map(arm, samples=20_000, voxel=5.0, seed=i)
            ik = arm.ik_batch(arm.position(q[:64]), restarts=1)  # parallel IK in the child
            return bool(np.array_equal(arm.fk(q), ref) and ik.success.all()), int(m.total)

        with mp.get_context("fork").Pool(2) as pool:
            print(pool.map(work, range(4)))
        print(np.array_equal(arm.fk(q), ref))    # the parent's pool still works
        """,
        timeout=60,
    )
    assert out.split("\n")[:2] == [str([(True, 20000)] * 4), "True"]


# --- memory ------------------------------------------------------------------------


@pytest.mark.parametrize("manipulability", [False, True])
def test_reachability_map_peak_rss_matches_its_estimate(manipulability):
    # The estimate (from the MemoryLimitError of a budget too small) against the
    # peak resident set of a fresh process that builds the map.
    out = _run(
        f"""
        import re, resource
        import arm5dof

        arm = arm5dof.paper_arm()
        kw = dict(step=10, degrees=True, voxel=0.5, manipulability={manipulability})
        try:
            arm5dof.reachability_map(arm, **kw, memory_limit=10**5)
        except arm5dof.MemoryLimitError as e:
            estimate = int(re.search(r"needs (\\d+) bytes", str(e)).group(1))
        before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
        arm5dof.reachability_map(arm, **kw)
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 - before
        print(estimate, peak)
        """
    )
    estimate, peak = map(int, out.split())
    assert estimate > 20 * 2**20  # large enough to dominate the interpreter's noise
    # Never an undercount (the issue: 1.8-2.3x below). Counters no configuration
    # touched stay untouched zero pages, so the peak may fall below the estimate.
    assert peak <= estimate * 1.25, (estimate, peak)


def test_grid_tables_are_checked_before_allocating():
    arm = arm5dof.Arm.from_dh([("R", 0, 0, 1, 0)], lower=[0], upper=[1.99])
    with pytest.raises(MemoryLimitError, match=r"grid's tables \(99500001 joint values"):
        arm5dof.workspace_grid(arm, 2e-8, memory_limit=10**9)
    with pytest.raises(InputError, match="max_configurations"):
        arm5dof.reachability_map(arm, step=2e-8, voxel=0.1, max_configurations=10**6)


def test_samples_map_of_many_joints_costs_no_grid():
    # joint_box_bounds used to build a 2^dof grid first (and fail at 64 joints with
    # a message about step=).
    arm = arm5dof.Arm.from_dh([("R", 0, 0, 1, 0.3)] * 80, lower=[-1] * 80, upper=[1] * 80)
    m = arm5dof.reachability_map(arm, samples=100, voxel=1.0)
    assert m.total == 100 == m.counts.sum()


def test_impossible_allocations_raise_memory_errors():
    arm = arm5dof.paper_arm()
    with pytest.raises(MemoryLimitError, match="sample_configs"):
        arm5dof._core.sample_configs(arm, 0, 2**62)
    with pytest.raises(InputError, match="stop: expected an integer in"):
        arm5dof._core.Grid(arm, 1.0).positions(0, 2**64)
    # Under an address-space limit, outputs that do not fit are MemoryLimitErrors,
    # both those Rust allocates (>= 256 MiB) and those numpy does.
    out = _run(
        """
        import re, resource
        import numpy as np
        import arm5dof

        arm = arm5dof.Arm.from_dh([("R", 0, 0, 1, 0)] * 7)
        big, small = np.zeros((1 << 22, 7)), np.zeros((1 << 17, 7))
        arm.fk(small)  # start the thread pool before limiting the address space
        vm = int(re.search(r"VmSize:\\s+(\\d+) kB", open("/proc/self/status").read()).group(1))
        limit = vm * 1024 + (64 << 20)
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
        for q in (big, small):  # 4 GiB of frames (Rust), 128 MiB (numpy)
            try:
                arm.fk_frames(q)
            except arm5dof.MemoryLimitError as e:
                print("MemoryLimitError")
        print(arm.fk(small[:10]).shape)
        """
    )
    assert out.split("\n")[:3] == ["MemoryLimitError", "MemoryLimitError", "(10, 4, 4)"]


# --- clear errors ------------------------------------------------------------------


def test_toml_files_that_are_not_utf8_or_too_deep(tmp_path):
    bad = tmp_path / "utf16.toml"
    bad.write_bytes('name = "x"'.encode("utf-16"))
    with pytest.raises(ArmDefinitionError, match="utf16.toml: not a TOML file"):
        arm5dof.Arm.from_toml(bad)
    deep = tmp_path / "deep.toml"
    deep.write_text("rows = " + "[" * 5000 + "]" * 5000)
    with pytest.raises(ArmDefinitionError, match="deep.toml: .*nested too deeply"):
        arm5dof.Arm.from_toml(deep)
    assert main(["ik", "0", "0", "18", "--arm", str(bad)]) == 2


def test_cli_big_integers_are_usage_errors(capsys):
    with pytest.raises(SystemExit) as e:
        main(["ik", "0", "0", "18", "--restarts", "99999999999999999999"])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "--restarts: expected an integer in [0, 1000000]" in err and err.count("\n") == 1


@pytest.mark.parametrize("protocol", range(pickle.HIGHEST_PROTOCOL + 1))
def test_pickle_every_protocol(protocol):
    arm = arm5dof.paper_arm()
    back = pickle.loads(pickle.dumps(arm, protocol=protocol))
    assert back == arm and type(back) is arm5dof.Arm
    np.testing.assert_array_equal(back.fk(arm.qmid), arm.fk(arm.qmid))


def test_arguments_of_the_wrong_type_are_named():
    row = [("R", 0, 0, 1, 0)]
    with pytest.raises(InputTypeError, match="name: expected a string, got int"):
        arm5dof.Arm.from_dh(row, name=5)
    with pytest.raises(InputTypeError, match="modified: expected True or False, got int"):
        arm5dof.Arm.from_dh(row, modified=1)
    with pytest.raises(InputTypeError, match="tol: expected a number, got str"):
        arm5dof.paper_arm().within_limits(np.zeros(5), tol="1")


def test_step_messages_are_short():
    arm = arm5dof.paper_arm()
    with pytest.raises(InputError) as e:
        arm5dof.workspace_grid(arm, 1e-300)
    assert "1e-300" in str(e.value) and len(str(e.value)) < 200
    with pytest.raises(InputError) as e:
        arm5dof.workspace_grid(arm, [1.0, 2.0])
    assert "got shape (2,)" in str(e.value) and "shape shape" not in str(e.value)


def test_out_written_by_another_thread_is_a_clear_error():
    # A thread reading an array that another thread's call is writing (as out=)
    # gets an InputError that says so, never a Rust borrow message.
    arm = arm5dof.Arm.from_dh([("R", 0, 0, 1, 0)] * 3)
    q = np.zeros((1 << 17, 3))
    out = np.zeros((1 << 17, 3))
    done = threading.Event()

    messages = set()

    def writer():
        try:
            for _ in range(20):
                try:
                    arm.position(q, out=out)
                except InputError as e:
                    messages.add(str(e))
        finally:
            done.set()

    t = threading.Thread(target=writer)
    t.start()
    for _ in range(10**6):
        if done.is_set():
            break
        try:
            arm.fk(out)
        except InputError as e:
            messages.add(str(e))
    t.join()
    assert messages <= {
        "q: the array is being written by a running call (it is the out= of a call in "
        "another thread); wait for that call or pass a copy",
        "out: cannot write to the array: it is read-only, or in use by a running call "
        "(in another thread)",
    }


def test_trajectory_and_path_arguments_that_overflow():
    arm = arm5dof.paper_arm()
    q = np.linspace(arm.lower, arm.upper, 4)
    with pytest.raises(InputError, match=r"m: expected an integer in \[2, 10000000\]"):
        arm5dof.stop_and_go(q, m=2**63)
    with pytest.raises(InputError, match="vmax: 1e-320 is too small"):
        arm5dof.stop_and_go(q, vmax=1e-320)
    with pytest.raises(InputError, match="t_knots: a knot spacing of 1e-300 s is too small"):
        arm5dof.stop_and_go(q, t_knots=np.arange(4) * 1e-300)
    with pytest.raises(InputError, match="s: expected finite path parameters"):
        arm5dof.polyline([[0, 0, 0], [1, 1, 1]])(np.array([np.nan]))
    with pytest.raises(InputError, match="spacing: 1e-300 gives"):
        arm5dof.line_path([[0, 0, 0], [1, 1, 1]], spacing=1e-300)
    with pytest.raises(InputError, match="turns: 1e\\+308 turns overflow"):
        arm5dof.spiral(turns=1e308)


def test_loading_a_file_that_is_not_a_map(tmp_path):
    for name, data in (("text.npz", b"hello"), ("zip.npz", b"PK\x03\x04junk")):
        p = tmp_path / name
        p.write_bytes(data)
        with pytest.raises(InputError, match=f"{name}: not a ReachabilityMap file"):
            arm5dof.ReachabilityMap.load(p)
