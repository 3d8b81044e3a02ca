"""Tests of avoidman.sim.paths: polylines, the PA10 path, function paths, sampling and reach."""

import math

import numpy as np
import pytest

import avoidman as am
from avoidman.sim import (
    FunctionPath,
    PA10Path,
    Polyline,
    check_path_reach,
    path_reach_violation,
    reach_bounds,
    sample,
)

STEPS_CM = np.array([[10, 140], [85, 140], [85, 215], [160, 215], [160, 140], [235, 140]], float)


@pytest.fixture
def steps() -> Polyline:
    return Polyline(STEPS_CM / 100.0, 0.075)


def test_polyline_passes_through_every_corner_at_its_corner_time(steps):
    np.testing.assert_allclose(steps.corner_times, [0, 10, 20, 30, 40, 50], atol=1e-12)
    np.testing.assert_allclose(steps.position(steps.corner_times), STEPS_CM / 100.0, atol=1e-15)
    np.testing.assert_array_equal(steps.start, STEPS_CM[0] / 100.0)
    np.testing.assert_array_equal(steps.end, STEPS_CM[-1] / 100.0)


def test_polyline_length_speed_and_duration(steps):
    np.testing.assert_allclose(steps.segment_lengths, 0.75, atol=1e-15)
    assert steps.length == pytest.approx(3.75)
    assert steps.speed == 0.075
    assert steps.duration == pytest.approx(50.0)
    t = np.linspace(0.0, 49.99, 997)
    np.testing.assert_allclose(np.linalg.norm(steps.velocity(t), axis=-1), 0.075, rtol=1e-12)


def test_polyline_is_straight_between_corners(steps):
    t = np.linspace(20.0, 30.0, 11)  # segment C -> D
    expected = np.stack([0.85 + 0.075 * (t - 20.0), np.full_like(t, 2.15)], axis=-1)
    np.testing.assert_allclose(steps.position(t), expected, atol=1e-14)


def test_polyline_velocity_is_the_finite_difference_of_position(steps):
    rng = np.random.default_rng(0)
    t = rng.uniform(0.0, 50.0, 200)
    t = t[np.min(np.abs(t[:, None] - steps.corner_times[None, :]), axis=1) > 1e-3]
    h = 1e-5
    difference = (steps.position(t + h) - steps.position(t - h)) / (2 * h)
    np.testing.assert_allclose(steps.velocity(t), difference, atol=1e-8)


def test_polyline_velocity_at_a_corner_is_that_of_the_next_segment(steps):
    np.testing.assert_allclose(steps.velocity(10.0), [0.0, 0.075], atol=1e-15)
    np.testing.assert_allclose(steps.velocity(30.0), [0.0, -0.075], atol=1e-15)


def test_time_beyond_the_ends_clamps_to_the_end_points_at_rest(steps):
    np.testing.assert_array_equal(
        steps.position([-5.0, 50.0, 60.0, 1e6]), STEPS_CM[[0, 5, 5, 5]] / 100
    )
    np.testing.assert_array_equal(steps.velocity([-5.0, 50.0, 60.0]), np.zeros((3, 2)))


def test_position_is_vectorized_over_any_shape_of_times(steps):
    assert steps.position(3.0).shape == (2,)
    assert steps.position(np.zeros((3, 4))).shape == (3, 4, 2)
    assert steps.velocity(np.zeros((5,))).shape == (5, 2)
    grid = np.linspace(0, 50, 12).reshape(3, 4)
    np.testing.assert_array_equal(steps.position(grid)[1, 2], steps.position(grid[1, 2]))


@pytest.mark.parametrize(
    ("points", "speed", "match"),
    [
        ([[0.0, 0.0]], 1.0, r"k >= 2"),
        ([0.0, 1.0, 2.0], 1.0, r"shape \(k, m\)"),
        ([[0.0, 0.0], [np.nan, 1.0]], 1.0, r"finite"),
        ([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0]], 1.0, r"points 1 and 2 coincide"),
        ([[0.0, 0.0], [1.0, 0.0]], 0.0, r"speed must be a finite positive"),
        ([[0.0, 0.0], [1.0, 0.0]], -2.0, r"speed must be a finite positive"),
        ([[0.0, 0.0], [1.0, 0.0]], math.inf, r"speed must be a finite positive"),
        ([[0.0, 0.0], [1.0, 0.0]], True, r"speed must be a finite positive number"),
        ([[0.0, 0.0], [1.0, 0.0]], "fast", r"speed must be a finite positive number"),
        ("abc", 1.0, r"points must be"),
    ],
)
def test_polyline_rejects_bad_points_and_speeds(points, speed, match):
    with pytest.raises(ValueError, match=match):
        Polyline(points, speed)


