"""Test helpers that build library objects (the reference itself is dh_reference)."""

from __future__ import annotations

import numpy as np

import arm5dof

from dh_reference import random_chain


def make_random_arm(rng: np.random.Generator, n: int, *, modified: bool = False, **kw):
    """A random mixed R/P arm and its rows (radians), for the reference; ``kw`` go to
    :func:`dh_reference.random_chain`."""
    rows, lower, upper = random_chain(rng, n, **kw)
    arm = arm5dof.Arm.from_dh(rows, lower=lower, upper=upper, modified=modified)
    return arm, rows


def random_q(rng: np.random.Generator, arm, n: int) -> np.ndarray:
    """n configurations drawn uniformly within the arm's limits."""
    return rng.uniform(arm.lower, arm.upper, size=(n, arm.dof))
