"""The distributed engine on a two-process LocalCluster equals the local results."""

from __future__ import annotations

import numpy as np
import pytest

import arm5dof
from arm5dof import _core
from arm5dof import capability as cap
from arm5dof import distributed as dist

distributed = pytest.importorskip(
    "distributed", reason="dask.distributed is not installed (pip install 'arm5dof[dask]')"
)


@pytest.fixture(scope="module")
def client():
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as c,
    ):
        yield c


class Progress:
    def __init__(self):
        self.done = []

    def __call__(self, done, total):
        self.done.append(done)


def same_map(a, b):
    assert np.array_equal(a.counts, b.counts) and a.counts.dtype == b.counts.dtype
    assert np.array_equal(a.origin, b.origin)
    assert a.total == b.total
    if a.manipulability is None:
        assert b.manipulability is None
    else:
        assert np.array_equal(a.manipulability, b.manipulability, equal_nan=True)


def test_capability_map_on_cluster(client, monkeypatch):
    arm = arm5dof.paper_arm()
    monkeypatch.setattr(cap, "SAMPLE_PIECE", 40_000)
    monkeypatch.setattr(cap, "GRID_PIECE", 5_000)
    for kw in ({"samples": 100_000, "seed": 4}, {"step": 10, "degrees": True}):
        local = cap.capability_map(arm, voxel=6.0, directions=90, **kw)
        seen = Progress()
        remote = cap.capability_map(
            arm, voxel=6.0, directions=90, client=client, progress=seen, **kw
        )
        assert np.array_equal(local.bits, remote.bits)
        assert np.array_equal(local.origin, remote.origin) and local.total == remote.total
        assert len(seen.done) > 1 and seen.done[-1] == local.total


def test_ik_capability_map_on_cluster(client, monkeypatch):
    arm = arm5dof.paper_arm()
    kw = {"voxel": 30.0, "directions": 12, "method": "ik", "restarts": 2}
    whole = cap.capability_map(arm, **kw)
    # Pieces of one row each (the map does not depend on the split).
    monkeypatch.setattr(cap, "IK_PIECE", 1)
    monkeypatch.setattr(cap, "IK_PIECE_ROWS", 1)
    local = cap.capability_map(arm, **kw)
    seen = Progress()
    remote = cap.capability_map(arm, client=client, progress=seen, **kw)
    assert local.occupied > 0 and len(seen.done) > 1
    assert np.array_equal(whole.bits, local.bits)
    assert np.array_equal(local.bits, remote.bits) and np.array_equal(local.origin, remote.origin)


def test_reachability_map_on_cluster(client):
    arm = arm5dof.paper_arm()
    for kw in (
        {"samples": 300_000, "seed": 5, "manipulability": True},
        {"step": 5, "degrees": True},
    ):
        local = arm5dof.reachability_map(arm, voxel=4.0, **kw)
        remote = dist.reachability_map(arm, client, voxel=4.0, piece=70_001, **kw)
        same_map(local, remote)
        same_map(local, arm5dof.reachability_map(arm, voxel=4.0, client=client, **kw))


def test_ik_batch_on_cluster(client):
    arm = arm5dof.paper_arm()
    q = np.asarray(_core.sample_configs(arm, 0, 300, seed=1))
    targets = arm.position(q)
    targets[::7] += 500.0  # some unreachable
    local = arm.ik_batch(targets, restarts=2)
    remote = dist.ik_batch(arm, targets, client, piece=64, restarts=2)
    assert len(remote) == 300
    assert np.array_equal(local.q, remote.q)
    assert np.array_equal(local.success, remote.success)
    assert np.array_equal(local.iterations, remote.iterations)
    assert tuple(local.reason) == remote.reason
    assert not remote.success[::7].any() and remote.success.sum() > 200
