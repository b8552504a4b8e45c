"""Collision checking: arm5dof against Pinocchio + coal on the Panda, and the
paper arm's capsule model.

* The Panda of example-robot-data: its STL collision meshes as convex hulls on
  both sides, its SRDF's pairs (arm5dof's pairs, given to coal too), a table
  (half-space) and 3 boxes. arm5dof's batch yes/no on every core against
  Pinocchio's ``computeCollisions`` (stop at the first contact) in a Python loop,
  the same configurations; the yes/no compared where coal's distance is not
  within 1e-9 of contact.
* The paper arm with capsule links (radius 2 mm) beside a table (a half-space
  and a box): configurations per second.
* Collision-free pose IK on the same Panda with self-collision and the table
  (TRAC-IK's protocol: ``--ik`` poses = FK of q uniform in the limits, seed 42,
  kept when collision-free; each solved from the middle of the limits with
  ``tol = orientation_tol = 1e-5``; one ``ik_batch`` on every core): success
  (position within 1e-5 m, rotation within 1e-5 rad, q inside the limits),
  solves/s, and the claimed solutions that collide by Pinocchio + coal's
  ``computeCollisions`` (must be 0). cuRobo's GPU figure, ~7,000 collision-free
  solves/s, is the target.

Indicative only on a shared machine: the ratio, not the absolute figures.

Run (in an environment with arm5dof, pin and example-robot-data)::

    python benchmarks/bench_collide.py [--configs N] [--write-docs]
"""

from __future__ import annotations

import argparse
import os
import sysconfig
import time

import _docs
import numpy as np

import arm5dof
from arm5dof.collide import checker

ERD = os.path.join(
    sysconfig.get_paths()["purelib"], "cmeel.prefix", "share", "example-robot-data", "robots"
)
BOXES = [
    ([0.3, 0.3, 0.3], [0.55, 0.0, 0.3]),
    ([0.1, 0.2, 0.1], [-0.3, 0.4, 0.6]),
    ([0.2, 0.1, 0.4], [0.1, -0.5, 0.5]),
]


def panda_scene() -> arm5dof.Scene:
    scene = arm5dof.Scene().add_halfspace([0, 0, 1], -0.01)
    for size, at in BOXES:
        scene.add_box(size, at)
    return scene


def pinocchio_panda(arm: arm5dof.Arm, pairs: list[tuple[str, str]], obstacles: int = 4):
    """Pinocchio's model and geometry of the same Panda: hulls, the same pairs,
    the same obstacles on the universe (the table and the first
    ``obstacles - 1`` boxes)."""
    import coal
    import pinocchio as pin

    urdf = os.path.join(ERD, "panda_description/urdf/panda.urdf")
    model = pin.buildModelFromUrdf(urdf)
    gm = pin.buildGeomFromUrdf(
        model, urdf, pin.COLLISION, package_dirs=[os.path.dirname(os.path.dirname(ERD))]
    )
    ids: dict[str, int] = {}
    for k, go in enumerate(gm.geometryObjects):
        if isinstance(go.geometry, coal.BVHModelBase):
            go.geometry.buildConvexHull(True, "Qt")
            go.geometry = go.geometry.convex
        ids.setdefault(model.frames[go.parentFrame].name, k)
    shapes = [coal.Halfspace(np.array([0, 0, 1.0]), -0.01)]
    places = [pin.SE3.Identity()]
    for size, at in BOXES[: obstacles - 1]:
        shapes.append(coal.Box(*size))
        places.append(pin.SE3(np.eye(3), np.array(at, float)))
    obs_ids = [
        gm.addGeometryObject(pin.GeometryObject(f"obstacle{k}", 0, 0, p, o))
        for k, (o, p) in enumerate(zip(shapes, places))
    ]
    links = sorted({s.link for s in arm.collisions})
    for a, b in pairs:
        gm.addCollisionPair(pin.CollisionPair(ids[a], ids[b]))
    for link in links:
        for o in obs_ids:
            gm.addCollisionPair(pin.CollisionPair(ids[link], o))
    return model, gm


