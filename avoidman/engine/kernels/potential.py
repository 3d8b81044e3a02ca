"""The potential U of arm shapes over the sample points of their links, compiled."""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .chain import CHUNK

#: Object kinds of a packed scene.
POLYGON, BOX, SPHERE = 0, 1, 2


@njit(cache=True, nogil=True)
def _polygon(x, y, edges, lo, hi):  # pragma: no cover
    """Signed distance to a polygon: min over edges of the clamped projection, negative where the
    winding number (Sunday's crossing rule) is non-zero. ``edges`` rows: a_x, a_y, e_x, e_y,
    e_x/‖e‖², e_y/‖e‖², b_y."""
    best = np.inf
    for k in range(edges.shape[0]):
        ax, ay, ex, ey, fx, fy = (
            edges[k, 0],
            edges[k, 1],
            edges[k, 2],
            edges[k, 3],
            edges[k, 4],
            edges[k, 5],
        )
        dx = x - ax
        dy = y - ay
        t = dx * fx + dy * fy
        t = min(max(t, 0.0), 1.0)
        dx -= t * ex
        dy -= t * ey
        value = dx * dx + dy * dy
        if value < best:
            best = value
    d = math.sqrt(best)
    if x >= lo[0] and x <= hi[0] and y >= lo[1] and y <= hi[1]:
        winding = 0
        for k in range(edges.shape[0]):
            ax, ay, ex, ey, by = edges[k, 0], edges[k, 1], edges[k, 2], edges[k, 3], edges[k, 6]
            left = ex * (y - ay) - ey * (x - ax)
            if ay <= by:
                if ay <= y and y < by and left > 0.0:
                    winding += 1
            elif by <= y and y < ay and left < 0.0:
                winding -= 1
        if winding != 0:
            d = -d
    return d


@njit(cache=True, nogil=True)
def _box(x, y, z, p):  # pragma: no cover
    """Signed distance to a box; ``p``: centre (3), rotation (9, row-major), half-extents (3)."""
    dx, dy, dz = x - p[0], y - p[1], z - p[2]
    outside = 0.0
    largest = -np.inf
    for j in range(3):
        value = abs(dx * p[3 + j] + dy * p[6 + j] + dz * p[9 + j]) - p[12 + j]
        if value > 0.0:
            outside += value * value
        if value > largest:
            largest = value
    return math.sqrt(outside) + min(largest, 0.0)


@njit(cache=True, nogil=True)
def scene_distance(x, y, z, kinds, bounds, starts, data, reach):  # pragma: no cover
    """Signed distance to the nearest object whose bounding box widened by ``reach`` holds the
    point (+inf where none does: every layer there has a = 0)."""
    best = np.inf
    for o in range(kinds.shape[0]):
        lo, hi = bounds[o, 0], bounds[o, 1]
        if x < lo[0] - reach or x > hi[0] + reach or y < lo[1] - reach or y > hi[1] + reach:
            continue
        if z < lo[2] - reach or z > hi[2] + reach:
            continue
        part = data[starts[o] : starts[o + 1]]
        if kinds[o] == POLYGON:
            d = _polygon(x, y, part.reshape((-1, 7)), lo, hi)
        elif kinds[o] == BOX:
            d = _box(x, y, z, part)
        else:
            d = math.sqrt((x - part[0]) ** 2 + (y - part[1]) ** 2 + (z - part[2]) ** 2) - part[3]
        if d < best:
            best = d
    return best


@njit(cache=True, nogil=True)
def potential_one(
    tips, t, kinds, bounds, starts, data, boundaries, table, reach
):  # pragma: no cover
    """U = Σ_i Σ_j a(d(s_ij)) of one arm shape (docs/theory.md §4).

    .. math::

        s_{ij} = (1 - t_j) r_{i-1} + t_j r_i,\\qquad
        a(d) = v_k \\text{ for } d \\in u_k,\\ 0 \\text{ beyond the outer shell}
    """
    total = 0.0
    layers = boundaries.shape[0]
    for i in range(tips.shape[0] - 1):
        for j in range(t.shape[0]):
            w1 = t[j]
            w0 = 1.0 - w1
            x = w0 * tips[i, 0] + w1 * tips[i + 1, 0]
            y = w0 * tips[i, 1] + w1 * tips[i + 1, 1]
            z = w0 * tips[i, 2] + w1 * tips[i + 1, 2]
            d = scene_distance(x, y, z, kinds, bounds, starts, data, reach)
            index = 0
            for k in range(layers):
                if d > boundaries[k]:
                    index += 1
            total += table[index]
    return total


@njit(cache=True, nogil=True)
def potential_rows(
    lo, hi, tips, t, kinds, bounds, starts, data, boundaries, table, reach, out
):  # pragma: no cover
    """:func:`potential_one` of the shapes lo..hi − 1 of ``tips`` (B, n + 1, 3)."""
    for b in range(lo, hi):
        out[b] = potential_one(tips[b], t, kinds, bounds, starts, data, boundaries, table, reach)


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
