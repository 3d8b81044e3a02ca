"""The potential U of arm shapes over the sample points of their links, compiled."""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .chain import CHUNK
from .orientation import segments_meet

#: Object kinds of a packed scene.
POLYGON, BOX, SPHERE = 0, 1, 2


@njit(cache=True, nogil=True)
def _polygon(x, y, count, edges, lo, hi, best, winding, d):  # pragma: no cover
    """d ← min(d, signed distance to a polygon) for the first ``count`` points (x, y).

    The distance is the minimum over edges of the clamped projection, negative where the winding
    number (Sunday's crossing rule) is non-zero; ``edges`` rows: a_x, a_y, e_x, e_y, e_x/‖e‖²,
    e_y/‖e‖², b_y. Loops run over the points innermost, so they vectorize.
    """
    for p in range(count):
        best[p] = np.inf
        winding[p] = 0
    for k in range(edges.shape[0]):
        ax, ay, ex, ey = edges[k, 0], edges[k, 1], edges[k, 2], edges[k, 3]
        fx, fy, by = edges[k, 4], edges[k, 5], edges[k, 6]
        for p in range(count):
            dx = x[p] - ax
            dy = y[p] - ay
            t = min(max(dx * fx + dy * fy, 0.0), 1.0)
            dx -= t * ex
            dy -= t * ey
            best[p] = min(best[p], dx * dx + dy * dy)
        upward = ay <= by
        for p in range(count):
            left = ex * (y[p] - ay) - ey * (x[p] - ax)
            if upward:
                winding[p] += (ay <= y[p]) & (y[p] < by) & (left > 0.0)
            else:
                winding[p] -= (by <= y[p]) & (y[p] < ay) & (left < 0.0)
    for p in range(count):
        value = math.sqrt(best[p])
        boxed = x[p] >= lo[0] and x[p] <= hi[0] and y[p] >= lo[1] and y[p] <= hi[1]
        if boxed and winding[p] != 0:
            value = -value
        d[p] = min(d[p], value)


@njit(cache=True, nogil=True)
def _box(x, y, z, count, q, d):  # pragma: no cover
    """d ← min(d, signed distance to a box); ``q``: centre, rotation (row-major), half-extents."""
    for p in range(count):
        dx, dy, dz = x[p] - q[0], y[p] - q[1], z[p] - q[2]
        outside = 0.0
        largest = -np.inf
        for j in range(3):
            value = abs(dx * q[3 + j] + dy * q[6 + j] + dz * q[9 + j]) - q[12 + j]
            outside += max(value, 0.0) ** 2
            largest = max(largest, value)
        d[p] = min(d[p], math.sqrt(outside) + min(largest, 0.0))


@njit(cache=True, nogil=True)
def _sphere(x, y, z, count, q, d):  # pragma: no cover
    """d ← min(d, ‖x − c‖ − r)."""
    for p in range(count):
        value = math.sqrt((x[p] - q[0]) ** 2 + (y[p] - q[1]) ** 2 + (z[p] - q[2]) ** 2) - q[3]
        d[p] = min(d[p], value)


@njit(cache=True, nogil=True)
def potential_one(
    tips, t, kinds, bounds, starts, data, boundaries, table, reach, work, winding
):  # pragma: no cover
    """U = Σ_i Σ_j a(d(s_ij)) of one arm shape (docs/theory.md §4).

    .. math::

        s_{ij} = (1 - t_j) r_{i-1} + t_j r_i,\\qquad
        a(d) = v_k \\text{ for } d \\in u_k,\\ 0 \\text{ beyond the outer shell}

    An object whose bounding box widened by ``reach`` holds none of the points is skipped (every
    point has a = 0 from it). ``work`` (5, P) and ``winding`` (P,) are scratch, P = n N.
    """
    links, count = tips.shape[0] - 1, t.shape[0]
    total = links * count
    x, y, z, d, best = work[0], work[1], work[2], work[3], work[4]
    for i in range(links):
        for j in range(count):
            w1 = t[j]
            w0 = 1.0 - w1
            p = i * count + j
            x[p] = w0 * tips[i, 0] + w1 * tips[i + 1, 0]
            y[p] = w0 * tips[i, 1] + w1 * tips[i + 1, 1]
            z[p] = w0 * tips[i, 2] + w1 * tips[i + 1, 2]
            d[p] = np.inf
    for o in range(kinds.shape[0]):
        lo, hi = bounds[o, 0], bounds[o, 1]
        near = False
        for p in range(total):
            inside = x[p] >= lo[0] - reach and x[p] <= hi[0] + reach
            inside = inside and y[p] >= lo[1] - reach and y[p] <= hi[1] + reach
            if inside and z[p] >= lo[2] - reach and z[p] <= hi[2] + reach:
                near = True
                break
        if not near:
            continue
        part = data[starts[o] : starts[o + 1]]
        if kinds[o] == POLYGON:
            _polygon(x, y, total, part.reshape((-1, 7)), lo, hi, best, winding, d)
        elif kinds[o] == BOX:
            _box(x, y, z, total, part, d)
        else:
            _sphere(x, y, z, total, part, d)
    value = 0.0
    for p in range(total):
        index = 0
        for k in range(boundaries.shape[0]):
            index += d[p] > boundaries[k]
        value += table[index]
    return value


