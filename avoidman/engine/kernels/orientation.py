"""The orientation test of planar segments, compiled (``avoidman.scene.polygon``'s)."""

from __future__ import annotations

from numba import njit


@njit(cache=True, nogil=True)
def orient(ax, ay, bx, by, cx, cy):  # pragma: no cover
    """Sign of the turn a → b → c: −1, 0 or 1."""
    value = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    return (value > 0.0) - (value < 0.0)


@njit(cache=True, nogil=True)
def within_box(ax, ay, bx, by, cx, cy):  # pragma: no cover
    """c lies in the bounding box of [a, b]."""
    return min(ax, bx) <= cx <= max(ax, bx) and min(ay, by) <= cy <= max(ay, by)


@njit(cache=True, nogil=True)
def segments_meet(px, py, qx, qy, rx, ry, sx, sy):  # pragma: no cover
    """Whether the closed segments [p, q] and [r, s] meet, touching and collinear overlap
    included (:func:`avoidman.scene.polygon.closed_segments_meet`)."""
    o1, o2 = orient(px, py, qx, qy, rx, ry), orient(px, py, qx, qy, sx, sy)
    o3, o4 = orient(rx, ry, sx, sy, px, py), orient(rx, ry, sx, sy, qx, qy)
    if o1 * o2 < 0 and o3 * o4 < 0:
        return True
    return (
        (o1 == 0 and within_box(px, py, qx, qy, rx, ry))
        or (o2 == 0 and within_box(px, py, qx, qy, sx, sy))
        or (o3 == 0 and within_box(rx, ry, sx, sy, px, py))
        or (o4 == 0 and within_box(rx, ry, sx, sy, qx, qy))
    )
