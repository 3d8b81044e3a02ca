"""Tests of avoidman.viz.meshcat.world: a moving world drawn at its true poses, with its view."""

import numpy as np
import pytest

import avoidman as am
from avoidman.scene import ConstantVelocity, DynamicScene, MovingObject, Polygon, Sphere
from avoidman.sim.fov import PathFieldOfView, SensorRegion
from avoidman.sim.paths import Polyline
from avoidman.sim.window import PreviewWindow
from avoidman.viz.meshcat import Viewer, world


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


@pytest.fixture(scope="module")
def case():
    robot = am.load_robot("planar4")
    path = Polyline(np.array([[0.0, 1.0], [3.0, 1.0]]), speed=0.1)  # 30 s
    walker = MovingObject(
        square(1.5, -0.5, 0.1, "walker"), ConstantVelocity([0.0, 0.1], 0.3), t_off=20.0
    )
    scene = DynamicScene([square(0.5, 1.3, 0.1, "near"), walker, square(-2, -2, 0.1, "far")])
    return robot, path, scene


def test_moving_objects_are_drawn_at_their_true_pose_and_hidden_when_absent(case):
    robot, path, scene = case
    with Viewer(robot, live=False, quiet=True) as viewer:
        viewer.show_world(scene, 0.0)
        for t in (0.0, 4.0, 12.5, 25.0):
            viewer.show_world(scene, t, PreviewWindow(path, t, 5.0, scene))
            viewer.display(np.full(4, 0.4), t=t, force=True)
            node = "objects/moving_1_walker"
            assert viewer.node_visible(node) == (t < 20.0)
            if t < 20.0:
                matrix = viewer.node_transform(node)
                pose = scene.objects[1].motion.pose(t)
                np.testing.assert_allclose(matrix[:3, :3], pose.rotation, atol=1e-12)
                np.testing.assert_allclose(matrix[:3, 3], [1.5, -0.5 + 0.1 * t, 0.0], atol=1e-12)
                # the drawn vertices, mapped by the matrix, are the object's vertices at t
                truth = next(o for o in scene.at(t).objects if o.name == "walker").vertices
                body = scene.objects[1].shape.vertices - [1.5, -0.5]
                drawn = body @ matrix[:2, :2].T + matrix[:2, 3]
                np.testing.assert_allclose(drawn, truth, atol=1e-12)
        assert not viewer.node_has_object("objects/moving_0_near")  # static: drawn once


def test_what_the_camera_sees_is_highlighted_and_its_field_of_view_drawn(case):
    robot, path, scene = case
    fov = PathFieldOfView(0.25)
    with Viewer(robot, live=False, quiet=True) as viewer:
        for t in (0.0, 13.0):
            window = PreviewWindow(path, t, 5.0, scene, fov=fov)
            viewer.show_world(scene, t, window)
            viewer.display(np.full(4, 0.4), t=t, force=True)
            seen = {o.name for o in window.scene.objects}
            for k, entry in enumerate(scene.objects):
                assert viewer.node_visible(f"objects/seen_{k}_{entry.name}") == (entry.name in seen)
            assert viewer.node_visible("objects/fov_0") and not viewer.node_visible(
                "objects/fov_ball"
            )
            first = viewer.node_transform("objects/fov_0")
            np.testing.assert_allclose(np.linalg.norm(first[:3, 0]), 0.25)  # the radius
        assert seen == {"walker"}  # at 13 s: the walker has crossed into the view, near has left
        region = PreviewWindow(path, 1.0, 5.0, scene, fov=SensorRegion([1.2, 1.3], 0.3))
        viewer.show_world(scene, 1.0, region)
        viewer.display(np.full(4, 0.4), t=1.0, force=True)
        assert viewer.node_visible("objects/fov_ball") and not viewer.node_visible("objects/fov_0")
        np.testing.assert_allclose(
            viewer.node_transform("objects/fov_ball")[:3, 3], [1.2, 1.3, 0.0]
        )


def test_a_world_that_sees_everything_highlights_nothing(case):
    robot, path, scene = case
    with Viewer(robot, live=False, quiet=True) as viewer:
        viewer.show_world(scene, 2.0, PreviewWindow(path, 2.0, 5.0, scene))
        viewer.display(np.full(4, 0.4), t=2.0, force=True)
        assert not any(
            viewer.node_visible(f"objects/seen_{k}_{e.name}") for k, e in enumerate(scene.objects)
        )
        assert "WorldView" in repr(world.WorldView(viewer, scene))


def test_a_3d_world_poses_spheres(case):
    pa10 = am.load_robot("pa10")
    ball = MovingObject(Sphere([0.5, 0.0, 0.5], 0.1, name="ball"), ConstantVelocity([0, 0, -0.05]))
    scene = DynamicScene([ball])
    with Viewer(pa10, live=False, quiet=True) as viewer:
        viewer.show_world(scene, 4.0)
        viewer.display(np.full(7, 0.3), t=4.0, force=True)  # (straight up is singular)
        np.testing.assert_allclose(
            viewer.node_transform("objects/moving_0_ball")[:3, 3], [0.5, 0, 0.3]
        )
