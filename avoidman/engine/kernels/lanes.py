"""The first analysis of up to :data:`LANES` configurations at once, lane-last, compiled.

The scalar kernels (:mod:`.first`, :mod:`.jacobi`) decompose one small matrix at a time: the
3 × 7 J_n and 3 × 4 matrices J_i N of a 7-joint arm leave a core's vector units mostly idle.
Here the same arithmetic runs on up to :data:`LANES` configurations side by side, every
array's last axis the lane, so that the compiler turns each inner loop into vector
instructions over the lanes. Branches become selections: a pair
that the scalar one-sided Jacobi skips (already orthogonal) gets the rotation c = 1, s = 0 here,
which leaves its rows, its columns of U and its norms exactly as they were; a sweep loop runs
until no lane rotates, and a lane that stopped rotating finds the same pairs orthogonal in every
further sweep. So every output of :func:`analyze_rows` is that of the one-at-a-time
:func:`~.first.analyze_rows`, bit for bit (the tests check it).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .chain import CHUNK
from .chain_lanes import forward_lanes, forward_scratch
from .first import (
    amsi_scratch,
    analysis_scratch,
    finite_or_flagged,
    measure,
    null_basis,
    null_space_stage,
    rank_rule,
)
from .jacobi import EPS, MAX_SWEEPS

#: Most configurations decomposed side by side: a chunk of the threaded drivers. Every inner
#: loop runs over the lanes; 64 of them (8 AVX-512 or 16 AVX2 vectors) amortise each loop's
#: set-up, where 8 lanes measured 2× slower per matrix (a 3 × 4 Jacobi SVD: 206 against 103 ns;
#: 360 ns one at a time).
LANES = CHUNK

#: Fewest configurations that :func:`analyze_rows` takes faster than the one-at-a-time kernel.
FEWEST = 8


@njit(cache=True, nogil=True)
def lanes_scratch(n, m, lanes):  # pragma: no cover
    """Work arrays of :func:`jacobi_lanes`, :func:`analyze_rows` and :func:`amsi_lanes`: (norms,
    γ, c, s, swapped) for the Jacobi, then per lane the null basis, k, the link's J_i, J_i N, U,
    σ, ‖J_i N‖²_F and τ."""
    return (
        (
            np.empty((m, lanes)),
            np.empty(lanes),
            np.empty(lanes),
            np.empty(lanes),
            np.empty(lanes, np.bool_),
        ),
        np.zeros((n, n, lanes)),
        np.zeros(lanes, np.int64),
        np.zeros((m, n, lanes)),
        np.zeros((m, n, lanes)),
        np.empty((m, m, lanes)),
        np.empty((m, lanes)),
        np.empty(lanes),
        np.empty(lanes),
    )


@njit(cache=True, nogil=True, error_model="numpy")
def _pair_rotation(gamma, norms, p, q, cosine, sine):  # pragma: no cover
    """The rotation (c, s) of rows p, q in every lane, their norms α, β updated in place;
    (1, 0) and unchanged norms where the pair is already orthogonal. Returns how many lanes
    rotate. One loop of plain arithmetic and selections over a run-time number of lanes: it
    compiles to vector instructions (square roots and divisions included), where the time goes."""
    rotated = 0
    for lane in range(gamma.shape[0]):
        g, a, b = gamma[lane], norms[p, lane], norms[q, lane]
        active = abs(g) > EPS * math.sqrt(abs(a * b))
        zeta = (b - a) / (2.0 * g)
        far = 0.5 / zeta
        near = 1.0 / (zeta + math.copysign(math.sqrt(1.0 + zeta * zeta), zeta))
        t = far if abs(zeta) >= 1e150 else near
        c_ = 1.0 / math.sqrt(1.0 + t * t)
        cosine[lane] = c_ if active else 1.0
        sine[lane] = c_ * t if active else 0.0
        t = t * g if active else 0.0
        norms[p, lane] = a - t
        norms[q, lane] = b + t
        rotated += active
    return rotated


@njit(cache=True, nogil=True, error_model="numpy")
def jacobi_lanes(rows, k, u, sigma, scratch, sort_rows):  # pragma: no cover
    """:func:`~.jacobi.jacobi_rows` of the matrices rows[:, :k, l] (m, k) of every lane l.

    .. math::

        \\zeta = \\frac{\\beta - \\alpha}{2\\gamma},\\quad
        t = \\frac{\\operatorname{sign}\\zeta}{|\\zeta| + \\sqrt{1 + \\zeta^2}},\\quad
        (c, s) = \\begin{cases} (1/\\sqrt{1+t^2},\\ c\\,t) &
        |\\gamma| > \\epsilon\\sqrt{\\alpha\\beta} \\\\ (1, 0) & \\text{otherwise} \\end{cases}

    (docs/theory.md §3), then the same descending sort, one column of U negated per swap.
    ``rows`` (m, k, L) is left holding diag(σ) Vᵀ, sorted with the same negations where
    ``sort_rows`` (J_n's decomposition needs V; the link ellipsoids need only σ and U); ``u``
    (m, m, L) and ``sigma`` (m, L) receive U and σ; ``scratch`` is the first item of
    :func:`lanes_scratch`.
    """
    norms, gamma, cosine, sine, swapped = scratch
    m = rows.shape[0]
    lanes = rows.shape[2]
    for p in range(m):
        for q in range(m):
            for lane in range(lanes):
                u[p, q, lane] = 1.0 if p == q else 0.0
    for _ in range(MAX_SWEEPS):
        for p in range(m):
            for lane in range(lanes):
                norms[p, lane] = 0.0
            for c in range(k):
                for lane in range(lanes):
                    norms[p, lane] += rows[p, c, lane] * rows[p, c, lane]
        rotated = 0
        for p in range(m - 1):
            for q in range(p + 1, m):
                for lane in range(lanes):
                    gamma[lane] = 0.0
                for c in range(k):
                    for lane in range(lanes):
                        gamma[lane] += rows[p, c, lane] * rows[q, c, lane]
                rotated += _pair_rotation(gamma, norms, p, q, cosine, sine)
                for c in range(k):
                    for lane in range(lanes):
                        rp, rq = rows[p, c, lane], rows[q, c, lane]
                        rows[p, c, lane] = cosine[lane] * rp - sine[lane] * rq
                        rows[q, c, lane] = sine[lane] * rp + cosine[lane] * rq
                for c in range(m):
                    for lane in range(lanes):
                        up, uq = u[c, p, lane], u[c, q, lane]
                        u[c, p, lane] = cosine[lane] * up - sine[lane] * uq
                        u[c, q, lane] = sine[lane] * up + cosine[lane] * uq
        if rotated == 0:
            break
    for p in range(m):
        for lane in range(lanes):
            sigma[p, lane] = 0.0
        for c in range(k):
            for lane in range(lanes):
                sigma[p, lane] += rows[p, c, lane] * rows[p, c, lane]
        for lane in range(lanes):
            sigma[p, lane] = math.sqrt(sigma[p, lane])
    for _ in range(m - 1):
        for j in range(m - 1):
            for lane in range(lanes):
                a, b = sigma[j, lane], sigma[j + 1, lane]
                swap = a < b
                swapped[lane] = swap
                sigma[j, lane] = b if swap else a
                sigma[j + 1, lane] = a if swap else b
            for c in range(m):
                for lane in range(lanes):
                    a, b = u[c, j, lane], u[c, j + 1, lane]
                    u[c, j, lane] = b if swapped[lane] else a
                    u[c, j + 1, lane] = -a if swapped[lane] else b
            if sort_rows:
                for c in range(k):
                    for lane in range(lanes):
                        a, b = rows[j, c, lane], rows[j + 1, c, lane]
                        rows[j, c, lane] = b if swapped[lane] else a
                        rows[j + 1, c, lane] = -a if swapped[lane] else b


@njit(cache=True, nogil=True)
def ee_lanes(lane_jacobians, ks, product, u, singular, jacobi):  # pragma: no cover
    """J_n of the lanes whose ``ks`` is 0 (the others: zeros) decomposed side by side into
    ``product`` (m, n, L) = diag(σ) Vᵀ sorted, ``singular`` (m, L) = σ."""
    n, m = lane_jacobians.shape[0], lane_jacobians.shape[1]
    lanes = lane_jacobians.shape[3]
    for a in range(m):
        for c in range(n):
            for lane in range(lanes):
                product[a, c, lane] = lane_jacobians[n - 1, a, c, lane] if ks[lane] == 0 else 0.0
    jacobi_lanes(product, n, u, singular, jacobi, True)


@njit(cache=True, nogil=True)
def keep_basis(lane, k, basis, bases):  # pragma: no cover
    """Lane ``lane`` of ``bases`` (n, n, L): the first k columns of ``basis``, zeros after."""
    n = basis.shape[0]
    for d in range(n):
        for c in range(n):
            bases[d, c, lane] = basis[d, c] if c < k else 0.0


@njit(cache=True, nogil=True)
def link_lanes(
    lane_jacobians, i, used, ks, bases, widest, link, product, u, singular, frobenius, jacobi
):  # pragma: no cover
    """W_i = J_i N of every lane (columns d < ``used`` of J_i; N padded with zero columns to
    ``widest``) decomposed side by side: σ in ``singular``, U in ``u``, ‖W_i‖²_F in
    ``frobenius``. The padding adds zeros to every sum of the algorithm: it changes no bit."""
    m = lane_jacobians.shape[1]
    lanes = lane_jacobians.shape[3]
    for a in range(m):
        for d in range(used):
            for lane in range(lanes):
                link[a, d, lane] = lane_jacobians[i, a, d, lane] if ks[lane] >= 0 else 0.0
    for lane in range(lanes):
        frobenius[lane] = 0.0
    for a in range(m):
        for c in range(widest):
            for lane in range(lanes):
                product[a, c, lane] = 0.0
            for d in range(used):
                for lane in range(lanes):
                    product[a, c, lane] += link[a, d, lane] * bases[d, c, lane]
            for lane in range(lanes):
                frobenius[lane] += product[a, c, lane] * product[a, c, lane]
    jacobi_lanes(product, widest, u, singular, jacobi, False)


@njit(cache=True, nogil=True)
def link_semi_axes(lane, tol, singular, frobenius, sigma):  # pragma: no cover
    """The rank rule of :func:`~.first.link_ellipsoid` on lane ``lane``: σ (m,) into
    ``sigma`` with zeros at or below τ (all zeros where ‖W_i‖_F ≤ τ); returns the rank and
    whether W_i was decomposed."""
    decomposed = math.sqrt(frobenius[lane]) > tol
    found = 0
    for a in range(sigma.shape[0]):
        value = singular[a, lane] if decomposed else 0.0
        if value > tol:
            found += 1
        else:
            value = 0.0
        sigma[a] = value
    return found, decomposed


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
    """:func:`~.first.analyze_rows` of configurations lo..hi − 1, up to :data:`LANES` at a time.

    Forward kinematics (:func:`~.chain_lanes.forward_lanes`) and the decompositions of the
    lanes' J_n (:func:`jacobi_lanes`) run side by side; the projector, ¹M_i
    and the null basis N are formed one at a time (:func:`~.first.null_space_stage`); then,
    link by link, W_i = J_i N of every lane is formed and decomposed side by side, padded with
    zero columns to the largest k of the lanes (zeros add nothing to any sum of the algorithm,
    so the padding changes no bit). As in :func:`~.first.link_ellipsoid`, a link with
    ‖W_i‖_F ≤ τ has rank 0 and U = I.
    """
    n = configurations.shape[1]
    m = rows.shape[0]
    scratch = analysis_scratch(n, m)
    _, _, work, _, basis, _, _ = scratch
    lanes = max(1, min(LANES, hi - lo))
    jacobi, bases, ks, link, product, u, singular, frobenius, _ = lanes_scratch(n, m, lanes)
    chain = forward_scratch(n, lanes)
    q = np.empty((n, lanes))
    lane_tips = np.empty((n + 1, 3, lanes))
    lane_jacobians = np.empty((n, m, n, lanes))
    for start in range(lo, hi, lanes):
        count = min(lanes, hi - start)
        for lane in range(lanes):
            b = start + lane
            valid = lane < count and finite_or_flagged(b, configurations, flags)
            ks[lane] = 0 if valid else -1
            for j in range(n):
                q[j, lane] = configurations[b, j] if ks[lane] == 0 else 0.0
        forward_lanes(q, joints, parent, offset, rows, lane_tips, lane_jacobians, chain)
        for lane in range(lanes):
            if ks[lane] == 0:
                b = start + lane
                for i in range(n + 1):
                    for a in range(3):
                        tips[b, i, a] = lane_tips[i, a, lane]
                for i in range(n):
                    for a in range(m):
                        for d in range(n):
                            jacobians[b, i, a, d] = lane_jacobians[i, a, d, lane]
        ee_lanes(lane_jacobians, ks, product, u, singular, jacobi)
        widest = np.int64(0)  # not the literal 0: one compilation of the callees
        for lane in range(lanes):
            b = start + lane
            if ks[lane] == 0:
                for a in range(m):
                    ee_sigma[b, a] = singular[a, lane]
                    for c in range(n):
                        work[a, c] = product[a, c, lane]
                tol, flags[b] = rank_rule(ee_sigma[b], n, rtol, near_ratio)
                tolerance[b] = tol
                ks[lane] = null_space_stage(
                    b, work, tol, parent, jacobians, matrices, projector, sigma, axes, rank,
                    volume, ee_sigma, scratch,
                )  # fmt: skip
            keep_basis(lane, ks[lane], basis, bases)
            widest = max(widest, ks[lane])
        for i in range(n - 1):
            used = min(parent[i] + 1, n)
            link_lanes(
                lane_jacobians, i, used, ks, bases, widest, link, product, u, singular, frobenius,
                jacobi,
            )  # fmt: skip
            for lane in range(count):
                b = start + lane
                if ks[lane] < 0:
                    continue
                found, decomposed = link_semi_axes(
                    lane, tolerance[b], singular, frobenius, sigma[b, i]
                )
                for a in range(m):
                    for c in range(m):
                        identity = 1.0 if a == c else 0.0
                        axes[b, i, a, c] = u[a, c, lane] if decomposed else identity
                rank[b, i] = found
                volume[b, i] = measure(sigma[b, i], found, coefficients, False)


@njit(cache=True, nogil=True, parallel=True)
def analyze_parallel(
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
    """:func:`analyze_rows` in chunks of :data:`~.chain.CHUNK` configurations over numba's
    threads."""
    count = configurations.shape[0]
    for c in prange((count + CHUNK - 1) // CHUNK):
        analyze_rows(
            c * CHUNK,
            min(count, (c + 1) * CHUNK),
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
        )


@njit(cache=True, nogil=True)
def amsi_lanes(
    lane_jacobians, ks, rtol, coefficients, weights, factor, strict, energy, scratch, lanes_work
):  # pragma: no cover
    """¹E = Σ_{i<n} a_i V_i (docs/theory.md §4) of the Jacobian stacks (n, m, n, L) of the lanes
    whose ``ks`` is 0, into ``energy`` (L,), as :func:`~.first.amsi_one` bit for bit.

    ``scratch``: :func:`~.first.amsi_scratch`; ``lanes_work``: :func:`lanes_scratch`.
    """
    n, m = lane_jacobians.shape[0], lane_jacobians.shape[1]
    lanes = lane_jacobians.shape[3]
    ee_sigma, _, work, _, basis, reflectors, betas, sigma = scratch
    jacobi, bases, _, link, product, u, singular, frobenius, kept = lanes_work
    ee_lanes(lane_jacobians, ks, product, u, singular, jacobi)
    widest = np.int64(0)  # not the literal 0: one compilation of the callees
    for lane in range(lanes):
        energy[lane] = 0.0
        if ks[lane] == 0:
            for a in range(m):
                ee_sigma[a] = singular[a, lane]
                for c in range(n):
                    work[a, c] = product[a, c, lane]
            kept[lane], _ = rank_rule(ee_sigma, n, rtol, 0.0)
            ks[lane] = null_basis(work, ee_sigma, kept[lane], basis, reflectors, betas)
        keep_basis(lane, ks[lane], basis, bases)
        widest = max(widest, ks[lane])
    for i in range(n - 1):
        if weights[i] == 0.0:
            continue
        link_lanes(
            lane_jacobians, i, n, ks, bases, widest, link, product, u, singular, frobenius, jacobi
        )
        for lane in range(lanes):
            if ks[lane] < 0:
                continue
            rank, _ = link_semi_axes(lane, kept[lane], singular, frobenius, sigma)
            for a in range(m):
                sigma[a] *= factor
            energy[lane] += weights[i] * measure(sigma, rank, coefficients, strict)


@njit(cache=True, nogil=True)
def amsi_rows(
    lo, hi, jacobians, rtol, coefficients, weights, factor, strict, energy
):  # pragma: no cover
    """:func:`~.first.amsi_rows` of the Jacobian stacks lo..hi − 1 of (B, n, m, n), up to
    :data:`LANES` side by side (:func:`amsi_lanes`)."""
    n, m = jacobians.shape[1], jacobians.shape[2]
    lanes = max(1, min(LANES, hi - lo))
    scratch = amsi_scratch(n, m)
    lanes_work = lanes_scratch(n, m, lanes)
    ks = lanes_work[2]
    lane_jacobians = np.empty((n, m, n, lanes))
    lane_energy = np.empty(lanes)
    for start in range(lo, hi, lanes):
        count = min(lanes, hi - start)
        for lane in range(lanes):
            ks[lane] = 0 if lane < count else -1
            for i in range(n):
                for a in range(m):
                    for d in range(n):
                        lane_jacobians[i, a, d, lane] = (
                            jacobians[start + lane, i, a, d] if lane < count else 0.0
                        )
        amsi_lanes(
            lane_jacobians, ks, rtol, coefficients, weights, factor, strict, lane_energy,
            scratch, lanes_work,
        )  # fmt: skip
        for lane in range(count):
            energy[start + lane] = lane_energy[lane]


@njit(cache=True, nogil=True, parallel=True)
def amsi_parallel(
    jacobians, rtol, coefficients, weights, factor, strict, energy
):  # pragma: no cover
    """:func:`amsi_rows` in chunks of :data:`~.chain.CHUNK` stacks over numba's threads."""
    count = jacobians.shape[0]
    for c in prange((count + CHUNK - 1) // CHUNK):
        amsi_rows(
            c * CHUNK,
            min(count, (c + 1) * CHUNK),
            jacobians,
            rtol,
            coefficients,
            weights,
            factor,
            strict,
            energy,
        )
