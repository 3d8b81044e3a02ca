"""The robot and its ellipsoids as meshcat nodes: created once, then one transform each per frame."""

from __future__ import annotations

import meshcat
import meshcat.geometry as g
import numpy as np
from meshcat.commands import SetProperty

from ... import nullspace as ns
from ...analysis import analyze
from . import shapes
from .style import (
    COLOR_COMPLETE,
    COLOR_MANIPULABILITY,
    COLOR_PARTIAL,
    COLOR_STICKS,
    ROBOT_OPACITY,
    material,
)

SCALE_FRACTION = 0.2
"""The default ellipsoid scale draws a typical largest semi-axis this fraction of the reach."""
SCALE_SAMPLES = 32
"""Random shapes (seed 0, within the joint limits) the default scale is measured on."""


def default_scale(robot, reach: float, seed: int = 0) -> float:
    r"""The default ellipsoid scale of a robot: a typical ellipsoid is a fifth of its reach.

    .. math::

        s = \frac{0.2\,\mathrm{reach}}{\operatorname{median}_k \max_i \sigma_{i1}(q_k)}

    over :data:`SCALE_SAMPLES` shapes :math:`q_k` drawn uniformly within the joint limits
    (±π where a joint has none) with ``seed`` (docs/theory.md §2: the singular values of
    :math:`{}^1M_i`). A robot whose sampled ellipsoids are all degenerate gets 1.
    """
    rng = np.random.default_rng(seed)
    low = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    high = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    samples = rng.uniform(low, high, size=(SCALE_SAMPLES, robot.n))
    sigma = np.asarray(analyze(robot, samples).singular_values)  # (k, n, m)
    typical = float(np.median(sigma[..., 0].max(axis=1)))
    if not np.isfinite(typical) or typical <= 1e-9 * reach:
        return 1.0
    return SCALE_FRACTION * reach / typical


class _Collector:
    """Stands in for ``meshcat.Visualizer`` so that Pinocchio's placements can be collected."""

    def __init__(self) -> None:
        self.paths: list[str] = []
        self.matrices: list[np.ndarray] = []
        self._path = ""

    def __getitem__(self, path: str) -> _Collector:
        self._path = path
        return self

    def set_transform(self, matrix) -> None:
        self.paths.append(self._path)
        self.matrices.append(matrix)


