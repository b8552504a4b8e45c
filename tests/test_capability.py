"""Capability maps against an independent numpy binning of the same configurations."""

from __future__ import annotations

import numpy as np
import pytest

import arm5dof
from arm5dof import _core
from arm5dof import capability as cap
from arm5dof.capability import CapabilityMap, capability_map, fibonacci_directions

AXES = {
    "x": (0, 1.0),
    "y": (1, 1.0),
    "z": (2, 1.0),
    "-x": (0, -1.0),
    "-y": (1, -1.0),
    "-z": (2, -1.0),
}


def map_pairs(m: CapabilityMap) -> set[tuple[int, int, int, int]]:
    """Every (lattice i, j, k, direction) pair the map holds."""
    d = np.arange(len(m.directions))
    on = (m.bits[..., d // 64] >> (d % 64).astype(np.uint64)) & np.uint64(1) != 0
    base = np.round(m.origin / m.voxel).astype(np.int64)
    idx = np.argwhere(on)
    return {(int(i + base[0]), int(j + base[1]), int(k + base[2]), int(s)) for i, j, k, s in idx}


def reference(points, approach, voxel, directions):
    """Lattice voxel and nearest direction of every configuration, in plain numpy:
    the largest dot product (first index on ties), and the gap to the second."""
    vox = np.floor(points * (1.0 / voxel)).astype(np.int64)
    dots = (
        approach[:, 0:1] * directions[None, :, 0]
        + approach[:, 1:2] * directions[None, :, 1]
        + approach[:, 2:3] * directions[None, :, 2]
    )
    j = np.argmax(dots, axis=1)
    top2 = np.sort(dots, axis=1)[:, -2:] if dots.shape[1] > 1 else np.zeros((len(dots), 2))
    return vox, j, top2[:, 1] - top2[:, 0]


def approach_of(poses: np.ndarray, axis: str) -> np.ndarray:
    c, sign = AXES[axis]
    return sign * poses[:, :3, c]


@pytest.mark.parametrize("axis", ["z", "-x"])
def test_samples_equal_numpy_binning(axis):
    arm = arm5dof.paper_arm()
    n, voxel = 30_000, 7.0
    m = capability_map(arm, voxel=voxel, samples=n, seed=3, directions=60, approach_axis=axis)
    q = np.asarray(_core.sample_configs(arm, 0, n, seed=3))
    t = arm.fk(q)
    vox, j, _ = reference(t[:, :3, 3], approach_of(t, axis), voxel, m.directions)
    want = {(int(a), int(b), int(c), int(d)) for (a, b, c), d in zip(vox, j)}
    assert map_pairs(m) == want
    assert m.total == n
    # Every sample is reachable in the map.
    assert m.reachable(t[:, :3, 3], approach_of(t, axis)).all()


def test_grid_equals_numpy_binning():
    arm = arm5dof.paper_arm()
    voxel = 5.0
    m = capability_map(arm, voxel=voxel, step=10, degrees=True, directions=100)
    grid = _core.Grid(arm, 10, degrees=True)
    ws = arm5dof.workspace_grid(arm, 10, degrees=True)
    # Positions as the kernel computes them (grid points can sit on voxel faces);
    # directions from the FK of every configuration.
    t = arm.fk(ws.q(np.arange(ws.count)))
    vox, j, gap = reference(np.asarray(grid.positions()), t[:, :3, 2], voxel, m.directions)
    got = map_pairs(m)
    sure = gap > 1e-12
    want = {(int(a), int(b), int(c), int(d)) for (a, b, c), d in zip(vox[sure], j[sure])}
    assert want <= got
    assert len(got - want) <= int((~sure).sum())
    assert m.total == ws.count


def test_pieces_merge_exactly(monkeypatch):
    arm = arm5dof.paper_arm()
    whole = capability_map(arm, voxel=6.0, samples=50_000, seed=1, directions=80)
    monkeypatch.setattr(cap, "SAMPLE_PIECE", 7 * 4096 + 5)
    parts = capability_map(arm, voxel=6.0, samples=50_000, seed=1, directions=80)
    assert np.array_equal(whole.bits, parts.bits)
    assert np.array_equal(whole.origin, parts.origin)
    seen = []
    capability_map(arm, voxel=6.0, samples=50_000, progress=lambda a, b: seen.append((a, b)))
    assert seen[-1] == (50_000, 50_000) and len(seen) == 2


def test_index_counts_and_queries(tmp_path):
    arm = arm5dof.paper_arm()
    m = capability_map(arm, voxel=8.0, samples=20_000, directions=130)
    bits = np.unpackbits(m.bits.view(np.uint8), axis=-1, bitorder="little")
    assert np.array_equal(m.counts, bits.sum(axis=-1))
    assert np.array_equal(m.index, m.counts / 130)
    assert 0 < m.index.max() <= 1 and m.index.min() >= 0
    assert m.occupied == np.count_nonzero(m.counts)
    i, j, k = np.argwhere(m.counts > 0)[0]
    centre = m.origin + m.voxel * (np.array([i, j, k]) + 0.5)
    at = m.directions_at(centre)
    assert at.sum() == m.counts[i, j, k]
    assert m.reachable(np.tile(centre, (130, 1)), m.directions).tolist() == at.tolist()
    assert not m.reachable([1e6, 0, 0], [0, 0, 1])
    path = tmp_path / "cap.npz"
    m.save(path)
    back = CapabilityMap.load(path)
    assert np.array_equal(back.bits, m.bits) and np.array_equal(back.directions, m.directions)
    assert repr(back) == repr(m) and "130 directions" in repr(m)
    np.savez(tmp_path / "other.npz", x=1)
    with pytest.raises(arm5dof.InputError, match="not a CapabilityMap"):
        CapabilityMap.load(tmp_path / "other.npz")


def test_fibonacci_directions_are_near_uniform():
    d = fibonacci_directions(200)
    assert d.shape == (200, 3)
    assert np.allclose(np.linalg.norm(d, axis=1), 1.0)
    assert abs(d.mean(axis=0)).max() < 0.01
    # Nearest-neighbour angles within a factor 1.5 of each other.
    dots = d @ d.T
    np.fill_diagonal(dots, -1)
    nn = np.arccos(dots.max(axis=1))
    assert nn.max() / nn.min() < 1.5
    # Explicit directions are accepted and normalised.
    m = capability_map(arm5dof.paper_arm(), voxel=20.0, samples=2000, directions=2 * d[:10] / 2)
    assert len(m.directions) == 10


def test_bad_input():
    arm = arm5dof.paper_arm()
    err = arm5dof.InputError
    with pytest.raises(err, match="method"):
        capability_map(arm, voxel=5.0, method="flood")
    with pytest.raises(err, match="approach_axis"):
        capability_map(arm, voxel=5.0, approach_axis="w")
    with pytest.raises(err, match="voxel"):
        capability_map(arm, voxel=0.0)
    with pytest.raises(err, match="directions"):
        capability_map(arm, voxel=5.0, directions=np.ones((4, 2)))
    with pytest.raises(err, match="directions"):
        capability_map(arm, voxel=5.0, directions=np.ones((4, 3)))
    with pytest.raises(err, match="directions"):
        capability_map(arm, voxel=5.0, directions=0)
    with pytest.raises(err, match="both"):
        capability_map(arm, voxel=5.0, step=10, samples=10)
    with pytest.raises(arm5dof.MemoryLimitError, match="capability map"):
        capability_map(arm, voxel=0.5, samples=10, memory_limit=1 << 20)
    with pytest.raises(arm5dof.InputTypeError):
        capability_map("arm", voxel=5.0)
    m = capability_map(arm, voxel=20.0, samples=1000, directions=10)
    with pytest.raises(err, match="approach"):
        m.reachable([0, 0, 0], [0, 0, 0])
    with pytest.raises(err, match="shape"):
        m.reachable(np.zeros((3, 3)), np.ones((2, 3)))


def test_plots_and_cli(tmp_path):
    import arm5dof.plot as P
    from arm5dof.cli import main

    m = capability_map(arm5dof.paper_arm(), voxel=8.0, samples=20_000)
    fig = P.capability(m)
    assert fig.axes[0].images[0].get_array().max() == pytest.approx(m.index.max())
    fig = P.capability(m, axis="x", index=-1)
    assert fig.axes[0].images[0].get_array().shape == (m.shape[2], m.shape[1])
    fig = P.capability(m, view="3d", max_points=50)
    assert len(fig.axes[0].collections[0].get_offsets()) == 50
    with pytest.raises(arm5dof.InputError, match="view"):
        P.capability(m, view="4d")
    with pytest.raises(arm5dof.InputTypeError):
        P.capability(object())
    out = tmp_path / "map.npz"
    png = tmp_path / "map.png"
    argv = ["capability", "--voxel", "8", "--samples", "20000", "--out", str(out)]
    assert main([*argv, "--plot", str(png), "-q"]) == 0
    back = CapabilityMap.load(out)
    assert np.array_equal(back.bits, m.bits) and png.stat().st_size > 0
    assert main(["capability", "--voxel", "8", "--out", str(tmp_path / "x.txt")]) == 2
    assert main([*argv, "--axis", "w"]) == 2


def targets_of(m: CapabilityMap, pairs) -> np.ndarray:
    """Pose targets (K, 4, 4) at the voxel centres whose z axis is the direction."""
    out = np.tile(np.eye(4), (len(pairs), 1, 1))
    for r, (i, j, k, s) in enumerate(pairs):
        z = m.directions[s]
        h = np.array([1.0, 0, 0]) if abs(z[0]) < 0.9 else np.array([0, 1.0, 0])
        x = np.cross(h, z)
        x /= np.linalg.norm(x)
        out[r, :3, :3] = np.column_stack([x, np.cross(z, x), z])
        out[r, :3, 3] = (np.array([i, j, k]) + 0.5) * m.voxel
    return out


#: A 6-DOF arm with a spherical wrist, lengths in mm, limits +-180 deg.
SIX_DOF = [
    ("R", 0, 0, 0, 90),
    ("R", 0, 0, 100, 0),
    ("R", 90, 0, 0, 90),
    ("R", 0, 100, 0, -90),
    ("R", 0, 0, 0, 90),
    ("R", 0, 30, 0, 0),
]


@pytest.fixture(scope="module")
def ik_maps():
    arm = arm5dof.Arm.from_dh(SIX_DOF, lower=[-180] * 6, upper=[180] * 6, degrees=True)
    kw = {"voxel": 50.0, "directions": 20}
    ik = capability_map(arm, method="ik", **kw)
    return arm, ik, capability_map(arm, samples=10**6, **kw)


def test_ik_method_claims_are_verified(ik_maps):
    arm, m, _ = ik_maps
    assert m.method == "ik" and m.occupied > 0
    pairs = sorted(map_pairs(m))
    t = targets_of(m, pairs)
    r = arm.ik_batch(
        t, mask=[1, 1, 1, 1, 1, 0], mask_frame="target", tol=1e-6, orientation_tol=1e-6
    )
    q = np.asarray(r.q)
    ok = np.asarray(r.success)
    assert ok.mean() > 0.99, f"{(~ok).sum()} of {len(ok)} claims not re-solved"
    q = q[ok]
    assert all(arm.within_limits(qi) for qi in q)
    f = arm.fk(q)
    assert np.abs(f[:, :3, 3] - t[ok, :3, 3]).max() <= 1e-5
    cos = np.sum(f[:, :3, 2] * t[ok, :3, 2], axis=1)
    assert np.arccos(np.clip(cos, -1, 1)).max() <= 1e-5


def test_ik_method_witnesses_are_the_map(ik_maps):
    # The engine's own configurations: exactly the claimed pairs, each inside the
    # limits with its FK at the voxel centre and its z axis on the direction.
    arm, m, _ = ik_maps
    base, dims = _core.arm_frame(arm, m.voxel)
    acc = _core.CapabilityAccumulator(base, dims, m.voxel, m.directions, per_thread=False)
    rows = range(0, dims[0] * dims[1], 3)  # a third of the rows keeps the test short
    parts = [acc.ik_row(arm, r) for r in rows]
    v = np.concatenate([p[0] for p in parts])
    s = np.concatenate([p[1] for p in parts])
    q = np.concatenate([p[2] for p in parts])
    ijk = np.column_stack(np.unravel_index(v, dims)) + np.asarray(base)
    got = {(int(a), int(b), int(c), int(d)) for (a, b, c), d in zip(ijk, s)}
    picked = {(i, j) for i, j in np.ndindex(dims[0], dims[1]) if (i * dims[1] + j) % 3 == 0}
    want = {p for p in map_pairs(m) if (p[0] - base[0], p[1] - base[1]) in picked}
    assert len(want) > 100 and got == want
    assert all(arm.within_limits(qi) for qi in q)
    f = arm.fk(q)
    centres = (ijk + 0.5) * m.voxel
    assert np.linalg.norm(f[:, :3, 3] - centres, axis=1).max() <= 1e-6
    cos = np.sum(f[:, :3, 2] * m.directions[s], axis=1)
    assert np.arccos(np.clip(cos, -1, 1)).max() <= 1e-5
    with pytest.raises(arm5dof.InputError, match="start, stop"):
        acc.ik_row(arm, dims[0] * dims[1])


def test_ik_method_covers_the_sampled_directions(ik_maps):
    # A sample in a voxel and direction bin is not at the voxel centre and bin
    # direction, so near the workspace's boundary the two methods differ. Inside
    # the arm's dexterous shell (wrist centre within 200 mm of the shoulder at the
    # origin, tool 30 mm beyond it: every direction reachable at 30..170 mm) the
    # samples see every direction, and so does the IK map up to the solver's
    # misses (random restarts: 1 of 2720 pairs with the default 10, ~400 with 3).
    arm, m, s = ik_maps
    ik, sampled = map_pairs(m), map_pairs(s)

    def inner(p):
        return 40.0 <= np.linalg.norm((np.array(p[:3]) + 0.5) * m.voxel) <= 160.0

    ik_in = {p for p in ik if inner(p)}
    sampled_in = {p for p in sampled if inner(p)}
    voxels_in = {p[:3] for p in sampled_in}
    assert len(voxels_in) > 50
    assert len(sampled_in) == len(voxels_in) * len(m.directions)
    assert ik_in <= sampled_in
    assert len(sampled_in - ik_in) <= 0.01 * len(sampled_in)
    assert len(sampled & ik) > 0.5 * len(sampled)
    assert m.total == int(np.prod(_core.arm_frame(arm, m.voxel)[1])) * len(m.directions)


def test_core_bad_input_raises_package_errors():
    arm = arm5dof.paper_arm()
    d = fibonacci_directions(10)
    err = arm5dof.InputError
    with pytest.raises(err, match="approach"):
        _core.nearest_directions(d, [[np.nan, 0, 0]])
    with pytest.raises(err, match="directions"):
        _core.nearest_directions(np.zeros((3, 3)), [[1.0, 0, 0]])
    base, dims = _core.arm_frame(arm, 20.0)
    with pytest.raises(err, match="dims: expected at least one voxel along every axis"):
        _core.CapabilityAccumulator(base, [0, 1, 1], 20.0, d)
    with pytest.raises(err, match="approach_axis"):
        _core.CapabilityAccumulator(base, dims, 20.0, d, approach_axis="q")
    acc = _core.CapabilityAccumulator(base, dims, 20.0, d)
    grid = _core.Grid(arm, 20, degrees=True)
    with pytest.raises(err, match="start, stop"):
        acc.add_grid(grid, 0, grid.count + 1)
    with pytest.raises(err, match="tol"):
        acc.add_ik(arm, 0, 1, tol=float("nan"))
    acc.finish()
    with pytest.raises(err, match="finished"):
        acc.finish()
    with pytest.raises(err, match="voxel"):
        _core.reach_samples_range(arm, 0.0, 0, 10)


# --- issue 20 -------------------------------------------------------------------------


# Voxel sizes the paper arm's maps refused (64 of 380 did; these are the issue's).
ODD_VOXELS = [1.15, 1.45, 2.2, 2.35, 6.15]


@pytest.mark.parametrize("voxel", ODD_VOXELS)
def test_every_voxel_size_works_and_matches_numpy(voxel):
    # Item 1: the pieces rebuilt the voxel box from coordinates and refused it
    # ("base, dims: not a voxel box of voxel 2.2").
    arm = arm5dof.paper_arm()
    n = 3000
    m = capability_map(arm, voxel=voxel, samples=n, seed=1, directions=40)
    q = np.asarray(_core.sample_configs(arm, 0, n, seed=1))
    t = arm.fk(q)
    vox, j, _ = reference(t[:, :3, 3], t[:, :3, 2], voxel, m.directions)
    assert map_pairs(m) == {(int(a), int(b), int(c), int(d)) for (a, b, c), d in zip(vox, j)}
    # The map and a reachability map of the same voxel share one lattice.
    r = arm5dof.reachability_map(arm, samples=n, seed=1, voxel=voxel)
    assert np.array_equal(r.base, m.base) and np.array_equal(r.counts > 0, m.counts > 0)
    assert np.array_equal(m.origin, m.base * voxel)


def test_ur5_sized_voxels_work():
    rows = [
        ("R", 0, 0.089159, 0, 90),
        ("R", 0, 0, -0.425, 0),
        ("R", 0, 0, -0.39225, 0),
        ("R", 0, 0.10915, 0, 90),
        ("R", 0, 0.09465, 0, -90),
        ("R", 0, 0.0823, 0, 0),
    ]
    ur5 = arm5dof.Arm.from_dh(rows, lower=[-360] * 6, upper=[360] * 6, degrees=True)
    for voxel in (0.025, 0.05, 0.07, 0.095, 0.1, 0.14, 0.19):  # refused before
        assert capability_map(ur5, voxel=voxel, samples=2000, directions=20).occupied > 0


def test_repr_says_its_mean_index_is_over_the_occupied_voxels():
    # Item 2: "mean index 0.274" while index.mean() (the whole box) was 0.140.
    m = capability_map(arm5dof.paper_arm(), voxel=8.0, samples=100_000, directions=50)
    occupied = m.index[m.counts > 0]
    assert m.mean_index == pytest.approx(occupied.mean())
    assert m.index.mean() < m.mean_index  # the box has empty voxels
    assert f"mean index {occupied.mean():.3f} over the occupied voxels" in repr(m)


def test_progress_true_draws_a_bar_and_callables_still_work(capsys):
    arm = arm5dof.paper_arm()
    capability_map(arm, voxel=20.0, samples=5000, directions=10, progress=True)
    err = capsys.readouterr().err
    assert "capability_map" in err and "100%" in err
    seen = []
    capability_map(arm, voxel=20.0, samples=5000, progress=lambda d, t: seen.append((d, t)))
    assert seen[-1] == (5000, 5000)
    with pytest.raises(arm5dof.InputTypeError, match="progress"):
        capability_map(arm, voxel=20.0, samples=5000, progress="yes")


@pytest.mark.parametrize(
    ("kw", "exc", "match"),
    [
        ({"tol": "a"}, arm5dof.InputTypeError, "tol: expected a number, got str"),
        ({"tol": True}, arm5dof.InputTypeError, "tol: expected a number, got bool"),
        ({"tol": -1.0}, arm5dof.InputError, "tol: expected a finite number > 0"),
        ({"orientation_tol": None}, None, None),
        ({"restarts": True}, arm5dof.InputTypeError, "restarts"),
        ({"max_iter": 0}, arm5dof.InputError, "max_iter"),
    ],
)
def test_ik_options_are_checked_by_name_before_any_work(kw, exc, match):
    arm = arm5dof.paper_arm()
    if exc is None:  # None is the default of the core's options
        kw = {"voxel": 60.0, "directions": 4, "method": "ik", **kw}
        assert capability_map(arm, **kw).method == "ik"
        return
    with pytest.raises(exc, match=match):
        capability_map(arm, voxel=1.0, method="ik", **kw)


@pytest.mark.parametrize(
    ("kw", "exc", "match"),
    [
        ({"voxel": True}, arm5dof.InputTypeError, "voxel"),
        ({"voxel": "1"}, arm5dof.InputTypeError, "voxel"),
        ({"samples": True}, arm5dof.InputTypeError, "samples"),
        ({"seed": True}, arm5dof.InputTypeError, "seed"),
        ({"directions": True}, arm5dof.InputTypeError, "directions"),
        ({"directions": [[True, False, False]]}, arm5dof.InputTypeError, "directions"),
        ({"directions": "x"}, arm5dof.InputTypeError, "directions"),
        ({"degrees": 1, "step": 20, "samples": None}, arm5dof.InputTypeError, "degrees"),
        ({"approach_axis": ["z"]}, arm5dof.InputError, "approach_axis"),
        ({"method": None}, arm5dof.InputError, "method"),
        ({"max_configurations": True}, arm5dof.InputTypeError, "max_configurations"),
        ({"memory_limit": True}, arm5dof.InputTypeError, "memory_limit"),
    ],
)
def test_python_side_arguments_refuse_bools_and_strings(kw, exc, match):
    kw = {"voxel": 20.0, "samples": 100, **kw}
    with pytest.raises(exc, match=match):
        capability_map(arm5dof.paper_arm(), **kw)


def _tampered(tmp_path, m, name, **changes):
    """A copy of ``m``'s file with entries replaced (None: removed)."""
    good = tmp_path / "good.npz"
    m.save(good)
    with np.load(good) as z:
        entries = {k: z[k] for k in z.files}
    for k, v in changes.items():
        if v is None:
            entries.pop(k)
        else:
            entries[k] = v
    path = tmp_path / name
    np.savez(path, **entries)
    return path


def test_tampered_files_are_one_clear_error_naming_the_file(tmp_path):
    # Item 19: KeyError, BadZipFile, EOFError, TypeError, a ValueError from the
    # repr, and approach_axis="w" / NaN directions that loaded and failed later.
    m = capability_map(arm5dof.paper_arm(), voxel=20.0, samples=2000, directions=10)
    nan_dirs = m.directions.copy()
    nan_dirs[3, 1] = np.nan
    cases = {
        "missing.npz": ({"bits": None}, "entry 'bits' is missing"),
        "axis.npz": ({"approach_axis": np.str_("w")}, "approach_axis: expected one of"),
        "nan.npz": ({"directions": nan_dirs}, "directions: expected finite unit vectors"),
        "voxel.npz": ({"voxel": np.array([1.0, 2.0])}, "entry 'voxel': expected one number"),
        "text.npz": ({"method": np.float64(3)}, "entry 'method': expected a string"),
        "bits.npz": ({"bits": m.bits.astype(np.float64)}, "entry 'bits': expected a 4-D"),
        "total.npz": ({"total": np.int64(-5)}, "total: expected an integer >= 0"),
        "origin.npz": ({"origin": m.origin + 0.3}, "origin, base"),
        "format.npz": ({"format": np.str_("something else")}, "not a CapabilityMap file"),
    }
    for name, (changes, match) in cases.items():
        path = _tampered(tmp_path, m, name, **changes)
        with pytest.raises(arm5dof.InputError, match=match) as e:
            CapabilityMap.load(path)
        assert str(e.value).startswith(str(path)), e.value
    # A Fortran-ordered bits array (its repr failed: the uint8 view needs C order).
    path = _tampered(tmp_path, m, "fortran.npz", bits=np.asfortranarray(m.bits))
    back = CapabilityMap.load(path)
    assert np.array_equal(back.bits, m.bits) and repr(back) == repr(m)
    good = tmp_path / "good.npz"
    raw = good.read_bytes()
    for name, data in {
        "truncated.npz": raw[: len(raw) // 2],
        "empty.npz": b"",
        "zip.npz": b"PK\x03\x04junk",
        "text.txt": b"hello",
        "corrupt.npz": raw[:200] + bytes(b ^ 0x5A for b in raw[200:400]) + raw[400:],
    }.items():
        (tmp_path / name).write_bytes(data)
        with pytest.raises(arm5dof.InputError, match=f"{name}: ") as e:
            CapabilityMap.load(tmp_path / name)
        assert isinstance(e.value, arm5dof.Arm5dofError)
    np.save(tmp_path / "bare.npy", np.zeros(3))
    with pytest.raises(arm5dof.InputError, match="bare .npy"):
        CapabilityMap.load(tmp_path / "bare.npy")


@pytest.fixture
def sigint_raises():
    """Python's Ctrl-C handler, also where SIGINT is inherited as ignored."""
    import signal

    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)


@pytest.mark.parametrize(
    "kw",
    [
        {"voxel": 5.0, "samples": 10**9, "directions": 50},
        {"voxel": 4.0, "method": "ik", "directions": 50},
    ],
)
def test_ctrl_c_stops_a_long_map(sigint_raises, kw):
    # The map stops within a piece of the interrupt: the work reported done when
    # it stops is a small part of the whole (no timing is asserted).
    import _thread
    import threading

    seen = [(0, 1)]
    timer = threading.Timer(0.5, _thread.interrupt_main)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            capability_map(arm5dof.paper_arm(), progress=lambda d, t: seen.append((d, t)), **kw)
    finally:
        timer.cancel()
    done, total = seen[-1]
    assert done < total / 10, (done, total)


# --- issue 19, item 3: the core and Python agree on the approach axis names ----------


@pytest.mark.parametrize("plus, name", [("+x", "x"), ("+y", "y"), ("+z", "z")])
def test_a_plus_axis_is_the_axis(plus, name):
    """The core reads "+x" as "x"; Python did refuse it. Decision: both accept it, and
    the map names the axis without the sign."""
    arm = arm5dof.paper_arm()
    a = capability_map(arm, voxel=20.0, directions=20, samples=20_000, approach_axis=plus)
    b = capability_map(arm, voxel=20.0, directions=20, samples=20_000, approach_axis=name)
    assert a.approach_axis == name and np.array_equal(a.bits, b.bits)
    assert (
        CapabilityMap(a.bits, a.directions, a.origin, a.voxel, approach_axis=plus).approach_axis
        == name
    )


@pytest.mark.parametrize("bad", ["+", "++x", "+-x", "w", "X", "", 2])
def test_other_axis_names_are_refused_by_both(bad):
    arm = arm5dof.paper_arm()
    with pytest.raises(arm5dof.InputError, match="approach_axis"):
        capability_map(arm, voxel=20.0, directions=20, samples=1000, approach_axis=bad)
    if isinstance(bad, str):
        with pytest.raises(arm5dof.InputError, match="approach_axis"):
            arm5dof._core.CapabilityAccumulator(
                [0, 0, 0], [1, 1, 1], 1.0, np.eye(3), approach_axis=bad
            )
