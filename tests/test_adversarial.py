"""Inputs that used to hang, abort or crash the interpreter (issue 20, items 13-18).

Each runs in a child interpreter with a timeout and, where memory is the point, an
address-space limit (``RLIMIT_AS``, as ``ulimit -v``): a hang, an abort ("memory
allocation of ... failed") or a segfault then fails the test instead of the run.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

#: The address-space limit of the children that test memory: 1 GiB.
ADDRESS_SPACE = 1 << 30

#: Prepended to every child: the limit, then Python's Ctrl-C handler (a CI started
#: as a shell's background job inherits SIGINT ignored, and Python then installs
#: none, so the interrupt would be lost).
PRELUDE = """
import resource, signal, sys, time
if {limit}:
    resource.setrlimit(resource.RLIMIT_AS, ({limit}, {limit}))
signal.signal(signal.SIGINT, signal.default_int_handler)
import numpy as np
import arm5dof
"""

#: Bounded thread and malloc-arena counts, so that the virtual memory a child
#: reserves at start does not grow with the machine's core count.
CHILD_ENV = {**os.environ, "RAYON_NUM_THREADS": "2", "MALLOC_ARENA_MAX": "2"}


def run_child(code: str, *, limit: int = 0, timeout: float = 60) -> str:
    """Runs ``code`` in a fresh interpreter (with ``RLIMIT_AS = limit`` when
    non-zero); returns its output, failing on a non-zero exit or a timeout."""
    script = PRELUDE.format(limit=limit) + textwrap.dedent(code)
    r = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=CHILD_ENV,
    )
    assert r.returncode == 0, f"exit {r.returncode}: {r.stderr[-2000:]}"
    return r.stdout


# --- item 13: kinematic loops and duplicate names in a URDF ------------------------

URDF_LOOP = """
links = "".join(f'<link name="{n}"/>' for n in ["r", "s", "c1", "c2"])
def j(name, p, c):
    return (f'<joint name="{name}" type="continuous"><parent link="{p}"/>'
            f'<child link="{c}"/></joint>')
xml = f'<robot name="t">{links}{j("rs", "r", "s")}{j("j12", "c1", "c2")}{j("j21", "c2", "c1")}</robot>'
"""


@pytest.mark.parametrize(
    "kwargs", ["base_link='c1'", "tip_link='c1'", "", "base_link='r', tip_link='s'"]
)
def test_urdf_loop_is_refused_naming_it(kwargs):
    out = run_child(
        URDF_LOOP
        + f"""
try:
    arm5dof.Arm.from_urdf(xml, {kwargs})
except arm5dof.ArmDefinitionError as e:
    print(e)
""",
        limit=ADDRESS_SPACE,
        timeout=30,
    )
    assert 'the joints ["j12", "j21"] form a loop "c1" -> "c2" -> "c1"' in out, out


# --- item 14: deeply nested XML ------------------------------------------------------


@pytest.mark.parametrize("depth", [20_000, 1_000_000])
def test_deeply_nested_unknown_elements_are_skipped(depth):
    # a recursive parser overflowed the stack (SIGSEGV) at 20,000 levels; the
    # reader is iterative, so nesting costs memory in proportion to the text only
    out = run_child(
        f"""
joint = ('<joint name="j" type="continuous"><parent link="a"/><child link="b"/>'
         '<origin xyz="0 0 1"/></joint>')
deep = ('<robot name="t"><link name="a"/>' + "<x>" * {depth} + "</x>" * {depth}
        + '<link name="b"/>' + joint + "</robot>")
arm = arm5dof.Arm.from_urdf(deep)
print(arm.joint_names, arm.position([0.0]).tolist())
""",
        limit=ADDRESS_SPACE,
        timeout=60,
    )
    assert out.strip() == "['j'] [0.0, 0.0, 1.0]"


# --- item 16: aborts under an address-space limit ------------------------------------


@pytest.mark.parametrize(
    "call",
    [
        "arm.ik_batch(np.tile(arm.position(arm.qmid), (6_000_000, 1)), restarts=0)",
        "arm.ik_path(np.tile(arm.position(arm.qmid), (5_000_000, 1)), restarts=0)",
    ],
)
def test_large_ik_calls_raise_memory_limit_error_under_rlimit_as(call):
    # under 1 GiB of address space these aborted the interpreter ("memory
    # allocation of 240000000 bytes failed"): every buffer that scales with the
    # input is estimated and allocated fallibly
    out = run_child(
        f"""