class RobotLayer:
    r"""The robot's geometry (translucent) and the ellipsoid at every link tip.

    At the tip :math:`p_i` of link i the ellipsoid of :math:`{}^1M_i` is the unit sphere
    mapped by

    .. math::

        T_i = \begin{bmatrix} U_i \operatorname{diag}(s\,\sigma_{i1}, \dots, s\,\sigma_{im})
              & p_i \\ 0 & 1 \end{bmatrix}

    (docs/theory.md §2; :math:`U_i` the left singular vectors, :math:`s` the scale; a missing
    axis is drawn ``thickness`` thick), so that a rank-3 ellipsoid is solid, a rank-2-of-3 one a
    flat disc, a rank-1 one a thin segment and a rank-0 one hidden. Planar (``"xy"``) arms are
    drawn in z = 0, their ellipses as flat discs in that plane. Tasks with orientation rows
    show the ellipsoid of the position rows. The robot is drawn :data:`ROBOT_OPACITY` opaque
    and the ellipsoids opaque, so that an ellipsoid inside a link shows through it.
    """

    def __init__(
        self, vis: meshcat.Visualizer, robot, scale: float, thickness: float, reach: float
    ) -> None:
        self.vis = vis
        self.robot = robot
        self.reach = float(reach)
        self.scale = float(scale)
        self.thickness = float(thickness)
        rows = np.asarray(robot.task_rows)
        self._position_rows = np.flatnonzero(rows < 3)
        self.world_rows = rows[self._position_rows]
        self._position_only = len(self._position_rows) == len(rows)
        n = robot.n
        self.link_paths = {
            group: tuple(f"{group}/link_{i}" for i in range(1, n + 1))
            for group in ("avoidance", "manipulability", "robot/sticks")
        }
        self.kind_paths = [
            (f"avoidance/link_{i}/complete", f"avoidance/link_{i}/partial") for i in range(1, n + 1)
        ]
        self._pinocchio = None
        self._load_robot()
        self._create_ellipsoids()

    def __repr__(self) -> str:
        return f"RobotLayer({self.robot.name!r}, scale={self.scale:.3g})"

    @property
    def planar(self) -> bool:
        """Whether the task's position rows are x and y only (a planar arm)."""
        return set(self.world_rows.tolist()) <= {0, 1}

    def _load_robot(self) -> None:
        """Geometry from the URDF through Pinocchio's MeshcatVisualizer (or sticks)."""
        visual = self.robot.visual_model
        if visual is None or len(visual.geometryObjects) == 0:
            visual = self.robot.collision_model
        if visual is not None and len(visual.geometryObjects) > 0:
            import pinocchio as pin
            from pinocchio.visualize import MeshcatVisualizer

            viz = MeshcatVisualizer(self.robot.model, None, visual)
            viz.initViewer(viewer=self.vis)
            viz.loadViewerModel(rootNodeName="robot")
            for obj in visual.geometryObjects:  # translucent, in each geometry's own colour
                color = [float(c) for c in obj.meshColor[:3]] + [ROBOT_OPACITY]
                node = viz.getViewerNodeName(obj, pin.GeometryType.VISUAL)
                self.vis.window.send(SetProperty("color", color, self.vis[node].path))
            self._pinocchio = viz
            return
        stick = material(COLOR_STICKS, opacity=ROBOT_OPACITY, emissive=0.0)
        for path in self.link_paths["robot/sticks"]:
            self.vis[path].set_object(g.Cylinder(1.0, 1.0), stick)

    def _create_ellipsoids(self) -> None:
        sphere = g.Sphere(1.0)
        for kind, color in (("complete", COLOR_COMPLETE), ("partial", COLOR_PARTIAL)):
            look = material(color)
            for i in range(1, self.robot.n + 1):
                self.vis[f"avoidance/link_{i}/{kind}"].set_object(sphere, look)
        look = material(COLOR_MANIPULABILITY, opacity=0.3, emissive=0.2)
        for path in self.link_paths["manipulability"]:
            self.vis[path].set_object(sphere, look)

    # ------------------------------------------------------------------ one frame
    def frame(self, q, analysis, avoidance: bool, manipulability: bool):
        """Paths, transforms (k, 4, 4) and visibility flags of the robot and its ellipsoids.

        Returns:
            ``(paths, matrices, visible, tips, ellipsoids)``: the drawn ellipsoids' transforms
            (for framing the camera) last.
        """
        visible: dict[str, bool] = {}
        tips = analysis.tips if analysis is not None else self.robot.tip_positions(q)
        tips = np.asarray(tips, dtype=float)
        path_groups, groups = self._robot_transforms(q, tips)
        shown = []
        if analysis is not None and avoidance:
            sigma, axes, rank = self._position_ellipsoids(
                analysis.M,
                analysis.tolerance,
                analysis.singular_values,
                analysis.axes,
                analysis.rank,
            )
            for (complete, partial), kind, r in zip(
                self.kind_paths, analysis.kind, np.asarray(rank).tolist(), strict=True
            ):
                visible[complete] = r > 0 and kind == "complete"
                visible[partial] = r > 0 and kind == "partial"
            shown.append(self._ellipsoid_group("avoidance", tips, axes, sigma, rank))
        if analysis is not None and manipulability:
            jac = analysis.jacobians
            sigma, axes, rank, _ = ns.avoidance_ellipsoids(jac, analysis.tolerance[..., None])
            sigma, axes, rank = self._position_ellipsoids(
                jac, analysis.tolerance, sigma, axes, rank
            )
            for path, flag in zip(
                self.link_paths["manipulability"], (rank > 0).tolist(), strict=True
            ):
                visible[path] = flag
            shown.append(self._ellipsoid_group("manipulability", tips, axes, sigma, rank))
        paths = path_groups + sum((p for p, _ in shown), ())
        matrices = np.concatenate([groups, *(m for _, m in shown)])
        return paths, matrices, visible, tips, [m for _, m in shown]

    def _position_ellipsoids(self, matrices, tolerance, sigma, axes, rank):
        """Ellipsoids of the position rows of the task (all of them for position tasks)."""
        if self._position_only:
            return sigma, axes, rank
        rows = matrices[..., self._position_rows, :]
        sigma, axes, rank, _ = ns.avoidance_ellipsoids(rows, np.asarray(tolerance)[..., None])
        return sigma, axes, rank

    def _ellipsoid_group(self, group, tips, axes, sigma, rank):
        """Paths and matrices (k, 4, 4) of the ellipsoids of rank > 0 of one kind, in one pass."""
        rank = np.asarray(rank)
        matrices = self.ellipsoids(tips[1:], axes, sigma, rank)
        drawn = rank > 0
        if drawn.all():
            return self.link_paths[group], matrices
        paths = tuple(
            p for p, flag in zip(self.link_paths[group], drawn.tolist(), strict=True) if flag
        )
        return paths, matrices[drawn]

    def ellipsoids(self, centers, axes, sigma, rank) -> np.ndarray:
        """Unit-sphere transforms (n, 4, 4) of n ellipsoids: axes (n, p, p), sigma (n, ≥p)."""
        axes = np.asarray(axes, dtype=float)
        p = axes.shape[-1]
        rotation = shapes.embed_axes(axes, self.world_rows)
        radii = np.full((len(axes), 3), self.thickness)
        kept = np.arange(p)[None, :] < np.asarray(rank)[:, None]
        scaled = np.maximum(self.scale * np.asarray(sigma, dtype=float)[:, :p], self.thickness)
        radii[:, :p] = np.where(kept, scaled, self.thickness)
        return shapes.ellipsoid_matrix(centers, rotation, radii)

    def _robot_transforms(self, q: np.ndarray, tips: np.ndarray):
        """Paths and transforms (k, 4, 4) of the robot's geometry (or of its sticks)."""
        if self._pinocchio is not None:
            collector = _Collector()
            viewer, self._pinocchio.viewer = self._pinocchio.viewer, collector
            try:
                self._pinocchio.display(self.robot.to_pinocchio(q))
            finally:
                self._pinocchio.viewer = viewer
            paths = tuple(collector.paths)
            if not paths:
                return paths, np.zeros((0, 4, 4))
            return paths, np.asarray(collector.matrices, dtype=float).reshape(-1, 4, 4)
        radius = 0.01 * self.reach
        return self.link_paths["robot/sticks"], shapes.segment_matrices(tips[:-1], tips[1:], radius)
