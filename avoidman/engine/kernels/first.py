"""The first avoidance analysis of one configuration and of batches, compiled."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .chain import forward_one
from .jacobi import jacobi_rows
from .views import c_view

#: Flags of a configuration's EE Jacobian: singular (σ_min ≤ τ) and near-singular; and of a
#: configuration with a NaN or infinite joint value (nothing else of its row is written).
SINGULAR, NEAR_SINGULAR, NOT_FINITE = 1, 2, 3


@njit(cache=True, nogil=True)
def ee_decomposition(ee, rtol, near_ratio, ee_sigma, u, rows, norms):  # pragma: no cover
    """Jacobi SVD of J_n (m, n) into ``rows = diag(σ) Vᵀ``; returns (τ, flags) of
    :func:`rank_rule`."""
    m, n = ee.shape
    for a in range(m):
        for b in range(n):
            rows[a, b] = ee[a, b]
    jacobi_rows(rows, n, u, ee_sigma, norms)
    return rank_rule(ee_sigma, n, rtol, near_ratio)


@njit(cache=True, nogil=True)
def rank_rule(ee_sigma, n, rtol, near_ratio):  # pragma: no cover
    """(τ, flags) of the singular values σ (m,) of J_n (m, n), sorted descending.

    .. math::

        \\tau = \\mathrm{rtol} \\cdot \\max(m, n) \\cdot \\sigma_1(J_n)

    (docs/theory.md §2). ``flags`` is :data:`SINGULAR` where σ_m ≤ τ, :data:`NEAR_SINGULAR`
    where σ_m < ``near_ratio`` · σ_1, else 0.
    """
    m = ee_sigma.shape[0]
    tolerance = rtol * max(m, n) * ee_sigma[0]
    smallest = ee_sigma[m - 1]
    flags = 0
    if smallest <= tolerance:
        flags = SINGULAR
    elif smallest < near_ratio * ee_sigma[0]:
        flags = NEAR_SINGULAR
    return tolerance, flags


@njit(cache=True, nogil=True)
def projector_from_rows(rows, ee_sigma, tolerance, projector):  # pragma: no cover
    """L_n = I − Σ_{σ_j > τ} v_j v_jᵀ with v_j = (diag(σ) Vᵀ)_j / σ_j (docs/theory.md §3)."""
    m, n = rows.shape
    for a in range(n):
        for b in range(n):
            projector[a, b] = 1.0 if a == b else 0.0
    for j in range(m):
        if ee_sigma[j] > tolerance:
            inverse2 = 1.0 / (ee_sigma[j] * ee_sigma[j])
            for a in range(n):
                va = rows[j, a] * inverse2
                for b in range(n):
                    projector[a, b] -= va * rows[j, b]


@njit(cache=True, nogil=True)
def null_basis(rows, ee_sigma, tolerance, basis, reflectors, betas):  # pragma: no cover
    """An orthonormal basis N of the range of L_n in ``basis[:, :k]`` (n, n); returns k.

    .. math::

        L_n = N N^\\top,\\qquad N = H_1 \\cdots H_r \\begin{bmatrix} 0 \\\\ I_{n-r} \\end{bmatrix}

    with H_j the Householder reflections of the QR factorisation of the kept right singular
    vectors [v_1 … v_r] of J_n (σ_j > τ), k = n − r. Since Nᵀ has orthonormal rows,
    ¹M_i = J_i N Nᵀ has the singular values and left singular vectors of the m × k matrix J_i N
    (docs/theory.md §3): the kernels decompose that smaller matrix.
    """
    m, n = rows.shape
    r = 0
    for j in range(m):
        if ee_sigma[j] > tolerance:
            inverse = 1.0 / ee_sigma[j]
            for a in range(n):
                reflectors[a, r] = rows[j, a] * inverse
            r += 1
    for j in range(r):
        norm = 0.0
        for a in range(j, n):
            norm += reflectors[a, j] * reflectors[a, j]
        norm = math.sqrt(norm)
        alpha = -norm if reflectors[j, j] >= 0.0 else norm
        reflectors[j, j] -= alpha
        length2 = 0.0
        for a in range(j, n):
            length2 += reflectors[a, j] * reflectors[a, j]
        beta = 2.0 / length2 if length2 > 0.0 else 0.0
        betas[j] = beta
        for c in range(j + 1, r):
            dot = 0.0
            for a in range(j, n):
                dot += reflectors[a, j] * reflectors[a, c]
            dot *= beta
            for a in range(j, n):
                reflectors[a, c] -= dot * reflectors[a, j]
    k = n - r
    for c in range(k):
        for a in range(n):
            basis[a, c] = 1.0 if a == r + c else 0.0
        for j in range(r - 1, -1, -1):
            dot = 0.0
            for a in range(j, n):
                dot += reflectors[a, j] * basis[a, c]
            dot *= betas[j]
            for a in range(j, n):
                basis[a, c] -= dot * reflectors[a, j]
    return k


@njit(cache=True, nogil=True)
def link_ellipsoid(jacobian, basis, k, tolerance, u, sigma, work, norms):  # pragma: no cover
    """Semi-axes σ (m,) with zeros at or below τ, axes U (m, m) and rank of ¹M_i = J_i N Nᵀ.

    The Jacobi SVD runs on J_i N (m, k) (see :func:`null_basis`). A matrix with ‖¹M_i‖_F ≤ τ has
    rank 0 for certain (σ_max ≤ ‖M‖_F) and is not decomposed: U = I.
    """
    m, n = jacobian.shape
    used = 0  # columns past the joint that carries the tip are zero
    for d in range(n):
        for a in range(m):
            if jacobian[a, d] != 0.0:
                used = d + 1
    frobenius = 0.0
    for a in range(m):
        for c in range(k):
            total = 0.0
            for d in range(used):
                total += jacobian[a, d] * basis[d, c]
            work[a, c] = total
            frobenius += total * total
    if not math.sqrt(frobenius) > tolerance:
        for a in range(m):
            sigma[a] = 0.0
            for b in range(m):
                u[a, b] = 1.0 if a == b else 0.0
        return 0
    jacobi_rows(work, k, u, sigma, norms)
    rank = 0
    for a in range(m):
        if sigma[a] > tolerance:
            rank += 1
        else:
            sigma[a] = 0.0
    return rank


@njit(cache=True, nogil=True)
def measure(sigma, rank, coefficients, strict):  # pragma: no cover
    """V = c_r σ_1 ⋯ σ_r (strict: c_m σ_1 ⋯ σ_m), docs/theory.md §4."""
    m = sigma.shape[0]
    if strict:
        value = coefficients[m]
        for a in range(m):
            value *= sigma[a]
        return value
    if rank == 0:
        return 0.0
    value = coefficients[rank]
    for a in range(rank):
        value *= sigma[a]
    return value


@njit(cache=True, nogil=True)
def analysis_scratch(n, m):  # pragma: no cover
    """Work arrays of the stages of :func:`analyze_rows` for n joints and m task rows: (chain
    scratch, U, work, norms, basis, reflectors, betas)."""
    return (
        np.empty((n + 2, 18)),
        np.empty((m, m)),
        np.empty((m, n)),
        np.empty(m),
        np.empty((n, n)),
        np.empty((n, m)),
        np.empty(m),
    )


@njit(cache=True, nogil=True)
def finite_or_flagged(b, configurations, flags):  # pragma: no cover
    """Whether every joint value of configuration b is finite; where one is NaN or infinite,
    the row is flagged :data:`NOT_FINITE` (and nothing else of it is to be written)."""
    for j in range(configurations.shape[1]):
        if not math.isfinite(configurations[b, j]):
            flags[b] = NOT_FINITE
            return False
    return True


@njit(cache=True, nogil=True)
def forward_stage(
    b, configurations, joints, parent, offset, rows, tips, jacobians, flags, chain_scratch
):  # pragma: no cover
    """Tips and Jacobians of configuration b; False where :func:`finite_or_flagged` is."""
    if not finite_or_flagged(b, configurations, flags):
        return False
    forward_one(
        configurations[b], joints, parent, offset, rows, tips[b], jacobians[b], chain_scratch
    )
    return True


@njit(cache=True, nogil=True)
def null_space_stage(
    b, work, tol, parent, jacobians, matrices, projector, sigma, axes, rank, volume, ee_sigma,
    scratch,
):  # pragma: no cover  # fmt: skip
    """L_n, ¹M_i = J_i L_n of every link, and the null basis N of configuration b in
    ``scratch[4][:, :k]`` from its decomposed J_n (``work`` = diag(σ) Vᵀ, ``ee_sigma[b]``, τ);
    link n's ellipsoid ("none" by definition) is written too. Returns k."""
    n = jacobians.shape[1]
    m = jacobians.shape[2]
    basis, reflectors, betas = scratch[4], scratch[5], scratch[6]
    J = jacobians[b]
    P = projector[b]
    projector_from_rows(work, ee_sigma[b], tol, P)
    k = null_basis(work, ee_sigma[b], tol, basis, reflectors, betas)
    for i in range(n):
        used = min(parent[i] + 1, n)
        for a in range(m):
            for c in range(n):
                total = 0.0
                for d in range(used):
                    total += J[i, a, d] * P[d, c]
                matrices[b, i, a, c] = total
    for a in range(m):
        sigma[b, n - 1, a] = 0.0
        for c in range(m):
            axes[b, n - 1, a, c] = 1.0 if a == c else 0.0
    rank[b, n - 1] = 0
    volume[b, n - 1] = 0.0
    return k


