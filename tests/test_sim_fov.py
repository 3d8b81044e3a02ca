"""Tests of avoidman.sim.fov: which objects the camera sees, against brute force."""

import itertools

import numpy as np
import pytest

from avoidman.errors import InputError
from avoidman.scene import Box, Polygon, Scene, Sphere
from avoidman.sim.fov import PathFieldOfView, SensorRegion, check_fov
from avoidman.sim.paths import FunctionPath, Polyline


def brute_distance(obj, points, samples=4000):
    """min over a dense sampling of the polyline of max(d_O, 0) (an upper bound, tight)."""
    dense = [
        a + np.linspace(0, 1, samples)[:, None] * (b - a) for a, b in itertools.pairwise(points)
    ]
    return float(np.maximum(obj.signed_distance(np.concatenate(dense)), 0.0).min())


def random_polygon(rng, center, size):
    angles = (np.arange(6) + rng.uniform(-0.4, 0.4, 6)) * (np.pi / 3)  # star-shaped about center
    radii = rng.uniform(0.4, 1.0, 6) * size
    return Polygon(center + np.column_stack([radii * np.cos(angles), radii * np.sin(angles)]))


@pytest.mark.parametrize("seed", range(6))
def test_planar_visibility_agrees_with_a_dense_sampling_of_the_visible_path(seed):
    rng = np.random.default_rng(seed)
    path = Polyline(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [2.0, 1.5]]), speed=0.1)
    fov = PathFieldOfView(0.2)
    checked = 0
    for _ in range(40):
        obj = random_polygon(rng, rng.uniform([-0.5, -0.8], [2.5, 2.0]), rng.uniform(0.05, 0.4))
        t, horizon = rng.uniform(0, 30), rng.uniform(0, 15)
        points = fov.path_points(path, t, horizon)
        truth = brute_distance(obj, points) if len(points) > 1 else obj.signed_distance(points)[0]
        if abs(truth - 0.2) < 1e-3:  # too close to the edge for the sampling to decide
            continue
        (seen,) = fov.visible(Scene(obj), path, t, horizon)
        assert seen == (truth <= 0.2)
        checked += 1
    assert checked >= 30


def segment_point_distance(a, b, p):
    u = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0, 1)
    return float(np.linalg.norm(a + u * (b - a) - p))


def test_a_sphere_is_seen_exactly_when_it_comes_within_the_radius_of_the_path():
    path = Polyline(np.array([[0.0, 0.0, 0.5], [1.0, 0.0, 0.5]]), speed=0.1)
    fov = PathFieldOfView(0.1)
    a, b = np.array([0.2, 0.0, 0.5]), np.array([0.7, 0.0, 0.5])  # r_d([2, 7] s)
    for center, radius in [([0.5, 0.3, 0.5], 0.19), ([0.5, 0.3, 0.5], 0.21), ([0.9, 0.0, 0.5], 0.15),
                           ([0.9, 0.0, 0.5], 0.05), ([0.0, 0.0, 0.0], 0.45)]:  # fmt: skip
        sphere = Sphere(center, radius)
        gap = segment_point_distance(a, b, np.array(center)) - radius
        (seen,) = fov.visible(Scene(sphere), path, 2.0, 5.0)
        assert seen == (gap <= 0.1), (center, radius, gap)


def test_the_chord_bound_is_exact_near_a_corner_the_samples_miss():
    # The corner at t = 10 s is between two even samples; a box just beyond the corner.
    path = Polyline(np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]]), speed=0.1)
    near = Box([1.25, -0.05, 0.0], [0.1, 0.1, 0.1])  # 0.2 m beyond the corner in x
    far = Box([1.27, -0.05, 0.0], [0.1, 0.1, 0.1])
    fov = PathFieldOfView(0.2 + 1e-4)
    seen = fov.visible(Scene([near, far]), path, 5.0, 10.3)
    assert seen.tolist() == [True, False]


def test_a_curved_path_is_followed_through_its_samples():
    path = FunctionPath(
        lambda t: np.stack([np.cos(t / 10), np.sin(t / 10)], axis=-1),
        lambda t: np.stack([-np.sin(t / 10), np.cos(t / 10)], axis=-1) / 10,
        duration=30.0,
    )
    fov = PathFieldOfView(0.05)
    inside = Sphere([0.0, 1.0, 0.0], 0.02)  # on the arc at t = 15.7 s
    (seen,) = fov.visible(Scene(inside), path, 10.0, 10.0)
    (missed,) = fov.visible(Scene(inside), path, 0.0, 10.0)
    assert seen and not missed


def test_a_zero_horizon_camera_sees_around_the_present_point_only():
    path = Polyline(np.array([[0.0, 0.0], [2.0, 0.0]]), speed=0.1)
    ahead = Polygon([[1.0, -0.1], [1.2, -0.1], [1.2, 0.1], [1.0, 0.1]])
    fov = PathFieldOfView(0.3)
    assert not fov.visible(Scene(ahead), path, 0.0, 0.0)[0]
    assert fov.visible(Scene(ahead), path, 8.0, 0.0)[0]
    assert fov.visible(Scene(ahead), path, 0.0, 8.0)[0]
    assert PathFieldOfView(0.3, horizon=8.0).visible(Scene(ahead), path, 0.0, 0.0)[0]


def test_a_sensor_region_sees_what_meets_its_ball():
    region = SensorRegion([1.0, 1.0, 0.0], 0.5)
    objects = [Sphere([1.0, 1.8, 0.0], 0.29, name="a"), Sphere([1.0, 1.8, 0.0], 0.31, name="b"),
               Box([1.0, 1.0, 0.0], [3, 3, 3], name="around")]  # fmt: skip
    assert region.visible(Scene(objects), None, 0.0, 0.0).tolist() == [False, True, True]


@pytest.mark.parametrize("radius", [-0.1, np.nan, np.inf, "far"])
def test_a_bad_radius_is_an_error_naming_fov_radius(radius):
    with pytest.raises(InputError, match="fov_radius"):
        PathFieldOfView(radius)
    with pytest.raises(InputError, match="radius"):
        SensorRegion([0, 0], radius)
    with pytest.raises(InputError, match="fov"):
        check_fov(0.3)
