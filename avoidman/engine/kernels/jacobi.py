"""One-sided Jacobi SVD of one small matrix, compiled: the algorithm of the numpy engine."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

EPS = np.finfo(np.float64).eps

#: Most Jacobi sweeps, as the numpy engine (three-row matrices converge in four or five).
MAX_SWEEPS = 12


@njit(cache=True, nogil=True)
def jacobi_rows(rows, k, u, sigma, norms):  # pragma: no cover
    """Orthogonalise the rows of ``rows`` (m, k) in place by plane rotations (Hestenes).

    .. math::

        \\zeta = \\frac{\\beta - \\alpha}{2\\gamma},\\quad
        t = \\frac{\\operatorname{sign}\\zeta}{|\\zeta| + \\sqrt{1 + \\zeta^2}},\\quad
        (\\alpha, \\beta, \\gamma) = (r_p \\cdot r_p,\\ r_q \\cdot r_q,\\ r_p \\cdot r_q)

    until every ``|γ| ≤ eps √(αβ)`` (docs/theory.md §3), then sort by descending
    ``σ_j = ‖r_j‖`` with compare-and-swap passes that negate one column of U per swap, so that
    det U = +1. On return ``rows`` holds ``diag(σ) Vᵀ`` (sorted), ``u`` (m, m) the left singular
    vectors and ``sigma`` (m,) the singular values; ``norms`` (m,) is scratch.
    """
    m = rows.shape[0]
    for p in range(m):
        for q in range(m):
            u[p, q] = 1.0 if p == q else 0.0
    for _ in range(MAX_SWEEPS):
        for p in range(m):
            total = 0.0
            for c in range(k):
                total += rows[p, c] * rows[p, c]
            norms[p] = total
        rotated = False
        for p in range(m - 1):
            for q in range(p + 1, m):
                gamma = 0.0
                for c in range(k):
                    gamma += rows[p, c] * rows[q, c]
                alpha, beta = norms[p], norms[q]
                if not abs(gamma) > EPS * math.sqrt(abs(alpha * beta)):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                if abs(zeta) >= 1e150:
                    t = 0.5 / zeta
                else:
                    t = 1.0 / (zeta + math.copysign(math.sqrt(1.0 + zeta * zeta), zeta))
                c_ = 1.0 / math.sqrt(1.0 + t * t)
                s_ = c_ * t
                for c in range(k):
                    rp, rq = rows[p, c], rows[q, c]
                    rows[p, c] = c_ * rp - s_ * rq
                    rows[q, c] = s_ * rp + c_ * rq
                for c in range(m):
                    up, uq = u[c, p], u[c, q]
                    u[c, p] = c_ * up - s_ * uq
                    u[c, q] = s_ * up + c_ * uq
                t *= gamma
                norms[p] = alpha - t
                norms[q] = beta + t
        if not rotated:
            break
    for p in range(m):
        total = 0.0
        for c in range(k):
            total += rows[p, c] * rows[p, c]
        sigma[p] = math.sqrt(total)
    for _ in range(m - 1):
        for j in range(m - 1):
            if sigma[j] < sigma[j + 1]:
                sigma[j], sigma[j + 1] = sigma[j + 1], sigma[j]
                for c in range(m):
                    a, b = u[c, j], u[c, j + 1]
                    u[c, j] = b
                    u[c, j + 1] = -a
                for c in range(k):
                    a, b = rows[j, c], rows[j + 1, c]
                    rows[j, c] = b
                    rows[j + 1, c] = -a