arm = arm5dof.paper_arm()
try:
    {call}
except arm5dof.MemoryLimitError as e:
    print("MemoryLimitError:", e)
""",
        limit=ADDRESS_SPACE,
        timeout=120,
    )
    name = call.split("(")[0].removeprefix("arm.")
    assert out.startswith(f"MemoryLimitError: {name}") and "targets" in out, out


# --- item 18: Ctrl-C and timeout inside long IK attempts -----------------------------

#: A 3,000-joint chain: one Levenberg-Marquardt iteration of a pose target factors
#: a 3,000 x 3,000 matrix (seconds of work), so polling only between restarts
#: missed the timeout, and Ctrl-C, by the length of an attempt (a minute or more).
BIG_CHAIN = """
n = 3000
rng = np.random.default_rng(0)
rows = [("R", 0.0, 0.0, 1.0 / n, float(a)) for a in rng.uniform(-1.5, 1.5, n)]
big = arm5dof.Arm.from_dh(rows, lower=[-3.0] * n, upper=[3.0] * n)
"""


def test_timeout_is_honoured_inside_an_attempt():
    out = run_child(
        BIG_CHAIN
        + """
import threading
count = [0]
def spin():
    while count[0] >= 0:
        count[0] += 1
threading.Thread(target=spin, daemon=True).start()
time.sleep(0.1)
before = count[0]
r = big.ik(big.fk(rng.uniform(-0.5, 0.5, n)), timeout=0.5)
during = count[0] - before
count[0] = -(10**18)
print(r.reason, r.success, bool(big.within_limits(r.q)), during > 1000)
""",
        timeout=60,
    )
    # "during": another Python thread ran while the solver worked (GIL released)
    assert out.split() == ["timeout", "False", "True", "True"], out


def interrupt_child(code: str, *, grace: float = 30) -> str:
    """Starts ``code`` (which prints "ready" first), sends SIGINT once it is ready,
    and returns its output; the child must exit 0 before ``grace`` seconds."""
    script = PRELUDE.format(limit=0) + textwrap.dedent(code)
    child = subprocess.Popen(
        [sys.executable, "-c", script],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=CHILD_ENV,
    )
    try:
        assert child.stdout is not None
        assert child.stdout.readline().strip() == "ready"
        time.sleep(0.3)
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=grace)
    finally:
        child.kill()
    assert child.returncode == 0, err[-2000:]
    return out


def test_ctrl_c_stops_one_long_ik_attempt():
    out = interrupt_child(
        BIG_CHAIN
        + """
target = big.fk(rng.uniform(-0.5, 0.5, n))
print("ready", flush=True)
try:
    big.ik(target, restarts=0)
except KeyboardInterrupt:
    print("interrupted", flush=True)
"""
    )
    assert out.strip() == "interrupted"


def test_time_optimal_on_a_fine_grid_raises_memory_limit_error_under_rlimit_as():
    # 2 segments x 2,000,000 steps: the grid's tables aborted the interpreter
    out = run_child(
        """
q = np.array([[0.0] * 5, [0.5] * 5, [0.2, 0.4, 0.1, 0.3, 0.2]])
try:
    arm5dof.time_optimal(q, vmax=1.0, amax=1.0, per_segment=2_000_000)
except arm5dof.MemoryLimitError as e:
    print("MemoryLimitError:", e)
""",
        limit=ADDRESS_SPACE,
        timeout=120,
    )
    assert out.startswith("MemoryLimitError:"), out


def test_ctrl_c_stops_time_optimal_on_many_knots():
    # 100,000 knots: minutes of TOPP-RA passes, which ignored SIGINT until the end
    out = interrupt_child(
        """
import scipy.interpolate  # (imported by time_optimal: loaded before the signal)
rng = np.random.default_rng(0)
q = np.cumsum(rng.uniform(-0.05, 0.05, (100_000, 5)), axis=0)
print("ready", flush=True)
try:
    arm5dof.time_optimal(q, vmax=1.0, amax=1.0)
except KeyboardInterrupt:
    print("interrupted", flush=True)
"""
    )
    assert out.strip() == "interrupted"
