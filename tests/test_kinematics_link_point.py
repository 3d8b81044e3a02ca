"""Tests of the Jacobian of a point along a link: Robot.point_jacobian, segment_point_jacobian."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import avoidman as am
from avoidman.kinematics import segment_point_jacobian

ROBOTS = {name: am.load_robot(name, load_geometry=False) for name in ("pa10", "planar4")}


def finite_difference(robot, q, link, s, h=1e-6):
    columns = []
    for k in range(robot.n):
        dq = np.zeros(robot.n)
        dq[k] = h
        ahead = robot.point_jacobian(q + dq, link, s).point
        behind = robot.point_jacobian(q - dq, link, s).point
        columns.append((ahead - behind) / (2 * h))
    return np.stack(columns, axis=-1)


@settings(max_examples=40, deadline=None)
@given(name=st.sampled_from(sorted(ROBOTS)), seed=st.integers(0, 10**6), data=st.data())
def test_linear_jacobian_matches_finite_differences(name, seed, data):
    robot = ROBOTS[name]
    q = robot.random_configurations(1, seed=seed)[0]
    link = data.draw(st.integers(1, robot.n))
    s = data.draw(st.floats(0.0, 1.0))
    result = robot.point_jacobian(q, link, s)
    np.testing.assert_allclose(result.linear, finite_difference(robot, q, link, s), atol=1e-8)
    tips = robot.tip_positions(q)
    np.testing.assert_allclose(result.point, tips[link - 1] + s * (tips[link] - tips[link - 1]))


@pytest.mark.parametrize("name", ["pa10", "planar4", "panda"])
def test_task_rows_at_the_tip_are_pinocchio_s_tip_jacobian(name):
    robot = am.load_robot(name, load_geometry=False)
    q = robot.random_configurations(1, seed=3)[0]
    tips_jacobians = robot.jacobians(q)  # one configuration: through Pinocchio
    for link in range(1, robot.n + 1):
        np.testing.assert_allclose(
            robot.point_jacobian(q, link, 1.0).task, tips_jacobians[link - 1], atol=1e-12
        )
        start = robot.point_jacobian(q, link, 0.0).task
        expected = tips_jacobians[link - 2] if link > 1 else np.zeros_like(start)
        np.testing.assert_allclose(start[..., :3, :], expected[..., :3, :], atol=1e-12)


def test_orientation_rows_are_the_link_s_angular_velocity():
    robot = am.load_robot("planar4", task="xy+rz", load_geometry=False)
    q = robot.random_configurations(1, seed=4)[0]
    task = robot.point_jacobian(q, 3, 0.5).task
    np.testing.assert_allclose(task[2], [1.0, 1.0, 1.0, 0.0])  # ω_z of link 3


def test_batches_and_the_loop_s_jacobians_give_the_same_rows():
    robot = ROBOTS["pa10"]
    q = robot.random_configurations(6, seed=5)
    batch = robot.point_jacobian(q, 5, 0.25)
    assert batch.point.shape == (6, 3) and batch.linear.shape == (6, 3, 7)
    from_tips = segment_point_jacobian(robot.jacobians(q), 5, 0.25)
    np.testing.assert_allclose(from_tips, batch.task, atol=1e-12)  # xyz task: linear rows
    one = robot.point_jacobian(q[2], 5, 0.25)
    np.testing.assert_allclose(one.linear, batch.linear[2], atol=1e-12)
    assert repr(one).startswith("PointJacobian(point=")


@pytest.mark.parametrize(
    ("link", "s", "match"),
    [
        (0, 0.5, "between 1 and 7"),
        (8, 0.5, "between 1 and 7"),
        (2, 1.5, "s must be a number"),
        (2, float("nan"), "s must be"),
        (2, "x", "s must be"),
        (1.5, 0.5, "1-based integers"),
    ],
)
def test_bad_link_or_fraction_is_rejected(link, s, match):
    with pytest.raises(ValueError, match=match):
        ROBOTS["pa10"].point_jacobian(np.zeros(7), link, s)
