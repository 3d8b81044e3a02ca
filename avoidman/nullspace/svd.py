"""Batched singular value decompositions of small matrices, with a closed form for two rows."""

from __future__ import annotations

import numpy as np


def singular_values(matrices: np.ndarray) -> np.ndarray:
    """Singular values in descending order, batched (..., m, k) -> (..., min(m, k)).

    Two-row matrices use the closed form below (exact to rounding, an order of magnitude faster
    than LAPACK on many small matrices); others use ``numpy.linalg.svd``.

    .. math::

        \\sigma_1^2 = \\tfrac{a+c}{2} + \\sqrt{\\left(\\tfrac{a-c}{2}\\right)^2 + b^2},\\qquad
        \\sigma_1\\sigma_2 = \\sqrt{\\textstyle\\sum_{j<k} (M_{1j}M_{2k} - M_{1k}M_{2j})^2}

    with ``[[a, b], [b, c]] = M Mᵀ``; the product uses the Cauchy–Binet formula, so the small
    singular value keeps full relative accuracy instead of the √eps of an eigen-solve.
    """
    if _two_rows(matrices):
        return _two_row_singular_values(matrices)
    if _jacobi_size(matrices):
        return jacobi_svd(matrices)[1]
    return np.linalg.svd(matrices, compute_uv=False)


def left_singular_vectors(matrices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Singular values and left singular vectors U (..., m, m) as proper rotations (det U = +1).

    The columns of U are the directions of the ellipsoid axes, in the order of the singular
    values; where det U would be −1 the last column is negated (it is either a null direction or
    the smallest axis, whose sign is arbitrary).
    """
    if _two_rows(matrices):
        return _two_row_singular_values(matrices), _two_row_left_vectors(matrices)
    if _jacobi_size(matrices):
        u, sigma, _ = jacobi_svd(matrices)
        return sigma, _proper(u)
    u, sigma, _ = np.linalg.svd(matrices, full_matrices=True)
    return sigma, _proper(u)


def compact_svd(matrices: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``A = U diag(σ) Vᵀ`` with U (..., m, m) a proper rotation and V (..., k, m) orthonormal.

    For two-row matrices: U from the closed-form eigenvectors of A Aᵀ, ``v_1 = Aᵀu_1 / σ_1``,
    and v_2 from ``Aᵀu_2`` re-orthogonalised against v_1 and normalised; so projectors built
    from U or V are orthogonal to rounding and lose only ``eps · σ_1/σ_2``, as LAPACK does
    (forming ``Aᵀ(AAᵀ)⁻¹`` instead would lose ``eps · (σ_1/σ_2)²``).
    """
    if not _two_rows(matrices):
        if _jacobi_size(matrices):
            u, sigma, v = jacobi_svd(matrices)
        else:
            u, sigma, vt = np.linalg.svd(matrices, full_matrices=False)
            v = np.swapaxes(vt, -1, -2)
        flip = np.linalg.det(u) < 0
        sign = np.where(flip[..., None], np.r_[np.ones(u.shape[-1] - 1), -1.0], 1.0)
        return u * sign[..., None, :], sigma, v * sign[..., None, :]
    sigma = _two_row_singular_values(matrices)
    u = _two_row_left_vectors(matrices)
    w = np.swapaxes(matrices, -1, -2) @ u  # (..., k, 2): Aᵀ u_j = σ_j v_j
    v1 = _normalised(w[..., 0])
    w2 = w[..., 1] - np.einsum("...i,...i->...", w[..., 1], v1)[..., None] * v1
    v2 = _normalised(w2)
    return u, sigma, np.stack([v1, v2], axis=-1)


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


def _jacobi_size(matrices: np.ndarray) -> bool:
    rows, columns = matrices.shape[-2:]
    count = matrices.size // max(rows * columns, 1)
    return rows in JACOBI_ROWS and columns >= rows and count >= JACOBI_MIN_BATCH


def _two_rows(matrices: np.ndarray) -> bool:
    return matrices.shape[-2] == 2 and matrices.shape[-1] >= 2


def _normalised(vectors: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(vectors, axis=-1, keepdims=True)
    return np.divide(vectors, norm, out=np.zeros_like(vectors), where=norm > 0)


def _proper(u: np.ndarray) -> np.ndarray:
    flip = np.linalg.det(u) < 0
    u = u.copy()
    u[..., :, -1] = np.where(flip[..., None], -u[..., :, -1], u[..., :, -1])
    return u


def _two_row_left_vectors(matrices: np.ndarray) -> np.ndarray:
    first, second = matrices[..., 0, :], matrices[..., 1, :]
    a = np.einsum("...j,...j->...", first, first)
    c = np.einsum("...j,...j->...", second, second)
    b = np.einsum("...j,...j->...", first, second)
    angle = 0.5 * np.arctan2(2.0 * b, a - c)
    cos, sin = np.cos(angle), np.sin(angle)
    return np.stack([np.stack([cos, -sin], -1), np.stack([sin, cos], -1)], -2)


def _two_row_singular_values(matrices: np.ndarray) -> np.ndarray:
    first, second = matrices[..., 0, :], matrices[..., 1, :]
    a = np.einsum("...j,...j->...", first, first)
    c = np.einsum("...j,...j->...", second, second)
    b = np.einsum("...j,...j->...", first, second)
    largest = np.sqrt(0.5 * (a + c) + np.sqrt((0.5 * (a - c)) ** 2 + b**2))
    outer = first[..., :, None] * second[..., None, :]
    minors = outer - np.swapaxes(outer, -1, -2)
    product = np.sqrt(0.5 * np.einsum("...jk,...jk->...", minors, minors))
    smallest = np.divide(product, largest, out=np.zeros_like(largest), where=largest > 0)
    return np.stack([largest, np.minimum(smallest, largest)], axis=-1)
