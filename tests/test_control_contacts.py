"""Tests of avoidman.control.contacts: the arm's nearest points and their distance rates."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import avoidman as am
from avoidman.control import LoopState, arm_contacts
from avoidman.scene import Box, Scene, Sphere

PA10 = am.load_robot("pa10", load_geometry=False)
STEPS = am.load_scenario("planar_steps")
BOXES = Scene([Box([0.5, 0.1, 0.5], [0.2, 0.3, 0.4]), Sphere([-0.3, 0.4, 0.7], 0.15)])


def link_segment_distances(robot, scene, q, tool_length):
    """D of every link segment, the last tool_length metres of the chain cut off (a plain
    loop from the EE backwards)."""
    tips = robot.tip_positions(q)
    start, end = tips[:-1].copy(), tips[1:].copy()
    left = tool_length
    for i in reversed(range(robot.n)):
        length = np.linalg.norm(end[i] - start[i])
        cut = min(left, length)
        if length > 0:
            end[i] = start[i] + (1 - cut / length) * (end[i] - start[i])
        left -= cut
    return scene.segment_distance(start, end, per_object=True).distance


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10**6), planar=st.booleans())
def test_rows_are_the_rate_of_the_exact_distance(seed, planar):
    # D(q + h q̇) - D(q) ~ h a^T q̇ for every contact, against the exact segment distances
    robot, scene = (STEPS.robot, STEPS.scene) if planar else (PA10, BOXES)
    rng = np.random.default_rng(seed)
    q = robot.random_configurations(1, seed=seed)[0]
    state = LoopState.compute(robot, q)
    contacts = arm_contacts(robot, scene, state, per_object=True, tool_length=0.1)
    qdot = rng.normal(size=robot.n)
    h = 1e-6
    ahead = link_segment_distances(robot, scene, q + h * qdot, 0.1)
    behind = link_segment_distances(robot, scene, q - h * qdot, 0.1)
    rate = (ahead - behind) / (2 * h)
    expected = rate[contacts.link - 1, contacts.object_index]
    # apart from the object, where the closest pair is unique (almost everywhere), the rate is
    # the row's (inside, the deepest point sits where two boundary features tie: one-sided)
    apart = contacts.distance > 1e-6
    close = np.abs(contacts.rows @ qdot - expected) <= 1e-5 * (1 + np.abs(expected))
    assert close[apart].mean() > 0.9 if apart.sum() >= 3 else True
    # reach inf: every link and object but the links wholly inside the tool (the PA10's links
    # 6, 7 cm, and 7, 0 m) and the points no joint moves (its links 1 and 2, on the S1 axis,
    # and the shoulder point where link 3 starts)
    left_out = 0 if planar else 4
    assert 0 < len(contacts) <= (robot.n - left_out) * len(scene.objects)
    assert not ({6, 7} & set(contacts.link)) if not planar else True
    assert np.all(np.abs(contacts.jacobian).max(axis=(1, 2)) > 0.0)


def test_the_tool_and_the_ee_point_are_left_out():
    q = np.deg2rad([20.0, 30.0, 40.0, 50.0])
    state = LoopState.compute(STEPS.robot, q)
    every = arm_contacts(STEPS.robot, STEPS.scene, state)
    assert set(every.link) <= {1, 2, 3, 4}
    long_tool = arm_contacts(STEPS.robot, STEPS.scene, state, tool_length=2.0)
    assert 4 not in long_tool.link  # link 4 (1 m) is all tool
    some = arm_contacts(STEPS.robot, STEPS.scene, state, tool_length=0.25)
    if 4 in some.link:
        assert some.fraction[list(some.link).index(4)] <= 0.75 + 1e-12
    near = arm_contacts(STEPS.robot, STEPS.scene, state, reach=0.3)
    assert np.all(near.distance < 0.3)
    assert repr(near).startswith("Contacts(")


@pytest.mark.parametrize(
    ("name", "task", "scene"), [("planar4", "xy+rz", STEPS.scene), ("pa10", "xy", BOXES)]
)
def test_every_task_gets_the_points_linear_jacobian(name, task, scene):
    # "xy+rz" holds the planar rows; the PA10 with an "xy" task lacks z: Robot.point_jacobian
    robot = am.load_robot(name, task=task, load_geometry=False)
    q = robot.random_configurations(1, seed=2)[0]
    tips, jacobians = robot.kinematics(q)
    zero = np.zeros(robot.m)  # (LoopState.compute reads tip positions at the task rows)
    state = LoopState(q, tips, jacobians, zero, jacobians[-1], zero, zero, 10.0)
    contacts = arm_contacts(robot, scene, state)
    assert len(contacts)
    dim = contacts.jacobian.shape[1]
    for k in range(len(contacts)):
        found = robot.point_jacobian(q, int(contacts.link[k]), float(contacts.fraction[k]))
        np.testing.assert_allclose(contacts.jacobian[k], found.linear[:dim], atol=1e-12)
