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
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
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


# --- issue 20, item 20: lost pieces are run again, failures are one clear error ------

KILL_SCRIPT = """
import os, signal, sys
import numpy as np
import distributed
import arm5dof
from arm5dof import capability as cap, distributed as dist

if __name__ == "__main__":
    arm = arm5dof.paper_arm()
    cap.SAMPLE_PIECE = 20_000  # many short pieces
    kw = dict(voxel=6.0, directions=60, samples=600_000, seed=3)
    local = cap.capability_map(arm, **kw)
    reach = arm5dof.reachability_map(arm, samples=600_000, voxel=4.0)
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    )
    with cluster, distributed.Client(cluster) as client:
        pids = list(client.run(os.getpid).values())
        killed = []

        def progress(done, total):
            # Kill one worker a quarter of the way, the other past half way: a
            # running piece and whatever the killed worker held are lost.
            for at, pid in ((0.25, pids[0]), (0.55, pids[1])):
                if done >= at * total and pid not in killed:
                    os.kill(pid, signal.SIGKILL)
                    killed.append(pid)

        remote = cap.capability_map(arm, client=client, progress=progress, **kw)
        killed_reach = []
        r2 = dist.reachability_map(
            arm, client, samples=600_000, voxel=4.0, piece=20_000,
            progress=lambda d, t: killed_reach or (
                d >= t // 3 and killed_reach.append(os.kill(
                    list(client.run(os.getpid).values())[0], signal.SIGKILL)))
        )
    print(len(killed), np.array_equal(local.bits, remote.bits), local.total == remote.total)
    print(np.array_equal(reach.counts, r2.counts), np.array_equal(reach.base, r2.base))
"""


def test_killed_workers_lose_no_piece(tmp_path):
    # A worker killed mid-capability_map(client=) aborted the call with
    # FutureCancelledError ("lost scattered data") in 2 of 4 runs.
    import subprocess
    import sys

    script = tmp_path / "kill_workers.py"
    script.write_text(KILL_SCRIPT)
    r = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=240, cwd=tmp_path
    )
    assert r.returncode == 0, r.stderr[-3000:]
    assert r.stdout.split("\n")[:2] == ["2 True True", "True True"], r.stderr[-3000:]


@pytest.fixture(scope="module")
def threads_client():
    """A cluster in this process, so that a monkeypatched piece reaches its workers."""
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=2, processes=False, dashboard_address=":0"
        ) as cluster,
        distributed.Client(cluster) as c,
    ):
        yield c


def test_a_piece_that_keeps_failing_is_one_clear_error(threads_client, monkeypatch, tmp_path):
    calls = tmp_path / "calls"

    def broken(job, start, stop):
        with open(calls, "a") as fh:  # the workers run a copy of this function
            fh.write(f"{start}\n")
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(cap, "_run_piece", broken)
    monkeypatch.setattr(cap, "SAMPLE_PIECE", 10_000)
    with pytest.raises(arm5dof.Arm5dofError, match=r"capability_map: piece .* failed") as e:
        cap.capability_map(arm5dof.paper_arm(), voxel=10.0, samples=100_000, client=threads_client)
    assert "RuntimeError: disk on fire" in str(e.value)
    assert f"after {dist.RETRIES} retries" in str(e.value)
    starts = calls.read_text().split()
    assert max(starts.count(s) for s in starts) == dist.RETRIES + 1  # run again first


def test_arm5dof_errors_on_a_worker_come_back_as_they_are(threads_client):
    # The workers' counters (a bit array per thread) exceed a budget the merge
    # here fits in: the workers' MemoryLimitError is raised as it is.
    arm = arm5dof.paper_arm()
    grid = _core.Grid(arm, 20, degrees=True)
    dims = _core.grid_frame(grid, 5.0)[1]
    budget = 20 * int(np.prod(dims))  # merge: 16 bytes a voxel; workers: 32 or more
    with pytest.raises(arm5dof.MemoryLimitError, match="reachability map"):
        dist.reachability_map(
            arm,
            threads_client,
            voxel=5.0,
            step=20,
            degrees=True,
            manipulability=True,
            memory_limit=budget,
            piece=1000,
        )


