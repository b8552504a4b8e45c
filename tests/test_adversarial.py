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
