"""General chains, base and tool transforms, exact TOML, URDF text edge cases."""

import math
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import arm5dof
from arm5dof import Arm, ArmDefinitionError, InputTypeError

import dh_reference as ref


def general_arm(rng, n, *, with_base=True):
    joints, lower, upper = ref.random_general_chain(rng, n)
    tip = ref.random_transform(rng, 0.5)
    base = ref.random_transform(rng, 2.0) if with_base else None
    tool = ref.random_transform(rng, 0.3) if with_base else None
    arm = Arm(joints=joints, tip=tip, base=base, tool=tool, lower=lower, upper=upper, name="g")
    return arm, joints, tip, base, tool


@pytest.mark.parametrize("seed", range(20))
def test_general_chain_matches_reference(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 9))
    arm, joints, tip, base, tool = general_arm(rng, n)
    q = rng.uniform(arm.lower, arm.upper, size=(5, n))
    frames = arm.fk_frames(q)
    for k in range(len(q)):
        want = ref.general_frames(joints, q[k], tip=tip, base=base, tool=tool)
        np.testing.assert_allclose(frames[k], np.array(want), atol=1e-12)
        np.testing.assert_allclose(arm.fk(q[k]), want[-1], atol=1e-12)
        np.testing.assert_allclose(arm.position(q[k]), want[-1][:3, 3], atol=1e-12)

        def fk_ref(x):
            return ref.general_frames(joints, x, tip=tip, base=base, tool=tool)[-1]

        np.testing.assert_allclose(
            arm.jacobian(q[k]), ref.numeric_jacobian(fk_ref, q[k]), atol=1e-7
        )
    # batch equals single, bit for bit
    assert np.array_equal(arm.fk(q)[2], arm.fk(q[2]))
    assert np.array_equal(arm.jacobian(q)[3], arm.jacobian(q[3]))


@pytest.mark.parametrize("modified", [False, True])
def test_dh_with_base_and_tool(rng, modified):
    rows, lower, upper = ref.random_chain(rng, 5)
    base, tool = ref.random_transform(rng, 50.0), ref.random_transform(rng, 10.0)
    plain = Arm.from_dh(rows, lower=lower, upper=upper, modified=modified)
    arm = plain.with_base(base).with_tool(tool)
    assert np.array_equal(arm.base, base) and np.array_equal(arm.tool, tool)
    assert np.array_equal(plain.base, np.eye(4)) and arm != plain
    q = rng.uniform(lower, upper, size=(4, 5))
    for k in range(4):
        want = ref.frames(rows, q[k], modified=modified)
        want = [base @ f for f in want]
        want[-1] = want[-1] @ tool
        np.testing.assert_allclose(arm.fk_frames(q[k]), np.array(want), atol=1e-9)

        def fk_ref(x):
            return base @ ref.fk(rows, x, modified=modified) @ tool

        np.testing.assert_allclose(
            arm.jacobian(q[k]), ref.numeric_jacobian(fk_ref, q[k]), atol=1e-5
        )
    # IK reaches a pose target of the arm with base and tool
    target = arm.fk(q[0])
    r = arm.ik(target[:3, 3], q0=arm.qmid)
    assert r.success
    np.testing.assert_allclose(arm.position(r.q), target[:3, 3], atol=1e-6)


def test_general_chain_equals_dh_chain(paper):
    """The paper's DH table written as general joints gives the same FK."""
    joints, prev = [], np.eye(4)
    for kind, theta, d, a, alpha in ref.PAPER_ROWS_RAD:
        joints.append({"kind": kind, "origin": prev, "axis": (0, 0, 1)})
        prev = ref._rz(theta) @ ref._tz(d) @ ref._tx(a) @ ref._rx(alpha)
    g = Arm.from_joints(
        [dict(j, lower=lo, upper=hi) for j, lo, hi in zip(joints, paper.lower, paper.upper)],
        tip=prev,
    )
    q = np.random.default_rng(1).uniform(paper.lower, paper.upper, size=(50, 5))
    np.testing.assert_allclose(g.fk(q), paper.fk(q), atol=1e-12)
    np.testing.assert_allclose(g.jacobian(q)[:, :, 1:], paper.jacobian(q)[:, :, 1:], atol=1e-12)
    assert g.joint_names == ["q1", "q2", "q3", "q4", "q5"]
    assert not g.is_dh and paper.is_dh and g.joints is not None and paper.joints is None
    with pytest.raises(ArmDefinitionError, match="general chain"):
        _ = g.dh