@njit(cache=True, nogil=True)
def analyze_rows(
    lo,
    hi,
    configurations,
    joints,
    parent,
    offset,
    rows,
    rtol,
    near_ratio,
    coefficients,
    tips,
    jacobians,
    matrices,
    projector,
    sigma,
    axes,
    rank,
    volume,
    ee_sigma,
    tolerance,
    flags,
):  # pragma: no cover
    """Forward kinematics and the whole first analysis of configurations lo..hi − 1.

    .. math::

        {}^1M_i = J_i L_n,\\qquad
        {}^1M_i = U_i \\operatorname{diag}(\\sigma_i) V_i^\\top,\\qquad
        V_i = c_r \\prod_{j \\le r} \\sigma_{ij}

    (docs/theory.md §3, §4), one configuration at a time (batches of at least
    :data:`~.lanes.FEWEST` go through :func:`~.lanes.analyze_rows`). ¹M_n = J_n L_n is stored
    but not decomposed (its ellipsoid is "none" by definition). A configuration with a
    non-finite joint value is flagged :data:`NOT_FINITE` and skipped.
    """
    scratch = analysis_scratch(configurations.shape[1], rows.shape[0])
    for b in range(lo, hi):
        analyze_configuration(
            b, configurations, joints, parent, offset, rows, rtol, near_ratio, coefficients,
            tips, jacobians, matrices, projector, sigma, axes, rank, volume, ee_sigma,
            tolerance, flags, scratch,
        )  # fmt: skip


