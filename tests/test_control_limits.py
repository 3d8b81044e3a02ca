"""Joint limits inside the control law (avoidman.control.limits)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from avoidman.control import tracking_law
from avoidman.control.limits import joint_rate_bounds, limited_tracking_law

SLACK = 1e-9


@st.composite
def problems(draw):
    """A random EE Jacobian (m < n), task velocity, shape velocity and q̇ bounds around 0."""
    m = draw(st.integers(1, 3))
    n = draw(st.integers(m + 1, 8))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    jacobian = rng.normal(size=(m, n))
    task = rng.normal(size=m) * draw(st.sampled_from([0.1, 1.0, 5.0]))
    shape = rng.normal(size=n) * draw(st.sampled_from([0.0, 0.5, 3.0]))
    high = rng.uniform(0.0, 2.0, size=n) * (rng.random(n) > 0.2)  # some joints at a limit
    low = -rng.uniform(0.0, 2.0, size=n) * (rng.random(n) > 0.2)
    return jacobian, task, shape, low, high


@settings(max_examples=400, deadline=None)
@given(problems())
def test_the_rate_keeps_its_bounds_the_shape_part_stays_in_the_null_space(problem):
    jacobian, task, shape, low, high = problem
    rate = limited_tracking_law(jacobian, task, shape, low, high)
    assert np.all(rate.qdot <= high + SLACK) and np.all(rate.qdot >= low - SLACK)
    assert np.linalg.norm(jacobian @ rate.null_part) < 1e-9 * (1 + np.linalg.norm(shape))
    # the EE gets the task velocity itself, or a shorter one in the same direction
    assert 0.0 <= rate.task_scale <= 1.0
    np.testing.assert_allclose(jacobian @ rate.qdot, rate.task_scale * task, atol=1e-9)
    if not rate.limited:  # then it is the unlimited law itself
        qdot, _ = tracking_law(jacobian, task, np.zeros_like(task), shape, kp=0.0)
        np.testing.assert_allclose(rate.qdot, qdot, atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(problems())
def test_the_task_is_never_cut_when_the_minimum_norm_solution_fits(problem):
    jacobian, task, shape, low, high = problem
    minimum_norm = np.linalg.pinv(jacobian) @ task
    rate = limited_tracking_law(jacobian, task, shape, low, high)
    if np.all(minimum_norm <= high) and np.all(minimum_norm >= low):
        assert rate.task_scale == 1.0


def test_without_active_limits_it_is_the_tracking_law():
    rng = np.random.default_rng(3)
    jacobian, task, shape = rng.normal(size=(3, 7)), rng.normal(size=3), rng.normal(size=7)
    rate = limited_tracking_law(jacobian, task, shape, np.full(7, -np.inf), np.full(7, np.inf))
    qdot, null_part = tracking_law(jacobian, task, np.zeros(3), shape, kp=0.0)
    np.testing.assert_allclose(rate.qdot, qdot, atol=1e-12)
    np.testing.assert_allclose(rate.null_part, null_part, atol=1e-12)
    assert not rate.limited and not rate.clamped.any()


def test_a_joint_at_its_limit_is_held_and_the_others_do_the_task():
    # planar 3R, links 1 m, at q = (0, 90°, -90°): joint 1 at its upper limit; the
    # minimum-norm solution would turn it further
    q = np.array([0.0, np.pi / 2, -np.pi / 2])
    angles = np.cumsum(q)
    jacobian = np.zeros((2, 3))
    for k in range(3):
        jacobian[0, k] = -np.sum(np.sin(angles[k:]))
        jacobian[1, k] = np.sum(np.cos(angles[k:]))
    task = np.array([0.0, 1.0])  # straight up
    assert (np.linalg.pinv(jacobian) @ task)[0] > 0
    low, high = joint_rate_bounds(
        q, np.full(3, -3.0), np.array([0.0, 3.0, 3.0]), np.full(3, 5.0), 0.01
    )
    rate = limited_tracking_law(jacobian, task, None, low, high)
    assert rate.clamped.tolist() == [True, False, False]
    assert rate.qdot[0] == 0.0 and rate.task_scale == 1.0
    np.testing.assert_allclose(jacobian @ rate.qdot, task, atol=1e-12)


def test_a_held_joint_leaves_the_shape_motion_to_the_others():
    # one task row, three joints: the shape motion drives joint 1 past its bound
    jacobian = np.ones((1, 3))
    limit = np.ones(3)
    rate = limited_tracking_law(jacobian, np.zeros(1), np.array([3.0, -1.0, -2.0]), -limit, limit)
    assert rate.clamped.tolist() == [True, False, False] and rate.task_scale == 1.0
    np.testing.assert_allclose(rate.qdot, [1.0, 0.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(rate.null_part, [0.0, 0.5, -0.5], atol=1e-12)


def test_an_infeasible_task_is_scaled_down_in_its_own_direction():
    jacobian = np.array([[1.0, 1.0]])
    limit = np.ones(2)
    rate = limited_tracking_law(jacobian, np.array([4.0]), np.array([1.0, -1.0]), -limit, limit)
    assert rate.task_scale == pytest.approx(0.5) and rate.null_scale == 0.0
    np.testing.assert_allclose(rate.qdot, [1.0, 1.0])


def test_bounds_combine_speed_and_position_limits():
    q = np.array([0.0, 0.95, -1.0])
    low, high = joint_rate_bounds(q, -np.ones(3), np.ones(3), np.full(3, 2.0), 0.1)
    np.testing.assert_allclose(high, [2.0, 0.5, 2.0])
    np.testing.assert_allclose(low, [-2.0, -2.0, 0.0])
