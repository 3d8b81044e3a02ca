"""The viewer's camera and background: placing, aiming and framing (a part of the Viewer)."""

from __future__ import annotations

import numpy as np
from meshcat.commands import SetProperty

from . import camera, shapes


class CameraControls:
    """The camera methods of :class:`~avoidman.viz.meshcat.viewer.Viewer`.

    A mixin: it uses the viewer's ``robot``, ``reach``, ``_vis`` (meshcat visualizer),
    ``_send``, ``_path``, ``_extent`` (the last shape's tips and ellipsoid boxes),
    ``_scene_points`` and ``_overlays``.
    """

    def set_camera(
        self, position, target, fov_degrees: float | None = None, near: float | None = None
    ) -> None:
        """Place the browser camera at ``position`` looking at ``target`` (world, z up).

        ``fov_degrees`` sets the vertical field of view (meshcat's default is 75°), ``near``
        the near clipping distance (0.01 m; a larger one sharpens depth for a distant camera).
        """
        position = np.asarray(position, dtype=float)
        target = np.asarray(target, dtype=float)
        for command in camera.camera_commands(self._vis.path, position, target, fov_degrees, near):
            self._send(command)
        self.camera = {
            "position": position.copy(),
            "target": target.copy(),
            "fov_degrees": 75.0 if fov_degrees is None else float(fov_degrees),
        }
        self._camera_set = True

    def set_background(self, top=(1.0, 1.0, 1.0), bottom=(0.80, 0.82, 0.86)) -> None:
        """Background gradient colours, RGB in [0, 1] (default: white to light grey)."""
        for key, value in (("top_color", top), ("bottom_color", bottom)):
            rgb = [float(c) for c in value]
            self._send(SetProperty(key, rgb, self._path("/Background")))

    def fit_camera(self, points=None, direction=None, max_fov_degrees: float = 50.0) -> None:
        """Aim the camera so that ``points`` (default: the last shape, its ellipsoids and the
        scene) fill the view (:func:`~avoidman.viz.meshcat.camera.framing`).

        Args:
            points: (k, 3) points to frame.
            direction: from the target towards the camera (default: from above for planar arms,
                from the front-right above otherwise).
            max_fov_degrees: the widest vertical field of view used.
        """
        points = self._frame_points() if points is None else shapes.as_points3(points, "points")
        if direction is None:
            rows = np.asarray(self.robot.task_rows)
            planar = set(rows[rows < 3].tolist()) <= {0, 1}
            direction = [0.0, -0.35, 1.0] if planar else [1.0, -1.6, 0.9]
        position, target, fov, near = camera.framing(points, direction, self.reach, max_fov_degrees)
        self.set_camera(position, target, fov_degrees=fov, near=near)

    def _frame_points(self) -> np.ndarray:
        """The last shape's tips and the bounding-box corners of its drawn ellipsoids."""
        if self._extent is None:
            points = [np.asarray(self.robot.tip_positions(np.zeros(self.robot.n)), dtype=float)]
        else:
            tips, groups = self._extent
            points = [tips, camera.box_corners(np.concatenate([*groups, np.zeros((0, 4, 4))]))]
        extra = list(self._scene_points.values()) + list(self._overlays.points.values())
        return np.vstack(points + extra)
