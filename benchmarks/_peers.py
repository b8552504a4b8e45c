"""The paper's arm built in each peer library, for side-by-side benchmarks.

Every model is checked against arm5dof before it is timed (``check_*``), so a table
never compares different arms. Peers are benchmark-only dependencies
(``benchmarks/requirements.txt``), never runtime ones.
"""

from __future__ import annotations

import numpy as np

import arm5dof


def dh_constant_parts(arm: arm5dof.Arm) -> list[np.ndarray]:
    """C_i with A_i(q) = Joint_i(q) C_i (standard DH): Rz(theta) Tz(d) Tx(a) Rx(alpha).

    A revolute Rz(q) and a prismatic Tz(q) both commute with Rz(theta) Tz(d), so each
    link is a joint motion about/along z followed by a constant transform.
    """
    if arm.modified:
        raise ValueError("peer models are built for standard-DH arms")
    out = []
    for theta, d, a, alpha in arm.dh:
        ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
        out.append(
            np.array(
                [
                    [ct, -st * ca, st * sa, a * ct],
                    [st, ct * ca, -ct * sa, a * st],
                    [0, sa, ca, d],
                    [0, 0, 0, 1.0],
                ]
            )
        )
    return out


def numpy_fk(arm: arm5dof.Arm, Q: np.ndarray) -> np.ndarray:
    """Vectorised plain-numpy DH forward kinematics over a batch (N, n) -> (N, 4, 4)."""
    N = len(Q)
    T = np.broadcast_to(np.eye(4), (N, 4, 4)).copy()
    for j, (kind, (theta, d, a, alpha)) in enumerate(zip(arm.kinds, arm.dh)):
        th = theta + Q[:, j] if kind == "R" else np.full(N, theta)
        dd = d + Q[:, j] if kind == "P" else np.full(N, d)
        ct, st = np.cos(th), np.sin(th)
        ca, sa = np.cos(alpha), np.sin(alpha)
        A = np.zeros((N, 4, 4))
        A[:, 0, 0], A[:, 0, 1], A[:, 0, 2], A[:, 0, 3] = ct, -st * ca, st * sa, a * ct
        A[:, 1, 0], A[:, 1, 1], A[:, 1, 2], A[:, 1, 3] = st, ct * ca, -ct * sa, a * st
        A[:, 2, 1], A[:, 2, 2], A[:, 2, 3] = sa, ca, dd
        A[:, 3, 3] = 1.0
        T = T @ A
    return T


def rtb_robot(arm: arm5dof.Arm):
    import roboticstoolbox as rtb

    links = []
    for kind, (theta, d, a, alpha), lo, hi in zip(arm.kinds, arm.dh, arm.lower, arm.upper):
        if kind == "R":
            links.append(rtb.RevoluteDH(d=d, a=a, alpha=alpha, offset=theta, qlim=[lo, hi]))
        else:
            links.append(rtb.PrismaticDH(theta=theta, a=a, alpha=alpha, offset=d, qlim=[lo, hi]))
    return rtb.DHRobot(links, name="paper")


def pinocchio_model(arm: arm5dof.Arm):
    """(model, data, tool frame id): joint k sits at C_{k-1}; the tool frame at C_n."""
    import pinocchio as pin

    model = pin.Model()
    parent = 0
    placement = pin.SE3.Identity()
    C = dh_constant_parts(arm)
    for k, kind in enumerate(arm.kinds):
        joint = pin.JointModelRZ() if kind == "R" else pin.JointModelPZ()
        parent = model.addJoint(parent, joint, placement, f"j{k + 1}")
        model.appendBodyToJoint(parent, pin.Inertia.Random(), pin.SE3.Identity())
        placement = pin.SE3(C[k][:3, :3], C[k][:3, 3])
    fid = model.addFrame(pin.Frame("tool", parent, 0, placement, pin.FrameType.OP_FRAME))
    return model, model.createData(), fid


def ikpy_chain(arm: arm5dof.Arm):
    """An ikpy chain: each link's origin is C_{k-1} (as URDF xyz/rpy), then its joint."""
    import warnings

    from ikpy.chain import Chain
    from ikpy.link import OriginLink, URDFLink

    C = [np.eye(4), *dh_constant_parts(arm)]
    links = [OriginLink()]
    for k, kind in enumerate(arm.kinds):
        R = C[k][:3, :3]
        # URDF rpy: R = Rz(yaw) Ry(pitch) Rx(roll)
        pitch = -np.arcsin(np.clip(R[2, 0], -1, 1))
        roll = np.arctan2(R[2, 1], R[2, 2])
        yaw = np.arctan2(R[1, 0], R[0, 0])
        common = dict(
            name=f"j{k + 1}",
            origin_translation=C[k][:3, 3],
            origin_orientation=[roll, pitch, yaw],
            bounds=(arm.lower[k], arm.upper[k]),
        )
        if kind == "R":
            links.append(URDFLink(rotation=[0, 0, 1], **common))
        else:
            links.append(URDFLink(translation=[0, 0, 1], joint_type="prismatic", **common))
    R = C[-1][:3, :3]
    links.append(
        URDFLink(
            name="tool",
            origin_translation=C[-1][:3, 3],
            origin_orientation=[
                np.arctan2(R[2, 1], R[2, 2]),
                -np.arcsin(np.clip(R[2, 0], -1, 1)),
                np.arctan2(R[1, 0], R[0, 0]),
            ],
            joint_type="fixed",
        )
    )
    mask = [False] + [True] * arm.dof + [False]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return Chain(links, active_links_mask=mask, name="paper")


def ikpy_q(q: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], q, [0.0]])


def as_general(arm: arm5dof.Arm) -> arm5dof.Arm:
    """A standard-DH arm as general joints (the URDF model): joint k's origin is
    C_{k-1} (see :func:`dh_constant_parts`), its axis z, and C_n the tip."""
    parts = dh_constant_parts(arm)
    origins = [np.eye(4), *parts[:-1]]
    joints = [(k, c, (0.0, 0.0, 1.0)) for k, c in zip(arm.kinds, origins)]
    return arm5dof.Arm(joints=joints, tip=parts[-1], lower=arm.lower, upper=arm.upper)


def example_robot_urdf(rel: str) -> str:
    """The path of a URDF file of the ``example-robot-data`` package."""
    import os
    import sysconfig

    root = sysconfig.get_paths()["purelib"]
    return os.path.join(root, "cmeel.prefix", "share", "example-robot-data", "robots", rel)
