"""Tests of avoidman.scene.segment_polygon: exact segment-polygon signed distance."""

import numpy as np
import pytest
import shapely
from dense_sampling import assert_closest_points_are_consistent, assert_is_the_minimum_along
from hypothesis import given, settings
from hypothesis import strategies as st

from avoidman.engine import use_engine
from avoidman.scenario import load_scenario
from avoidman.scene import Polygon
from avoidman.scene.segment_polygon import (
    polygon_nearest_boundary,
    polygon_segment_distance,
    polygon_segments_meet,
    polygon_segments_within,
)

DENSE = 20001  # points of the brute-force sampling along every segment


@pytest.fixture(autouse=True, params=["numpy", "numba"])
def engine(request):
    """Every test on both engines: the compiled kernel of segments that do not cross the
    polygon (avoidman.engine.kernels.segment_polygon) and the numpy reference."""
    with use_engine(request.param):
        yield request.param


def star_polygon(seed, k):
    """A random polygon star-shaped about its centre (hence simple): k sorted angles, radii."""
    rng = np.random.default_rng(seed)
    gaps = rng.uniform(0.1, 1.0, k)
    while gaps.max() >= 0.45 * gaps.sum():  # every gap below pi: star-shaped about the centre
        gaps = rng.uniform(0.1, 1.0, k)
    angles = 2.0 * np.pi * np.cumsum(gaps) / gaps.sum()
    radii = rng.uniform(0.2, 1.5, len(angles))
    centre = rng.uniform(-0.5, 0.5, 2)
    return Polygon(centre + radii[:, None] * np.column_stack([np.cos(angles), np.sin(angles)]))


def random_segments(seed, count, scale=1.5):
    rng = np.random.default_rng(seed)
    a = rng.uniform(-scale, scale, (count, 2))
    return a, a + rng.normal(0.0, 0.8, (count, 2))


OVERHANG = load_scenario("planar_steps").scene.objects[0]


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10**6), k=st.integers(3, 11))
def test_never_reports_more_clearance_than_dense_sampling(seed, k):
    polygon = star_polygon(seed, k)
    a, b = random_segments(seed + 1, 40)
    exact = polygon_segment_distance(polygon, a, b).distance
    assert_is_the_minimum_along(exact, polygon, a, b, DENSE)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10**6), k=st.integers(3, 11))
def test_separated_distance_and_meeting_agree_with_shapely(seed, k):
    polygon = star_polygon(seed, k)
    a, b = random_segments(seed + 2, 40)
    result = polygon_segment_distance(polygon, a, b)
    shape = shapely.Polygon(polygon.vertices)
    lines = [shapely.LineString([p, q]) for p, q in zip(a, b, strict=True)]
    meets = np.array([shape.intersects(line) for line in lines])
    np.testing.assert_array_equal(polygon_segments_meet(polygon, a, b), meets)
    np.testing.assert_array_equal(result.distance <= 0.0, meets)
    apart = [shape.distance(line) for line in lines]
    np.testing.assert_allclose(result.distance[~meets], np.array(apart)[~meets], atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10**6), k=st.integers(3, 11), count=st.integers(1, 6))
def test_within_a_radius_agrees_with_shapely(seed, k, count):
    polygon = star_polygon(seed, k)
    a, b = random_segments(seed + 3, count, scale=3.0)
    shape = shapely.Polygon(polygon.vertices)
    gap = min(shape.distance(shapely.LineString([p, q])) for p, q in zip(a, b, strict=True))
    for radius in (0.0, gap * 0.999, gap * 1.001 + 1e-9, 2.0 * gap + 0.1):
        assert polygon_segments_within(polygon, a, b, radius) == (gap <= radius)


