"""Robot files as they are found: URDF quirks, link shapes as data, velocity and
effort limits, SRDF, xacro, MJCF (against MuJoCo's own kinematics) and URDF out
(loaded back by arm5dof and by Pinocchio)."""

from __future__ import annotations

import os
import pickle
import sysconfig

import numpy as np
import pytest

from arm5dof import Arm, ArmDefinitionError, paper_arm
from arm5dof._core import LinkShape

ERD = os.path.join(
    sysconfig.get_paths()["purelib"], "cmeel.prefix", "share", "example-robot-data", "robots"
)
PANDA = os.path.join(ERD, "panda_description", "urdf", "panda.urdf")
PANDA_SRDF = os.path.join(ERD, "panda_description", "srdf", "panda.srdf")

ONE = (
    '<link name="a"/><link name="b"/><joint name="j" type="continuous"><parent link="a"/>'
    '<child link="b"/><axis xyz="0 0 1"/></joint>'
)


def robot(body: str, attrs: str = "") -> str:
    return f'<robot name="r"{attrs}>{body}</robot>'


# --- URDF as found -------------------------------------------------------------------


def test_xacro_in_a_comment_is_not_xacro():
    # the reproducer: xacro leaves such comments in its output
    arm = Arm.from_urdf(robot("<!-- <xacro:foo/> -->" + ONE))
    assert arm.joint_names == ["j"]
    # an expanded file keeps its xmlns:xacro declaration
    assert Arm.from_urdf(robot(ONE, ' xmlns:xacro="http://www.ros.org/wiki/xacro"')).dof == 1


def test_real_xacro_elements_are_refused_naming_the_line_and_the_extra():
    xml = robot(
        '\n<xacro:property name="a" value="1"/>' + ONE, ' xmlns:xacro="http://ros.org/wiki/xacro"'
    )
    with pytest.raises(ArmDefinitionError, match=r"<xacro:property> on line 2.*arm5dof\[xacro\]"):
        Arm.from_urdf(xml)
    with pytest.raises(ArmDefinitionError, match=r"xacro file.*line 1"):
        Arm.from_urdf(robot("<xacro:macro/>" + ONE))  # no namespace declared


def test_byte_order_marks_crlf_and_encodings(tmp_path):
    text = '<?xml version="1.0" encoding="{}"?>\r\n' + robot(ONE.replace("><", ">\r\n<"))
    assert Arm.from_urdf("\ufeff" + text.format("UTF-8")).joint_names == ["j"]
    for codec, declared in [("utf-8-sig", "UTF-8"), ("utf-16", "UTF-16"), ("utf-16-le", "UTF-16"),
                            ("latin-1", "ISO-8859-1")]:  # fmt: skip
        p = tmp_path / f"{codec}.urdf"
        p.write_bytes(text.format(declared).replace('name="r"', 'name="r\u00e9"').encode(codec))
        arm = Arm.from_urdf(p)
        assert (arm.name, arm.joint_names) == ("r\u00e9", ["j"]), codec


def test_empty_texture_and_empty_robot():
    arm = Arm.from_urdf(robot('<material name="m"><texture/></material>' + ONE))
    assert arm.dof == 1
    with pytest.raises(ArmDefinitionError, match="has no <link>"):
        Arm.from_urdf(robot(""))


def test_bullet_style_limits_lower_above_upper_are_unbounded():
    xml = robot(ONE.replace("continuous", "prismatic").replace(
        "</joint>", '<limit lower="1" upper="-1" effort="0" velocity="0"/></joint>'))  # fmt: skip
    arm = Arm.from_urdf(xml)
    assert (arm.lower[0], arm.upper[0]) == (-np.inf, np.inf)


# --- link shapes, link names, velocity and effort limits ---------------------------

