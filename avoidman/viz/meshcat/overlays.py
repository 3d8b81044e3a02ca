"""What is drawn with the robot and changes with it: the camera window, ghost arms, posed objects.

Each is *staged* (computed when given) and drawn with the next frame, so that it is sent and
recorded with the robot. Adding a moving object is two calls: :meth:`Overlays.add_object`
once (any meshcat geometry, a colour and an opacity: a translucent region is an object with
opacity < 1), then :meth:`Overlays.set_pose` with its pose whenever it moves.
"""

from __future__ import annotations

import functools

import meshcat
import meshcat.geometry as g
import numpy as np

from ...errors import InputError
from . import shapes
from .objects import node_name
from .style import COLOR_GHOST, COLOR_WINDOW, material

WINDOW_SEGMENTS = 32
"""The camera-window tube is drawn as this many cylinders (a fixed pool, animated cheaply)."""


class Overlays:
    """The staged overlays of a view and their current transforms and visibility flags."""

    def __init__(self, vis: meshcat.Visualizer, robot, reach: float) -> None:
        self.vis = vis
        self.robot = robot
        self.reach = float(reach)
        self.groups: dict[str, tuple[tuple[str, ...], np.ndarray]] = {}
        self.visible: dict[str, bool] = {}
        self.points: dict[str, np.ndarray] = {}  # what the camera should frame, by overlay
        self._staged: dict[str, tuple] = {}  # cylinders to compute: paths, starts, ends, radius
        self._window_ready = False
        self._window_input: np.ndarray | None = None
        self._window_paths = tuple(f"window/seg_{k}" for k in range(WINDOW_SEGMENTS))
        self._ghost_count = 0
        self._ghost_input: np.ndarray | None = None
        self._objects: set[str] = set()

    def __repr__(self) -> str:
        return f"Overlays({', '.join(self.groups) or 'none'})"

    # ------------------------------------------------------------------ the camera window
    def show_window(self, points) -> None:
        """Stage the part of the path inside the camera window (None or < 2 points: hidden)."""
        if not self._window_ready:
            look = material(COLOR_WINDOW, emissive=0.3)
            for path in self._window_paths:
                self.vis[path].set_object(g.Cylinder(1.0, 1.0), look)
            self._window_ready = True
        if points is None or len(points) < 2:
            self.visible["window"] = False
            return
        points = np.asarray(points, dtype=float)
        last = self._window_input
        if last is None or last.shape != points.shape or not np.array_equal(last, points):
            p = shapes.resample_polyline(shapes.as_points3(points, "points"), WINDOW_SEGMENTS + 1)
            self._staged["window"] = (self._window_paths, p[:-1], p[1:], 0.006 * self.reach)
            self._window_input = points.copy()
        self.visible["window"] = True

    # ------------------------------------------------------------------ ghost arms
    def show_ghosts(self, configurations) -> None:
        """Stage ghost arms at the given shapes (a list of q or an array (k, n); empty hides)."""
        n = self.robot.n
        if configurations is None or len(configurations) == 0:
            qs = np.zeros((0, n))
        else:
            qs = np.asarray(configurations, dtype=float).reshape(-1, n)
            last = self._ghost_input
            if last is not None and last.shape == qs.shape and np.array_equal(last, qs):
                return  # the same shapes as last time: nothing to compute
            qs = self.robot.check_q(qs)
        look = None
        while self._ghost_count < len(qs):
            look = look or material(COLOR_GHOST, opacity=0.35, emissive=0.0)
            for i in range(1, n + 1):
                self.vis[f"ghosts/{self._ghost_count}/link_{i}"].set_object(
                    g.Cylinder(1.0, 1.0), look
                )
            self._ghost_count += 1
        for k in range(self._ghost_count):
            self.visible[f"ghosts/{k}"] = k < len(qs)
        self._ghost_input = qs.copy()
        if not len(qs):
            return  # hidden ghosts keep their last transforms
        if len(qs) <= 8:  # one Pinocchio pass per shape beats the batched numpy chain here
            tips = np.stack([self.robot.tip_positions(q) for q in qs]).astype(float)
        else:
            tips = np.asarray(self.robot.tip_positions(qs), dtype=float)
        tips = tips.reshape(len(qs), n + 1, 3)
        starts, ends = tips[:, :-1].reshape(-1, 3), tips[:, 1:].reshape(-1, 3)
        self._staged["ghosts"] = (_ghost_paths(len(qs), n), starts, ends, 0.008 * self.reach)

    # ------------------------------------------------------------------ posed objects
    def add_object(self, name: str, geometry, color: int, opacity: float = 1.0) -> str:
        """Create an object ``objects/<name>`` drawn with the frames; returns its node path.

        Args:
            name: a name unique among the objects.
            geometry: any meshcat geometry (``meshcat.geometry.Box``, ``Sphere``, a mesh...).
            color: 0xRRGGBB.
            opacity: 1 opaque; below 1 a translucent region (drawn without hiding what is
                behind it).

        Raises:
            InputError: an opacity outside (0, 1].
        """
        if not 0.0 < float(opacity) <= 1.0:
            raise InputError(f"must be in (0, 1], got {opacity!r}", name="opacity")
        path = f"objects/{node_name(name)}"
        self.vis[path].set_object(geometry, material(color, opacity=opacity, emissive=0.2))
        self._objects.add(path)
        return path

    def set_pose(self, name: str, pose=None, visible: bool = True) -> None:
        """Stage the pose (4, 4) of an object of :meth:`add_object` (None keeps it) and its
        visibility, drawn with the next frame.

        Raises:
            InputError: an unknown object, or a pose that is not a finite (4, 4) matrix.
        """
        path = f"objects/{node_name(name)}"
        if path not in self._objects:
            raise InputError(f"unknown object {name!r}; add it first", name="name")
        if pose is not None:
            pose = np.asarray(pose, dtype=float)
            if pose.shape != (4, 4) or not np.all(np.isfinite(pose)):
                raise InputError(f"must be a finite (4, 4) matrix, got {pose.shape}", name="pose")
            self.groups[path] = ((path,), pose[None].copy())
            self.points[path] = pose[None, :3, 3]
        self.visible[path] = bool(visible)

    # ------------------------------------------------------------------ one frame
    def frame(self):
        """Paths and transforms of every overlay; staged cylinders computed in one pass."""
        if self._staged:
            staged = list(self._staged.items())
            self._staged.clear()
            radii = [np.full(len(starts), radius) for _, (_, starts, _, radius) in staged]
            matrices = shapes.segment_matrices(
                np.concatenate([starts for _, (_, starts, _, _) in staged]),
                np.concatenate([ends for _, (_, _, ends, _) in staged]),
                np.concatenate(radii),
            )
            at = 0
            for name, (paths, starts, _, _) in staged:
                self.groups[name] = (paths, matrices[at : at + len(starts)])
                at += len(starts)
        groups = list(self.groups.values())
        paths = tuple(p for group_paths, _ in groups for p in group_paths)
        if not groups:
            return paths, np.zeros((0, 4, 4))
        return paths, np.concatenate([m for _, m in groups])


@functools.lru_cache(maxsize=64)
def _ghost_paths(count: int, n: int) -> tuple[str, ...]:
    return tuple(f"ghosts/{k}/link_{i}" for k in range(count) for i in range(1, n + 1))