def test_finds_a_crossing_that_ten_sample_points_miss():
    # A 1 m link with sample points every 1/9 m crosses a 2 cm wide post between two of them.
    post = Polygon([[0.15, -0.5], [0.17, -0.5], [0.17, 0.5], [0.15, 0.5]], name="post")
    a, b = np.array([[0.0, 0.0]]), np.array([[1.0, 0.0]])
    samples = np.linspace(0.0, 1.0, 10)[:, None] * (b - a) + a
    assert np.all(post.signed_distance(samples) > 0.0)
    result = polygon_segment_distance(post, a, b)
    assert result.distance[0] == pytest.approx(-0.01, abs=1e-15)
    assert result.point[0, 0] == pytest.approx(0.16)
    assert polygon_segments_meet(post, a, b)[0]


def test_deepest_point_of_a_segment_through_the_overhang_matches_dense_sampling():
    # The bundled planar_steps object (a non-convex overhang with a recess), many segments.
    a, b = random_segments(7, 3000, scale=3.0)
    shift = np.array([1.1, 2.0])
    a, b = a + shift, b + shift
    result = polygon_segment_distance(OVERHANG, a, b)
    assert (result.distance < 0.0).mean() > 0.2
    assert_is_the_minimum_along(result.distance, OVERHANG, a, b, 4001)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10**6), k=st.integers(3, 9))
def test_closest_points_are_consistent(seed, k):
    polygon = star_polygon(seed, k)
    a, b = random_segments(seed + 3, 30)
    assert_closest_points_are_consistent(polygon, polygon_segment_distance(polygon, a, b), a, b)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10**6), k=st.integers(3, 9))
def test_moving_the_segment_along_the_normal_raises_its_distance_at_most_at_unit_rate(seed, k):
    polygon = star_polygon(seed, k)
    a, b = random_segments(seed + 4, 30)
    r = polygon_segment_distance(polygon, a, b)
    h = 1e-7
    # the segment moved by h n: D grows at rate 1 when apart (a unique closest pair), at most 1
    # when it enters (its deepest point sits where two edges are equally near)
    moved = polygon_segment_distance(polygon, a + h * r.normal, b + h * r.normal)
    rate = (moved.distance - r.distance) / h
    assert np.all(rate <= 1.0 + 1e-6)
    apart = r.distance > 1e-3
    np.testing.assert_allclose(rate[apart], 1.0, atol=1e-5)


def test_points_are_zero_length_segments():
    points = np.random.default_rng(5).uniform(-1.0, 4.0, (500, 2))
    r = polygon_segment_distance(OVERHANG, points, points)
    np.testing.assert_allclose(r.distance, OVERHANG.signed_distance(points), atol=1e-14)
    d, nearest, _ = polygon_nearest_boundary(OVERHANG, points)
    np.testing.assert_allclose(np.abs(r.distance), d, atol=1e-14)
    np.testing.assert_allclose(r.object_point, nearest, atol=1e-14)


def test_touching_segment_has_zero_distance_and_the_edge_normal():
    square = Polygon([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    a, b = np.array([[0.2, 1.0], [1.0, 0.5]]), np.array([[0.8, 1.0], [2.0, 0.5]])
    r = polygon_segment_distance(square, a, b)
    np.testing.assert_array_equal(r.distance, [0.0, 0.0])
    np.testing.assert_allclose(r.normal, [[0.0, 1.0], [1.0, 0.0]], atol=1e-15)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10**6), k=st.integers(3, 11))
def test_both_engines_give_the_same_closest_points(seed, k):
    polygon = star_polygon(seed, k)
    a, b = random_segments(seed + 3, 40)
    b[:4] = a[:4]  # points
    a[4], b[4] = polygon.vertices[0], polygon.vertices[1]  # an edge itself
    a[5], b[5] = polygon.vertices[0], 2.0 * polygon.vertices[0]  # from a vertex outwards
    overhang_a, overhang_b = random_segments(seed + 4, 40, scale=3.0)
    for shape, start, end in ((polygon, a, b), (OVERHANG, overhang_a, overhang_b)):
        with use_engine("numpy"):
            reference = polygon_segment_distance(shape, start, end)
        with use_engine("numba"):
            compiled = polygon_segment_distance(shape, start, end)
        for field in ("distance", "fraction", "point", "object_point", "normal"):
            np.testing.assert_allclose(
                getattr(compiled, field), getattr(reference, field), rtol=0, atol=1e-12
            )