@njit(cache=True, nogil=True)
def _meets_polygon_edges(px, py, qx, qy, edges):  # pragma: no cover
    """Whether the closed segment [p, q] meets an edge of the polygon (touching and collinear
    overlap count), by the orientation test of :func:`avoidman.scene.polygon.closed_segments_meet`."""
    for k in range(edges.shape[0]):
        rx, ry = edges[k, 0], edges[k, 1]
        if segments_meet(px, py, qx, qy, rx, ry, rx + edges[k, 2], ry + edges[k, 3]):
            return True
    return False


@njit(cache=True, nogil=True)
def _meets_box(a, b, q):  # pragma: no cover
    """Whether the closed segment [a, b] meets the closed box (the slab test in box
    coordinates, as ``box_segments_meet``)."""
    t_in, t_out = 0.0, 1.0
    for j in range(3):
        u0 = (a[0] - q[0]) * q[3 + j] + (a[1] - q[1]) * q[6 + j] + (a[2] - q[2]) * q[9 + j]
        du = (b[0] - a[0]) * q[3 + j] + (b[1] - a[1]) * q[6 + j] + (b[2] - a[2]) * q[9 + j]
        half = q[12 + j]
        if du == 0.0:
            if abs(u0) > half:
                return False
            continue
        t1, t2 = (-half - u0) / du, (half - u0) / du
        t_in = max(t_in, min(t1, t2))
        t_out = min(t_out, max(t1, t2))
    return t_in <= t_out


@njit(cache=True, nogil=True)
def _meets_sphere(a, b, q):  # pragma: no cover
    """Whether the closed segment [a, b] meets the ball: ‖a + s* e − c‖ − r ≤ 0 at the clipped
    parameter s* of the point nearest the centre (as ``sphere_segment_distance``)."""
    e0, e1, e2 = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    length2 = e0 * e0 + e1 * e1 + e2 * e2
    s = 0.0
    if length2 > 0.0:
        s = ((q[0] - a[0]) * e0 + (q[1] - a[1]) * e1 + (q[2] - a[2]) * e2) / length2
        if not math.isfinite(s):
            s = 0.0
    s = min(max(s, 0.0), 1.0)
    r0, r1, r2 = a[0] + s * e0 - q[0], a[1] + s * e1 - q[1], a[2] + s * e2 - q[2]
    return math.sqrt(r0 * r0 + r1 * r1 + r2 * r2) - q[3] <= 0.0


@njit(cache=True, nogil=True)
def links_between(tips, count, d, kinds, bounds, starts, data):  # pragma: no cover
    """How many links meet an object while none of their ``count`` sample points (signed
    distances ``d``, link by link) is inside one: the links of the potential's collision term
    (:meth:`avoidman.scene.Scene.link_collision_term`, docs/theory.md §9).

    The ends are sample points (t = 0 and 1), so such a link meets a polygon only across an
    edge; objects whose bounding box misses the link's are not tested.
    """
    hits = 0
    for i in range(tips.shape[0] - 1):
        inside = False
        for j in range(count):
            if d[i * count + j] <= 0.0:
                inside = True
                break
        if inside:
            continue
        a, b = tips[i], tips[i + 1]
        for o in range(kinds.shape[0]):
            lo, hi = bounds[o, 0], bounds[o, 1]
            overlap = True
            for k in range(3):
                if max(a[k], b[k]) < lo[k] or min(a[k], b[k]) > hi[k]:
                    overlap = False
            if not overlap:
                continue
            part = data[starts[o] : starts[o + 1]]
            if kinds[o] == POLYGON:
                met = _meets_polygon_edges(a[0], a[1], b[0], b[1], part.reshape((-1, 7)))
            elif kinds[o] == BOX:
                met = _meets_box(a, b, part)
            else:
                met = _meets_sphere(a, b, part)
            if met:
                hits += 1
                break
    return hits


@njit(cache=True, nogil=True)
def potential_rows(
    lo, hi, tips, t, kinds, bounds, starts, data, boundaries, table, reach, out
):  # pragma: no cover
    """U of the shapes lo..hi − 1 of ``tips`` (B, n + 1, 3): the sample sum of
    :func:`potential_one` plus v_0 (``table[0]``) for each link of :func:`links_between`."""
    points = (tips.shape[1] - 1) * t.shape[0]
    work = np.empty((5, points))
    winding = np.empty(points, dtype=np.int64)
    for b in range(lo, hi):
        value = potential_one(
            tips[b], t, kinds, bounds, starts, data, boundaries, table, reach, work, winding
        )
        hits = links_between(tips[b], t.shape[0], work[3], kinds, bounds, starts, data)
        out[b] = value + table[0] * hits if hits else value


@njit(cache=True, nogil=True, parallel=True)
def potential_parallel(
    tips, t, kinds, bounds, starts, data, boundaries, table, reach, out
):  # pragma: no cover
    """:func:`potential_rows` in chunks over numba's threads."""
    count = tips.shape[0]
    for c in prange((count + CHUNK - 1) // CHUNK):
        potential_rows(
            c * CHUNK,
            min(count, (c + 1) * CHUNK),
            tips,
            t,
            kinds,
            bounds,
            starts,
            data,
            boundaries,
            table,
            reach,
            out,
        )
