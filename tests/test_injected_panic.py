"""A panic inside a map or grid worker reaches Python as ``InternalError``, and the
no-panic tests' ``call`` (which accepts the input-error classes only) lets it through,
so those tests would fail on a real panic. The panic is injected by the core's
test hook ``ARM5DOF_TEST_PANIC=<site>`` (rust/src/fault.rs), in a subprocess."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = """
import sys
sys.path.insert(0, {tests!r})
import arm5dof
from test_no_panic import call
arm = arm5dof.paper_arm()
calls = {{
    "map worker": lambda: call(arm5dof.reachability_map, arm, samples=5000, voxel=20.0),
    "grid worker": lambda: next(iter(call(arm5dof.iter_workspace, arm, 30.0, degrees=True))),
}}
try:
    calls[{site!r}]()
except arm5dof.InternalError as e:
    print("InternalError", isinstance(e, arm5dof.Arm5dofError), e)
else:
    print("no error")
"""


@pytest.mark.parametrize("site", ["map worker", "grid worker"])
def test_an_injected_worker_panic_is_an_internal_error_the_no_panic_tests_refuse(site):
    env = dict(os.environ, ARM5DOF_TEST_PANIC=site)
    script = SCRIPT.format(tests=str(Path(__file__).parent), site=site)
    run = subprocess.run(
        [sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=120
    )
    assert run.returncode == 0, run.stderr
    assert run.stdout.startswith("InternalError True"), run.stdout + run.stderr
    assert f"injected at {site}" in run.stdout