def test_from_joints_xyz_rpy_degrees():
    a = Arm.from_joints(
        [
            {
                "kind": "R",
                "xyz": (0, 0, 1),
                "rpy": (90, 0, 0),
                "axis": (0, 0, 1),
                "lower": -90,
                "upper": 90,
                "name": "shoulder",
            },
            {"kind": "P", "xyz": (0.5, 0, 0), "axis": (1, 0, 0), "lower": 0, "upper": 0.2},
        ],
        degrees=True,
    )
    assert a.joint_names == ["shoulder", "q2"]
    np.testing.assert_allclose(a.lower, [-math.pi / 2, 0.0])
    origin = ref.rpy_matrix((0, 0, 1), (math.pi / 2, 0, 0))
    np.testing.assert_allclose(a.joints[0][1], origin, atol=1e-15)
    np.testing.assert_allclose(a.position([0, 0.1]), [0.6, 0, 1], atol=1e-15)
    for bad, match in [
        ([{"kind": "R"}], "missing"),
        ([{"kind": "R", "axis": (0, 0, 0)}], "axis"),
        ([{"kind": "X", "axis": (0, 0, 1)}], "kind"),
        ([{"kind": "R", "axis": (0, 0, 1), "origin": np.diag([1, 1, 2, 1.0])}], "rotation"),
        ([{"kind": "R", "axis": (0, 0, 1), "wat": 1}], "unknown"),
    ]:
        with pytest.raises(ArmDefinitionError, match=match):
            Arm.from_joints(bad)


@pytest.mark.parametrize("bound", [math.inf, -math.inf])
def test_same_infinite_limits_refused(bound, tmp_path):
    with pytest.raises(ArmDefinitionError, match="hold no value"):
        Arm.from_dh([("R", 0, 0, 1, 0)], lower=[bound], upper=[bound])
    path = tmp_path / "a.toml"
    path.write_text('rows = [["R", 0, 0, 1, 0]]\nlower = [1e400]\n')
    with pytest.raises(ArmDefinitionError, match="hold no value"):
        Arm.from_toml(path)


def test_bad_base_and_tool():
    arm = arm5dof.paper_arm()
    for bad, match in [
        (np.eye(3), "shape"),
        (np.diag([1.0, 1.0, -1.0, 1.0]), "rotation"),
        (np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1.0]]), "last row"),
        (np.full((4, 4), np.nan), "finite"),
    ]:
        with pytest.raises(ValueError, match=match):
            arm.with_tool(bad)


# --- exact TOML round trip -------------------------------------------------------

names = st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=12)


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1), name=names, unit=names, general=st.booleans(), joint_name=names
)
def test_toml_round_trip_exact(tmp_path_factory, seed, name, unit, general, joint_name):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 7))
    base = ref.random_transform(rng, 3.0) if rng.random() < 0.5 else None
    tool = ref.random_transform(rng, 1.0) if rng.random() < 0.5 else None
    jn = [joint_name + str(i) for i in range(n)]
    if general:
        joints, lower, upper = ref.random_general_chain(rng, n)
        arm = Arm(
            joints=joints,
            tip=ref.random_transform(rng),
            lower=lower,
            upper=upper,
            base=base,
            tool=tool,
            name=name,
            length_unit=unit,
            joint_names=jn,
        )
    else:
        rows, lower, upper = ref.random_chain(rng, n)
        lower[0] = -math.inf
        arm = Arm.from_dh(
            rows,
            lower=lower,
            upper=upper,
            modified=bool(rng.random() < 0.5),
            name=name,
            length_unit=unit,
            base=base,
            tool=tool,
        )
    path = tmp_path_factory.mktemp("toml") / "arm.toml"
    path.write_text(arm.to_toml(), encoding="utf-8")
    back = Arm.from_toml(path)
    assert back == arm
    assert back.name == name and back.length_unit == unit
    q = arm.qmid + 0.1
    assert np.array_equal(back.fk(q), arm.fk(q))
    assert np.array_equal(back.upper, arm.upper)
    # and pickling is exact too
    assert pickle.loads(pickle.dumps(arm)) == arm