SHAPES = robot(
    '<material name="red"><color rgba="1 0 0 1"/></material>'
    '<link name="a"><visual><geometry><box size="1 2 3"/></geometry><material name="red"/>'
    "</visual></link>"
    '<link name="b"><collision name="c"><origin xyz="0 0 0.5"/><geometry>'
    '<cylinder radius="0.1" length="1"/></geometry></collision>'
    '<visual><geometry><mesh filename="package://nowhere/m.stl" scale="1 1 1 1"/></geometry>'
    "</visual></link>"
    '<link name="c"><visual><origin rpy="0 0 1.5707963267948966"/><geometry>'
    '<sphere radius="0.2"/></geometry><material name="g"><color rgba="0 1 0 1"/></material>'
    "</visual></link>"
    '<link name="finger"><visual><geometry><sphere radius="1"/></geometry></visual></link>'
    '<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>'
    '<limit lower="-1" upper="1" velocity="2" effort="3"/></joint>'
    '<joint name="f" type="fixed"><parent link="b"/><child link="c"/><origin xyz="1 0 0"/></joint>'
    '<joint name="k" type="prismatic"><parent link="c"/><child link="finger"/>'
    '<limit lower="0" upper="1"/></joint>'
)


def test_link_shapes_are_data_on_the_frame_they_move_with():
    arm = Arm.from_urdf(SHAPES, tip_link="c")
    assert arm.link_names == ["a", "b"]
    box, sphere = arm.visuals
    assert (box.link, box.frame, box.kind, box.rgba) == ("a", 0, "box", (1.0, 0.0, 0.0, 1.0))
    np.testing.assert_array_equal(box.size, [1, 2, 3])
    assert box.radius is None and box.filename is None
    # the fixed joint's offset is on the shape's origin; the named material's colour
    assert (sphere.link, sphere.frame, sphere.radius, sphere.rgba) == ("c", 1, 0.2, (0, 1, 0, 1))
    np.testing.assert_allclose(sphere.origin[:3, 3], [1, 0, 0])
    np.testing.assert_allclose(sphere.origin[:3, 0], [0, 1, 0], atol=1e-15)
    # the malformed mesh scale is skipped (as urdfdom skips it); the finger moves with
    # a joint the arm does not have
    (cyl,) = arm.collisions
    assert (cyl.kind, cyl.radius, cyl.length, cyl.name, cyl.frame) == ("cylinder", 0.1, 1.0, "c", 1)
    assert all(s.link != "finger" for s in arm.visuals)
    np.testing.assert_array_equal(arm.velocity_limits, [2.0])
    np.testing.assert_array_equal(arm.effort_limits, [3.0])
    # link frames: the shapes' world pose is link_frames(q)[frame] @ origin
    q = np.array([0.3])
    world = arm.link_frames(q)[sphere.frame] @ sphere.origin
    np.testing.assert_allclose(world, arm.fk(q) @ sphere.origin @ np.linalg.inv(sphere.origin)
                               @ np.linalg.inv(arm.tip) @ sphere.origin, atol=1e-15)  # fmt: skip
    assert arm.link_frames(np.zeros((3, 1))).shape == (3, 2, 4, 4)


def test_shapes_limits_and_names_survive_pickle_with_base_and_toml(tmp_path):
    arm = Arm.from_urdf(SHAPES, tip_link="c")
    assert pickle.loads(pickle.dumps(arm)) == arm
    assert pickle.loads(pickle.dumps(arm.visuals[0])) == arm.visuals[0]
    moved = arm.with_base(np.diag([1.0, -1.0, -1.0, 1.0]))
    assert moved.visuals == arm.visuals and moved.link_names == arm.link_names
    p = tmp_path / "a.toml"
    p.write_text(arm.to_toml())
    assert Arm.from_toml(p) == arm
    # absent limits are NaN, and different limits make different arms
    assert np.isnan(paper_arm().velocity_limits).all()
    assert arm._rebuilt(velocity_limits=[1.0]) != arm


