"""Every array argument is read right whatever its memory layout or dtype.

One table of layouts (:data:`LAYOUTS`) builds, from the same values, arrays that
numpy lays out differently; every public entry point that takes an array must give,
for each of them, exactly (bit for bit, or the same exception and message) what it
gives for the C-contiguous float64 copy ``np.ascontiguousarray(a, np.float64)``.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import arm5dof
from arm5dof import InputError


def _packed(v: np.ndarray) -> np.ndarray:
    """The values as a field of a packed record array: byte strides 4 + 8k, misaligned."""
    if v.ndim == 0:
        rec = np.zeros((), dtype=[("id", "i4"), ("q", "f8")])
    elif v.ndim == 1:
        rec = np.zeros(v.shape, dtype=[("id", "i4"), ("q", "f8")])
    else:
        rec = np.zeros(v.shape[:1], dtype=[("id", "i4"), ("q", "f8", v.shape[1:])])
    rec["q"] = v
    return rec["q"]


def _misaligned(v: np.ndarray) -> np.ndarray:
    return np.frombuffer(b"\0" + v.tobytes(), np.float64, offset=1).reshape(v.shape)


def _negative(v: np.ndarray) -> np.ndarray:
    flip = (slice(None, None, -1),) * v.ndim
    return np.ascontiguousarray(v[flip])[flip]


def _stride0(v: np.ndarray) -> np.ndarray:
    if v.ndim == 0 or len(v) == 0:
        return v
    return np.broadcast_to(v[:1], v.shape)


def _every_other(v: np.ndarray) -> np.ndarray:
    wide = np.zeros(v.shape[:-1] + (2 * v.shape[-1],) if v.ndim else (2,))
    if v.ndim == 0:
        wide[0] = v
        return wide[0:1].reshape(())
    wide[..., ::2] = v
    return wide[..., ::2]


def _read_only(v: np.ndarray) -> np.ndarray:
    c = v.copy()
    c.flags.writeable = False
    return c


#: Layouts numpy can make, each from the same values (C-contiguous float64 ``v``).
LAYOUTS: dict[str, Callable[[np.ndarray], Any]] = {
    "C": lambda v: v.copy(),
    "F": np.asfortranarray,
    "negative strides": _negative,
    "stride 0": _stride0,
    "every other column": _every_other,
    "packed record field": _packed,
    "misaligned": _misaligned,
    "big-endian": lambda v: v.astype(">f8"),
    "read-only": _read_only,
    "float32": lambda v: v.astype(np.float32),
    "int64": lambda v: np.round(v).astype(np.int64),
    "list": lambda v: v.tolist(),
    "0-d": lambda v: np.float64(v.flat[0]) if v.size else np.float64(0.0),
}


def _outcome(f: Callable[[Any], Any], a: Any) -> Any:
    try:
        r = f(a)
    except arm5dof.Arm5dofError as e:
        return ("raises", type(e), str(e))
    return _plain(r)


def _plain(r: Any) -> Any:
    """A comparable, bit-exact summary of a result."""
    if isinstance(r, np.ndarray):
        return ("array", r.dtype.str, r.shape, r.tobytes())
    if isinstance(r, (arm5dof.IKResult, arm5dof.IKBatchResult)):
        names = ("q", "success", "position_error", "task_error", "iterations", "reason")
        return tuple(_plain(np.asarray(getattr(r, k))) for k in names)
    if isinstance(r, arm5dof.Workspace):
        return _plain(r.points)
    return r


ARM = arm5dof.paper_arm()
N_DOF = ARM.dof


def _configs(rng: np.random.Generator, rows: int | None) -> np.ndarray:
    shape = (N_DOF,) if rows is None else (rows, N_DOF)
    return rng.uniform(ARM.lower, ARM.upper, shape)


def _positions(rng: np.random.Generator, rows: int | None) -> np.ndarray:
    return np.round(ARM.position(_configs(rng, rows)), 3)


def _poses(rng: np.random.Generator, rows: int) -> np.ndarray:
    return ARM.fk(_configs(rng, rows))


_IK = {"restarts": 1, "max_iter": 30}

#: Every public entry point that takes an array: (values, call).
ENTRIES: dict[
    str, tuple[Callable[[np.random.Generator, int], np.ndarray], Callable[[Any], Any]]
] = {
    "fk": (_configs, ARM.fk),
    "fk one": (lambda g, n: _configs(g, None), ARM.fk),
    "fk_frames": (_configs, ARM.fk_frames),
    "position": (_configs, ARM.position),
    "jacobian": (_configs, ARM.jacobian),
    "within_limits": (_configs, ARM.within_limits),
    "ik position": (lambda g, n: _positions(g, None), lambda a: ARM.ik(a, **_IK)),
    "ik pose": (lambda g, n: _poses(g, 1)[0], lambda a: ARM.ik(a, **_IK)),
    "ik q0": (
        lambda g, n: _configs(g, None),
        lambda a: ARM.ik([0.0, 100.0, 10.0], q0=a, **_IK),
    ),
    "ik mask": (
        lambda g, n: np.round(g.uniform(0.5, 2.0, 6), 2),
        lambda a: ARM.ik(_poses(np.random.default_rng(1), 1)[0], mask=a, **_IK),
    ),
    "ik_batch positions": (_positions, lambda a: ARM.ik_batch(a, **_IK)),
    "ik_batch poses": (_poses, lambda a: ARM.ik_batch(a, **_IK)),
    "ik_path": (_positions, lambda a: ARM.ik_path(a, **_IK)),
    "limits": (
        lambda g, n: np.round(g.uniform(-3.0, 0.0, N_DOF), 2),
        lambda a: arm5dof.Arm.from_dh(arm5dof.PAPER_DH_ROWS, lower=a, upper=np.ones(N_DOF)),
    ),
    "step": (
        lambda g, n: np.round(g.uniform([0.3, 40, 0.3, 0.3, 0.3], [0.6, 90, 0.6, 0.6, 0.6]), 2),
        lambda a: arm5dof.workspace_grid(ARM, a),
    ),
}


@settings(max_examples=60, deadline=None)
@given(
    entry=st.sampled_from(sorted(ENTRIES)),
    layout=st.sampled_from(sorted(LAYOUTS)),
    rows=st.integers(0, 3),
    seed=st.integers(0, 2**32 - 1),
)
def test_every_layout_reads_as_its_c_contiguous_copy(entry, layout, rows, seed):
    values, call = ENTRIES[entry]
    v = np.ascontiguousarray(values(np.random.default_rng(seed), rows), dtype=np.float64)
    a = LAYOUTS[layout](v)
    assert _outcome(call, a) == _outcome(call, _c_copy(a))


def _c_copy(a: Any) -> np.ndarray:
    """The C-contiguous, aligned float64 copy (0-d stays 0-d)."""
    return np.array(a, dtype=np.float64, order="C")


@pytest.mark.parametrize("layout", sorted(LAYOUTS))
def test_every_layout_of_a_batch(layout):
    # The reproducers: F-ordered IK targets solved as given, packed fields
    # and misaligned arrays read right; each layout against the plain float64 copy.
    rng = np.random.default_rng(7)
    q = _configs(rng, 6)
    a = LAYOUTS[layout](q)
    ref = _c_copy(a)
    for f in (ARM.fk, ARM.position, ARM.jacobian, ARM.fk_frames, ARM.within_limits):
        assert _outcome(f, a) == _outcome(f, ref)
    if np.ndim(ref) == 2:
        p = ARM.position(ref)
        r = ARM.ik_batch(LAYOUTS[layout](p) if layout != "int64" else p, **_IK)
        np.testing.assert_allclose(ARM.position(r.q)[r.success], p[r.success], atol=1e-6)


def test_fortran_path_is_solved_as_given():
    x, y, z = arm5dof.spiral().T
    path = np.vstack([x, y, z]).T  # F-ordered: the usual way to build a path
    assert path.flags.f_contiguous and not path.flags.c_contiguous
    r = ARM.ik_path(path)
    assert r.success.all()
    np.testing.assert_allclose(ARM.position(r.q), path, atol=1e-6)


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda s: np.empty(s, order="F"), "C-contiguous"),
        (lambda s: _misaligned(np.empty(s)), "aligned"),
        (lambda s: np.empty(s, ">f8"), "float64"),
        (lambda s: _read_only(np.empty(s)), "read-only"),
        (lambda s: np.empty(s, np.float32), "float64"),
    ],
)
def test_out_must_be_plain_writeable_float64(make, match):
    with pytest.raises(InputError, match=match):
        ARM.fk(np.zeros((3, N_DOF)), out=make((3, 4, 4)))


def test_out_overlap_through_another_base_object():
    # Two np.frombuffer views of one buffer have different base objects; numpy's
    # overlap test still sees them overlap.
    buf = bytearray(8 * 64)
    q = np.frombuffer(buf, np.float64, count=3 * N_DOF).reshape(3, N_DOF)
    out = np.frombuffer(buf, np.float64, count=9, offset=8 * 4).reshape(3, 3)
    with pytest.raises(InputError, match="out: shares memory with q"):
        ARM.position(q, out=out)
    # The next bytes of the same buffer do not overlap.
    after = np.frombuffer(buf, np.float64, count=9, offset=8 * 3 * N_DOF).reshape(3, 3)
    ARM.position(q, out=after)
    np.testing.assert_array_equal(after, ARM.position(q.copy()))
    # Interleaved but disjoint views are accepted (exact test, not bounds).
    base = np.zeros((3, 2 * N_DOF))
    q2, out2 = base[:, 0::2], np.zeros((3, 3))
    ARM.position(q2, out=out2)
    np.testing.assert_array_equal(out2, ARM.position(np.ascontiguousarray(q2)))


def test_bools_are_refused_in_lists_too():
    for bad in ([True, 0.1, 0.1, 0.1, 0.1], [[0.0, 1.0, 0.0, np.True_, 0.0]]):
        with pytest.raises(arm5dof.InputTypeError, match="q: expected real numbers"):
            ARM.fk(bad)
    with pytest.raises(arm5dof.InputTypeError, match="rows\\[0\\].theta"):
        arm5dof.Arm.from_dh([("R", True, 0, 1, 0)])
    with pytest.raises(arm5dof.InputTypeError, match="lower"):
        arm5dof.Arm.from_dh([("R", 0, 0, 1, 0)], lower=[False])
