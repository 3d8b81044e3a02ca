"""The potential U of arm shapes over the sample points of their links, compiled."""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .chain import CHUNK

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
def potential_rows(
    lo, hi, tips, t, kinds, bounds, starts, data, boundaries, table, reach, out
):  # pragma: no cover
    """:func:`potential_one` of the shapes lo..hi − 1 of ``tips`` (B, n + 1, 3)."""
    points = (tips.shape[1] - 1) * t.shape[0]
    work = np.empty((5, points))
    winding = np.empty(points, dtype=np.int64)
    for b in range(lo, hi):
        out[b] = potential_one(
            tips[b], t, kinds, bounds, starts, data, boundaries, table, reach, work, winding
        )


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
