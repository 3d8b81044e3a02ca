"""The result of a distance query: signed distance, the closest points and the unit normal."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ClosestPoints:
    r"""Signed distance of segments (or points) to working objects, batched (docs/theory.md §10).

    For the segment :math:`x(s) = a + s (b - a)`, :math:`s \in [0, 1]` (a point when a = b),
    and an object with point signed distance :math:`d_O` (negative inside),

    .. math::

        D = \min_{s \in [0, 1]} d_O\big(x(s)\big) - \rho, \qquad
        s^* = \arg\min_s d_O\big(x(s)\big), \qquad n = \nabla d_O\big(x(s^*)\big),

    with :math:`\rho` the capsule radius (0 for a bare segment). Outside (D > 0) it is the
    Euclidean distance between the segment and the object, :math:`x(s^*)` and the object point
    are the closest pair and :math:`n` points from the object towards the segment; when the
    segment enters the object, D is minus the depth of its deepest point, the object point is
    the boundary point nearest to it and :math:`n` points out of the object from there. Moving
    the segment point along n increases the distance at unit rate: with J the Jacobian of the
    link point :math:`x(s^*)`, :math:`\dot D = n^\top J \dot q` (a one-sided derivative where the
    closest feature is not unique).

    Attributes:
        distance: D, shape ``(...)``; +inf where the scene has no object.
        fraction: :math:`s^*`, shape ``(...)``.
        point: :math:`x(s^*)`, the point of the segment, shape ``(..., dim)``.
        object_point: the point of the object's surface, shape ``(..., dim)``.
        normal: the unit normal n, shape ``(..., dim)`` (zero z for a planar scene).
        object_index: index of the nearest object in the scene, shape ``(...)``; -1 where there
            is none.
    """

    distance: np.ndarray
    fraction: np.ndarray
    point: np.ndarray
    object_point: np.ndarray
    normal: np.ndarray
    object_index: np.ndarray

    def __repr__(self) -> str:
        d = np.asarray(self.distance)
        if d.size == 0:
            return f"ClosestPoints(shape={d.shape})"
        return (
            f"ClosestPoints(shape={d.shape}, min_distance={float(d.min()):.6g}, "
            f"penetrating={int(np.count_nonzero(d <= 0.0))})"
        )

    def __getitem__(self, index) -> ClosestPoints:
        """The results at ``index`` of the leading axes (numpy indexing)."""
        return ClosestPoints(
            self.distance[index],
            self.fraction[index],
            self.point[index],
            self.object_point[index],
            self.normal[index],
            self.object_index[index],
        )

    def reshape(self, shape: tuple[int, ...]) -> ClosestPoints:
        """The results with leading axes ``shape``."""
        dim = self.point.shape[-1]
        return ClosestPoints(
            self.distance.reshape(shape),
            self.fraction.reshape(shape),
            self.point.reshape(*shape, dim),
            self.object_point.reshape(*shape, dim),
            self.normal.reshape(*shape, dim),
            self.object_index.reshape(shape),
        )


def empty_closest(count: int, dim: int) -> ClosestPoints:
    """``count`` results for no object at all: distance +inf, zero normals, index -1."""
    return ClosestPoints(
        np.full(count, np.inf),
        np.zeros(count),
        np.zeros((count, dim)),
        np.zeros((count, dim)),
        np.zeros((count, dim)),
        np.full(count, -1, dtype=np.intp),
    )


def unit_or(vector: np.ndarray, length: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """Rows of ``vector / length``, or of ``fallback`` where the length is (numerically) zero."""
    ok = length > 1e-15
    safe = np.where(ok, length, 1.0)[:, None]
    return np.where(ok[:, None], vector / safe, fallback)


def scattered(base: ClosestPoints, mask: np.ndarray, values: ClosestPoints) -> ClosestPoints:
    """``base`` with the entries where ``mask`` holds replaced by ``values`` (in order)."""
    fields = []
    for old, new in zip(_fields(base), _fields(values), strict=True):
        out = np.array(old)
        out[mask] = new
        fields.append(out)
    return ClosestPoints(*fields)


def _fields(result: ClosestPoints) -> tuple[np.ndarray, ...]:
    return (
        result.distance,
        result.fraction,
        result.point,
        result.object_point,
        result.normal,
        result.object_index,
    )


def nearer(best: ClosestPoints, other: ClosestPoints, index: int) -> ClosestPoints:
    """Entry by entry the nearer of ``best`` and ``other`` (the results of object ``index``)."""
    take = other.distance < best.distance
    pick = take[:, None]
    return ClosestPoints(
        np.where(take, other.distance, best.distance),
        np.where(take, other.fraction, best.fraction),
        np.where(pick, other.point, best.point),
        np.where(pick, other.object_point, best.object_point),
        np.where(pick, other.normal, best.normal),
        np.where(take, index, best.object_index),
    )