def test_toml_velocity_limits_in_degrees(tmp_path):
    p = tmp_path / "a.toml"
    p.write_text('angle_unit = "deg"\nrows = [["R", 0, 0, 1, 0], ["P", 0, 0, 0, 0]]\n'
                 "velocity_limits = [180, 5]\neffort_limits = [2, nan]\n")  # fmt: skip
    arm = Arm.from_toml(p)
    np.testing.assert_allclose(arm.velocity_limits, [np.pi, 5])
    assert arm.effort_limits[0] == 2 and np.isnan(arm.effort_limits[1])


def test_bad_link_data_is_refused_naming_the_argument():
    arm = paper_arm()
    with pytest.raises(ArmDefinitionError, match="link_names: expected 6 names"):
        arm._rebuilt(link_names=["a"])
    with pytest.raises(ValueError, match=r"velocity_limits\[1\]: expected a number >= 0"):
        arm._rebuilt(velocity_limits=[1, -1, 1, 1, 1])
    with pytest.raises(ArmDefinitionError, match="LinkShape.kind: expected"):
        LinkShape(link="a", frame=0, origin=np.eye(4), kind="cone")
    shape = LinkShape(link="a", frame=9, origin=np.eye(4), kind="sphere", radius=1.0)
    with pytest.raises(ArmDefinitionError, match=r"visuals\[0\].frame: expected 0 to 5"):
        arm._rebuilt(visuals=[shape])


@pytest.mark.skipif(not os.path.exists(PANDA), reason="example-robot-data is not installed")
def test_meshes_resolve_through_package_dirs_and_the_files_folder():
    for kw in ({}, {"package_dirs": [os.path.dirname(os.path.dirname(ERD))]}):
        arm = Arm.from_urdf(PANDA, tip_link="panda_hand_tcp", **kw)
        meshes = [s.filename for s in arm.visuals if s.kind == "mesh"]
        assert meshes and all(os.path.isfile(f) for f in meshes), meshes[:2]


# --- SRDF ------------------------------------------------------------------------------


@pytest.mark.skipif(not os.path.exists(PANDA_SRDF), reason="example-robot-data is not installed")
def test_srdf_group_states_and_disabled_pairs_of_the_panda():
    arm = Arm.from_urdf(PANDA, srdf=PANDA_SRDF, group="arm")
    assert arm.joint_names == [f"panda_joint{i}" for i in range(1, 8)]
    np.testing.assert_allclose(
        arm.named_configurations["default"], [0, -0.785398, 0, -2.35619, 0, 1.5707, 0.785398]
    )
    pairs = arm.disabled_collision_pairs
    assert len(pairs) == 35 and ("panda_link0", "panda_link1", "Adjacent") in pairs


def test_srdf_chains_joint_lists_and_errors(tmp_path):
    urdf = robot(
        '<link name="a"/><link name="b"/><link name="c"/><link name="d"/>'
        + "".join(
            f'<joint name="{j}" type="continuous"><parent link="{p}"/><child link="{c}"/></joint>'
            for j, p, c in [("j1", "a", "b"), ("j2", "b", "c"), ("j3", "c", "d")]
        )
    )
    srdf = robot(
        '<group name="chain"><chain base_link="b" tip_link="d"/></group>'
        '<group name="list"><joint name="j2"/><joint name="j1"/></group>'
        '<group name="both"><group name="list"/></group>'
        '<group_state name="up" group="list"><joint name="j1" value="0.5"/></group_state>'
        '<disable_collisions link1="a" link2="b" reason="Adjacent"/>'
    )
    assert Arm.from_urdf(urdf, srdf=srdf, group="chain").joint_names == ["j2", "j3"]
    arm = Arm.from_urdf(urdf, srdf=srdf, group="both")
    assert arm.joint_names == ["j1", "j2"]
    np.testing.assert_array_equal(arm.named_configurations["up"], [0.5, 0.0])
    assert arm.disabled_collision_pairs == (("a", "b", "Adjacent"),)
    p = tmp_path / "r.srdf"
    p.write_text(srdf.replace('value="0.5"', 'value="x"'))
    with pytest.raises(ArmDefinitionError, match=r"r.srdf: group_state \"up\".*not a finite"):
        Arm.from_urdf(urdf, srdf=p)
    with pytest.raises(ArmDefinitionError, match=r"no group named 'nope'|no group named \"nope\""):
        Arm.from_urdf(urdf, srdf=srdf, group="nope")
    with pytest.raises(ArmDefinitionError, match="not both"):
        Arm.from_urdf(urdf, srdf=srdf, group="chain", tip_link="d")
    with pytest.raises(ArmDefinitionError, match="needs an SRDF"):
        Arm.from_urdf(urdf, group="chain")


