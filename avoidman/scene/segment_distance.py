"""Signed distance between segments and any working object: one entry point per question."""

from __future__ import annotations

import numpy as np

from avoidman.scene.closest import ClosestPoints
from avoidman.scene.polygon import Polygon
from avoidman.scene.segment_mesh import mesh_segment_distance
from avoidman.scene.segment_polygon import (
    polygon_segment_distance,
    polygon_segments_meet,
    polygon_segments_within,
)
from avoidman.scene.segment_solids import (
    box_segment_distance,
    box_segments_meet,
    sphere_segment_distance,
)
from avoidman.scene.shapes import Box, Sphere


def object_segment_distance(obj, start: np.ndarray, end: np.ndarray) -> ClosestPoints:
    r"""Exact signed distance :math:`\min_s d_O(a + s(b - a))` of segments to one object.

    A polygon is the prism :math:`P \times \mathbb{R}` (docs/theory.md §10): it is measured in
    the xy-plane, and for 3-D segments the points keep the segment point's z and the normal
    has zero z.

    Args:
        obj: a ``Polygon``, ``Box``, ``Sphere`` or ``Mesh``.
        start, end: segment ends, shape ``(S, d)`` (trusted; d = 3, or 2 for a polygon).

    Returns:
        :class:`ClosestPoints` with points of dimension d, ``object_index`` 0.
    """
    if isinstance(obj, Polygon):
        flat = polygon_segment_distance(obj, start[:, :2], end[:, :2])
        if start.shape[1] == 2:
            return flat
        z = start[:, 2] + flat.fraction * (end[:, 2] - start[:, 2])
        return ClosestPoints(
            flat.distance,
            flat.fraction,
            np.column_stack([flat.point, z]),
            np.column_stack([flat.object_point, z]),
            np.column_stack([flat.normal, np.zeros(len(z))]),
            flat.object_index,
        )
    if isinstance(obj, Box):
        return box_segment_distance(obj, start, end)
    if isinstance(obj, Sphere):
        return sphere_segment_distance(obj, start, end)
    return mesh_segment_distance(obj, start, end)


def object_segments_meet(obj, start: np.ndarray, end: np.ndarray) -> np.ndarray:
    r"""Whether segments meet one (closed) object: :math:`\min_s d_O(a + s(b - a)) \le 0`.

    The same answer as ``object_segment_distance(...).distance <= 0``, by cheaper tests where
    there are (orientation tests for a polygon, the slab test for a box).

    Args:
        obj: a ``Polygon``, ``Box``, ``Sphere`` or ``Mesh``.
        start, end: segment ends, shape ``(S, d)`` (trusted).

    Returns:
        Boolean array of shape ``(S,)``.
    """
    if isinstance(obj, Polygon):
        return polygon_segments_meet(obj, start[:, :2], end[:, :2])
    if isinstance(obj, Box):
        return box_segments_meet(obj, start, end)
    return object_segment_distance(obj, start, end).distance <= 0.0


def object_segments_within(obj, start: np.ndarray, end: np.ndarray, radius: float) -> bool:
    r"""Whether some segment comes within ``radius`` (>= 0) of one object:
    :math:`\min_k \min_s d_O(a_k + s(b_k - a_k)) \le \rho`.

    The same answer as ``object_segment_distance(...).distance.min() <= radius``, without the
    deepest points of the segments that meet a polygon (:func:`polygon_segments_within`).

    Args:
        obj: a ``Polygon``, ``Box``, ``Sphere`` or ``Mesh``.
        start, end: segment ends, shape ``(S, d)`` (trusted; d = 3, or 2 for a polygon).
        radius: ρ (trusted, >= 0).
    """
    if isinstance(obj, Polygon):
        return polygon_segments_within(obj, start[:, :2], end[:, :2], radius)
    return bool(object_segment_distance(obj, start, end).distance.min() <= radius)
