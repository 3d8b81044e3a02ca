"""The distance of planar segments to a polygon they do not cross, and whether they meet it."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .orientation import segments_meet


@njit(cache=True, nogil=True)
def separated_rows(
    vertices, edges, length2, outward, a, b, distance, fraction, point, target, normal, meet
):  # pragma: no cover
    r"""Per segment [a, b]: the closest pair with the polygon's boundary, assuming they do not
    cross, and whether the closed segment meets the closed polygon.

    The compiled form of ``avoidman.scene.segment_polygon._separated`` and
    ``polygon_segments_meet`` (docs/theory.md §10), with the same candidates in the same order
    (each end against every edge, then every vertex against the segment; the first smallest
    wins) and the same arithmetic: in the plane two segments that do not intersect are nearest
    at an end of one of them. ``meet[s]``: a lies in the polygon (winding number, Sunday's
    rule, or on its boundary) or the segment meets an edge.

    Args:
        vertices, edges, length2, outward: (k, 2), (k, 2), (k,), (k, 2) the polygon's vertices
            v_j, edge vectors e_j = v_{j+1} − v_j, their squared lengths and outward normals.
        a, b: (S, 2) the segments' ends.
        distance, fraction: (S,) out: the distance and the segment's fraction s*.
        point, target, normal: (S, 2) out: the segment's point, the boundary's, and the unit
            normal (point − target)/distance (the edge's outward normal at zero distance).
        meet: (S,) out, booleans.
    """
    k = vertices.shape[0]
    for s in range(a.shape[0]):
        ax, ay, bx, by = a[s, 0], a[s, 1], b[s, 0], b[s, 1]
        ex, ey = bx - ax, by - ay
        elen2 = ex * ex + ey * ey
        best = np.inf
        j_best = 0
        frac = 0.0
        px = py = tx = ty = 0.0
        winding = 0
        on_boundary = False
        crossing = False
        # each end of the segment against the foot of every edge (ends a, then b)
        for end in range(2):
            cx, cy = (ax, ay) if end == 0 else (bx, by)
            for j in range(k):
                vx, vy = vertices[j, 0], vertices[j, 1]
                gx, gy = edges[j, 0], edges[j, 1]
                t = min(max(((cx - vx) * gx + (cy - vy) * gy) / length2[j], 0.0), 1.0)
                fx, fy = vx + t * gx, vy + t * gy
                dx, dy = cx - fx, cy - fy
                d2 = dx * dx + dy * dy
                if d2 < best:
                    best, j_best, frac = d2, j, float(end)
                    px, py, tx, ty = cx, cy, fx, fy
                if end == 0:
                    on_boundary |= d2 == 0.0
        # every vertex against the segment
        for j in range(k):
            vx, vy = vertices[j, 0], vertices[j, 1]
            tv = ((vx - ax) * ex + (vy - ay) * ey) / elen2 if elen2 > 0.0 else 0.0
            if not math.isfinite(tv):
                tv = 0.0
            tv = min(max(tv, 0.0), 1.0)
            ox, oy = ax + tv * ex, ay + tv * ey
            dx, dy = ox - vx, oy - vy
            d2 = dx * dx + dy * dy
            if d2 < best:
                best, j_best, frac = d2, j, tv
                px, py, tx, ty = ox, oy, vx, vy
            # the winding number about a and the crossing of edge j (v_j, v_j + e_j)
            wx, wy = vx + edges[j, 0], vy + edges[j, 1]
            left = edges[j, 0] * (ay - vy) - edges[j, 1] * (ax - vx)
            if vy <= wy:
                if vy <= ay < wy and left > 0.0:
                    winding += 1
            elif wy <= ay < vy and left < 0.0:
                winding -= 1
            if not crossing:
                crossing = segments_meet(ax, ay, bx, by, vx, vy, wx, wy)
        dist = math.sqrt(best)
        distance[s] = dist
        fraction[s] = frac
        point[s, 0], point[s, 1] = px, py
        target[s, 0], target[s, 1] = tx, ty
        if dist > 1e-15:
            normal[s, 0], normal[s, 1] = (px - tx) / dist, (py - ty) / dist
        else:
            normal[s, 0], normal[s, 1] = outward[j_best, 0], outward[j_best, 1]
        meet[s] = winding != 0 or on_boundary or crossing