def test_toml_hand_written_general_degrees(tmp_path):
    path = tmp_path / "g.toml"
    path.write_text(
        'angle_unit = "deg"\nlength_unit = "m"\nlower = [-90, 0]\nupper = [90, 0.5]\n'
        "tool = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.1], [0, 0, 0, 1]]\n"
        '[[joints]]\nkind = "R"\nxyz = [0, 0, 1]\nrpy = [0, 0, 90]\naxis = [0, 0, 1]\n'
        '[[joints]]\nkind = "P"\nxyz = [1, 0, 0]\naxis = [0, 0, 1]\n'
    )
    arm = Arm.from_toml(path)
    np.testing.assert_allclose(arm.upper, [math.pi / 2, 0.5])
    # yaw 90: x of joint 2 is world y; the prismatic joint and the tool move along z
    np.testing.assert_allclose(arm.position([0, 0.2]), [0, 1, 1.3], atol=1e-15)


def test_toml_control_characters_in_names(tmp_path):
    name = 'a"b\\c\x00\x07\n\x1f\x7f\u00e9\U0001f600'
    arm = Arm.from_dh(arm5dof.PAPER_DH_ROWS, degrees=True, name=name, length_unit=name)
    path = tmp_path / "n.toml"
    path.write_text(arm.to_toml(), encoding="utf-8")
    assert Arm.from_toml(path).name == name


def test_toml_binary_file_is_a_clear_error(tmp_path):
    path = tmp_path / "b.toml"
    path.write_bytes("name = 'x'".encode("utf-16"))
    with pytest.raises(ArmDefinitionError, match="not UTF-8"):
        Arm.from_toml(path)


# --- URDF text edge cases --------------------------------------------------------


def urdf(joints: str, links=("a", "b", "c")) -> str:
    ls = "".join(f'<link name="{name}"/>' for name in links)
    return f'<robot name="t">{ls}{joints}</robot>'


def joint(
    name,
    parent,
    child,
    kind="revolute",
    *,
    origin="",
    axis='<axis xyz="0 0 1"/>',
    limit='<limit lower="-1" upper="1" effort="1" velocity="1"/>',
    extra="",
):
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/>'
        f'<child link="{child}"/>{origin}{axis}{limit}{extra}</joint>'
    )


def test_urdf_fixed_joints_fold_and_default_axis():
    text = urdf(
        joint(
            "f0",
            "a",
            "b",
            "fixed",
            origin='<origin xyz="0 0 1" rpy="0 0 1.5707963267948966"/>',
            axis="",
            limit="",
        )
        + joint("j1", "b", "c", axis="", origin='<origin xyz="1 0 0"/>')
        + joint("f2", "c", "d", "fixed", origin='<origin xyz="0 0 0.5"/>', axis="", limit=""),
        links=("a", "b", "c", "d"),
    )
    arm = Arm.from_urdf(text)
    assert arm.joint_names == ["j1"] and arm.length_unit == "m" and arm.name == "t"
    np.testing.assert_allclose(arm.joints[0][2], [1, 0, 0])  # URDF's default axis
    # world: Rz(90) then x 1 -> (0, 1, 1); revolute about joint-frame x; tip z 0.5
    for q in (0.0, 0.7):
        want = (
            ref.rpy_matrix((0, 0, 1), (0, 0, math.pi / 2))
            @ ref.rpy_matrix((1, 0, 0), (0, 0, 0))
            @ ref.joint_motion("R", (1, 0, 0), q)
            @ ref.rpy_matrix((0, 0, 0.5), (0, 0, 0))
        )
        np.testing.assert_allclose(arm.fk([q]), want, atol=1e-15)


