"""Cells of a planar distribution map, compiled end to end: IK, kinematics, ¹E and U."""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .chain import CHUNK
from .first import amsi_scratch
from .lanes import LANES, amsi_lanes, lanes_scratch
from .potential import links_between, potential_one


@njit(cache=True, nogil=True)
def cell(free, lengths, relative, branch, chain):  # pragma: no cover
    """Points of one cell's arm (n + 1, 2) relative to the base; returns whether it reaches.

    The first n − 2 links by ``p_k = p_{k−1} + l_k (cos θ_k, sin θ_k)``, θ_k = q_1 + … + q_k,
    the last two by the closed-form IK of ``planar_last_tip`` (docs/theory.md §5), with the same
    operations in the same order as the numpy engine.
    """
    n = lengths.shape[0]
    k = n - 2
    chain[0, 0] = 0.0
    chain[0, 1] = 0.0
    theta = free[0]
    for j in range(k):
        if j:
            theta = theta + free[j]
        x = lengths[j] * math.cos(theta)
        y = lengths[j] * math.sin(theta)
        if j:
            x += chain[j, 0]
            y += chain[j, 1]
        chain[j + 1, 0] = x
        chain[j + 1, 1] = y
    l_a, l_b = lengths[n - 2], lengths[n - 1]
    sx, sy = chain[k, 0], chain[k, 1]
    d0, d1 = relative[0] - sx, relative[1] - sy
    distance2 = d0 * d0 + d1 * d1
    cos_b = (distance2 - l_a**2 - l_b**2) / (2.0 * l_a * l_b)
    ok = abs(cos_b) <= 1.0
    cos_b = min(max(cos_b, -1.0), 1.0)
    sin_b = branch * math.sqrt(1.0 - cos_b * cos_b)
    distance = math.sqrt(distance2)
    if distance > 0:
        scale = 1.0 / (distance * distance)
        along, across = (l_a + l_b * cos_b) * scale, (l_b * sin_b) * scale
        chain[n - 1, 0] = sx + l_a * (along * d0 + across * d1)
        chain[n - 1, 1] = sy + l_a * (along * d1 - across * d0)
    else:
        chain[n - 1, 0] = sx + l_a
        chain[n - 1, 1] = sy
    chain[n, 0] = relative[0]
    chain[n, 1] = relative[1]
    return ok


@njit(cache=True, nogil=True)
def planar_jacobians(chain, jacobians):  # pragma: no cover
    """J_i[:, k] = ẑ × (p_i − p_{k−1}) for k ≤ i, else 0 (docs/theory.md §2), (n, 2, n)."""
    n = chain.shape[0] - 1
    for i in range(1, n + 1):
        for k in range(n):
            if k < i:
                jacobians[i - 1, 0, k] = -(chain[i, 1] - chain[k, 1])
                jacobians[i - 1, 1, k] = chain[i, 0] - chain[k, 0]
            else:
                jacobians[i - 1, 0, k] = 0.0
                jacobians[i - 1, 1, k] = 0.0


@njit(cache=True, nogil=True)
def map_rows(
    lo,
    hi,
    grid,
    lengths,
    relative,
    branch,
    base,
    rtol,
    coefficients,
    weights,
    factor,
    strict,
    scene,
    ke,
    ku,
    values,
    energy,
    potential,
    ok,
):  # pragma: no cover
    """Cells lo..hi − 1 of ``grid`` (C, n − 2): reachability, ¹E, U (the sample sum and the
    links' collision term, as :func:`~avoidman.engine.kernels.potential.potential_rows`) and
    k_e ¹E + k_u U; ¹E of up to :data:`~.lanes.LANES` cells side by side
    (:func:`~.lanes.amsi_lanes`, bit for bit :func:`~.first.amsi_one`).

    ``scene`` is the tuple (t, kinds, bounds, starts, data, boundaries, table, margin) of a
    packed scene with at least one object, or has no objects for ¹E alone (U = 0).
    """
    n = lengths.shape[0]
    lanes = max(1, min(LANES, hi - lo))
    chains = np.empty((lanes, n + 1, 2))
    jacobians = np.empty((n, 2, n))
    lane_jacobians = np.empty((n, 2, n, lanes))
    lane_energy = np.empty(lanes)
    tips = np.empty((n + 1, 3))
    scratch = amsi_scratch(n, 2)
    lanes_work = lanes_scratch(n, 2, lanes)
    ks = lanes_work[2]
    t, kinds, bounds, starts, data, boundaries, table, margin = scene
    points = n * t.shape[0]
    work = np.empty((5, points))
    winding = np.empty(points, dtype=np.int64)
    for start in range(lo, hi, lanes):
        count = min(lanes, hi - start)
        for lane in range(lanes):  # each cell's arm and Jacobians, then ¹E side by side
            ks[lane] = -1
            if lane < count:
                c = start + lane
                ok[c] = cell(grid[c], lengths, relative, branch, chains[lane])
                if ok[c]:
                    ks[lane] = 0
                    planar_jacobians(chains[lane], jacobians)
            for i in range(n):
                for a in range(2):
                    for d in range(n):
                        lane_jacobians[i, a, d, lane] = jacobians[i, a, d] if ks[lane] == 0 else 0.0
        amsi_lanes(
            lane_jacobians, ks, rtol, coefficients, weights, factor, strict, lane_energy, scratch,
            lanes_work,
        )  # fmt: skip
        for lane in range(count):
            c = start + lane
            if not ok[c]:
                continue
            e = lane_energy[lane]
            u = 0.0
            if kinds.shape[0]:
                chain = chains[lane]
                for p in range(n + 1):
                    tips[p, 0] = chain[p, 0] + base[0]
                    tips[p, 1] = chain[p, 1] + base[1]
                    tips[p, 2] = base[2]
                u = potential_one(
                    tips, t, kinds, bounds, starts, data, boundaries, table, margin, work, winding
                )
                hits = links_between(tips, t.shape[0], work[3], kinds, bounds, starts, data)
                if hits:
                    u += table[0] * hits
            energy[c] = e
            potential[c] = u
            values[c] = ke * e + ku * u


@njit(cache=True, nogil=True, parallel=True)
def map_parallel(
    grid,
    lengths,
    relative,
    branch,
    base,
    rtol,
    coefficients,
    weights,
    factor,
    strict,
    scene,
    ke,
    ku,
    values,
    energy,
    potential,
    ok,
):  # pragma: no cover
    """:func:`map_rows` in chunks of :data:`CHUNK` cells over numba's threads."""
    count = grid.shape[0]
    for c in prange((count + CHUNK - 1) // CHUNK):
        map_rows(
            c * CHUNK,
            min(count, (c + 1) * CHUNK),
            grid,
            lengths,
            relative,
            branch,
            base,
            rtol,
            coefficients,
            weights,
            factor,
            strict,
            scene,
            ke,
            ku,
            values,
            energy,
            potential,
            ok,
        )