def test_times_must_be_finite_numbers(steps):
    with pytest.raises(ValueError, match="finite"):
        steps.position([0.0, np.nan])
    with pytest.raises(ValueError, match="time"):
        steps.velocity("soon")


@pytest.mark.parametrize(
    ("t", "expected"),
    [
        (0.0, (-0.8, -0.5, 0.6)),
        (10.0, (-0.8, 0.0, 0.6)),
        (20.0, (-0.8, 0.5, 0.6)),
        (30.0, (-0.3, 0.5, 0.6)),
        (36.0, (0.0, 0.5, 0.6)),
    ],
)
def test_pa10_path_follows_the_published_formula(t, expected):
    np.testing.assert_allclose(PA10Path().position(t), expected, atol=1e-15)


def test_pa10_path_is_continuous_at_the_corner_and_turns_there():
    path = PA10Path()
    assert path.duration == 36.0
    np.testing.assert_array_equal(path.corner_times, [0.0, 20.0, 36.0])
    eps = 1e-9
    before, at, after = path.position([20.0 - eps, 20.0, 20.0 + eps])
    np.testing.assert_allclose(before, at, atol=1e-10)
    np.testing.assert_allclose(after, at, atol=1e-10)
    np.testing.assert_allclose(path.velocity(19.0), [0.0, 0.05, 0.0])
    np.testing.assert_allclose(path.velocity(21.0), [0.05, 0.0, 0.0])
    np.testing.assert_array_equal(path.velocity(36.0), [0.0, 0.0, 0.0])


def test_pa10_path_matches_the_polyline_through_its_corners_at_0_05_m_per_s():
    path = PA10Path()
    line = Polyline(path.points, 0.05)
    t = np.linspace(0.0, 36.0, 721)
    np.testing.assert_allclose(path.position(t), line.position(t), atol=1e-12)
    assert line.duration == pytest.approx(36.0)
    assert isinstance(path, Polyline)


def test_function_path_clamps_and_differentiates_numerically():
    def circle(t):
        return np.stack([np.cos(t), np.sin(t)], axis=-1)

    path = FunctionPath(circle, None, duration=math.pi)
    assert path.dimension == 2
    np.testing.assert_allclose(
        path.position([-1.0, 0.0, 10.0]), [[1, 0], [1, 0], [-1, 0]], atol=1e-15
    )
    t = np.linspace(0.1, 3.0, 7)
    np.testing.assert_allclose(path.velocity(t), np.stack([-np.sin(t), np.cos(t)], -1), atol=1e-6)
    exact = FunctionPath(circle, lambda t: np.stack([-np.sin(t), np.cos(t)], -1), math.pi)
    np.testing.assert_allclose(exact.velocity(t), path.velocity(t), atol=1e-6)
    assert "FunctionPath" in repr(exact)


def test_function_path_rejects_a_function_of_the_wrong_shape():
    with pytest.raises(ValueError, match=r"shape \(p, m\)"):
        FunctionPath(lambda t: t, None, 1.0)
    with pytest.raises(ValueError, match="duration must be a finite positive"):
        FunctionPath(lambda t: np.zeros((t.size, 2)), None, -1.0)
    with pytest.raises(TypeError, match="callable"):
        FunctionPath("not a function", None, 1.0)


def test_sample_includes_both_ends_at_the_given_step(steps):
    samples = sample(steps, 1.0 / 30.0)
    assert len(samples) == 1501
    assert samples.t[0] == 0.0 and samples.t[-1] == steps.duration
    np.testing.assert_allclose(np.diff(samples.t), 1.0 / 30.0, atol=1e-9)
    np.testing.assert_array_equal(samples.position, steps.position(samples.t))
    uneven = sample(steps, 7.0)
    np.testing.assert_allclose(uneven.t, [0, 7, 14, 21, 28, 35, 42, 49, 50], atol=1e-12)
    with pytest.raises(ValueError, match="dt must be"):
        sample(steps, 0.0)


def test_repr_names_every_path():
    assert repr(Polyline([[0, 0], [1, 0]], 0.5)).startswith("Polyline(points=[(0, 0), (1, 0)]")
    assert "PA10Path" in repr(PA10Path())


@pytest.mark.parametrize("name", ["pa10", "planar4", "planar7"])
def test_reach_bounds_hold_for_random_configurations(name):
    robot = am.load_robot(name)
    reach = reach_bounds(robot)
    q = robot.random_configurations(5000, seed=1)
    distance = reach.distance(robot.task_position(q))
    assert np.all(distance <= reach.outer + 1e-12)
    assert np.all(distance >= reach.inner - 1e-12)
    stretched = reach.distance(robot.task_position(np.zeros(robot.n)))
    assert stretched == pytest.approx(reach.outer)  # q = 0 is stretched: the bound is tight


