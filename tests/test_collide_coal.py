"""Collision checks against coal (via Pinocchio) on the Panda and the UR5 of
example-robot-data: their STL collision meshes as convex hulls on both sides,
their SRDFs, random configurations, and a scene of a table and boxes.

Agreement: the yes/no equals coal's except where coal's distance is within 1e-9
of contact; the signed distance of the closest pair (convex solids) within 1e-6 m.
The pairs are this library's (adjacent links and SRDF pairs left out); coal is
asked about the same pairs.
"""

from __future__ import annotations

import os
import sysconfig

import numpy as np
import pytest

import arm5dof
from arm5dof.collide import checker

pin = pytest.importorskip("pinocchio")
coal = pytest.importorskip("coal")

ERD = os.path.join(
    sysconfig.get_paths()["purelib"], "cmeel.prefix", "share", "example-robot-data", "robots"
)
ROBOTS = {
    "panda": (
        "panda_description/urdf/panda.urdf",
        "panda_description/srdf/panda.srdf",
        {"group": "arm"},
    ),
    "ur5": (
        "ur_description/urdf/ur5_robot.urdf",
        "ur_description/srdf/ur5.srdf",
        {"tip_link": "tool0"},
    ),
}
pytestmark = pytest.mark.skipif(
    not os.path.isdir(ERD), reason="example-robot-data is not installed"
)
CONFIGS = 400


def scene_and_coal() -> tuple[arm5dof.Scene, list[tuple[object, np.ndarray]]]:
    """A table top (half-space z <= -0.01, below the base), a box and two small boxes, with coal's
    copies of them and their poses."""
    scene = arm5dof.Scene().add_halfspace([0, 0, 1], -0.01)
    objs: list[tuple[object, np.ndarray]] = [
        (coal.Halfspace(np.array([0, 0, 1.0]), -0.01), np.eye(4))
    ]
    for size, at in [
        ([0.3, 0.3, 0.3], [0.55, 0.0, 0.3]),
        ([0.1, 0.2, 0.1], [-0.3, 0.4, 0.6]),
        ([0.2, 0.1, 0.4], [0.1, -0.5, 0.5]),
    ]:
        pose = np.eye(4)
        pose[:3, 3] = at
        scene.add_box(size, pose)
        objs.append((coal.Box(*size), pose))
    return scene, objs


class Reference:
    """coal's answers for an arm read from example-robot-data."""

    def __init__(self, robot: str):
        urdf, srdf, kw = ROBOTS[robot]
        self.urdf = os.path.join(ERD, urdf)
        self.arm = arm5dof.Arm.from_urdf(
            self.urdf, srdf=os.path.join(ERD, srdf), collision=True, **kw
        )
        self.model = pin.buildModelFromUrdf(self.urdf)
        pkg = os.path.dirname(os.path.dirname(ERD))
        gm = pin.buildGeomFromUrdf(self.model, self.urdf, pin.COLLISION, package_dirs=[pkg])
        self.gm, self.gd, self.data = gm, None, self.model.createData()
        self.gd = gm.createData()
        self.by_link: dict[str, list[int]] = {}
        for k, go in enumerate(gm.geometryObjects):
            link = self.model.frames[go.parentFrame].name
            if isinstance(go.geometry, coal.BVHModelBase):
                go.geometry.buildConvexHull(True, "Qt")
            self.by_link.setdefault(link, []).append(k)
        self.idx = [self.model.getJointId(j) for j in self.arm.joint_names]

    def shape(self, k: int) -> object:
        g = self.gm.geometryObjects[k].geometry
        return g.convex if isinstance(g, coal.BVHModelBase) else g

    def placements(self, q: np.ndarray) -> list[np.ndarray]:
        full = pin.neutral(self.model)
        for j, v in zip(self.idx, q):
            full[self.model.joints[j].idx_q] = v
        pin.framesForwardKinematics(self.model, self.data, full)
        pin.updateGeometryPlacements(self.model, self.data, self.gm, self.gd, full)
        return [m.homogeneous for m in self.gd.oMg]

    def distance(self, a: object, ta: np.ndarray, b: object, tb: np.ndarray) -> float:
        req, res = coal.DistanceRequest(), coal.DistanceResult()
        tf = lambda t: coal.Transform3s(t[:3, :3], t[:3, 3])  # noqa: E731
        return coal.distance(a, tf(ta), b, tf(tb), req, res)

    def nearest(self, q: np.ndarray, pairs, obstacles) -> float:
        """coal's smallest signed distance over this library's pairs at ``q``."""
        t = self.placements(q)
        best = np.inf
        for a, b in pairs:
            for i in self.by_link[a]:
                for j in self.by_link[b]:
                    best = min(best, self.distance(self.shape(i), t[i], self.shape(j), t[j]))
        for link in {s.link for s in self.arm.collisions}:
            for i in self.by_link[link]:
                for shape, pose in obstacles:
                    best = min(best, self.distance(self.shape(i), t[i], shape, pose))
        return best


@pytest.fixture(scope="session", params=sorted(ROBOTS))
def reference(request) -> Reference:
    return Reference(request.param)


def test_the_pairs_follow_adjacency_and_the_srdf(reference):
    c = checker(reference.arm)
    disabled = {frozenset(p[:2]) for p in reference.arm.disabled_collision_pairs}
    assert c.pairs and not any(frozenset(p) in disabled for p in c.pairs)
    names = reference.arm.link_names
    frame = {s.link: s.frame for s in reference.arm.collisions}
    assert all(abs(frame[a] - frame[b]) > 1 for a, b in c.pairs)
    assert {s.link for s in reference.arm.collisions} <= set(names) | set(frame)


def test_yes_no_and_signed_distance_agree_with_coal(reference):
    scene, obstacles = scene_and_coal()
    arm = reference.arm
    rng = np.random.default_rng(3)
    q = rng.uniform(arm.lower, arm.upper, (CONFIGS, arm.dof))
    c = checker(arm, scene)
    yes = c.in_collision(q)
    dist, pairs = c.distance(q)
    ref = np.array([reference.nearest(x, c.pairs, obstacles) for x in q])
    clear = np.abs(ref) > 1e-9
    np.testing.assert_array_equal(yes[clear], ref[clear] <= 0)
    np.testing.assert_allclose(dist, ref, atol=1e-6, rtol=0)
    # both outcomes occur, and single calls equal the batch bit for bit
    assert yes.any() and not yes.all()
    for k in range(0, CONFIGS, 97):
        assert c.in_collision(q[k]) == yes[k]
        d, p = c.distance(q[k])
        assert d == dist[k] and p == pairs[k]


def test_self_collision_alone_agrees_with_coal(reference):
    arm = reference.arm
    q = np.random.default_rng(4).uniform(arm.lower, arm.upper, (CONFIGS, arm.dof))
    c = checker(arm)
    yes = c.in_collision(q)
    ref = np.array([reference.nearest(x, c.pairs, []) for x in q])
    clear = np.abs(ref) > 1e-9
    np.testing.assert_array_equal(yes[clear], ref[clear] <= 0)
