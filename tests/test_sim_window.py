"""Tests of avoidman.sim.window: what the camera window shows of the scene and its prediction."""

import gc

import numpy as np
import pytest

from avoidman.errors import InputError, OutsideWindowError
from avoidman.scene import (
    Box,
    ConstantVelocity,
    DynamicScene,
    Mesh,
    MovingObject,
    Polygon,
    Scene,
    Sphere,
    Waypoints,
)
from avoidman.sim.fov import PathFieldOfView
from avoidman.sim.paths import Polyline
from avoidman.sim.window import PreviewWindow

SHAPES = (Polygon, Box, Sphere, Mesh)


def square(cx, cy, half, name):
    return Polygon(
        [
            [cx - half, cy - half],
            [cx + half, cy - half],
            [cx + half, cy + half],
            [cx - half, cy + half],
        ],
        name=name,
    )


@pytest.fixture
def world():
    path = Polyline(np.array([[0.0, 0.0], [3.0, 0.0]]), speed=0.1)  # 30 s along x
    near = square(0.5, 0.3, 0.1, "near")  # 0.2 m off the path at the start
    late = square(2.5, 0.3, 0.1, "late")  # comes into view when r_d(t + T) nears x = 2.3
    crossing = MovingObject(square(1.0, -1.5, 0.1, "crossing"), ConstantVelocity([0.0, 0.1], 0.2))
    popup = MovingObject(square(0.8, 0.2, 0.05, "popup"), t_on=4.0, t_off=9.0)
    scene = DynamicScene([near, late, crossing, popup])
    return path, scene


def names(scene):
    return sorted(o.name for o in scene.objects)


def test_without_a_field_of_view_the_window_sees_the_whole_static_scene():
    path = Polyline(np.array([[0.0, 0.0], [1.0, 0.0]]), speed=0.1)
    scene = Scene(square(5.0, 5.0, 0.1, "far"))
    window = PreviewWindow(path, 1.0, 3.0, scene)
    assert window.scene is scene and window.predict(3.0) is scene
    assert window.velocities[0].is_zero


def test_the_window_holds_only_the_objects_in_the_field_of_view_at_t(world):
    path, scene = world
    fov = PathFieldOfView(0.25)
    seen = {t: names(PreviewWindow(path, t, 5.0, scene, fov=fov).scene) for t in (0, 5, 13, 18, 25)}
    # the window's segment is x in [0.1 t, 0.1 t + 0.5] on y = 0; crossing is the square of
    # half-side 0.1 at x = 1.0, y = -1.5 + 0.1 t: at 13 s its corner (1.1, -0.1) is 0.224 m from
    # (1.3, 0); late's corner (2.4, 0.2) is 0.224 m from (2.3, 0) at 18 s
    assert seen == {
        0: ["near"],
        5: ["near", "popup"],
        13: ["crossing"],
        18: ["late"],
        25: ["late"],
    }
    window = PreviewWindow(path, 13.0, 5.0, scene, fov=fov)
    (twist,) = window.velocities
    np.testing.assert_allclose(twist.linear, [0.0, 0.1, 0.0])
    np.testing.assert_allclose(twist.point, [1.0, -0.2, 0.0])
    full = PreviewWindow(path, 13.0, 5.0, scene)
    assert names(full.scene) == ["crossing", "late", "near"]


def test_prediction_at_constant_twist_is_exact_for_a_constant_velocity_object(world):
    path, scene = world
    window = PreviewWindow(path, 13.0, 5.0, scene, fov=PathFieldOfView(0.25))
    rng = np.random.default_rng(0)
    points = rng.uniform([0.5, -0.5], [1.5, 0.5], (500, 2))
    for t_star in (13.0, 14.5, 18.0):
        (predicted,) = window.predict(t_star).objects
        truth = next(o for o in scene.at(t_star).objects if o.name == "crossing")
        np.testing.assert_allclose(
            predicted.signed_distance(points), truth.signed_distance(points), atol=1e-12
        )


def test_prediction_keeps_what_it_saw_and_knows_nothing_it_did_not(world):
    path, scene = world
    window = PreviewWindow(path, 5.0, 5.0, scene, fov=PathFieldOfView(0.25))
    # popup vanishes at 9 s; the model does not know it; crossing is unseen at 5 s
    assert names(window.predict(10.0)) == ["near", "popup"]
    turning = MovingObject(
        Sphere([0.0, 0.0, 0.0], 0.1), Waypoints([0.0, 1.0, 2.0], [[0, 0, 0], [1, 0, 0], [1, 1, 0]])
    )
    path3 = Polyline(np.array([[0.0, 0.0, 0.0], [3.0, 0.0, 0.0]]), speed=0.1)
    window3 = PreviewWindow(path3, 0.5, 2.0, DynamicScene([turning]))
    (predicted,) = window3.predict(2.0).objects
    np.testing.assert_allclose(predicted.center, [2.0, 0.0, 0.0])  # straight on at 1 m/s
    np.testing.assert_allclose(scene_center(DynamicScene([turning]).at(2.0)), [1.0, 1.0, 0.0])


def scene_center(scene):
    return scene.objects[0].center


def test_prediction_outside_the_window_is_refused(world):
    path, scene = world
    window = PreviewWindow(path, 5.0, 5.0, scene, fov=PathFieldOfView(0.25))
    with pytest.raises(OutsideWindowError, match="outside the camera window"):
        window.predict(10.5)
    with pytest.raises(OutsideWindowError):
        window.predict(4.0)
    with pytest.raises(InputError, match="horizon"):
        PreviewWindow(path, 5.0, -1.0, scene)


def reachable_shapes(root):
    """Every working object reachable from ``root`` through Python references."""
    seen, stack, found = set(), [root], []
    while stack:
        obj = stack.pop()
        if id(obj) in seen or isinstance(obj, (type, np.ndarray, str, bytes, int, float)):
            continue
        seen.add(id(obj))
        if isinstance(obj, SHAPES):
            found.append(obj)
        stack.extend(gc.get_referents(obj))
    return found


def test_nothing_outside_the_field_of_view_is_reachable_from_the_window(world):
    path, scene = world
    for t in (0.0, 5.0, 13.0, 25.0):
        window = PreviewWindow(path, t, 5.0, scene, fov=PathFieldOfView(0.25))
        window.predict(t + 2.0)
        visible = {o.name for o in window.scene.objects}
        reached = {o.name for o in reachable_shapes(window)}
        assert reached == visible, (t, reached, visible)
