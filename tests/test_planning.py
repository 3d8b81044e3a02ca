"""The path-planning baseline's GA candidates (arms without a planar map): the PA10."""

import numpy as np
import pytest

import avoidman as am
from avoidman.control import PathPlanning
from avoidman.control.law import shape_error
from avoidman.control.preview import ControlContext
from avoidman.sim.paths import Polyline


@pytest.fixture(scope="module")
def pa10_case():
    scenario = am.load_scenario("pa10_corner")
    path = Polyline([[-0.8, -0.5, 0.6], [-0.8, -0.35, 0.6]], 0.05)  # its first 3 s
    context = ControlContext(
        scenario.robot, scenario.scene, scenario.index_kwargs, 1 / 30, 0, None, path
    )
    planner = PathPlanning(first_generations=30, generations=5)
    return scenario.robot, path, context, planner, planner.make_plan(context)


def test_the_ga_plan_is_continuous_and_puts_the_ee_on_the_path(pa10_case):
    robot, path, _, planner, plan = pa10_case
    np.testing.assert_allclose(plan.times, np.arange(0.0, 3.01, 0.5))
    limit = planner.max_joint_speed * planner.sample_period
    for before, after in zip(plan.shapes[:-1], plan.shapes[1:], strict=True):
        assert np.max(np.abs(shape_error(robot, after, before))) <= limit
    np.testing.assert_allclose(
        robot.task_position(plan.shapes), path.position(plan.times), atol=1e-9
    )
    assert np.all(plan.values > 0.0)
    for found in plan.candidates:  # the populations' bests, then at most as many continuations
        assert 1 <= len(found) <= 2 * planner.candidate_count


def test_the_ga_plan_is_reproducible(pa10_case):
    _, _, context, _, plan = pa10_case
    again = PathPlanning(first_generations=30, generations=5).make_plan(context)
    np.testing.assert_array_equal(again.shapes, plan.shapes)
    np.testing.assert_array_equal(again.values, plan.values)


def test_generation_counts_must_be_positive():
    with pytest.raises(ValueError, match="at least 1"):
        PathPlanning(generations=0)
    with pytest.raises(ValueError, match="at least 1"):
        PathPlanning(first_generations=0)


def test_the_planar_plan_starts_where_the_arm_is_and_is_continuous():
    from avoidman.optimize.maps import distribution_map

    scenario = am.load_scenario("planar_steps")
    robot = scenario.robot
    path = Polyline([[0.1, 1.4], [0.85, 1.4]], 0.075)  # A -> B, 10 s
    start = distribution_map(
        robot,
        path.position(0.0),
        index="amsip",
        scene=scenario.scene,
        step_deg=3.0,
        branch="best",
        length_unit=scenario.index_unit,
        progress=False,
    ).peaks(4)
    q0 = start[2].q  # a lower peak (S 8756 against 14250): the plan must start there all the same
    assert start[2].value < 0.7 * start[0].value
    context = ControlContext(robot, scenario.scene, scenario.index_kwargs, 1 / 30, 0, q0, path)
    planner = PathPlanning()
    plan = planner.make_plan(context)
    np.testing.assert_array_equal(plan.shapes[0], q0)
    limit = planner.max_joint_speed * planner.sample_period
    for before, after in zip(plan.shapes[:-1], plan.shapes[1:], strict=True):
        assert np.max(np.abs(shape_error(robot, after, before))) <= limit
    np.testing.assert_allclose(
        robot.task_position(plan.shapes), path.position(plan.times), atol=1e-9
    )
    assert np.all(plan.values > 0.0)