def bench_panda(configs: int) -> None:
    import pinocchio as pin

    arm = panda_arm()
    scene = panda_scene()
    c = checker(arm, scene)
    q = np.random.default_rng(0).uniform(arm.lower, arm.upper, (configs, arm.dof))
    model, gm = pinocchio_panda(arm, c.pairs)
    data, gd = model.createData(), gm.createData()
    full = np.tile(pin.neutral(model), (configs, 1))
    full[:, : arm.dof] = q
    t = time.perf_counter()
    ref = np.array([pin.computeCollisions(model, data, gm, gd, x, True) for x in full])
    t_coal = time.perf_counter() - t
    c.in_collision(q[:1000])  # warm
    t = time.perf_counter()
    yes = c.in_collision(q)
    t_ours = time.perf_counter() - t
    agree = np.mean(yes == ref)
    print(
        f"Panda, convex hulls, {len(c.pairs)} self pairs + {c.solid_count} links x "
        f"{len(scene)} obstacles, {configs} configurations ({yes.mean():.1%} in collision):\n"
    )
    print("| | configurations/s | µs per configuration |")
    print("|---|---:|---:|")
    print(
        f"| Pinocchio + coal computeCollisions loop | {configs / t_coal:,.0f} | {t_coal / configs * 1e6:.1f} |"
    )
    print(
        f"| arm5dof in_collision batch | {configs / t_ours:,.0f} | {t_ours / configs * 1e6:.2f} |"
    )
    print(f"\nratio {t_coal / t_ours:.0f}x; yes/no equal on {agree:.4%} of configurations\n")


def panda_arm() -> arm5dof.Arm:
    return arm5dof.Arm.from_urdf(
        os.path.join(ERD, "panda_description/urdf/panda.urdf"),
        srdf=os.path.join(ERD, "panda_description/srdf/panda.srdf"),
        group="arm",
        collision=True,
    )


def bench_ik(poses: int) -> None:
    import pinocchio as pin

    arm = panda_arm()
    table = arm5dof.Scene().add_halfspace([0, 0, 1], -0.01)
    c = checker(arm, table)
    rng = np.random.default_rng(42)
    q = rng.uniform(arm.lower, arm.upper, (3 * poses, arm.dof))
    q = q[~c.in_collision(q)][:poses]
    targets = arm.fk(q)
    kw = dict(tol=1e-5, orientation_tol=1e-5, scene=table, self_collision=True)
    arm.ik_batch(targets[:50], **kw)  # warm
    t = time.perf_counter()
    r = arm.ik_batch(targets, **kw)
    dt = time.perf_counter() - t
    t = arm.fk(r.q)
    pe = np.linalg.norm(t[:, :3, 3] - targets[:, :3, 3], axis=1)
    cos = (np.einsum("nij,nij->n", t[:, :3, :3], targets[:, :3, :3]) - 1) / 2
    ang = np.arccos(np.clip(cos, -1, 1))
    inside = ((r.q >= arm.lower) & (r.q <= arm.upper)).all(axis=1)
    ok = (pe <= 1e-5) & (ang <= 1e-5) & inside & r.success
    model, gm = pinocchio_panda(arm, c.pairs, obstacles=1)
    data, gd = model.createData(), gm.createData()
    full = np.tile(pin.neutral(model), (len(q), 1))
    full[:, : arm.dof] = r.q
    hits = sum(bool(pin.computeCollisions(model, data, gm, gd, x, True)) for x in full[r.success])
    reasons = {k: r.reason.count(k) for k in sorted(set(r.reason)) if k != "converged"}
    print(
        f"Collision-free pose IK, Panda (hulls, {len(c.pairs)} self pairs) over a table, "
        f"{len(q)} collision-free random poses, tolerances 1e-5 m / 1e-5 rad:\n"
    )
    print("| | success | solves/s (ik_batch, all cores) | claimed solutions colliding (coal) |")
    print("|---|---:|---:|---:|")
    print(f"| arm5dof | {ok.mean():.2%} | {len(q) / dt:,.0f} | {hits} |")
    print("| cuRobo (published, GPU) | | ~7,000 | |")
    print(f"\nfailures by reason: {reasons or 'none'}\n")


def bench_capsules(configs: int) -> None:
    arm = arm5dof.paper_arm().with_collision(radius=2.0)
    scene = arm5dof.Scene().add_halfspace([0, 0, 1], -20.0).add_box([100, 60, 10], [60, -80, -5])
    q = np.random.default_rng(1).uniform(arm.lower, arm.upper, (configs, arm.dof))
    c = checker(arm, scene)
    c.in_collision(q[:1000])
    t = time.perf_counter()
    yes = c.in_collision(q)
    dt = time.perf_counter() - t
    print(
        f"Paper arm, capsule links (r = 2 mm), a floor and a plate, {configs} configurations "
        f"({yes.mean():.1%} in collision): {configs / dt:,.0f} configurations/s on "
        f"{os.cpu_count()} cores\n"
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--configs", type=int, default=20_000)
    p.add_argument("--ik", type=int, default=10_000, help="poses of the IK protocol")
    p.add_argument("--write-docs", action="store_true")
    a = p.parse_args()
    bench_panda(a.configs)
    bench_capsules(max(a.configs * 50, 1_000_000))
    bench_ik(a.ik)


if __name__ == "__main__":
    with _docs.section("bench_collide", "python benchmarks/bench_collide.py"):
        main()
