"""Exact signed distance between segments and a planar polygon, crossing segments included."""

from __future__ import annotations

import numpy as np

from avoidman.engine.dispatch import polygon_separated
from avoidman.scene.closest import ClosestPoints, scattered, unit_or
from avoidman.scene.envelope import hyperplane_quadratics, point_quadratics, switch_points
from avoidman.scene.polygon import Polygon, closed_segments_meet, next_vertices


def _edges(polygon: Polygon) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Start vertices, edge vectors, their squared lengths and outward unit normals (cached)."""
    cached = polygon.__dict__.get("_segment_edges")
    if cached is None:
        v = polygon.vertices
        edge = next_vertices(v) - v
        length2 = np.einsum("kd,kd->k", edge, edge)
        outward = np.column_stack([edge[:, 1], -edge[:, 0]]) / np.sqrt(length2)[:, None]
        cached = (v, edge, length2, outward)
        polygon.__dict__["_segment_edges"] = cached  # a polygon never changes
    return cached


def polygon_segments_meet(polygon: Polygon, start: np.ndarray, end: np.ndarray) -> np.ndarray:
    r"""Whether closed segments meet the closed polygon: :math:`\min_s d(x(s)) \le 0`.

    A segment meets the polygon iff an end lies in it or the segment meets an edge (the
    orientation test, touching and collinear overlap included).

    Args:
        polygon: the object.
        start, end: segment ends, shape ``(S, 2)`` (trusted).

    Returns:
        Boolean array of shape ``(S,)``.
    """
    inside = polygon._signed_distance_xy(start[:, 0].copy(), start[:, 1].copy()) <= 0.0
    v, edge, _, _ = _edges(polygon)
    cross = closed_segments_meet(start[:, None, :], end[:, None, :], v[None], (v + edge)[None])
    return inside | cross.any(axis=1)


def _feet(polygon: Polygon, points: np.ndarray) -> np.ndarray:
    """The point of every edge nearest to each point, shape ``(P, k, 2)``."""
    v, edge, length2, _ = _edges(polygon)
    rel = points[:, None, :] - v[None]
    t = np.clip(np.einsum("pkd,kd->pk", rel, edge) / length2, 0.0, 1.0)
    return v[None] + t[..., None] * edge[None]


def polygon_nearest_boundary(
    polygon: Polygon, points: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The boundary point nearest to each point, its distance and the index of its edge.

    Args:
        polygon: the object.
        points: shape ``(P, 2)`` (trusted).

    Returns:
        ``(distance (P,), nearest (P, 2), edge (P,))``.
    """
    foot = _feet(polygon, points)
    gap = points[:, None, :] - foot
    d2 = np.einsum("pkd,pkd->pk", gap, gap)
    k = np.argmin(d2, axis=1)
    rows = np.arange(len(points))
    return np.sqrt(d2[rows, k]), foot[rows, k], k


def _separated(polygon: Polygon, a: np.ndarray, b: np.ndarray) -> ClosestPoints:
    """Closest pair of segments and the boundary, assuming they do not cross.

    In the plane, two segments that do not intersect are nearest at an end of one of them: so
    the candidates are the two ends against every edge and every vertex against the segment.
    """
    v, _, _, outward = _edges(polygon)
    e = b - a
    elen2 = np.einsum("sd,sd->s", e, e)
    foot_a, foot_b = _feet(polygon, a), _feet(polygon, b)
    with np.errstate(divide="ignore", invalid="ignore"):
        tv = np.einsum("skd,sd->sk", v[None] - a[:, None, :], e) / elen2[:, None]
    tv = np.clip(np.nan_to_num(tv, nan=0.0, posinf=0.0, neginf=0.0), 0.0, 1.0)
    on_segment = a[:, None, :] + tv[..., None] * e[:, None, :]
    count = len(a)
    k = len(v)
    ends = [np.broadcast_to(x[:, None], (count, k, 2)) for x in (a, b)]
    link = np.concatenate([*ends, on_segment], axis=1)
    obj = np.concatenate([foot_a, foot_b, np.broadcast_to(v[None], (count, k, 2))], axis=1)
    frac = np.concatenate([np.zeros((count, k)), np.ones((count, k)), tv], axis=1)
    gap = link - obj
    d2 = np.einsum("sjd,sjd->sj", gap, gap)
    j = np.argmin(d2, axis=1)
    rows = np.arange(count)
    dist = np.sqrt(d2[rows, j])
    point, target = link[rows, j], obj[rows, j]
    normal = unit_or(point - target, dist, outward[j % k])
    return ClosestPoints(dist, frac[rows, j], point, target, normal, np.zeros(count, np.intp))