def test_urdf_continuous_and_prismatic():
    text = urdf(
        joint("j1", "a", "b", "continuous", limit="")
        + joint(
            "j2",
            "b",
            "c",
            "prismatic",
            axis='<axis xyz="0 0 2"/>',
            limit='<limit lower="0" upper="0.3" effort="1" velocity="1"/>',
        )
    )
    arm = Arm.from_urdf(text)
    assert arm.kinds == "RP"
    assert arm.lower[0] == -math.inf and arm.upper[0] == math.inf
    np.testing.assert_allclose(arm.joints[1][2], [0, 0, 1])  # normalised
    np.testing.assert_allclose(arm.position([1.0, 0.2]), [0, 0, 0.2], atol=1e-15)
    # a grid enumerates the continuous joint over one turn
    ws = arm5dof.workspace_grid(arm, [math.pi / 2, 0.1])
    assert ws.shape == (4, 4)
    np.testing.assert_allclose(ws.axes[0], [-math.pi, -math.pi / 2, 0, math.pi / 2])


@pytest.mark.parametrize(
    "text, match",
    [
        (urdf(joint("j1", "a", "b") + joint("j2", "a", "c")), r'leaf links \["b", "c"\]'),
        (urdf(joint("j1", "a", "zz"), links=("a",)), 'child link "zz"'),
        (urdf(joint("j1", "a", "b", "planar"), links=("a", "b")), "planar"),
        (urdf(joint("j1", "a", "b", "floating"), links=("a", "b")), "floating"),
        (
            urdf(joint("j1", "a", "b", origin='<origin xyz="0 0 x"/>'), links=("a", "b")),
            "cannot read",
        ),
        (urdf(joint("j1", "a", "b", limit=""), links=("a", "b")), "no <limit"),
        (urdf(joint("j1", "a", "b", axis='<axis xyz="0 0 0"/>'), links=("a", "b")), "axis"),
        (urdf(joint("j1", "a", "b", "fixed"), links=("a", "b")), "no movable joint"),
        (
            '<robot name="x" xmlns:xacro="http://www.ros.org/wiki/xacro"><xacro:macro name="m"/>'
            "</robot>",
            "xacro",
        ),
        ("<robot", "cannot read"),
        # a tree: unique names, one parent each, no loop (issue 20, item 13)
        (urdf(joint("j1", "a", "b"), links=("a", "b", "a")), 'two links are named "a"'),
        (urdf(joint("j1", "a", "b") + joint("j1", "b", "c")), 'two joints are named "j1"'),
        (
            urdf(joint("j1", "a", "c") + joint("j2", "b", "c")),
            r'"c" is the child of more than one joint \("j1" and "j2"\)',
        ),
        (
            urdf(joint("j1", "a", "b") + joint("j2", "b", "a")),
            r'\["j1", "j2"\] form a loop "a" -> "b" -> "a"',
        ),
        (urdf(joint("j1", "a", "a"), links=("a",)), r'\["j1"\] form a loop "a" -> "a"'),
        ('<robot name="empty"/>', "the robot has no <link>"),
        ('<model name="m"/>', "the root element is <model>, expected <robot>"),
        (
            urdf(joint("j1", "a", "b", limit='<limit lower="x"/>'), links=("a", "b")),
            r'joint "j1" \(line 1\): <limit lower="x">: expected a number',
        ),
        (urdf(joint("j1", "a", "b", "screw"), links=("a", "b")), 'joint "j1" is screw'),
    ],
)
def test_urdf_errors(text, match):
    with pytest.raises(ArmDefinitionError, match=match):
        Arm.from_urdf(text)


