"""Vectorized one-sided Jacobi SVD for stacks of small matrices with few rows."""

from __future__ import annotations

import numpy as np

#: Row counts handled by the vectorized Jacobi SVD (LAPACK's per-matrix call costs more there).
JACOBI_ROWS = (3,)

#: Fewest matrices for which the Jacobi path pays off (below it, LAPACK's loop is quicker).
JACOBI_MIN_BATCH = 256

#: Most Jacobi sweeps; three-row matrices converge to rounding in four or five.
JACOBI_MAX_SWEEPS = 12


def jacobi_svd(matrices: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One-sided (Hestenes) Jacobi SVD on the rows, vectorized over the whole batch.

    Plane rotations G_pq applied from the left make the rows of ``Gᵀ A`` mutually orthogonal:

    .. math::

        \zeta = \frac{\beta - \alpha}{2\gamma},\quad
        t = \frac{\operatorname{sign}\zeta}{|\zeta| + \sqrt{1 + \zeta^2}},\quad
        (\alpha, \beta, \gamma) = (r_p \cdot r_p,\ r_q \cdot r_q,\ r_p \cdot r_q)

    until every ``|γ| ≤ eps √(αβ)``; then ``σ_j = ‖r_j‖``, ``v_j = r_j / σ_j`` and U is the
    product of the rotations. One-sided Jacobi computes small singular values to high relative
    accuracy, which the rank rule needs.

    Args:
        matrices: (..., m, k).

    Returns:
        ``(u, sigma, v)`` sorted by descending σ: (..., m, m), (..., m), (..., k, m).
    """
    batch, (m, k) = matrices.shape[:-2], matrices.shape[-2:]
    flat = matrices.reshape(-1, m, k)
    layout = np.ascontiguousarray(np.moveaxis(flat, 0, -1))  # (m, k, N): batch last
    rows = [layout[j] for j in range(m)]
    columns = [np.zeros((m, flat.shape[0])) for _ in range(m)]
    for j in range(m):
        columns[j][j] = 1.0
    eps = np.finfo(float).eps
    for _ in range(JACOBI_MAX_SWEEPS):
        rotated = False
        for p in range(m - 1):
            for q in range(p + 1, m):
                rp, rq = rows[p], rows[q]
                alpha = np.einsum("kn,kn->n", rp, rp)
                beta = np.einsum("kn,kn->n", rq, rq)
                gamma = np.einsum("kn,kn->n", rp, rq)
                active = np.abs(gamma) > eps * np.sqrt(alpha * beta)
                if not active.any():
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * np.where(active, gamma, 1.0))
                t = np.copysign(1.0, zeta) / (np.abs(zeta) + np.sqrt(1.0 + zeta * zeta))
                t[~active] = 0.0
                c = 1.0 / np.sqrt(1.0 + t * t)
                s = c * t
                rows[p], rows[q] = c * rp - s * rq, s * rp + c * rq
                up, uq = columns[p], columns[q]
                columns[p], columns[q] = c * up - s * uq, s * up + c * uq
        if not rotated:
            break
    sigma = np.sqrt(np.stack([np.einsum("kn,kn->n", r, r) for r in rows], axis=-1))  # (N, m)
    u = np.moveaxis(np.stack(columns, axis=1), -1, 0)  # (N, m, m), column j = columns[j]
    r = np.moveaxis(np.stack(rows, axis=-1), 1, 0)  # (N, k, m), column j = row j
    v = np.divide(r, sigma[:, None, :], out=np.zeros_like(r), where=sigma[:, None, :] > 0)
    order = np.argsort(-sigma, axis=-1, kind="stable")
    sigma = np.take_along_axis(sigma, order, axis=-1)
    u = np.take_along_axis(u, order[:, None, :], axis=-1)
    v = np.take_along_axis(v, order[:, None, :], axis=-1)
    return u.reshape(*batch, m, m), sigma.reshape(*batch, m), v.reshape(*batch, k, m)


def jacobi_size(matrices: np.ndarray) -> bool:
    rows, columns = matrices.shape[-2:]
    count = matrices.size // max(rows * columns, 1)
    return rows in JACOBI_ROWS and columns >= rows and count >= JACOBI_MIN_BATCH
