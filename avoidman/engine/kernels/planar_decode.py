"""Closed-form decoding of planar GA genes with tips and Jacobians, compiled per row."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .planar_map import planar_jacobians


@njit(cache=True, nogil=True)
def _wrap(angle):  # pragma: no cover
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True, nogil=True)
def decode_rows(
    lo, hi, genes, targets, lengths, base, branch, q, ok, tips, jacobians
):  # pragma: no cover
    """Rows lo..hi − 1: free joints ``genes``, the last two joints in closed form (docs/theory.md
    §5), and the tips (n + 1, 3) and Jacobians (n, 2, n) of the decoded arm.

    .. math::

        p_k = \\sum_{j \\le k} l_j e^{\\mathrm i \\theta_j},\\qquad
        \\cos q_b = \\frac{|d|^2 - l_a^2 - l_b^2}{2 l_a l_b},\\qquad
        \\text{elbow} = p_{n-2} + l_a\\, d\\, \\bar w / |d|^2,\\quad w = l_a + l_b e^{\\mathrm i q_b}

    with d = target − p_{n−2}: the arithmetic of ``Parametrization._planar_solve``.
    """
    n = lengths.shape[0]
    free = n - 2
    l_a, l_b = lengths[n - 2], lengths[n - 1]
    chain = np.empty((n + 1, 2))
    for b in range(lo, hi):
        chain[0, 0] = 0.0
        chain[0, 1] = 0.0
        theta = 0.0
        x = y = 0.0
        for j in range(free):
            theta = genes[b, j] if j == 0 else theta + genes[b, j]
            x += lengths[j] * math.cos(theta)
            y += lengths[j] * math.sin(theta)
            chain[j + 1, 0] = x
            chain[j + 1, 1] = y
            q[b, j] = genes[b, j]
        gx, gy = targets[b, 0] - base[0], targets[b, 1] - base[1]
        dx, dy = gx - x, gy - y
        distance2 = dx * dx + dy * dy
        cos_b = (distance2 - l_a * l_a - l_b * l_b) / (2.0 * l_a * l_b)
        ok[b] = abs(cos_b) <= 1.0
        cos_b = min(max(cos_b, -1.0), 1.0)
        sin_b = branch * math.sqrt(1.0 - cos_b * cos_b)
        wr, wi = l_a + l_b * cos_b, -(l_b * sin_b)  # w̄
        if distance2 > 0:
            ux = (dx * wr - dy * wi) / distance2
            uy = (dx * wi + dy * wr) / distance2
        else:
            ux, uy = 1.0, 0.0
        chain[n - 1, 0] = x + l_a * ux
        chain[n - 1, 1] = y + l_a * uy
        chain[n, 0] = gx
        chain[n, 1] = gy
        q[b, free] = _wrap(math.atan2(uy, ux) - theta)
        q[b, free + 1] = _wrap(math.atan2(sin_b, cos_b))
        planar_jacobians(chain, jacobians[b])
        for p in range(n + 1):
            tips[b, p, 0] = chain[p, 0] + base[0]
            tips[b, p, 1] = chain[p, 1] + base[1]
            tips[b, p, 2] = base[2]
