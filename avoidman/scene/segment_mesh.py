"""Exact signed distance between segments and a closed triangle mesh, through coal."""

from __future__ import annotations

import coal
import numpy as np

from avoidman.scene.closest import ClosestPoints, unit_or
from avoidman.scene.envelope import (
    axis_quadratics,
    hyperplane_quadratics,
    point_quadratics,
    switch_points,
)
from avoidman.scene.shapes import Mesh

#: GJK tolerance of the coal queries (m): far below any clearance the loop reports.
GJK_TOLERANCE = 1e-12


def _segment_geometry(a: np.ndarray, b: np.ndarray) -> tuple[coal.Capsule, coal.Transform3s]:
    """The segment [a, b] as a coal capsule of radius 0 (its axis is the capsule's z axis)."""
    e = b - a
    length = float(np.linalg.norm(e))
    z = e / length if length > 0.0 else np.array([0.0, 0.0, 1.0])
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    rotation = np.column_stack([x, np.cross(z, x), z])
    return coal.Capsule(0.0, length), coal.Transform3s(rotation, 0.5 * (a + b))


class _Query:
    """One coal distance query between the mesh and segments or points, reused per segment."""

    def __init__(self, mesh: Mesh) -> None:
        self.model, self.placement = mesh.to_coal()
        self.request = coal.DistanceRequest()
        self.request.gjk_tolerance = GJK_TOLERANCE
        self.result = coal.DistanceResult()

    def segment(self, a: np.ndarray, b: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """coal's distance (<= 0 where the segment crosses the surface), mesh point, segment point."""
        geometry, transform = _segment_geometry(a, b)
        self.result.clear()
        d = coal.distance(
            self.model, self.placement, geometry, transform, self.request, self.result
        )
        return (
            float(d),
            self.result.getNearestPoint1().copy(),
            self.result.getNearestPoint2().copy(),
        )


def mesh_segment_distance(mesh: Mesh, start: np.ndarray, end: np.ndarray) -> ClosestPoints:
    r"""Exact signed distance of segments to a closed mesh (docs/theory.md §10).

    .. math::

        D = \min_{s \in [0, 1]} d_M\big(a + s (b - a)\big)

    coal's distance between the mesh (``coal.BVHModelOBBRSS``) and the segment (a
    ``coal.Capsule`` of radius 0) is the separation of a segment outside the solid; coal sees
    the mesh as a triangle soup, so a segment that crosses the surface (coal's distance <= 0) or
    lies inside it (its start has winding number > 1/2) is measured by its deepest point
    instead: among its ends and the switch points of the face planes, edge lines and vertices
    of the triangles near it (:func:`~avoidman.scene.envelope.switch_points`). The distance to
    the surface is 1-Lipschitz along the segment, so it never exceeds
    :math:`\rho = (f(a) + f(b) + \|b - a\|)/2` there, and a triangle farther than
    :math:`\rho` from the segment's bounding box cannot be nearest to any of its points.

    Args:
        mesh: the object.
        start, end: segment ends, shape ``(S, 3)`` (trusted; a = b is a point).

    Returns:
        :class:`ClosestPoints`, ``object_index`` 0.
    """
    query = _Query(mesh)
    count = len(start)
    distance, fraction = np.empty(count), np.empty(count)
    point, target, normal = (np.empty((count, 3)) for _ in range(3))
    inside_start = mesh.winding_number(start) > 0.5
    for k in range(count):
        a, b = start[k], end[k]
        d, on_mesh, on_segment = query.segment(a, b)
        if d > 0.0 and not inside_start[k]:
            s = _fraction(a, b, on_segment)
            distance[k], fraction[k] = d, s
            point[k], target[k] = a + s * (b - a), on_mesh
            normal[k] = (point[k] - on_mesh) / d
        else:
            deep = _deepest(mesh, query, a, b)
            if deep is None:  # the segment only touches the surface: D = 0 where coal says
                deep = (
                    0.0,
                    _fraction(a, b, on_segment),
                    on_segment,
                    on_mesh,
                    _face_normal(mesh, on_segment),
                )
            distance[k], fraction[k], point[k], target[k], normal[k] = deep
    return ClosestPoints(distance, fraction, point, target, normal, np.zeros(count, np.intp))


def _fraction(a: np.ndarray, b: np.ndarray, x: np.ndarray) -> float:
    """The parameter s in [0, 1] of the point of [a, b] nearest to x."""
    e = b - a
    elen2 = float(e @ e)
    return float(np.clip((x - a) @ e / elen2, 0.0, 1.0)) if elen2 > 0.0 else 0.0


def _face_normal(mesh: Mesh, x: np.ndarray, corners: np.ndarray | None = None) -> np.ndarray:
    """Outward unit normal of the face (of ``corners``, default all) whose plane is nearest x."""
    corners = mesh.vertices[mesh.triangles] if corners is None else corners
    face = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    length = np.linalg.norm(face, axis=1)
    ok = length > 0.0
    unit = face[ok] / length[ok, None]
    gap = np.abs(np.einsum("td,td->t", x - corners[ok, 0], unit))
    return unit[int(np.argmin(gap))]


def _deepest(mesh: Mesh, query: _Query, a: np.ndarray, b: np.ndarray):
    """Deepest point of a segment that enters the mesh (docstring of mesh_segment_distance);
    ``None`` when no candidate lies inside (the segment only touches the surface)."""
    e = b - a
    ends = mesh.signed_distance(np.stack([a, b]))
    reach = 0.5 * (float(np.abs(ends).sum()) + float(np.linalg.norm(e)))
    lo = np.minimum(a, b) - reach
    hi = np.maximum(a, b) + reach
    vertices = mesh.vertices
    tri = mesh.triangles
    corners = vertices[tri]
    keep = np.all(corners.max(axis=1) >= lo, axis=1) & np.all(corners.min(axis=1) <= hi, axis=1)
    tri = tri[keep]
    corners = corners[keep]
    face = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    face_length = np.linalg.norm(face, axis=1)
    planes = face_length > 0.0
    face_normal = face[planes] / face_length[planes, None]
    edges = np.unique(np.sort(tri[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0)
    direction = vertices[edges[:, 1]] - vertices[edges[:, 0]]
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    corner = vertices[np.unique(tri)]
    a1, e1 = a[None], e[None]
    parts = [
        hyperplane_quadratics(a1, e1, corners[planes, 0], face_normal),
        axis_quadratics(a1, e1, vertices[edges[:, 0]], direction),
        point_quadratics(a1, e1, corner),
    ]
    coefficients = [np.concatenate([p[i] for p in parts], axis=1) for i in range(3)]
    s = switch_points(*coefficients)[0]
    s = s[~np.isnan(s)]
    pts = a + s[:, None] * e
    d = mesh.signed_distance(pts)
    j = int(np.argmin(d))
    if d[j] > 0.0:
        return None
    x = pts[j]
    _, on_mesh, _ = query.segment(x, x)
    gap = on_mesh - x  # from the deepest point to the nearest surface point: out of the solid
    fallback = _face_normal(mesh, x, corners)  # the deepest point is on the surface itself
    n = unit_or(gap[None], np.array([np.linalg.norm(gap)]), fallback[None])[0]
    return float(d[j]), float(s[j]), x, on_mesh, n