def test_urdf_reads_links_and_joints_only():
    """Elements without kinematic meaning are skipped, however malformed, and a
    type no chain takes refuses only a chain it is on."""
    noise = (
        '<material name="m"><texture/></material><gazebo><x:y xmlns:x="u"/></gazebo>'
        '<link name="a"><visual><geometry><plane/></geometry></visual></link>'
    )
    text = urdf(
        joint("j1", "a", "b") + joint("j2", "a", "c", "spherical") + noise,
        links=("b", "c"),
    )
    assert Arm.from_urdf(text, tip_link="b").joint_names == ["j1"]
    with pytest.raises(ArmDefinitionError, match='joint "j2" is spherical'):
        Arm.from_urdf(text, tip_link="c")


def test_urdf_locked_joint_and_missing_limit():
    # lower = upper is a locked joint (as urdfdom and Pinocchio read it), not a
    # missing <limit> (issue 20, item 19)
    locked = '<limit lower="0" upper="0" effort="1" velocity="1"/>'
    arm = Arm.from_urdf(urdf(joint("j1", "a", "b", limit=locked), links=("a", "b")))
    assert arm.lower.tolist() == [0.0] and arm.upper.tolist() == [0.0]
    # a <limit> without lower/upper: 0 in URDF 1.0, unbounded from URDF 1.2
    bare = '<limit effort="1" velocity="1"/>'
    text = urdf(joint("j1", "a", "b", limit=bare), links=("a", "b"))
    assert Arm.from_urdf(text).upper.tolist() == [0.0]
    v12 = text.replace('<robot name="t">', '<robot name="t" version="1.2">')
    assert Arm.from_urdf(v12).upper.tolist() == [math.inf]
    with pytest.raises(
        ArmDefinitionError, match=r'joint "j1" \(line 1\) is revolute but has no <limit'
    ):
        Arm.from_urdf(urdf(joint("j1", "a", "b", limit=""), links=("a", "b")))


@pytest.mark.parametrize(
    "source, kwargs, match",
    [
        (123, {}, r"source: expected a path to a URDF file or the URDF text \(a str\), got int"),
        (None, {}, "source: .* got NoneType"),
        (bytearray(b"<robot/>"), {}, "source: .* got bytearray"),
        (None, {"base_link": 5}, "base_link: expected a string, got int"),
        (None, {"tip_link": ["b"]}, "tip_link: expected a string, got list"),
        (None, {"name": 3}, "name: expected a string, got int"),
    ],
)
def test_urdf_argument_types(source, kwargs, match):
    if kwargs:
        source = urdf(joint("j1", "a", "b"), links=("a", "b"))
    with pytest.raises(InputTypeError, match=match):
        Arm.from_urdf(source, **kwargs)


def test_urdf_links_choose_the_chain(tmp_path):
    text = urdf(
        joint("j1", "a", "b") + joint("j2", "b", "c") + joint("j3", "b", "d"),
        links=("a", "b", "c", "d"),
    )
    assert Arm.from_urdf(text, tip_link="d").joint_names == ["j1", "j3"]
    assert Arm.from_urdf(text, base_link="b", tip_link="c").joint_names == ["j2"]
    with pytest.raises(ArmDefinitionError, match='no link named "nope"'):
        Arm.from_urdf(text, tip_link="nope")
    with pytest.raises(ArmDefinitionError, match="not below"):
        Arm.from_urdf(text, base_link="c", tip_link="d")
    path = tmp_path / "r.urdf"
    path.write_text(text)
    arm = Arm.from_urdf(path, tip_link="c", tool=np.eye(4), name="mine")
    assert arm.name == "mine"
    with pytest.raises(ArmDefinitionError, match="cannot read the URDF file"):
        Arm.from_urdf(tmp_path / "missing.urdf")


# --- CLI and plots on URDF arms --------------------------------------------------