def test_pa10_reach_is_measured_from_the_shoulder():
    reach = reach_bounds(am.load_robot("pa10"))
    np.testing.assert_allclose(reach.center, [0.0, 0.0, 0.317])
    assert reach.outer == pytest.approx(1.0)
    assert path_reach_violation(am.load_robot("pa10"), PA10Path()) is None


def test_a_path_out_of_reach_is_reported_with_its_time_and_point():
    robot = am.load_robot("planar", lengths=[1, 1, 1, 1])
    path = Polyline([[1.0, 1.0], [5.0, 1.0]], 1.0)  # leaves the 4 m disc at x = sqrt(15)
    violation = path_reach_violation(robot, path)
    assert violation.t == pytest.approx(math.sqrt(15.0) - 1.0, abs=0.005)
    with pytest.raises(
        ValueError, match=r"leaves the workspace at t = 2\.87\d* s: the point \(3\.87"
    ):
        check_path_reach(robot, path)
    with pytest.raises(ValueError, match="m = 2"):
        check_path_reach(robot, PA10Path())


@pytest.mark.parametrize(
    "path",
    [
        Polyline(STEPS_CM / 100.0, 0.075),
        PA10Path(),
        Polyline(np.random.default_rng(3).normal(size=(7, 3)), 0.3),
        FunctionPath(lambda t: np.stack([np.cos(t), np.sin(t)], axis=-1), None, math.pi),
    ],
    ids=["steps", "pa10", "random3d", "function"],
)
def test_a_single_float_gives_the_numbers_of_the_array_path_bit_for_bit(path):
    rng = np.random.default_rng(0)
    corners = getattr(path, "corner_times", np.array([]))
    end = path.duration
    t = np.concatenate(
        [rng.uniform(-1.0, end + 1.0, 300), corners, [-0.0, 0.0, end, np.nextafter(end, 0.0)]]
    )
    positions, velocities = path.position(t), path.velocity(t)
    for k, time in enumerate(t):
        for scalar in (float(time), np.float64(time)):
            position, velocity = path.position(scalar), path.velocity(scalar)
            assert position.shape == velocity.shape == (path.dimension,)
            np.testing.assert_array_equal(position, positions[k])
            np.testing.assert_array_equal(velocity, velocities[k])
    np.testing.assert_array_equal(path.position(0), path.position(np.array(0.0)))


def test_a_single_float_is_still_checked_and_the_results_are_fresh_arrays(steps):
    for bad in (math.nan, math.inf, -math.inf, np.float64("nan")):
        with pytest.raises(ValueError, match="t must be finite"):
            steps.position(bad)
        with pytest.raises(ValueError, match="t must be finite"):
            steps.velocity(bad)
    first = steps.position(60.0)
    first[:] = 0.0
    np.testing.assert_array_equal(steps.position(60.0), STEPS_CM[-1] / 100.0)
    moving = steps.velocity(5.0)
    moving[:] = 0.0
    np.testing.assert_array_equal(steps.velocity(5.0), [0.075, 0.0])


def test_a_subclass_overriding_the_array_method_is_used_for_single_floats_too():
    class Shifted(Polyline):
        def _position(self, t):
            return super()._position(t) + 1.0

    path = Shifted([[0.0, 0.0], [1.0, 0.0]], 1.0)
    np.testing.assert_array_equal(path.position(0.5), [1.5, 1.0])
    np.testing.assert_array_equal(path.position(0.5), path.position([0.5])[0])


def test_a_few_times_give_the_numbers_of_the_array_code():
    path = Polyline([[0.1, 1.4], [0.85, 1.4], [0.85, 2.15], [1.6, 2.15]], speed=0.075)
    times = np.linspace(-1.0, path.duration + 1.0, 41)
    many = path.position(times)
    for picked in ([3, 17, 30], [0, 40], [12]):
        np.testing.assert_array_equal(path.position(times[picked]), many[picked])


def test_a_function_path_is_called_once_for_a_few_times():
    calls = []

    def line(t):
        calls.append(np.size(t))
        return np.stack([t, 2.0 * t], axis=-1)

    path = FunctionPath(line, None, duration=2.0)
    calls.clear()
    np.testing.assert_allclose(
        path.position(np.array([0.5, 1.0, 1.5])), [[0.5, 1], [1, 2], [1.5, 3]]
    )
    assert calls == [3]
