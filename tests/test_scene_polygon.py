"""Tests of avoidman.scene.polygon: signed distance to a simple polygon in the xy-plane."""

import math

import numpy as np
import pytest

from avoidman.scene import Polygon

SQUARE = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
L_SHAPE = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 2.0], [0.0, 2.0]]
# A non-convex star with 5 reflex vertices.
STAR = [
    [math.cos(a) * r, math.sin(a) * r]
    for a, r in zip(
        np.linspace(0.0, 2.0 * math.pi, 10, endpoint=False), [1.0, 0.4] * 5, strict=True
    )
]


def brute_force_distance(vertices, point):
    """Unsigned distance of one point to the boundary: a plain loop over the edges."""
    best = math.inf
    k = len(vertices)
    px, py = point
    for i in range(k):
        ax, ay = vertices[i]
        bx, by = vertices[(i + 1) % k]
        ex, ey = bx - ax, by - ay
        t = ((px - ax) * ex + (py - ay) * ey) / (ex * ex + ey * ey)
        t = min(1.0, max(0.0, t))
        best = min(best, math.hypot(px - (ax + t * ex), py - (ay + t * ey)))
    return best


def ray_casting_inside(vertices, point):
    """Even-odd rule: count crossings of a horizontal ray to +x with the edges."""
    px, py = point
    inside = False
    k = len(vertices)
    for i in range(k):
        x1, y1 = vertices[i]
        x2, y2 = vertices[(i + 1) % k]
        if (y1 > py) != (y2 > py):
            x_cross = x1 + (py - y1) * (x2 - x1) / (y2 - y1)
            if px < x_cross:
                inside = not inside
    return inside


@pytest.mark.parametrize("vertices", [SQUARE, L_SHAPE, STAR], ids=["square", "L", "star"])
def test_signed_distance_matches_brute_force_loop_over_edges(vertices):
    rng = np.random.default_rng(1)
    points = rng.uniform(-2.5, 2.5, size=(400, 2))
    d = Polygon(vertices).signed_distance(points)
    expected = [brute_force_distance(vertices, p) for p in points]
    np.testing.assert_allclose(np.abs(d), expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("vertices", [SQUARE, L_SHAPE, STAR], ids=["square", "L", "star"])
def test_sign_matches_independent_ray_casting(vertices):
    rng = np.random.default_rng(2)
    points = rng.uniform(-2.5, 2.5, size=(2000, 2))
    d = Polygon(vertices).signed_distance(points)
    inside = np.array([ray_casting_inside(vertices, p) for p in points])
    assert inside.any() and (~inside).any()
    np.testing.assert_array_equal(d < 0.0, inside)


def test_unit_square_known_distances():
    square = Polygon(SQUARE)
    points = [[0.5, 0.5], [2.0, 0.5], [2.0, 2.0], [0.5, 0.9], [1.0, 0.3], [-0.25, -1.0]]
    expected = [-0.5, 1.0, math.sqrt(2.0), -0.1, 0.0, math.hypot(0.25, 1.0)]
    np.testing.assert_allclose(square.signed_distance(points), expected, atol=1e-15)


def test_l_shape_known_distances_around_reflex_corner():
    shape = Polygon(L_SHAPE)
    points = [[1.5, 1.5], [1.2, 1.2], [0.5, 1.5], [0.9, 0.9], [1.5, 0.5], [3.0, 3.0]]
    expected = [0.5, 0.2, -0.5, -math.sqrt(0.02), -0.5, math.hypot(1.0, 2.0)]
    np.testing.assert_allclose(shape.signed_distance(points), expected, atol=1e-15)


def test_either_orientation_gives_the_same_distance_and_is_stored_counter_clockwise():
    ccw = Polygon(L_SHAPE)
    cw = Polygon(L_SHAPE[::-1])
    v = cw.vertices
    shoelace = 0.5 * np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1])
    assert shoelace > 0.0
    assert cw.area == pytest.approx(3.0)
    points = np.random.default_rng(3).uniform(-1.0, 3.0, size=(300, 2))
    np.testing.assert_array_equal(cw.signed_distance(points), ccw.signed_distance(points))


def test_z_coordinate_is_ignored_for_planar_arms():
    poly = Polygon(STAR)
    rng = np.random.default_rng(4)
    xy = rng.uniform(-1.5, 1.5, size=(50, 2))
    xyz = np.concatenate([xy, rng.uniform(-5.0, 5.0, size=(50, 1))], axis=1)
    np.testing.assert_array_equal(poly.signed_distance(xyz), poly.signed_distance(xy))


