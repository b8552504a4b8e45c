"""Every root->leaf chain of every URDF shipped by example-robot-data and
pybullet_data that Pinocchio loads: arm5dof loads it too and equals Pinocchio's
forward kinematics and Jacobian to 1e-12 (skipped when a package is missing).
Mimic joints are compared with Pinocchio's own (``mimic=True``) where it loads
the file so; chains with mimic joints of a file it loads only without them are
not compared (Pinocchio's model then moves them freely)."""

from __future__ import annotations

import hashlib
import os
import sysconfig
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from arm5dof import Arm, ArmDefinitionError

pin = pytest.importorskip("pinocchio", reason="pin is not installed (pip install '.[test]')")

ERD = os.path.join(
    sysconfig.get_paths()["purelib"], "cmeel.prefix", "share", "example-robot-data", "robots"
)


def _urdf_files() -> list[str]:
    roots = [ERD]
    try:
        import pybullet_data

        roots.append(pybullet_data.getDataPath())
    except ImportError:
        pass
    seen, out = set(), []
    for root in roots:
        for folder, _, files in sorted(os.walk(root)):
            for f in sorted(files):
                if not f.endswith(".urdf"):
                    continue
                p = os.path.join(folder, f)
                with open(p, "rb") as fh:
                    digest = hashlib.sha1(fh.read()).hexdigest()
                if digest not in seen:
                    seen.add(digest)
                    out.append(p)
    return out


def _leaves(path: str) -> list[str]:
    """The URDF's leaf links below its root, from the test's own reading of it."""
    with open(path, "rb") as fh:
        robot = ET.fromstring(fh.read().lstrip())
    links = [link.get("name") for link in robot.findall("link")]
    parents = {j.find("parent").get("link") for j in robot.findall("joint")}  # type: ignore[union-attr]
    return [link for link in links if link not in parents]


def _pin_chain(model, data, arm: Arm, q: np.ndarray, tip: str):
    """Pinocchio's tip pose and Jacobian (6, n) at arm5dof's ``q``."""
    qp = pin.neutral(model)
    cols = []
    for name, value in zip(arm.joint_names, q):
        j = model.joints[model.getJointId(name)]
        if j.nq == 2:  # continuous: (cos, sin)
            qp[j.idx_q : j.idx_q + 2] = (np.cos(value), np.sin(value))
        else:
            qp[j.idx_q] = value
        cols.append(j.idx_v)
    fid = model.getFrameId(tip, pin.BODY)
    pin.framesForwardKinematics(model, data, qp)
    jac = pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL_WORLD_ALIGNED)
    return data.oMf[fid].homogeneous, np.reshape(jac, (6, model.nv))[:, cols]


def test_every_chain_equals_pinocchio():
    files = _urdf_files()
    if not files:
        pytest.skip("example-robot-data and pybullet_data are not installed")
    rng = np.random.default_rng(42)
    checked, mimic, uncompared, refused = 0, 0, 0, []
    for path in files:
        with open(path, "rb") as fh:
            has_mimic = b"<mimic" in fh.read()
        try:
            model = pin.buildModelFromUrdf(path, mimic=has_mimic)
            pin_mimic = has_mimic
        except Exception:  # noqa: BLE001 - what Pinocchio does not load is out of scope
            try:
                model, pin_mimic = pin.buildModelFromUrdf(path), False
            except Exception:  # noqa: BLE001
                continue
        data = model.createData()
        for tip in _leaves(path):
            try:
                arm = Arm.from_urdf(path, tip_link=tip)
            except ArmDefinitionError as exc:
                # a mimic of a joint the file lacks: Pinocchio's mimic=True refuses it too
                dangling = "which the file does not have" in str(exc) and not pin_mimic
                if dangling:
                    uncompared += 1
                elif "no movable joint" not in str(exc):
                    refused.append(f"{path} -> {tip}: {str(exc)[:200]}")
                continue
            if arm.mimic_joints:
                if not pin_mimic:
                    uncompared += 1
                    continue
                mimic += 1
            lo = np.where(np.isfinite(arm.lower), arm.lower, -np.pi)
            hi = np.where(np.isfinite(arm.upper), arm.upper, np.pi)
            for q in rng.uniform(lo, hi, (3, arm.dof)):
                t_pin, j_pin = _pin_chain(model, data, arm, q, tip)
                np.testing.assert_allclose(arm.fk(q), t_pin, rtol=0, atol=1e-12, err_msg=path)
                np.testing.assert_allclose(arm.jacobian(q), j_pin, rtol=0, atol=1e-12, err_msg=path)
            checked += 1
    assert not refused, "\n".join(refused)
    print(
        f"{checked} chains equal Pinocchio ({mimic} with mimic joints); "
        f"{uncompared} with mimic joints Pinocchio does not load (mimic=True)"
    )
    assert checked > 100 and mimic > 10