# --- xacro ------------------------------------------------------------------------------


def test_xacro_files_expand_with_their_arguments(tmp_path):
    pytest.importorskip("xacrodoc", reason="xacrodoc is not installed (pip install '.[test]')")
    p = tmp_path / "r.urdf.xacro"
    p.write_text(
        '<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro">'
        '<xacro:arg name="len" default="1"/><xacro:property name="l" value="$(arg len)"/>'
        '<xacro:macro name="link" params="n"><link name="${n}"/></xacro:macro>'
        '<xacro:link n="a"/><xacro:link n="b"/>'
        '<joint name="j" type="continuous"><parent link="a"/><child link="b"/>'
        '<origin xyz="${l} 0 0"/></joint></robot>'
    )
    np.testing.assert_allclose(Arm.from_urdf(p).fk([0.0])[:3, 3], [1, 0, 0])
    np.testing.assert_allclose(
        Arm.from_urdf(p, xacro_args={"len": 2.5}).fk([0.0])[:3, 3], [2.5, 0, 0]
    )
    with pytest.raises(ArmDefinitionError, match="only a .xacro file takes xacro arguments"):
        Arm.from_urdf(robot(ONE), xacro_args={"a": 1})


# --- URDF out ----------------------------------------------------------------------------


def _random_arms(rng):
    from helpers import make_random_arm

    out = [paper_arm(), paper_arm().with_base(_pose(rng)).with_tool(_pose(rng))]
    for modified in (False, True):
        out.append(make_random_arm(rng, 6, modified=modified)[0].with_base(_pose(rng)))
    joints = [{"kind": k, "axis": rng.normal(size=3), "xyz": rng.normal(size=3),
               "rpy": rng.uniform(-3, 3, 3), "lower": -2, "upper": 2} for k in "RPRRPR"]  # fmt: skip
    joints[0].pop("lower")
    joints[0].pop("upper")
    out.append(Arm.from_joints(joints, tip=_pose(rng), tool=_pose(rng), name="g"))
    return out


def _pose(rng):
    from scipy.spatial.transform import Rotation

    t = np.eye(4)
    t[:3, :3] = Rotation.random(random_state=rng.integers(1 << 31)).as_matrix()
    t[:3, 3] = rng.normal(size=3)
    return t


def _sample(arm, rng, n):
    lo = np.where(np.isfinite(arm.lower), arm.lower, -np.pi)
    hi = np.where(np.isfinite(arm.upper), arm.upper, np.pi)
    return rng.uniform(lo, hi, (n, arm.dof))


def test_to_urdf_round_trips_through_arm5dof_and_pinocchio():
    pin = pytest.importorskip("pinocchio", reason="pin is not installed (pip install '.[test]')")
    rng = np.random.default_rng(42)
    for arm in _random_arms(rng):
        text = arm.to_urdf()
        tip = "tool" if "tool" in text else None
        back = Arm.from_urdf(text, tip_link=tip)
        qs = _sample(arm, rng, 50)
        np.testing.assert_allclose(back.fk(qs), arm.fk(qs), rtol=0, atol=1e-12)
        np.testing.assert_array_equal(back.lower, arm.lower)
        np.testing.assert_array_equal(back.upper, arm.upper)
        model = pin.buildModelFromXML(text)
        data = model.createData()
        fid = model.getFrameId(tip or back.link_names[-1])
        for q in qs[:10]:
            qp = np.concatenate([[np.cos(v), np.sin(v)] if model.joints[i + 1].nq == 2 else [v]
                                 for i, v in enumerate(q)])  # fmt: skip
            pin.framesForwardKinematics(model, data, qp)
            np.testing.assert_allclose(data.oMf[fid].homogeneous, arm.fk(q), rtol=0, atol=1e-12)


