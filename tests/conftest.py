import os
import sys

import numpy as np
import pytest

# The tests import the installed package; only the reference helpers live here.
sys.path.insert(0, os.path.dirname(__file__))

import arm5dof  # noqa: E402


@pytest.fixture
def paper():
    return arm5dof.paper_arm()


@pytest.fixture
def rng():
    return np.random.default_rng(42)