def _deepest(polygon: Polygon, a: np.ndarray, b: np.ndarray) -> ClosestPoints:
    """Deepest point of segments in the polygon: the envelope's switch points (envelope.py)."""
    v, _, _, outward = _edges(polygon)
    e = b - a
    line = hyperplane_quadratics(a, e, v, outward)
    corner = point_quadratics(a, e, v)
    s = switch_points(*(np.concatenate(pair, axis=1) for pair in zip(line, corner, strict=True)))
    s = np.where(np.isnan(s), 0.0, s)
    pts = a[:, None, :] + s[..., None] * e[:, None, :]
    d = polygon._signed_distance_xy(pts[..., 0].ravel(), pts[..., 1].ravel()).reshape(s.shape)
    j = np.argmin(d, axis=1)
    rows = np.arange(len(a))
    point = pts[rows, j]
    depth, target, k = polygon_nearest_boundary(polygon, point)
    normal = unit_or(target - point, depth, outward[k])
    return ClosestPoints(d[rows, j], s[rows, j], point, target, normal, np.zeros(len(a), np.intp))


def polygon_segments_within(
    polygon: Polygon, start: np.ndarray, end: np.ndarray, radius: float
) -> bool:
    r"""Whether some segment comes within ``radius`` (>= 0) of the polygon:
    :math:`\min_k \max(D_k, 0) \le \rho`, with :math:`D_k` of :func:`polygon_segment_distance`.

    A segment that meets the polygon does (D ≤ 0 ≤ ρ); one that does not is nearest at an end
    of itself or of an edge (its separated distance is D), so the deepest points of
    :func:`polygon_segment_distance` are never needed.

    Args:
        polygon: the object.
        start, end: segment ends, shape ``(S, 2)`` (trusted).
        radius: ρ (trusted, >= 0).
    """
    result, meet = _separated_and_meet(polygon, start, end)
    return bool(meet.any() or (result.distance <= radius).any())


def _separated_and_meet(
    polygon: Polygon, start: np.ndarray, end: np.ndarray
) -> tuple[ClosestPoints, np.ndarray]:
    """:func:`_separated` and :func:`polygon_segments_meet`, in one compiled kernel where the
    compiled engine is in force."""
    separated = polygon_separated(*_edges(polygon), start, end)  # compiled, or None
    if separated is None:
        return _separated(polygon, start, end), polygon_segments_meet(polygon, start, end)
    *fields, meet = separated
    return ClosestPoints(*fields, np.zeros(len(start), np.intp)), meet


def polygon_segment_distance(polygon: Polygon, start: np.ndarray, end: np.ndarray) -> ClosestPoints:
    r"""Exact signed distance of segments to a polygon (docs/theory.md §10).

    .. math::

        D = \min_{s \in [0, 1]} d_P\big(a + s (b - a)\big)

    A segment that does not meet the polygon is nearest at an end of itself or of an edge (the
    plane has no skew segments). A segment that meets it has its deepest point among its ends
    and the points where the nearest boundary feature (an edge line or a vertex) changes,
    :func:`~avoidman.scene.envelope.switch_points`; the true signed distance is evaluated at each
    candidate. A segment that only touches the boundary has D = 0. On the compiled engine the
    first case and the meeting test run in one kernel
    (:mod:`avoidman.engine.kernels.segment_polygon`, the same candidates and arithmetic:
    ``tests/test_scene_segment_polygon.py`` runs on both engines).

    Args:
        polygon: the object.
        start, end: segment ends, shape ``(S, 2)`` (trusted; a = b is a point).

    Returns:
        :class:`ClosestPoints` with 2-D points and normals, ``object_index`` 0.
    """
    result, meet = _separated_and_meet(polygon, start, end)
    if not meet.any():
        return result
    deep = _deepest(polygon, start[meet], end[meet])
    touch = result[meet]
    # a segment that only grazes the boundary has no candidate inside: its depth is 0, there
    graze = deep.distance > touch.distance
    deep = scattered(deep, graze, touch[graze])
    deep = ClosestPoints(
        np.minimum(deep.distance, 0.0),
        deep.fraction,
        deep.point,
        deep.object_point,
        deep.normal,
        deep.object_index,
    )
    return scattered(result, meet, deep)
