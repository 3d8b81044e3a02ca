"""A moving world in the view: objects at their true poses, the field of view, what is seen.

Built on the viewer's posed objects (:meth:`~avoidman.viz.meshcat.viewer.Viewer.add_object`,
:meth:`~avoidman.viz.meshcat.viewer.Viewer.set_pose`), so that every frame of a live run and
of its recorded replay shows the world as it was at that time (docs/theory.md §9):

- objects that stand still and are always present are drawn once with their shells
  (:meth:`~avoidman.viz.meshcat.viewer.Viewer.show_scene`); every other object is a posed
  object, drawn at its pose of the frame's time and hidden while it is absent;
- the camera's field of view is a translucent blue tube of radius ρ around the visible path
  (a translucent ball for a fixed sensor region);
- each object the controller's camera sees at that time carries a translucent amber halo
  (with a restricted field of view only: a camera that sees everything highlights nothing).
"""

from __future__ import annotations

import meshcat.geometry as g
import numpy as np

from ...scene.dynamic import DynamicScene, MovingObject
from ...scene.polygon import Polygon
from ...scene.scene import Scene
from ...scene.shapes import Box, Sphere
from . import shapes
from .style import COLOR_FOV, COLOR_OBJECT, COLOR_SEEN

FOV_SEGMENTS = 24
"""The field-of-view tube is drawn as this many translucent cylinders."""
FOV_OPACITY = 0.12
SEEN_OPACITY = 0.45


class WorldView:
    """The posed objects, halos and field of view of one scene in one viewer.

    Args:
        viewer: a :class:`~avoidman.viz.meshcat.viewer.Viewer`.
        scene: a :class:`~avoidman.scene.Scene` or :class:`~avoidman.scene.DynamicScene`.
    """

    def __init__(self, viewer, scene) -> None:
        self.viewer = viewer
        self.scene = scene
        entries = (
            scene.objects
            if isinstance(scene, DynamicScene)
            else tuple(MovingObject(o) for o in scene.objects)
        )
        self.entries = entries
        still = tuple(e.shape for e in entries if not e.moving)
        if still:
            viewer.show_scene(
                Scene.from_trusted(still, scene.shells, scene.points_per_link, scene.planar)
            )
        self.thickness = 2.0 * viewer.thickness
        for k, entry in enumerate(entries):
            geometry = _geometry(entry, self.thickness, 1.0)
            if entry.moving:
                viewer.add_object(f"moving_{k}_{entry.name}", geometry, COLOR_OBJECT)
            halo = _geometry(entry, self.thickness, 1.6)
            viewer.add_object(f"seen_{k}_{entry.name}", halo, COLOR_SEEN, SEEN_OPACITY)
        for k in range(FOV_SEGMENTS):
            viewer.add_object(f"fov_{k}", g.Cylinder(1.0, 1.0), COLOR_FOV, FOV_OPACITY)
        viewer.add_object("fov_ball", g.Sphere(1.0), COLOR_FOV, FOV_OPACITY)

    def __repr__(self) -> str:
        moving = sum(e.moving for e in self.entries)
        return f"WorldView(objects={len(self.entries)}, moving={moving})"

    def update(self, t: float, window=None) -> None:
        """Stage the world at time t and what ``window`` (a camera window at t) sees."""
        seen = set()  # without a field of view the camera sees everything: no highlight
        if window is not None and window.scene is not None and window.fov is not None:
            seen = {o.name for o in window.scene.objects}
        for k, entry in enumerate(self.entries):
            present = entry.present(t)
            pose = _pose_matrix(entry, t) if present else None
            if entry.moving:
                self.viewer.set_pose(f"moving_{k}_{entry.name}", pose, visible=present)
            self.viewer.set_pose(
                f"seen_{k}_{entry.name}", pose, visible=present and entry.name in seen
            )
        region = None if window is None else window.field_of_view()
        if region is None:
            for k in range(FOV_SEGMENTS):
                self.viewer.set_pose(f"fov_{k}", visible=False)
            self.viewer.set_pose("fov_ball", visible=False)
            return
        points, radius = region
        tube = len(points) >= 2 and np.ptp(points, axis=0).max() > 0.0
        if tube:
            p = shapes.resample_polyline(points, FOV_SEGMENTS + 1)
            matrices = shapes.segment_matrices(p[:-1], p[1:], max(radius, 1e-6))
            for k, matrix in enumerate(matrices):
                self.viewer.set_pose(f"fov_{k}", matrix)
        else:
            for k in range(FOV_SEGMENTS):
                self.viewer.set_pose(f"fov_{k}", visible=False)
        ball = np.eye(4) * max(radius, 1e-6)
        ball[3, 3] = 1.0
        ball[:3, 3] = points[0]
        self.viewer.set_pose("fov_ball", ball, visible=not tube)


def _pose_matrix(entry: MovingObject, t: float) -> np.ndarray:
    """The homogeneous matrix placing the geometry of :func:`_geometry` at time t."""
    pose = entry.motion.pose(t) if entry.moving else None
    rotation = np.eye(3) if pose is None else pose.rotation
    center = entry.reference + (0.0 if pose is None else pose.translation)
    matrix = np.eye(4)
    shape = entry.shape
    matrix[:3, :3] = rotation @ shape.rotation if isinstance(shape, Box) else rotation
    matrix[:3, 3] = center
    return matrix


def _geometry(entry: MovingObject, thickness: float, grow: float):
    """The object's meshcat geometry about its reference point (``grow`` > 1: a halo, slightly
    larger than the object and, for a polygon, a taller prism)."""
    shape = entry.shape
    c = entry.reference
    if isinstance(shape, Polygon):
        v = np.asarray(shape.vertices, dtype=float) - c[:2]
        v = v * (1.0 + 0.05 * (grow - 1.0))
        points, faces = shapes.prism_mesh(v, -grow * thickness, grow * thickness)
        return g.TriangularMeshGeometry(points, faces)
    if isinstance(shape, Sphere):
        return g.Sphere(float(shape.radius) * (1.0 + 0.05 * (grow - 1.0)))
    if isinstance(shape, Box):
        size = np.asarray(shape.size, dtype=float) * (1.0 + 0.05 * (grow - 1.0))
        return g.Box(size.tolist())
    vertices = np.asarray(shape.vertices, dtype=float) - c  # a mesh, as placed at t = 0
    vertices = vertices * (1.0 + 0.05 * (grow - 1.0))
    return g.TriangularMeshGeometry(vertices, np.asarray(shape.triangles))