def test_leading_axes_are_kept_and_match_the_flat_result():
    poly = Polygon(L_SHAPE)
    points = np.random.default_rng(5).uniform(-1.0, 3.0, size=(4, 7, 3, 2))
    d = poly.signed_distance(points)
    assert d.shape == (4, 7, 3)
    np.testing.assert_array_equal(d.reshape(-1), poly.signed_distance(points.reshape(-1, 2)))
    assert poly.signed_distance([0.5, 0.5]).shape == ()


def test_many_points_beyond_one_block_match_the_brute_force():
    poly = Polygon(STAR)
    points = np.random.default_rng(6).uniform(-1.2, 1.2, size=(40000, 2))
    d = poly.signed_distance(points)
    some = np.arange(0, len(points), 997)
    expected = [brute_force_distance(STAR, points[i]) for i in some]
    np.testing.assert_allclose(np.abs(d[some]), expected, atol=1e-12)
    inside = [ray_casting_inside(STAR, points[i]) for i in some]
    np.testing.assert_array_equal(d[some] < 0.0, inside)


def test_contains_includes_the_boundary():
    square = Polygon(SQUARE)
    got = square.contains([[0.5, 0.5], [1.0, 0.5], [0.0, 0.0], [1.5, 0.5], [0.5, -1e-9]])
    np.testing.assert_array_equal(got, [True, True, True, False, False])


def test_self_intersecting_polygon_is_rejected():
    with pytest.raises(ValueError, match="self-intersecting"):
        Polygon([[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]])  # bow tie


def test_polygon_touching_itself_at_a_vertex_is_rejected():
    # Vertex 3 = (1, 0) lies on edge 0 from (0, 0) to (2, 0): a pinched boundary.
    with pytest.raises(ValueError, match="self-intersecting"):
        Polygon([[0.0, 0.0], [2.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]])


def test_spike_folding_back_onto_an_edge_is_rejected():
    with pytest.raises(ValueError, match="self-intersecting"):
        Polygon([[0.0, 0.0], [2.0, 0.0], [1.0, 0.0], [1.0, 1.0]])


def test_zero_area_polygon_is_rejected():
    with pytest.raises(ValueError, match="zero area"):
        Polygon([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]])


def test_repeated_vertex_is_rejected():
    with pytest.raises(ValueError, match="coincide"):
        Polygon([*SQUARE, SQUARE[0]])


@pytest.mark.parametrize(
    "vertices",
    [[[0.0, 0.0], [1.0, 0.0]], [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], [1.0, 2.0]],
)
def test_wrong_vertex_shape_is_rejected(vertices):
    with pytest.raises(ValueError, match=r"shape \(k, 2\) with k >= 3"):
        Polygon(vertices)


def test_non_finite_vertex_is_rejected():
    with pytest.raises(ValueError, match="finite"):
        Polygon([[0.0, 0.0], [1.0, np.nan], [0.0, 1.0]])


def test_bad_points_are_rejected():
    poly = Polygon(SQUARE)
    with pytest.raises(ValueError, match=r"\(\.\.\., 2\) or \(\.\.\., 3\)"):
        poly.signed_distance(np.zeros((5, 4)))
    with pytest.raises(ValueError, match="finite"):
        poly.signed_distance([[0.0, np.nan]])


def test_repr_names_the_polygon():
    text = repr(Polygon(L_SHAPE, name="table"))
    assert text.startswith("Polygon(") and "'table'" in text and "k=6" in text


def test_the_all_edges_pass_for_few_points_equals_the_edge_by_edge_loop(monkeypatch):
    import avoidman.scene.polygon as module

    rng = np.random.default_rng(7)
    for _ in range(20):
        angles = (np.arange(9) + rng.uniform(-0.4, 0.4, 9)) * 2 * np.pi / 9
        radii = rng.uniform(0.4, 1.0, 9)
        poly = Polygon(np.column_stack([radii * np.cos(angles), radii * np.sin(angles)]))
        points = rng.uniform(-1.5, 1.5, (300, 2))
        few = poly.signed_distance(points)  # 300 x 9 pairs: one pass
        monkeypatch.setattr(module, "_FEW", 0)
        loop = poly.signed_distance(points)
        monkeypatch.setattr(module, "_FEW", 4096)
        np.testing.assert_array_equal(few, loop)