TWO_LINK = urdf(
    joint("j1", "a", "b", origin='<origin xyz="0 0 0.5"/>')
    + joint("j2", "b", "c", origin='<origin xyz="1 0 0"/>')
    + joint("f", "c", "d", "fixed", origin='<origin xyz="0.5 0 0"/>', axis="", limit=""),
    links=("a", "b", "c", "d"),
)


def test_cli_takes_urdf_arms(tmp_path, capsys):
    from arm5dof.cli import main

    path = tmp_path / "two.urdf"
    path.write_text(TWO_LINK)
    assert main(["fk", "--arm", str(path), "0", "0"]) == 0
    assert "1.5 0 0.5 m" in capsys.readouterr().out
    assert main(["fk", "--arm", str(path), "--tip", "c", "0", "0"]) == 0
    assert "1 0 0.5 m" in capsys.readouterr().out
    x, y = 1.5 * math.cos(0.5), 1.5 * math.sin(0.5)
    assert main(["ik", "--arm", str(path), "--", str(x), str(y), "0.5"]) == 0
    out = capsys.readouterr().out
    assert "j1 = " in out and "success: True" in out
    assert main(["fk", "--arm", str(path), "--tip", "zz", "0", "0"]) == 2
    assert "no link named" in capsys.readouterr().err
    toml = tmp_path / "a.toml"
    toml.write_text(arm5dof.paper_arm().to_toml())
    assert main(["fk", "--arm", str(toml), "--tip", "c", "0", "0", "0", "0", "0"]) == 2
    assert "--tip" in capsys.readouterr().err


def test_plot_arm_pose_draws_urdf_arms_with_base():
    import matplotlib

    matplotlib.use("Agg")
    import arm5dof.plot as P

    base = ref.rpy_matrix((1.0, 2.0, 0.3), (0, 0, 0.5))
    arm = Arm.from_urdf(TWO_LINK, base=base)
    q = np.array([[0.3, -0.4], [1.0, 0.2]])
    fig = P.arm_pose(arm, q)
    ax = fig.axes[0]
    origins = arm.fk_frames(q)[:, :, :3, 3]
    drawn = [np.array(line.get_data_3d()).T for line in ax.get_lines()]
    for k in range(len(q)):
        np.testing.assert_allclose(drawn[k], origins[k])
    np.testing.assert_allclose(origins[0, 0], base[:3, 3])


def test_symbolic_includes_base_and_tool(rng):
    pytest.importorskip("sympy", reason="sympy (the symbolic extra) is not installed")
    base, tool = ref.random_transform(rng, 5.0), ref.random_transform(rng, 1.0)
    arm = Arm.from_dh(arm5dof.PAPER_DH_ROWS, degrees=True, base=base, tool=tool)
    sym = arm.symbolic()
    for i in (0, 2, 5):
        f = sym.lambdify(i)
        q = np.array([0.3, 50.0, 0.2, -0.4, 0.1])
        np.testing.assert_allclose(f(*q), arm.fk_frames(q)[i], atol=1e-9)
    with pytest.raises(arm5dof.InputError, match="general chain"):
        Arm.from_urdf(TWO_LINK).symbolic()


@pytest.mark.parametrize(
    "change, match",
    [
        ({"lower": True}, r"joints\[0\].lower: expected real numbers, got an array of booleans"),
        ({"upper": "1"}, r"joints\[0\].upper: expected real numbers"),
        ({"name": 5}, r"joints\[0\].name: expected a string, got int"),
    ],
)
def test_from_joints_refuses_what_the_core_refuses(change, match):
    # booleans were read as 0/1 and names as str(...) (issue 20, item 19)
    with pytest.raises(InputTypeError, match=match):
        Arm.from_joints([{"kind": "R", "axis": [0, 0, 1], **change}])
    with pytest.raises(InputTypeError, match="degrees: expected True or False"):
        Arm.from_joints([{"kind": "R", "axis": [0, 0, 1]}], degrees="yes")
