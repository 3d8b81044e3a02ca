"""Tests of avoidman.scene.segment_mesh: exact segment distance to closed meshes."""

import numpy as np
import pytest
from dense_sampling import assert_closest_points_are_consistent, assert_is_the_minimum_along
from hypothesis import given, settings
from hypothesis import strategies as st

from avoidman.scene import Box, Mesh
from avoidman.scene.segment_mesh import mesh_segment_distance
from avoidman.scene.segment_solids import box_segment_distance


def box_mesh(box):
    """The box as a closed outward mesh of 12 triangles."""
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    vertices = box.center + (signs * box.size / 2) @ box.rotation.T
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    triangles = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    return Mesh(vertices, np.array(triangles))


def l_prism():
    """An L-shaped prism (non-convex), 1 m high."""
    outline = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], float)
    k = len(outline)
    vertices = np.vstack(
        [np.column_stack([outline, np.zeros(k)]), np.column_stack([outline, np.ones(k)])]
    )
    triangles = []
    for i in range(k):
        j = (i + 1) % k
        triangles += [[i, j, k + j], [i, k + j, k + i]]
    for a, b, c in [(0, 1, 2), (0, 2, 3), (0, 3, 4), (0, 4, 5)]:
        triangles += [[a, c, b], [k + a, k + b, k + c]]
    return Mesh(vertices, np.array(triangles))


def random_segments(seed, count, low=-1.0, high=1.0):
    rng = np.random.default_rng(seed)
    a = rng.uniform(low, high, (count, 3))
    return a, a + rng.normal(0.0, 0.6, (count, 3))


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 10**6))
def test_a_box_mesh_measures_as_the_box(seed):
    # Two independent computations: coal and the switch points against the closed form.
    rng = np.random.default_rng(seed)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.linalg.det(q))
    box = Box(rng.uniform(-0.2, 0.2, 3), rng.uniform(0.2, 1.0, 3), q)
    a, b = random_segments(seed + 1, 40, -0.6, 0.6)
    mesh = mesh_segment_distance(box_mesh(box), a, b)
    exact = box_segment_distance(box, a, b)
    assert (exact.distance < 0).any()
    np.testing.assert_allclose(mesh.distance, exact.distance, atol=1e-9)
    np.testing.assert_allclose(mesh.point, exact.point, atol=1e-6)


def test_non_convex_mesh_never_reports_more_clearance_than_dense_sampling():
    mesh = l_prism()
    a, b = random_segments(3, 150, -0.5, 2.5)
    r = mesh_segment_distance(mesh, a, b)
    assert (r.distance < 0).mean() > 0.1
    assert_is_the_minimum_along(r.distance, mesh, a, b, 2001, slack=1e-9)
    assert_closest_points_are_consistent(mesh, r, a, b)


def test_segment_wholly_inside_is_measured_by_its_deepest_point():
    mesh = l_prism()
    r = mesh_segment_distance(mesh, np.array([[0.2, 0.5, 0.5]]), np.array([[1.8, 0.5, 0.5]]))
    # the segment y = 0.5, z = 0.5 in the L's foot: deepest where y and z are 0.5 from faces
    assert r.distance[0] == pytest.approx(-0.5, abs=1e-12)


def test_segment_crossing_the_inner_corner():
    mesh = l_prism()
    # through the reflex edge region from (1.5, 1.5) (outside) to (0.5, 0.5) (inside)
    a, b = np.array([[1.5, 1.5, 0.5]]), np.array([[0.5, 0.5, 0.5]])
    r = mesh_segment_distance(mesh, a, b)
    assert r.distance[0] == pytest.approx(-0.5, abs=1e-12)
    np.testing.assert_allclose(r.point[0], [0.5, 0.5, 0.5], atol=1e-12)
