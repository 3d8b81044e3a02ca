"""Tests of avoidman.scene.segment_solids: exact segment distance to boxes and spheres."""

import coal
import numpy as np
import pytest
from dense_sampling import assert_closest_points_are_consistent, assert_is_the_minimum_along
from hypothesis import given, settings
from hypothesis import strategies as st

from avoidman.scenario import load_scenario
from avoidman.scene import Box, Sphere
from avoidman.scene.segment_distance import object_segments_within
from avoidman.scene.segment_solids import (
    box_segment_distance,
    box_segments_meet,
    sphere_segment_distance,
)

DENSE = 4001


def random_box(seed):
    rng = np.random.default_rng(seed)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.linalg.det(q))
    return Box(rng.uniform(-0.3, 0.3, 3), rng.uniform(0.05, 1.0, 3), q)


def random_sphere(seed):
    rng = np.random.default_rng(seed)
    return Sphere(rng.uniform(-0.3, 0.3, 3), rng.uniform(0.05, 0.8))


def random_segments(seed, count):
    rng = np.random.default_rng(seed)
    a = rng.uniform(-1.0, 1.0, (count, 3))
    b = a + rng.normal(0.0, 0.6, (count, 3))
    b[:3] = a[:3]  # a few points
    return a, b


def coal_distance(obj, a, b):
    """coal.distance between the object and a radius-0 capsule from a to b (independent)."""
    geometry, placement = obj.to_coal()
    request = coal.DistanceRequest()
    request.gjk_tolerance = 1e-12
    e = b - a
    length = np.linalg.norm(e)
    z = e / length
    x = np.cross([1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0], z)
    x /= np.linalg.norm(x)
    frame = coal.Transform3s(np.column_stack([x, np.cross(z, x), z]), (a + b) / 2)
    return coal.distance(
        geometry, placement, coal.Capsule(0.0, length), frame, request, coal.DistanceResult()
    )


KERNELS = [(random_box, box_segment_distance), (random_sphere, sphere_segment_distance)]


@pytest.mark.parametrize(("make", "kernel"), KERNELS, ids=["box", "sphere"])
@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10**6))
def test_never_reports_more_clearance_than_dense_sampling(make, kernel, seed):
    obj = make(seed)
    a, b = random_segments(seed + 1, 60)
    assert_is_the_minimum_along(kernel(obj, a, b).distance, obj, a, b, DENSE)


@pytest.mark.parametrize(("make", "kernel"), KERNELS, ids=["box", "sphere"])
@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10**6))
def test_separated_distance_agrees_with_coal(make, kernel, seed):
    obj = make(seed)
    a, b = random_segments(seed + 2, 40)
    exact = kernel(obj, a, b).distance
    for k in range(3, len(a)):
        if exact[k] > 1e-9:
            assert exact[k] == pytest.approx(coal_distance(obj, a[k], b[k]), abs=1e-9)
        else:
            assert coal_distance(obj, a[k], b[k]) <= 1e-9


@pytest.mark.parametrize(("make", "kernel"), KERNELS, ids=["box", "sphere"])
@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10**6))
def test_closest_points_and_normal_are_consistent(make, kernel, seed):
    obj = make(seed)
    a, b = random_segments(seed + 3, 40)
    assert_closest_points_are_consistent(obj, kernel(obj, a, b), a, b)


def test_box_meeting_is_the_sign_of_the_distance():
    box = random_box(11)
    a, b = random_segments(12, 4000)
    np.testing.assert_array_equal(
        box_segments_meet(box, a, b), box_segment_distance(box, a, b).distance <= 0.0
    )


def test_segment_through_a_thin_wall_between_sample_points():
    # The pa10_corner wall, thinned to 2 cm: a 45 cm link crosses it between two of its
    # ten sample points (5 cm apart).
    wall = load_scenario("pa10_corner").scene.objects[0]
    thin = Box([-0.88, wall.center[1], wall.center[2]], [0.02, wall.size[1], wall.size[2]])
    a, b = np.array([[-0.6, 0.0, 0.5]]), np.array([[-1.05, 0.0, 0.5]])
    samples = a + np.linspace(0.0, 1.0, 10)[:, None] * (b - a)
    assert np.all(thin.signed_distance(samples) > 0.0)
    r = box_segment_distance(thin, a, b)
    assert r.distance[0] == pytest.approx(-0.01, abs=1e-12)
    np.testing.assert_allclose(np.abs(r.normal[0]), [1.0, 0.0, 0.0], atol=1e-12)


def test_sphere_deepest_point_is_nearest_the_centre():
    ball = Sphere([0.0, 0.0, 0.0], 0.5)
    r = sphere_segment_distance(ball, np.array([[-1.0, 0.1, 0.0]]), np.array([[1.0, 0.1, 0.0]]))
    assert r.distance[0] == pytest.approx(-0.4)
    np.testing.assert_allclose(r.point[0], [0.0, 0.1, 0.0], atol=1e-15)
    np.testing.assert_allclose(r.normal[0], [0.0, 1.0, 0.0], atol=1e-15)


@pytest.mark.parametrize("make", [random_box, random_sphere], ids=["box", "sphere"])
@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10**6))
def test_within_a_radius_agrees_with_coal(make, seed):
    obj = make(seed)
    a, b = random_segments(seed + 5, 6)
    a, b = a[3:] * 2.0, b[3:] * 2.0  # segments, not points; some far from the object
    gap = min(max(coal_distance(obj, p, q), 0.0) for p, q in zip(a, b, strict=True))
    assert object_segments_within(obj, a, b, gap + 1e-6)
    if gap > 1e-6:
        assert not object_segments_within(obj, a, b, gap - 1e-6)
