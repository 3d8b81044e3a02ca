"""Tests of avoidman.scene.shapes: signed distances of boxes, spheres and meshes, against coal."""

import itertools
import math

import coal
import numpy as np
import pytest

from avoidman.scene import Box, Mesh, Sphere


def rotation_about(axis, angle):
    """Rodrigues' formula, written out for the tests."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * kx + (1.0 - math.cos(angle)) * kx @ kx


def coal_point_distance(geometry, placement, points):
    """coal.distance between a geometry and a point (a sphere of radius 0), one at a time."""
    point = coal.Sphere(0.0)
    request = coal.DistanceRequest()
    out = []
    for p in points:
        result = coal.DistanceResult()
        where = coal.Transform3s()
        where.setTranslation(np.asarray(p, float))
        out.append(coal.distance(geometry, placement, point, where, request, result))
    return np.array(out)


def cube_mesh(center, size, rotation=None):
    """The box as 8 vertices and 12 outward triangles."""
    rotation = np.eye(3) if rotation is None else rotation
    half = np.asarray(size, float) / 2.0
    signs = np.array(list(itertools.product((-1.0, 1.0), repeat=3)))  # index = 4x + 2y + z
    vertices = center + (signs * half) @ np.asarray(rotation).T
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    triangles = []
    for a, b, c, d in quads:
        triangles += [(a, b, c), (a, c, d)]
    return vertices, np.array(triangles)


def box_distance_closed_form(center, size, points):
    """Axis-aligned box: clamp for the outside, nearest face for the inside."""
    lo = np.asarray(center) - np.asarray(size) / 2.0
    hi = np.asarray(center) + np.asarray(size) / 2.0
    out = []
    for p in points:
        nearest = np.clip(p, lo, hi)
        if np.all(nearest == p):
            out.append(-min(np.min(p - lo), np.min(hi - p)))
        else:
            out.append(float(np.linalg.norm(p - nearest)))
    return np.array(out)


RNG = np.random.default_rng(7)
# Points all around the objects, and more near their centres so that many lie inside.
POINTS = np.concatenate([RNG.uniform(-2.0, 2.0, (200, 3)), RNG.uniform(-0.7, 0.7, (200, 3))])


def test_axis_aligned_box_matches_closed_form():
    center, size = [0.1, -0.2, 0.3], [1.0, 2.0, 0.6]
    d = Box(center, size).signed_distance(POINTS)
    np.testing.assert_allclose(d, box_distance_closed_form(center, size, POINTS), atol=1e-12)
    assert (d < 0).any() and (d > 0).any()


def test_rotated_box_matches_coal_inside_and_outside():
    rot = rotation_about([1.0, 2.0, 0.5], 0.7)
    box = Box([0.2, 0.1, -0.1], [1.2, 0.8, 1.6], rotation=rot)
    geometry, placement = coal.Box(1.2, 0.8, 1.6), coal.Transform3s(rot, np.array([0.2, 0.1, -0.1]))
    d = box.signed_distance(POINTS)
    np.testing.assert_allclose(d, coal_point_distance(geometry, placement, POINTS), atol=1e-6)
    assert (d < 0).sum() > 10


def test_box_to_coal_gives_the_same_object():
    rot = rotation_about([0.0, 0.0, 1.0], 0.3)
    box = Box([1.0, 0.0, 0.0], [0.5, 0.5, 0.5], rotation=rot)
    geometry, placement = box.to_coal()
    np.testing.assert_allclose(
        box.signed_distance(POINTS[:50]),
        coal_point_distance(geometry, placement, POINTS[:50]),
        atol=1e-6,
    )


def test_sphere_matches_closed_form_and_coal():
    sphere = Sphere([0.3, -0.4, 0.2], 0.9)
    d = sphere.signed_distance(POINTS)
    closed = np.linalg.norm(POINTS - [0.3, -0.4, 0.2], axis=1) - 0.9
    np.testing.assert_allclose(d, closed, atol=1e-14)
    placement = coal.Transform3s(np.eye(3), np.array([0.3, -0.4, 0.2]))
    np.testing.assert_allclose(
        d, coal_point_distance(coal.Sphere(0.9), placement, POINTS), atol=1e-6
    )


@pytest.mark.parametrize("flip", [False, True], ids=["outward", "inward"])
def test_cube_mesh_of_twelve_triangles_matches_the_box(flip):
    rot = rotation_about([0.3, -1.0, 0.4], 1.1)
    center, size = np.array([0.2, 0.0, -0.3]), np.array([1.4, 1.0, 1.8])
    vertices, triangles = cube_mesh(center, size, rot)
    if flip:
        triangles = triangles[:, ::-1]
    mesh = Mesh(vertices, triangles)
    box = Box(center, size, rotation=rot)
    np.testing.assert_allclose(mesh.signed_distance(POINTS), box.signed_distance(POINTS), atol=1e-9)
    assert mesh.volume == pytest.approx(np.prod(size))


def test_mesh_distance_magnitude_matches_coal_bvh():
    vertices, triangles = cube_mesh(np.zeros(3), [1.0, 1.0, 1.0])
    model = coal.BVHModelOBBRSS()
    model.beginModel(len(triangles), len(vertices))
    model.addVertices(vertices)
    model.addTriangles(triangles)
    model.endModel()
    mesh = Mesh(vertices, triangles)
    unsigned = coal_point_distance(model, coal.Transform3s(), POINTS)
    np.testing.assert_allclose(np.abs(mesh.signed_distance(POINTS)), unsigned, atol=1e-12)


def test_tetrahedron_sign_matches_half_space_test():
    vertices = np.array([[0.0, 0.0, 0.0], [1.5, 0.0, 0.0], [0.0, 1.5, 0.0], [0.0, 0.0, 1.5]])
    triangles = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    mesh = Mesh(vertices, triangles)
    inside = np.all(POINTS > 0.0, axis=1) & (POINTS.sum(axis=1) < 1.5)
    assert inside.sum() > 3
    np.testing.assert_array_equal(mesh.signed_distance(POINTS) < 0.0, inside)
    np.testing.assert_array_equal(mesh.contains(POINTS), inside)
    np.testing.assert_allclose(mesh.winding_number(POINTS), inside.astype(float), atol=1e-9)


def test_non_convex_mesh_sign_matches_membership():
    # One Mesh made of two disjoint unit cubes: closed, not convex, with a gap between them.
    v1, t1 = cube_mesh(np.array([-1.0, 0.0, 0.0]), [1.0, 1.0, 1.0])
    v2, t2 = cube_mesh(np.array([1.0, 0.0, 0.0]), [1.0, 1.0, 1.0])
    mesh = Mesh(np.concatenate([v1, v2]), np.concatenate([t1, t2 + len(v1)]))
    pts = np.array([[-1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.2, 0.1, 0.0], [0.6, 0.0, 0.0]])
    np.testing.assert_allclose(mesh.signed_distance(pts), [-0.5, 0.5, -0.3, -0.1], atol=1e-12)


def test_contains_includes_the_surface():
    box = Box([0.0, 0.0, 0.0], [2.0, 2.0, 2.0])
    sphere = Sphere([0.0, 0.0, 0.0], 1.0)
    pts = [[1.0, 0.0, 0.0], [0.5, 0.5, 0.5], [1.0 + 1e-9, 0.0, 0.0]]
    np.testing.assert_array_equal(box.contains(pts), [True, True, False])
    np.testing.assert_array_equal(sphere.contains(pts), [True, True, False])


def test_leading_axes_are_kept():
    vertices, triangles = cube_mesh(np.zeros(3), [1.0, 1.0, 1.0])
    pts = POINTS[:24].reshape(2, 3, 4, 3)
    for shape in (
        Box(np.zeros(3), [1.0, 1.0, 1.0]),
        Sphere(np.zeros(3), 0.5),
        Mesh(vertices, triangles),
    ):
        d = shape.signed_distance(pts)
        assert d.shape == (2, 3, 4)
        np.testing.assert_array_equal(d.reshape(-1), shape.signed_distance(POINTS[:24]))


def test_open_mesh_is_rejected():
    vertices, triangles = cube_mesh(np.zeros(3), [1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="closed"):
        Mesh(vertices, triangles[:-1])


def test_inconsistently_oriented_mesh_is_rejected():
    vertices, triangles = cube_mesh(np.zeros(3), [1.0, 1.0, 1.0])
    triangles = triangles.copy()
    triangles[0] = triangles[0, ::-1]
    with pytest.raises(ValueError, match="consistently oriented"):
        Mesh(vertices, triangles)


@pytest.mark.parametrize(
    ("triangles", "match"),
    [
        (np.array([[0, 1, 8], [0, 1, 2], [0, 2, 3], [1, 2, 3]]), "index vertices 0..7"),
        (np.array([[0.0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]]), "integer"),
        (np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3]]), r"shape \(t, 3\) with t >= 4"),
        (np.array([[0, 0, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]]), "repeats a vertex"),
    ],
)
def test_bad_triangles_are_rejected(triangles, match):
    vertices, _ = cube_mesh(np.zeros(3), [1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match=match):
        Mesh(vertices, triangles)


def test_bad_box_and_sphere_arguments_are_rejected():
    with pytest.raises(ValueError, match="size must be positive"):
        Box([0, 0, 0], [1.0, 0.0, 1.0])
    with pytest.raises(ValueError, match=r"center must have shape \(3,\)"):
        Box([0, 0], [1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="rotation must be a rotation matrix"):
        Box([0, 0, 0], [1.0, 1.0, 1.0], rotation=np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ValueError, match="rotation must be a rotation matrix"):
        Box([0, 0, 0], [1.0, 1.0, 1.0], rotation=2.0 * np.eye(3))
    with pytest.raises(ValueError, match="finite"):
        Sphere([0.0, np.nan, 0.0], 1.0)
    with pytest.raises(ValueError, match="radius must be a finite positive number"):
        Sphere([0.0, 0.0, 0.0], -1.0)
    with pytest.raises(ValueError, match=r"points must have shape \(\.\.\., 3\)"):
        Sphere([0.0, 0.0, 0.0], 1.0).signed_distance([[0.0, 0.0]])
    with pytest.raises(ValueError, match="finite"):
        Box([0, 0, 0], [1.0, 1.0, 1.0]).signed_distance([[0.0, np.inf, 0.0]])


def test_reprs_name_the_objects():
    vertices, triangles = cube_mesh(np.zeros(3), [1.0, 1.0, 1.0])
    assert "'crate'" in repr(Box([0, 0, 0], [1, 1, 1], name="crate"))
    assert "radius=0.5" in repr(Sphere([0, 0, 0], 0.5))
    assert "triangles=12" in repr(Mesh(vertices, triangles))
