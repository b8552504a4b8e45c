"""``to_urdf`` and velocity/effort limits a file did not give (NaN): written as the
largest double, which urdfdom requires (it reads neither ``inf`` nor ``nan``) and
Pinocchio reads as a limit that never binds; read back by arm5dof as unknown."""

from __future__ import annotations

import numpy as np
import pytest

from arm5dof import Arm

# j1: both limits given; j2: neither; j3: velocity only; j4: continuous, none
XML = (
    '<robot name="r"><link name="l0"/><link name="l1"/><link name="l2"/><link name="l3"/>'
    '<link name="l4"/>'
    '<joint name="j1" type="revolute"><parent link="l0"/><child link="l1"/><axis xyz="0 0 1"/>'
    '<limit lower="-1" upper="1" effort="10" velocity="1.5"/></joint>'
    '<joint name="j2" type="prismatic"><parent link="l1"/><child link="l2"/>'
    '<origin xyz="0.1 0 0"/><axis xyz="1 0 0"/><limit lower="0" upper="0.2"/></joint>'
    '<joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>'
    '<origin xyz="0 0 0.3"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" velocity="3"/>'
    "</joint>"
    '<joint name="j4" type="continuous"><parent link="l3"/><child link="l4"/>'
    '<origin xyz="0 0.2 0"/><axis xyz="1 0 0"/></joint></robot>'
)
NAN = float("nan")


@pytest.fixture(scope="module")
def arm() -> Arm:
    return Arm.from_urdf(XML)


def test_unknown_limits_are_written_as_the_largest_double_and_read_back_unknown(arm):
    np.testing.assert_array_equal(arm.velocity_limits, [1.5, NAN, 3, NAN])
    np.testing.assert_array_equal(arm.effort_limits, [10, NAN, NAN, NAN])
    text = arm.to_urdf()
    assert 'effort="0' not in text and 'velocity="0' not in text
    assert 'effort="1.7976931348623157e308" velocity="1.7976931348623157e308"' in text
    back = Arm.from_urdf(text, tip_link="l4")
    np.testing.assert_array_equal(back.velocity_limits, arm.velocity_limits)
    np.testing.assert_array_equal(back.effort_limits, arm.effort_limits)
    q = np.random.default_rng(5).uniform(-1, 1, (20, 4)) * [1, 0.1, 1, 3] + [0, 0.1, 0, 0]
    np.testing.assert_allclose(back.fk(q), arm.fk(q), rtol=0, atol=1e-12)


def test_pinocchio_loads_unknown_limits_as_never_binding(arm):
    pin = pytest.importorskip("pinocchio", reason="pin is not installed (pip install '.[test]')")
    model = pin.buildModelFromXML(arm.to_urdf())
    big = np.finfo(float).max
    # pinocchio's own "no limit" (a continuous joint without <limit>) is infinity
    np.testing.assert_array_equal(model.velocityLimit, [1.5, big, 3, np.inf])
    np.testing.assert_array_equal(model.effortLimit, [10, big, big, np.inf])
