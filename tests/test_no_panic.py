"""Random, malformed input to every entry point: a result or an input error, never a
Rust panic. The bindings turn a caught panic into ``InternalError`` (pyo3's
PanicException derives from BaseException and would escape ``except Exception``);
the errors accepted below are the input classes only, so a panic fails the test."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import arm5dof

ARM = arm5dof.paper_arm()
values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e308, -1e308, 5e-324, 1e6, -1e6]),
)
moderate = st.one_of(st.floats(-300, 300), values)
arrays = hnp.arrays(
    np.float64,
    hnp.array_shapes(min_dims=0, max_dims=4, min_side=0, max_side=6),
    elements=values,
)


def shaped(*shapes):
    """Arrays of the shapes a call accepts (mostly moderate values), or any array."""
    return st.one_of(arrays, hnp.arrays(np.float64, st.sampled_from(shapes), elements=moderate))


configs = shaped((5,), (7, 5), (0, 5), (1, 5))
targets = shaped((3,), (6, 3), (0, 3), (4, 4), (3, 4, 4))


#: What bad input may raise (ArmDefinitionError is an InputError); not InternalError.
INPUT_ERRORS = (arm5dof.InputError, arm5dof.InputTypeError, arm5dof.MemoryLimitError)


def call(fn, *args, **kwargs):
    try:
        return fn(*args, **kwargs)
    except INPUT_ERRORS:
        return None


@settings(max_examples=300, deadline=None)
@given(q=configs)
def test_fk_family(q):
    for f in (ARM.fk, ARM.fk_frames, ARM.position, ARM.jacobian, ARM.within_limits):
        out = call(f, q)
        if out is not None and np.all(np.isfinite(q)) and np.abs(q).max(initial=0) < 1e6:
            assert np.all(np.isfinite(np.asarray(out, dtype=float)))


@settings(max_examples=200, deadline=None)
@given(target=targets, q0=st.one_of(st.none(), configs))
def test_ik_family(target, q0):
    for f in (ARM.ik, ARM.ik_batch, ARM.ik_path):
        out = call(f, target, q0=q0, restarts=1, max_iter=20)
        if out is not None:
            q = np.asarray(out.q)
            assert np.all(q >= ARM.lower) and np.all(q <= ARM.upper)


@settings(max_examples=100, deadline=None)
@given(
    step=st.one_of(values, hnp.arrays(np.float64, st.integers(0, 7), elements=values)),
    voxel=values,
    samples=st.one_of(st.none(), st.integers(-5, 50)),
)
def test_workspace_family(step, voxel, samples):
    ws = call(arm5dof.workspace_grid, ARM, step, memory_limit=1 << 24)
    call(arm5dof.iter_workspace, ARM, step, memory_limit=1 << 24)
    if samples is not None:
        call(arm5dof.reachability_map, ARM, samples=samples, voxel=voxel, memory_limit=1 << 24)
    elif ws is not None:
        # only grids that passed the 16 MB guard (<= 0.7 M configurations): a valid
        # fine step would enumerate for hours, which is a request, not an error
        assert np.all(np.isfinite(ws.points))
        call(arm5dof.reachability_map, ARM, step=step, voxel=voxel, memory_limit=1 << 24)
    else:
        call(arm5dof.reachability_map, ARM, step=step, voxel=-1.0)
