"""Vectorized one-sided Jacobi SVD for stacks of small matrices with few rows."""

from __future__ import annotations

import numpy as np

#: Row counts handled by the vectorized Jacobi SVD (LAPACK's per-matrix call costs more there).
JACOBI_ROWS = (3,)

#: Fewest matrices for which the Jacobi path pays off (below it, LAPACK's loop is quicker).
JACOBI_MIN_BATCH = 256

#: Matrices handled per pass: large enough to amortise numpy's call overhead, small enough
#: for the working set to stay in cache.
JACOBI_CHUNK = 4096

#: Most Jacobi sweeps; three-row matrices converge to rounding in four or five.
JACOBI_MAX_SWEEPS = 12


def jacobi_svd(
    matrices: np.ndarray, want_v: bool = True
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """One-sided (Hestenes) Jacobi SVD on the rows, vectorized over the whole batch.

    Plane rotations G_pq applied from the left make the rows of ``Gᵀ A`` mutually orthogonal:

    .. math::

        \\zeta = \\frac{\\beta - \\alpha}{2\\gamma},\\quad
        t = \\frac{\\operatorname{sign}\\zeta}{|\\zeta| + \\sqrt{1 + \\zeta^2}},\\quad
        (\\alpha, \\beta, \\gamma) = (r_p \\cdot r_p,\\ r_q \\cdot r_q,\\ r_p \\cdot r_q)

    until every ``|γ| ≤ eps √(αβ)``; then ``σ_j = ‖r_j‖``, ``v_j = r_j / σ_j`` and U is the
    product of the rotations. One-sided Jacobi computes small singular values to high relative
    accuracy, which the rank rule needs.

    Args:
        matrices: (..., m, k).
        want_v: also return the right singular vectors.

    Returns:
        ``(u, sigma, v)`` sorted by descending σ: (..., m, m) with det U = +1, (..., m) and
        (..., k, m) (``None`` unless ``want_v``).
    """
    batch, (m, k) = matrices.shape[:-2], matrices.shape[-2:]
    flat = matrices.reshape(-1, m, k)
    if flat.shape[0] > JACOBI_CHUNK:
        parts = [
            _jacobi_flat(flat[start : start + JACOBI_CHUNK], want_v)
            for start in range(0, flat.shape[0], JACOBI_CHUNK)
        ]
        u, sigma = (np.concatenate([part[i] for part in parts]) for i in range(2))
        v = np.concatenate([part[2] for part in parts]) if want_v else None
    else:
        u, sigma, v = _jacobi_flat(flat, want_v)
    return (
        u.reshape(*batch, m, m),
        sigma.reshape(*batch, m),
        v.reshape(*batch, k, m) if want_v else None,
    )


def _jacobi_flat(flat: np.ndarray, want_v: bool):
    """:func:`jacobi_svd` on (N, m, k) matrices."""
    count, m, _ = flat.shape
    layout = np.ascontiguousarray(np.moveaxis(flat, 0, -1))  # (m, k, N): batch last
    rows = [layout[j] for j in range(m)]
    columns = [np.zeros((m, count)) for _ in range(m)]  # columns[j] = column j of U, (m, N)
    for j in range(m):
        columns[j][j] = 1.0
    eps = np.finfo(float).eps
    # squared row norms, updated with each rotation (α' = α − tγ, β' = β + tγ) and recomputed
    # every sweep so that rounding cannot drift; σ itself is taken from the final rows
    for _ in range(JACOBI_MAX_SWEEPS):
        norms = [np.einsum("kn,kn->n", r, r) for r in rows]
        rotated = False
        for p in range(m - 1):
            for q in range(p + 1, m):
                rp, rq = rows[p], rows[q]
                gamma = np.einsum("kn,kn->n", rp, rq)
                alpha, beta = norms[p], norms[q]
                active = np.abs(gamma) > eps * np.sqrt(np.abs(alpha * beta))
                if not active.any():
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * np.where(active, gamma, 1.0))
                # t = sign ζ / (|ζ| + √(1 + ζ²)); for |ζ| ≥ 1e150, ζ² overflows and t = 1 / 2ζ
                huge = np.abs(zeta) >= 1e150
                root = np.sqrt(1.0 + np.where(huge, 0.0, zeta * zeta))
                t = np.where(
                    huge, 0.5 / np.where(huge, zeta, 1.0), 1.0 / (zeta + np.copysign(root, zeta))
                )
                t[~active] = 0.0
                c = 1.0 / np.sqrt(1.0 + t * t)
                s = c * t
                rows[p], rows[q] = c * rp - s * rq, s * rp + c * rq
                up, uq = columns[p], columns[q]
                columns[p], columns[q] = c * up - s * uq, s * up + c * uq
                t *= gamma
                norms[p], norms[q] = alpha - t, beta + t
        if not rotated:
            break
    sigma = [np.sqrt(np.einsum("kn,kn->n", r, r)) for r in rows]
    # sort by descending σ with compare-and-swap passes; a swap negates one column to keep
    # det U = +1 (U is a product of rotations before sorting)
    for _ in range(m - 1):
        for j in range(m - 1):
            swap = sigma[j] < sigma[j + 1]
            if not swap.any():
                continue
            sigma[j], sigma[j + 1] = (
                np.where(swap, sigma[j + 1], sigma[j]),
                np.where(swap, sigma[j], sigma[j + 1]),
            )
            columns[j], columns[j + 1] = (
                np.where(swap, columns[j + 1], columns[j]),
                np.where(swap, -columns[j], columns[j + 1]),
            )
            if want_v:
                rows[j], rows[j + 1] = (
                    np.where(swap, rows[j + 1], rows[j]),
                    np.where(swap, -rows[j], rows[j + 1]),
                )
    sigma_out = np.stack(sigma, axis=-1)  # (N, m)
    u = np.moveaxis(np.stack(columns, axis=-1), 1, 0)  # (N, m, m)
    v = None
    if want_v:
        r = np.moveaxis(np.stack(rows, axis=-1), 1, 0)  # (N, k, m)
        scale = sigma_out[:, None, :]
        v = np.divide(r, scale, out=np.zeros_like(r), where=scale > 0)
    return u, sigma_out, v


def jacobi_size(matrices: np.ndarray) -> bool:
    """Whether ``matrices`` (..., m, k) are many enough and of a row count the Jacobi path serves."""
    rows, columns = matrices.shape[-2:]
    count = matrices.size // max(rows * columns, 1)
    return rows in JACOBI_ROWS and columns >= rows and count >= JACOBI_MIN_BATCH