def test_progress_true_on_a_cluster(client, capsys):
    arm = arm5dof.paper_arm()
    cap.capability_map(arm, voxel=10.0, samples=50_000, client=client, progress=True)
    dist.reachability_map(arm, client, voxel=10.0, samples=50_000, piece=20_000, progress=True)
    err = capsys.readouterr().err
    assert "capability_map" in err and "reachability_map" in err


# --- issue 19, item 6: the cluster paths check their input as the local ones -------


class NoCluster:
    """A client that fails the test if anything is sent to it."""

    def submit(self, *a, **k):
        raise AssertionError("nothing may be sent before the input is checked")


@pytest.mark.parametrize(
    "targets, kw, error",
    [
        (
            np.array([[0.0, 0.0, 0.0], [np.nan, 1.0, 2.0]]),
            {},
            r"targets\[1, 0\]: expected a finite",
        ),
        ([[100.0, 0.0, True]], {}, "targets: expected real numbers"),
        (np.zeros(3), {}, r"targets: expected shape \(N, 3\)"),
        (np.zeros((2, 3)), {"restarts": -1}, "restarts"),
        (np.zeros((2, 3)), {"bogus": 1}, "bogus"),
        (np.zeros((2, 3)), {"q0": np.zeros(4)}, "q0"),
    ],
)
def test_ik_batch_on_cluster_checks_as_the_local_one(targets, kw, error):
    arm = arm5dof.paper_arm()
    with pytest.raises(arm5dof.Arm5dofError, match=error) as local:
        arm.ik_batch(targets, **kw)
    with pytest.raises(type(local.value), match=error) as remote:
        dist.ik_batch(arm, targets, NoCluster(), **kw)
    assert str(remote.value) == str(local.value)


def test_ik_batch_on_cluster_of_no_targets_and_with_progress(client):
    arm = arm5dof.paper_arm()
    none = dist.ik_batch(arm, np.zeros((0, 3)), NoCluster())
    assert len(none) == len(arm.ik_batch(np.zeros((0, 3)))) == 0
    seen = Progress()
    targets = arm.position(np.asarray(_core.sample_configs(arm, 0, 40, seed=2)))
    remote = dist.ik_batch(arm, targets, client, piece=16, restarts=1, progress=seen)
    assert np.array_equal(remote.q, arm.ik_batch(targets, restarts=1).q)
    # one report a piece (16, 16, 8 targets), in the order they finish
    assert len(seen.done) == 3 and seen.done == sorted(seen.done) and seen.done[-1] == 40


@pytest.mark.parametrize(
    "kw, error",
    [
        ({"voxel": True, "samples": 10}, arm5dof.InputTypeError),
        ({"voxel": 5.0, "samples": 10, "manipulability": "yes"}, arm5dof.InputTypeError),
        ({"voxel": 5.0, "samples": 10**6, "max_configurations": 1000}, arm5dof.InputError),
        (
            {"voxel": 5.0, "step": 1, "degrees": True, "max_configurations": 1000},
            arm5dof.InputError,
        ),
    ],
)
def test_reachability_map_on_cluster_checks_as_the_local_one(kw, error):
    """The cluster path honours max_configurations and refuses what the local one
    refuses, with the same message, before anything is sent."""
    arm = arm5dof.paper_arm()
    with pytest.raises(error) as local:
        arm5dof.reachability_map(arm, **kw)
    with pytest.raises(error) as remote:
        dist.reachability_map(arm, NoCluster(), **kw)
    with pytest.raises(error) as via_client:
        arm5dof.reachability_map(arm, client=NoCluster(), **kw)
    assert str(local.value) == str(remote.value) == str(via_client.value)
