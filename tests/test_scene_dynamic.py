"""Tests of avoidman.scene.dynamic: moving objects, the world at time t and its velocities."""

import math

import numpy as np
import pytest

from avoidman.errors import InputError
from avoidman.scene import (
    Box,
    ConstantVelocity,
    DynamicScene,
    FunctionMotion,
    Mesh,
    MovingObject,
    Polygon,
    PotentialShells,
    Scene,
    Sphere,
    Waypoints,
)
from avoidman.scene.motion import rotation_from_vector


def cube_mesh(center, half, name="cube"):
    c = np.asarray(center, float)
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    faces = [
        [0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
        [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3],
    ]  # fmt: skip
    return Mesh(c + half * corners, np.array(faces), name=name)


def l_polygon(name="ell"):
    return Polygon([[0, 0], [2, 0], [2, 0.5], [0.5, 0.5], [0.5, 1.5], [0, 1.5]], name=name)


SHAPES = {
    "polygon": l_polygon,
    "box": lambda: Box([0.3, -0.2, 0.5], [0.4, 0.2, 0.6], rotation_from_vector([0.2, 0.4, 0.1])),
    "sphere": lambda: Sphere([0.1, 0.2, 0.3], 0.25),
    "mesh": lambda: cube_mesh([0.2, 0.1, 0.0], 0.3),
}


def planar_rotation(angle):
    return rotation_from_vector([0.0, 0.0, angle])


def motion_for(kind):
    if kind == "polygon":
        return ConstantVelocity([0.3, -0.2], 0.4)
    return ConstantVelocity([0.3, -0.2, 0.1], [0.2, -0.3, 0.5])


@pytest.mark.parametrize("kind", sorted(SHAPES))
def test_a_moved_object_has_the_distance_of_the_inverse_mapped_point(kind):
    shape = SHAPES[kind]()
    moving = MovingObject(shape, motion_for(kind))
    rng = np.random.default_rng(0)
    for t in (0.0, 0.7, 2.5):
        now = moving.shape_at(t)
        assert type(now) is type(shape) and now.name == shape.name
        pose = moving.pose(t)
        c = moving.reference
        points = rng.normal(scale=1.0, size=(200, 3)) + c
        if kind == "polygon":
            points[:, 2] = 0.0
        # x = c + p + R (x0 - c)  =>  x0 = c + Rᵀ (x - c - p)
        body = c + (points - c - pose.translation) @ pose.rotation
        np.testing.assert_allclose(
            now.signed_distance(points), shape.signed_distance(body), atol=1e-12
        )


def test_moved_shapes_equal_shapes_built_at_the_moved_pose():
    rng = np.random.default_rng(1)
    r = rotation_from_vector([0.3, -0.5, 0.9])
    box = SHAPES["box"]()
    moving = MovingObject(box, Waypoints([0.0, 1.0], [[0, 0, 0], [0.5, 0.1, -0.2]], [np.eye(3), r]))
    now = moving.shape_at(1.0)
    rebuilt = Box(box.center + np.array([0.5, 0.1, -0.2]), box.size, r @ box.rotation)
    points = rng.normal(size=(300, 3))
    np.testing.assert_allclose(now.signed_distance(points), rebuilt.signed_distance(points))
    np.testing.assert_allclose(now.bounds, rebuilt.bounds, atol=1e-12)
    mesh = cube_mesh([0.0, 0.0, 0.0], 0.3)
    mesh_now = MovingObject(mesh, ConstantVelocity([0.1, 0, 0], [0, 0, 0.5])).shape_at(2.0)
    r2 = planar_rotation(1.0)
    mesh_rebuilt = Mesh(mesh.vertices @ r2.T + [0.2, 0, 0], mesh.triangles)
    np.testing.assert_allclose(mesh_now.vertices, mesh_rebuilt.vertices, atol=1e-12)
    np.testing.assert_allclose(
        mesh_now.signed_distance(points), mesh_rebuilt.signed_distance(points), atol=1e-9
    )
    poly = l_polygon()
    poly_now = MovingObject(poly, ConstantVelocity([0.1, 0.2], -0.3)).shape_at(1.5)
    c = (poly.bounds[0] + poly.bounds[1]) / 2
    rebuilt_poly = Polygon(c + [0.15, 0.3] + (poly.vertices - c) @ planar_rotation(-0.45)[:2, :2].T)
    pts2 = rng.normal(size=(300, 2))
    np.testing.assert_allclose(poly_now.signed_distance(pts2), rebuilt_poly.signed_distance(pts2))
    assert poly_now.area == pytest.approx(rebuilt_poly.area)


@pytest.mark.parametrize("kind", sorted(SHAPES))
def test_point_velocities_from_the_twist_match_finite_differences(kind):
    shape = SHAPES[kind]()
    scene = DynamicScene([MovingObject(shape, motion_for(kind))])
    rng = np.random.default_rng(2)
    body = rng.normal(size=(20, 3)) * 0.3
    if kind == "polygon":
        body[:, 2] = 0.0
    moving = scene.objects[0]

    def world(t):
        pose = moving.pose(t)
        return moving.reference + pose.translation + (body - moving.reference) @ pose.rotation.T

    t, h = 1.3, 1e-6
    (twist,) = scene.velocity_at(t)
    numeric = (world(t + h) - world(t - h)) / (2 * h)
    np.testing.assert_allclose(twist.velocity_of(world(t)), numeric, atol=1e-6)


def test_objects_are_present_from_t_on_until_just_before_t_off():
    a = MovingObject(Sphere([1, 0, 0], 0.1, name="a"), t_on=2.0, t_off=5.0)
    b = Sphere([-1, 0, 0], 0.1, name="b")
    scene = DynamicScene([a, b])
    assert scene.moving
    names = {t: [o.name for o in scene.at(t).objects] for t in (0.0, 1.999, 2.0, 4.999, 5.0)}
    assert names == {0.0: ["b"], 1.999: ["b"], 2.0: ["a", "b"], 4.999: ["a", "b"], 5.0: ["b"]}
    assert len(scene.velocity_at(3.0)) == 2 and len(scene.velocity_at(6.0)) == 1
    gone = DynamicScene([MovingObject(Sphere([1, 0, 0], 0.1), t_off=1.0)])
    empty = gone.at(2.0)
    assert empty.objects == () and empty.potential(np.zeros((3, 3))) == 0.0
    assert not empty.in_collision(np.zeros((3, 3)))


def test_a_static_scene_at_any_time_is_itself_and_stands_still():
    scene = Scene(l_polygon(), PotentialShells(0.1))
    assert scene.at(3.0) is scene and not scene.moving
    (twist,) = scene.velocity_at(3.0)
    assert twist.is_zero
    np.testing.assert_allclose(twist.point, [1.0, 0.75, 0.0])
    still = DynamicScene([l_polygon()])
    assert not still.moving and still.at(9.0).objects[0] is still.objects[0].shape
    with pytest.raises(InputError, match="finite"):
        scene.at(math.nan)


def test_the_world_at_t_has_the_potential_of_a_static_scene_of_the_moved_objects():
    shells = PotentialShells(0.1)
    ell = MovingObject(l_polygon(), ConstantVelocity([0.2, 0.3], 0.2))
    block = Polygon([[1, 1], [1.5, 1], [1.5, 1.4], [1, 1.4]], name="block")
    scene = DynamicScene([ell, block], shells, points_per_link=12)
    rng = np.random.default_rng(3)
    angles = np.cumsum(rng.uniform(-np.pi, np.pi, (400, 3)), axis=1)
    xy = np.concatenate([np.zeros((400, 1, 2)), np.cumsum(0.8 * np.stack([np.cos(angles), np.sin(angles)], -1), axis=1)], axis=1)  # fmt: skip
    tips = np.concatenate([xy, np.zeros((400, 4, 1))], axis=-1)
    for t in (0.0, 1.0, 2.2):
        world = scene.at(t)
        static = Scene([ell.shape_at(t), block], shells, points_per_link=12)
        np.testing.assert_array_equal(world.potential(tips), static.potential(tips))
        np.testing.assert_array_equal(world.in_collision(tips), static.in_collision(tips))


def test_bad_moving_objects_are_errors_naming_the_problem():
    with pytest.raises(InputError, match="t_on = 5 s >= t_off = 5 s"):
        MovingObject(l_polygon(), t_on=5.0, t_off=5.0)
    with pytest.raises(InputError, match="xy plane"):
        MovingObject(l_polygon(), ConstantVelocity([0, 0, 1.0]))
    with pytest.raises(InputError, match="about z"):
        MovingObject(l_polygon(), ConstantVelocity([0, 0], [0.1, 0, 0]))
    with pytest.raises(InputError, match="Motion"):
        MovingObject(l_polygon(), motion="constant")
    with pytest.raises(InputError, match="distinct"):
        DynamicScene([l_polygon("x"), l_polygon("x")])
    with pytest.raises(InputError, match="planar"):
        DynamicScene([l_polygon(), Sphere([0, 0, 0], 1.0)])
    tilted = MovingObject(
        l_polygon(), FunctionMotion(lambda t: (rotation_from_vector([t, 0, 0]), [0, 0]))
    )
    with pytest.raises(InputError, match=r"t = 0\.5 s .* leaves the xy plane"):
        DynamicScene([tilted]).at(0.5)


def test_while_nothing_present_moves_every_time_gets_the_same_world():
    wall = Polygon([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]], name="wall")
    cart = Polygon([[2.0, 0.0], [2.5, 0.0], [2.5, 0.5], [2.0, 0.5]], name="cart")
    scene = DynamicScene(
        [MovingObject(wall), MovingObject(cart, ConstantVelocity([-0.1, 0.0]), t_on=5.0)]
    )
    before = scene.at(1.0)
    assert scene.at(2.5) is before and scene.at(4.9) is before  # the wall alone, standing
    assert [o.name for o in before.objects] == ["wall"]
    later, later_still = scene.at(6.0), scene.at(7.0)  # the cart moves: a world per time
    assert later is not before and later_still is not later
    np.testing.assert_allclose(
        later_still.objects[1].vertices - later.objects[1].vertices, [[-0.1, 0.0]] * 4
    )