@njit(cache=True, nogil=True)
def analyze_configuration(
    b, configurations, joints, parent, offset, rows, rtol, near_ratio, coefficients, tips,
    jacobians, matrices, projector, sigma, axes, rank, volume, ee_sigma, tolerance, flags,
    scratch,
):  # pragma: no cover  # fmt: skip
    """The first analysis of configuration b (see :func:`analyze_rows`), in the work arrays
    ``scratch`` of :func:`analysis_scratch`."""
    if not forward_stage(
        b, configurations, joints, parent, offset, rows, tips, jacobians, flags, scratch[0]
    ):
        return
    n = configurations.shape[1]
    u, work, norms, basis = scratch[1], scratch[2], scratch[3], scratch[4]
    tol, flags[b] = ee_decomposition(
        jacobians[b, n - 1], rtol, near_ratio, ee_sigma[b], u, work, norms
    )
    tolerance[b] = tol
    k = null_space_stage(
        b, work, tol, parent, jacobians, matrices, projector, sigma, axes, rank, volume,
        ee_sigma, scratch,
    )  # fmt: skip
    J = jacobians[b]
    for i in range(n - 1):
        rank[b, i] = link_ellipsoid(J[i], basis, k, tol, axes[b, i], sigma[b, i], work, norms)
        volume[b, i] = measure(sigma[b, i], rank[b, i], coefficients, False)


