"""MJCF joint equalities (``<equality><joint joint1= joint2= polycoef=>``) read as
mimic couplings: checked against MuJoCo's own ``mj_kinematics`` with the constraint
applied by hand to ``qpos``."""

from __future__ import annotations

import numpy as np
import pytest

from arm5dof import Arm, ArmDefinitionError

# j1 hinge; j2 (slide) follows j1; j3 hinge; j4 hinge follows j2 (so j1, through j2);
# j5 held by an equality without joint2; j6 (hinge) follows j0 on another branch
MODEL = """<mujoco model="eq"><compiler angle="radian"/>
<default><geom size="0.01" mass="1"/></default>
<worldbody>
<body name="side"><geom/><joint name="j0" axis="1 0 0" range="-0.5 0.7"/></body>
<body name="b1" pos="0 0 0.1" euler="0.1 0.2 0.3"><geom/>
<joint name="j1" axis="0 1 1" pos="0.1 0 0" ref="0.2" range="-1 1"/>
<body name="b2" pos="0.3 0 0" quat="0.9 0.1 0.2 0.3"><geom/>
<joint name="j2" type="slide" axis="1 0 0" ref="0.05"/>
<joint name="j3" axis="0 0 1" pos="0 0.1 0" range="-2 2"/>
<body name="b3" pos="0 0 0.2" axisangle="1 0 0 0.5"><geom/>
<joint name="j4" axis="1 0 0" pos="0.05 0 0" ref="-0.3"/>
<joint name="j5" axis="0 1 0" ref="0.1"/>
<joint name="j6" type="slide" axis="0 0 1"/>
<site name="s" pos="0.1 0.2 0.3" euler="0.05 0.06 0.07"/></body></body></body>
</worldbody>
<equality>
<joint joint1="j2" joint2="j1" polycoef="0.01 -0.5 0 0 0"/>
<joint joint1="j4" joint2="j2" polycoef="0.2 3 0 0 0"/>
<joint joint1="j5" polycoef="0.4 0 0 0 0"/>
<joint joint1="j6" joint2="j0" polycoef="0 0.25 0 0 0"/>
<joint joint1="j3" joint2="j1" polycoef="0 7 0 0 0" active="false"/>
{extra}
</equality></mujoco>"""


def _id(mujoco, m, name):
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)


def _constrained_qpos(mujoco, m, free: dict[str, float]) -> np.ndarray:
    """``qpos`` with the free joints set and every active joint equality applied
    (``y = y0 + a0 + a1 (x - x0)``, MuJoCo's XML reference), in dependency order."""
    q = m.qpos0.copy()
    for name, v in free.items():
        q[m.jnt_qposadr[_id(mujoco, m, name)]] = v
    adr = m.jnt_qposadr
    order = ["j6", "j2", "j4", "j5"]  # each after its source
    eqs = {int(m.eq_obj1id[e]): e for e in range(m.neq) if m.eq_active0[e]}
    for name in order:
        y = _id(mujoco, m, name)
        e = eqs[y]
        a0, a1 = m.eq_data[e, 0], m.eq_data[e, 1]
        x = int(m.eq_obj2id[e])
        q[adr[y]] = m.qpos0[adr[y]] + a0 + (a1 * (q[adr[x]] - m.qpos0[adr[x]]) if x >= 0 else 0)
    return q


def test_joint_equalities_are_mimic_couplings_equal_to_mujoco():
    mujoco = pytest.importorskip("mujoco", reason="mujoco is not installed (pip install '.[test]')")
    xml = MODEL.format(extra="")
    m = mujoco.MjModel.from_xml_string(xml)
    arm = Arm.from_mjcf(xml, tip_site="s")
    # j2, j4 follow j1; j5 is fixed; j6's source j0 is off the chain: a q of its own,
    # of the kind of the joint it moves (as for a URDF mimic source off the chain)
    assert arm.joint_names == ["j1", "j3", "j0"] and arm.kinds == "RRP"
    names = [(f, s) for f, s, _, _ in arm.mimic_joints]
    assert names == [("j2", "j1"), ("j4", "j1"), ("j6", "j0")]
    np.testing.assert_allclose(arm.lower, [-1, -2, -0.5])
    np.testing.assert_allclose(arm.upper, [1, 2, 0.7])
    d = mujoco.MjData(m)
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "s")
    rng = np.random.default_rng(42)
    qs = rng.uniform(arm.lower, arm.upper, (300, 3))
    poses = arm.fk(qs)
    err = 0.0
    for q, t in zip(qs, poses):
        d.qpos[:] = _constrained_qpos(mujoco, m, dict(zip(arm.joint_names, q)))
        mujoco.mj_kinematics(m, d)
        r = d.site_xmat[site].reshape(3, 3)
        err = max(err, abs(t[:3, 3] - d.site_xpos[site]).max(), abs(t[:3, :3] - r).max())
    assert err <= 1e-12
    # the Jacobian over the independent joints: the columns of the followers added
    h = 1e-6
    q = qs[0]
    num = np.stack(
        [(arm.position(q + h * e) - arm.position(q - h * e)) / (2 * h) for e in np.eye(3)], axis=1
    )
    np.testing.assert_allclose(arm.jacobian(q)[:3], num, atol=1e-8)


def test_an_inactive_equality_is_ignored_and_a_model_without_ties_is_unchanged():
    pytest.importorskip("mujoco", reason="mujoco is not installed (pip install '.[test]')")
    xml = MODEL.format(extra="")
    arm = Arm.from_mjcf(xml, tip_site="s")
    assert "j3" in arm.joint_names  # its equality is inactive
    plain = Arm.from_mjcf(xml.split("<equality>")[0] + "</mujoco>", tip_site="s")
    assert plain.mimic_joints == [] and plain.joint_names == ["j1", "j2", "j3", "j4", "j5", "j6"]


@pytest.mark.parametrize(
    "extra, match",
    [
        (
            '<joint joint1="j3" joint2="j1" polycoef="0 1 0.5 0 0"/>',
            r"<equality><joint joint1='j3' joint2='j1'> has polycoef \[0.0, 1.0, 0.5, 0.0, 0.0\]"
            r".*only a linear coupling",
        ),
        ('<joint joint1="j1" joint2="j4"/>', "joint equalities of .* form a loop"),
        ('<joint joint1="j2" joint2="j3"/>', "joint 'j2' is joint1 of 2 joint equalities"),
    ],
)
def test_equalities_a_chain_cannot_take_are_refused_by_element(extra, match):
    pytest.importorskip("mujoco", reason="mujoco is not installed (pip install '.[test]')")
    with pytest.raises(ArmDefinitionError, match=match):
        Arm.from_mjcf(MODEL.format(extra=extra), tip_site="s")


def test_an_equality_the_chain_does_not_meet_does_not_matter():
    pytest.importorskip("mujoco", reason="mujoco is not installed (pip install '.[test]')")
    xml = MODEL.format(extra='<joint joint1="j0" polycoef="0 0 1 0 0"/>')
    # the quadratic equality holds j0, which only j6 (beyond b2) follows
    assert Arm.from_mjcf(xml, tip_body="b2").joint_names == ["j1", "j3"]
    with pytest.raises(ArmDefinitionError, match="joint1='j0'> has polycoef"):
        Arm.from_mjcf(xml, tip_site="s")