@pytest.mark.skipif(not os.path.exists(PANDA), reason="example-robot-data is not installed")
def test_to_urdf_keeps_shapes_limits_and_names():
    arm = Arm.from_urdf(PANDA, tip_link="panda_hand_tcp")
    back = Arm.from_urdf(arm.to_urdf(), tip_link="tool")
    assert back.joint_names == arm.joint_names and back.link_names == arm.link_names
    np.testing.assert_array_equal(back.velocity_limits, arm.velocity_limits)
    assert [s.filename for s in back.visuals] == [s.filename for s in arm.visuals]
    for a, b in zip(arm.visuals + arm.collisions, back.visuals + back.collisions):
        assert (a.frame, a.kind) == (b.frame, b.kind)
        np.testing.assert_allclose(b.origin, a.origin, atol=1e-12)


# --- MJCF -----------------------------------------------------------------------------------

MJCF = """<mujoco model="m"><compiler angle="{unit}"/><default><geom size="0.01" mass="1"/></default>
<worldbody><body name="b1" pos="0 0 0.1" euler="{e1}"><geom/>
<joint name="j1" type="hinge" axis="0 1 1" pos="0.1 0 0" ref="{ref}" range="{rng}"/>
<body name="b2" pos="0.3 0 0" quat="0.9 0.1 0.2 0.3"><geom/>
<joint name="j2" type="slide" axis="1 0 0" ref="0.05" range="-0.1 0.2"/>
<joint name="j3" type="hinge" axis="0 0 1" pos="0 0.1 0"/>
<body name="b3" pos="0 0 0.2" axisangle="{aa}"><geom/><joint name="j4" axis="1 0 0"/>
<site name="s" pos="0.1 0.2 0.3" euler="{e2}"/></body></body></body></worldbody></mujoco>"""


def _against_mujoco(mujoco, arm, m, n, rng, *, body=None, site=None):
    d = mujoco.MjData(m)
    adr = [
        m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)] for j in arm.joint_names
    ]
    qs = _sample(arm, rng, n)
    poses = arm.fk(qs)
    err = 0.0
    for q, t in zip(qs, poses):
        d.qpos[:] = m.qpos0
        d.qpos[adr] = q
        mujoco.mj_kinematics(m, d)
        p, r = (
            (d.site_xpos[site], d.site_xmat[site])
            if site is not None
            else (d.xpos[body], d.xmat[body])
        )
        err = max(err, abs(t[:3, 3] - p).max(), abs(t[:3, :3] - r.reshape(3, 3)).max())
    return err


def test_mjcf_written_in_the_test_equals_mujoco():
    mujoco = pytest.importorskip("mujoco", reason="mujoco is not installed (pip install '.[test]')")
    rng = np.random.default_rng(42)
    for unit, e1, ref, lim, aa, e2 in [
        ("degree", "10 20 30", "15", "-90 90", "1 0 0 30", "5 6 7"),
        ("radian", "0.1 0.2 0.3", "0.2", "-1.5 1.5", "1 0 0 0.5", "0.05 0.06 0.07"),
    ]:
        xml = MJCF.format(unit=unit, e1=e1, ref=ref, rng=lim, aa=aa, e2=e2)
        arm = Arm.from_mjcf(xml, tip_site="s")
        assert arm.kinds == "RPRR" and arm.link_names == ["world", "b1", "b2", "b2", "b3"]
        np.testing.assert_allclose(arm.upper[0], np.pi / 2 if unit == "degree" else 1.5)
        m = mujoco.MjModel.from_xml_string(xml)
        assert _against_mujoco(mujoco, arm, m, 1000, rng, site=0) <= 1e-12