@njit(cache=True, nogil=True)
def analyze_one(q, rtol, near_ratio, floats, ints):  # pragma: no cover
    """The first analysis of one configuration q (n,) (:func:`analyze_configuration`) with
    everything it reads and writes in two flat buffers, so that a call passes five arguments.

    ``ints`` starts with m, then the offsets of the pieces of ``floats``, then the chain's
    ``parent`` and ``rows``, the output ``rank`` and ``flags``; ``floats`` holds, in this
    order: the chain's joints, offsets and unit-ball volumes, the work arrays of
    :func:`analysis_scratch`, the outputs ``tips`` … ``tolerance`` of :func:`analyze_rows` for
    one configuration, and the configuration row (q is copied there). The layout is
    ``avoidman.engine.calls.SINGLE_FLOATS`` (built there, checked by the tests). Returns the
    configuration's flag.
    """
    n = q.shape[0]
    m = ints[0]
    at = ints[1 : 2 + SINGLE_PIECES]
    joints = c_view(floats, at[0], (n, 16))
    offset = c_view(floats, at[1], (n, 3))
    coefficients = floats[at[2] : at[3]]
    scratch = (
        c_view(floats, at[3], (n + 2, 18)),
        c_view(floats, at[4], (m, m)),
        c_view(floats, at[5], (m, n)),
        floats[at[6] : at[7]],
        c_view(floats, at[7], (n, n)),
        c_view(floats, at[8], (n, m)),
        floats[at[9] : at[10]],
    )
    tips = c_view(floats, at[10], (1, n + 1, 3))
    jacobians = c_view(floats, at[11], (1, n, m, n))
    matrices = c_view(floats, at[12], (1, n, m, n))
    projector = c_view(floats, at[13], (1, n, n))
    sigma = c_view(floats, at[14], (1, n, m))
    axes = c_view(floats, at[15], (1, n, m, m))
    volume = c_view(floats, at[16], (1, n))
    ee_sigma = c_view(floats, at[17], (1, m))
    tolerance = floats[at[18] : at[19]]
    configuration = c_view(floats, at[19], (1, n))
    rest = 2 + SINGLE_PIECES
    parent = ints[rest : rest + n]
    rows = ints[rest + n : rest + n + m]
    rank = c_view(ints, rest + n + m, (1, n))
    flags = ints[rest + 2 * n + m : rest + 2 * n + m + 1]
    for j in range(n):
        configuration[0, j] = q[j]
    analyze_configuration(
        0, configuration, joints, parent, offset, rows, rtol, near_ratio, coefficients, tips,
        jacobians, matrices, projector, sigma, axes, rank, volume, ee_sigma, tolerance, flags,
        scratch,
    )  # fmt: skip
    return flags[0]


#: Pieces of :func:`analyze_one`'s float buffer.
SINGLE_PIECES = 20


@njit(cache=True, nogil=True)
def amsi_one(jacobians, rtol, coefficients, weights, factor, strict, scratch):  # pragma: no cover
    """¹E = Σ_{i<n} a_i V_i (docs/theory.md §4) of one Jacobian stack (n, m, n), singular values
    scaled by ``factor``; only the singular values are formed (no axes kept).

    ``scratch``: the tuple of :func:`amsi_scratch`.
    """
    n = jacobians.shape[0]
    m = jacobians.shape[1]
    ee_sigma, u, work, norms, basis, reflectors, betas, sigma = scratch
    tol, _ = ee_decomposition(jacobians[n - 1], rtol, 0.0, ee_sigma, u, work, norms)
    k = null_basis(work, ee_sigma, tol, basis, reflectors, betas)
    total = 0.0
    for i in range(n - 1):
        if weights[i] == 0.0:
            continue
        rank = link_ellipsoid(jacobians[i], basis, k, tol, u, sigma, work, norms)
        for a in range(m):
            sigma[a] *= factor
        total += weights[i] * measure(sigma, rank, coefficients, strict)
    return total


@njit(cache=True, nogil=True)
def amsi_scratch(n, m):  # pragma: no cover
    """Work arrays of :func:`amsi_one` for n joints and m task rows: σ(J_n), those of
    :func:`analysis_scratch` but the chain's, and the link's σ."""
    _, u, work, norms, basis, reflectors, betas = analysis_scratch(n, m)
    return (np.empty(m), u, work, norms, basis, reflectors, betas, np.empty(m))


@njit(cache=True, nogil=True)
def amsi_rows(
    lo, hi, jacobians, rtol, coefficients, weights, factor, strict, energy
):  # pragma: no cover
    """:func:`amsi_one` of the Jacobian stacks lo..hi − 1 of (B, n, m, n)."""
    scratch = amsi_scratch(jacobians.shape[1], jacobians.shape[2])
    for b in range(lo, hi):
        energy[b] = amsi_one(jacobians[b], rtol, coefficients, weights, factor, strict, scratch)
