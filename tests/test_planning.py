"""The path-planning baseline's GA candidates (arms without a planar map): the PA10."""

import numpy as np
import pytest

import avoidman as am
from avoidman.control import PathPlanning
from avoidman.control.law import shape_error
from avoidman.control.preview import ControlContext
from avoidman.sim.paths import Polyline

CM = {"length_unit": 0.01}


@pytest.fixture(scope="module")
def pa10_case(pa10_corner):
    scenario = pa10_corner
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
    with pytest.raises(ValueError, match="generations must be an integer >= 1"):
        PathPlanning(generations=0)
    with pytest.raises(ValueError, match="generations must be an integer >= 1"):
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


# ----------------------------------------------------------------------------- moving worlds


@pytest.fixture(scope="module")
def moving_case():
    from avoidman.scene import ConstantVelocity, DynamicScene, MovingObject, Polygon

    robot = am.load_robot("planar", lengths=[1, 1, 1, 1], load_geometry=False)
    path = Polyline(np.array([[1.0, 1.0], [1.6, 1.0]]), speed=0.1)
    block = Polygon([[1.1, 0.2], [1.5, 0.2], [1.5, 0.9], [1.1, 0.9]], name="block")
    late = MovingObject(
        Polygon([[0.2, 0.6], [0.5, 0.6], [0.5, 0.9], [0.2, 0.9]], name="late"), t_on=2.0
    )
    sweeper = MovingObject(
        Polygon([[-0.8, 1.2], [-0.6, 1.2], [-0.6, 1.4], [-0.8, 1.4]], name="sweeper"),
        ConstantVelocity([0.15, -0.1]),
    )
    scene = DynamicScene([block, late, sweeper], am.scene.PotentialShells(0.05))
    from avoidman.sim.loop import initial_configuration

    q0 = initial_configuration(robot, path.position(0.0), scene.at(0.0), CM, generations=60)
    return robot, path, scene, q0


def test_the_planner_knows_the_world_at_t0_only_and_the_oracle_the_true_one(moving_case):
    from avoidman.control import OraclePlanning
    from avoidman.optimize.maps import distribution_map
    from avoidman.sim.loop import simulate

    robot, path, scene, q0 = moving_case
    options = {"sample_period": 1.0, "map_step_deg": 6.0}
    planner, oracle = PathPlanning(**options), OraclePlanning(**options)
    for controller in (planner, oracle):
        simulate(
            robot,
            path,
            controller,
            scene=scene,
            q0=q0,
            duration=0.1,
            progress=False,
            index_kwargs=CM,
        )
    frozen = PathPlanning(**options)
    frozen.reset(ControlContext(robot, scene.at(0.0), CM, 1 / 30, 0, q0, path))
    np.testing.assert_array_equal(planner.plan.shapes, frozen.plan.shapes)  # W(0), nothing more
    differ = 0
    for j, t in enumerate(oracle.plan.times[1:], start=1):  # the oracle's candidates: the
        truth = distribution_map(  # peaks of the S map on the true world at t_j
            robot, path.position(t), "amsip", scene=scene.at(float(t)), step_deg=6.0,
            branch="best", length_unit=0.01, progress=False,
        )  # fmt: skip
        peaks = [float(peak.value) for peak in truth.peaks(oracle.candidate_count)]
        np.testing.assert_allclose([v for _, v in oracle.plan.candidates[j]], peaks)
        differ += not np.allclose(
            [v for _, v in planner.plan.candidates[j]], peaks, rtol=0.0, atol=1e-9
        )
    assert differ >= 1  # the planner's own candidates ignore what appears and moves later


def test_the_oracle_plan_has_the_fewest_colliding_or_too_fast_transitions(moving_case):
    import itertools

    from avoidman.control import OraclePlanning
    from avoidman.sim.loop import simulate

    robot, path, scene, q0 = moving_case
    oracle = OraclePlanning(sample_period=1.0, map_step_deg=6.0)
    simulate(robot, path, oracle, scene=scene, q0=q0, duration=0.1, progress=False, index_kwargs=CM)
    plan, limit = oracle.plan, oracle.max_joint_speed * oracle.sample_period

    def bad(start, end, t0):
        """Too fast, or colliding at a control period between the samples (brute force)."""
        step = shape_error(robot, end, start)
        if np.max(np.abs(step)) > limit:
            return True
        for f in np.arange(1, 30) / 30.0:
            tips = robot.tip_positions(start + f * step)
            if scene.at(t0 + f * oracle.sample_period).in_collision(tips[None])[0]:
                return True
        return False

    shapes = [[c for c, _ in found] for found in plan.candidates]
    flags = [
        np.array([[bad(a, b, float(plan.times[j - 1])) for b in shapes[j]] for a in shapes[j - 1]])
        for j in range(1, len(shapes))
    ]
    fewest = min(
        sum(flags[j][chain[j], chain[j + 1]] for j in range(len(flags)))
        for chain in itertools.product(*[range(len(c)) for c in shapes])
    )
    chosen = sum(
        bad(plan.shapes[j - 1], plan.shapes[j], float(plan.times[j - 1]))
        for j in range(1, plan.times.size)
    )
    assert chosen == fewest