#: robosuite's arms, each to its hand body
ROBOSUITE = ["panda", "sawyer", "iiwa", "jaco", "kinova3", "ur5e"]


def _asset(package: str, *parts: str) -> str | None:
    import importlib.util

    spec = importlib.util.find_spec(package)
    if spec is None or not spec.submodule_search_locations:
        return None
    p = os.path.join(list(spec.submodule_search_locations)[0], *parts)
    return p if os.path.exists(p) else None


@pytest.mark.parametrize("robot_id", ROBOSUITE)
def test_robosuite_arms_equal_mujoco(robot_id):
    mujoco = pytest.importorskip("mujoco", reason="mujoco is not installed (pip install '.[test]')")
    path = _asset("robosuite", "models", "assets", "robots", robot_id, "robot.xml")
    if path is None:
        pytest.skip("robosuite's assets are not installed (pip install --no-deps robosuite)")
    m = mujoco.MjModel.from_xml_path(path)
    arm = Arm.from_mjcf(m, tip_body="right_hand")
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "right_hand")
    assert _against_mujoco(mujoco, arm, m, 1000, np.random.default_rng(7), body=body) <= 1e-12


def test_dm_control_jaco_equals_mujoco():
    mujoco = pytest.importorskip("mujoco", reason="mujoco is not installed (pip install '.[test]')")
    path = _asset("dm_control", "third_party", "kinova", "jaco_arm.xml")
    if path is None:
        pytest.skip("dm_control's assets are not installed (pip install --no-deps dm_control)")
    m = mujoco.MjModel.from_xml_path(path)
    arm = Arm.from_mjcf(m)
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, arm.link_names[-1])
    assert _against_mujoco(mujoco, arm, m, 1000, np.random.default_rng(7), body=body) <= 1e-12


def test_mjcf_errors_name_what_to_do():
    pytest.importorskip("mujoco", reason="mujoco is not installed (pip install '.[test]')")
    xml = MJCF.format(unit="degree", e1="0 0 0", ref="0", rng="-1 1", aa="1 0 0 0", e2="0 0 0")
    with pytest.raises(ArmDefinitionError, match="tip_site: no site named 'x'"):
        Arm.from_mjcf(xml, tip_site="x")
    with pytest.raises(ArmDefinitionError, match="cannot compile"):
        Arm.from_mjcf("<mujoco><worldbody><body><joint/></body></worldbody></mujoco>")
    ball = xml.replace('name="j3" type="hinge"', 'name="j3" type="ball"')
    with pytest.raises(ArmDefinitionError, match="j3.*ball or free joint"):
        Arm.from_mjcf(ball, tip_site="s")


# --- the CLI -------------------------------------------------------------------------------


def test_cli_export_writes_the_paper_arm_as_urdf(tmp_path, capsys):
    from arm5dof.cli import main

    out = tmp_path / "paper.urdf"
    assert main(["export", "--urdf", str(out)]) == 0
    arm, back = paper_arm(), Arm.from_urdf(out)
    np.testing.assert_allclose(back.fk(arm.qmid), arm.fk(arm.qmid), rtol=0, atol=1e-12)
    assert "wrote" in capsys.readouterr().out


def test_cli_errors_name_the_flags_not_the_keywords(tmp_path, capsys):
    from arm5dof.cli import main

    p = tmp_path / "r.urdf"
    two_leaves = ONE + (
        '<link name="c"/><joint name="k" type="continuous"><parent link="a"/>'
        '<child link="c"/></joint>'
    )
    p.write_text(robot(two_leaves))
    assert main(["fk", "0", "--arm", str(p)]) != 0
    err = capsys.readouterr().err
    assert "--tip" in err and "tip_link" not in err, err
