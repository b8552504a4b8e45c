"""Runtime behaviour: the GIL is released during batch work; imports stay light."""

from __future__ import annotations

import subprocess
import sys
import threading

import numpy as np

import arm5dof


def test_batch_releases_the_gil(paper):
    Q = np.random.default_rng(0).uniform(paper.lower, paper.upper, (2_000_000, 5))
    counter = [0]
    stop = threading.Event()

    def count():
        while not stop.is_set():
            counter[0] += 1

    t = threading.Thread(target=count)
    t.start()
    try:
        for method in (paper.position, paper.fk):
            c0 = counter[0]
            method(Q)
            c1 = counter[0]
            # Holding the GIL for the whole call would freeze the counting thread.
            assert c1 - c0 > 1000, method
    finally:
        stop.set()
        t.join()


def test_import_does_not_load_matplotlib_or_sympy():
    code = "import sys, arm5dof; print('matplotlib' in sys.modules, 'sympy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


def test_version():
    assert isinstance(arm5dof.__version__, str) and arm5dof.__version__.count(".") == 2
