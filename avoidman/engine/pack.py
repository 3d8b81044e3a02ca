"""Robots and scenes as the flat arrays the compiled kernels read (numpy only, no numba)."""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from math import gamma, pi

import numpy as np

#: Object kinds of a packed scene (the codes of :mod:`avoidman.engine.kernels.potential`).
POLYGON, BOX, SPHERE = 0, 1, 2


@dataclass(frozen=True)
class PackedChain:
    """A robot's chain for the kernels.

    Attributes:
        joints: (n, 16) per joint: placement rotation (row-major), translation, axis, revolute.
        parent: (n,) 0-based joint carrying tip i.
        offset: (n, 3) tip i in its parent joint's frame.
        rows: (m,) task rows of [v; ω].
        coefficients: (m + 1,) unit-ball volumes c_0..c_m (c_0 unused: V = 0 at rank 0).
    """

    joints: np.ndarray
    parent: np.ndarray
    offset: np.ndarray
    rows: np.ndarray
    coefficients: np.ndarray

    def __repr__(self) -> str:
        return f"PackedChain(n={self.joints.shape[0]}, m={self.rows.size})"


@dataclass(frozen=True)
class PackedScene:
    """A scene of polygons, boxes and spheres for the potential kernel.

    Attributes:
        kinds: (o,) object kind codes.
        bounds: (o, 2, 3) bounding boxes (polygons: unbounded in z).
        starts: (o + 1,) offsets of each object's parameters in ``data``.
        data: parameters: polygon edges (7 per edge), box centre/rotation/half-extents (15),
            sphere centre/radius (4).
        t: (N,) the sample fractions j / (N − 1) along each link (the scene's own).
        boundaries: (K + 1,) layer boundaries 0, Δh, …, KΔh.
        table: (K + 2,) a(d) by the count of boundaries below d (v_0..v_K, then 0).
        margin: the bounding-box widening, the outer shell radius plus rounding room.
    """

    kinds: np.ndarray
    bounds: np.ndarray
    starts: np.ndarray
    data: np.ndarray
    t: np.ndarray
    boundaries: np.ndarray
    table: np.ndarray
    margin: float

    def __repr__(self) -> str:
        return f"PackedScene(objects={self.kinds.size}, points_per_link={self.t.size})"


def unit_ball_volumes(m: int) -> np.ndarray:
    """c_r = π^{r/2} / Γ(r/2 + 1) for r = 0..m (docs/theory.md §4)."""
    return np.array([pi ** (r / 2) / gamma(r / 2 + 1) for r in range(m + 1)])


_chains: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_scenes: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_objects: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def packed_chain(robot) -> PackedChain:
    """The robot's :class:`PackedChain` (built once per robot object)."""
    packed = _chains.get(robot)
    if packed is None:
        chain = robot.chain
        n = chain.n
        joints = np.zeros((n, 16))
        joints[:, :9] = chain.placement_rotation.reshape(n, 9)
        joints[:, 9:12] = chain.placement_translation
        joints[:, 12:15] = chain.axis
        joints[:, 15] = chain.revolute
        packed = PackedChain(
            joints=joints,
            parent=np.ascontiguousarray(chain.tip_parent, dtype=np.int64),
            offset=np.ascontiguousarray(chain.tip_offset, dtype=float),
            rows=np.ascontiguousarray(robot.task_rows, dtype=np.int64),
            coefficients=unit_ball_volumes(robot.m),
        )
        _chains[robot] = packed
    return packed


def _packed_object(obj) -> tuple[int, np.ndarray, np.ndarray] | None:
    """(kind, bounds (2, 3), data) of one object, cached per object (a moving world builds a new
    scene every period from mostly the same objects); ``None`` for a mesh."""
    if obj in _objects:
        return _objects[obj]
    from ..scene import Box, Polygon, Sphere
    from ..scene.polygon import next_vertices

    packed = None
    if isinstance(obj, Polygon):
        v = obj.vertices
        following = next_vertices(v)
        edges = np.empty((len(v), 7))
        edges[:, 0:2] = v
        e = edges[:, 2:4]
        np.subtract(following, v, out=e)
        inverse = 1.0 / np.einsum("ij,ij->i", e, e)
        np.multiply(e, inverse[:, None], out=edges[:, 4:6])
        edges[:, 6] = following[:, 1]
        (lo_x, lo_y), (hi_x, hi_y) = obj.bounds
        bounds = np.array([[lo_x, lo_y, -np.inf], [hi_x, hi_y, np.inf]])
        packed = (POLYGON, bounds, edges.reshape(-1))
    elif isinstance(obj, Box):
        data = np.concatenate([obj.center, obj.rotation.reshape(-1), obj.size / 2.0])
        packed = (BOX, np.asarray(obj.bounds, dtype=float), data)
    elif isinstance(obj, Sphere):
        data = np.concatenate([obj.center, [obj.radius]])
        packed = (SPHERE, np.asarray(obj.bounds, dtype=float), data)
    _objects[obj] = packed  # a mesh: coal's distances and winding numbers stay in numpy
    return packed


_shells: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _shell_arrays(shells) -> tuple[np.ndarray, np.ndarray]:
    """The shells' boundaries and their value table (the last entry 0, beyond the shells), once
    per shells object (every predicted scene of a moving world shares its world's)."""
    arrays = _shells.get(shells)
    if arrays is None:
        boundaries = np.array(shells.boundaries, dtype=float)
        table = np.append(np.asarray(shells.values, dtype=float), 0.0)
        arrays = _shells[shells] = (boundaries, table)
    return arrays


def packed_scene(scene) -> PackedScene | None:
    """The scene's :class:`PackedScene`, or ``None`` when it holds a mesh or no object at all
    (a camera's view of nothing, a world at a time when nothing is present): numpy computes
    those."""
    if not scene.objects:
        return None
    if scene in _scenes:
        return _scenes[scene]
    parts = [_packed_object(obj) for obj in scene.objects]
    packed = None
    if all(part is not None for part in parts):
        from ..scene.scene import link_fractions

        shells = scene.shells
        reach = shells.outer_radius
        boundaries, table = _shell_arrays(shells)
        packed = PackedScene(
            kinds=np.array([kind for kind, _, _ in parts], dtype=np.int64),
            bounds=np.ascontiguousarray([b for _, b, _ in parts], dtype=float).reshape(-1, 2, 3),
            starts=np.concatenate([[0], np.cumsum([d.size for _, _, d in parts])]).astype(np.int64),
            data=np.concatenate([d for _, _, d in parts]).astype(float),
            t=link_fractions(scene.points_per_link),
            boundaries=boundaries,
            table=table,
            margin=reach * (1.0 + 1e-9) + 1e-12,
        )
    _scenes[scene] = packed
    return packed
