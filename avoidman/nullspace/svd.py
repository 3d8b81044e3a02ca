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
    return np.linalg.svd(matrices, compute_uv=False)


def left_singular_vectors(matrices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Singular values and left singular vectors U (..., m, m) as proper rotations (det U = +1).

    The columns of U are the directions of the ellipsoid axes, in the order of the singular
    values; where det U would be −1 the last column is negated (it is either a null direction or
    the smallest axis, whose sign is arbitrary).
    """
    if _two_rows(matrices):
        return _two_row_singular_values(matrices), _two_row_left_vectors(matrices)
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
        u, sigma, vt = np.linalg.svd(matrices, full_matrices=False)
        flip = np.linalg.det(u) < 0
        sign = np.where(flip[..., None], np.r_[np.ones(u.shape[-1] - 1), -1.0], 1.0)
        return u * sign[..., None, :], sigma, np.swapaxes(vt, -1, -2) * sign[..., None, :]
    sigma = _two_row_singular_values(matrices)
    u = _two_row_left_vectors(matrices)
    w = np.swapaxes(matrices, -1, -2) @ u  # (..., k, 2): Aᵀ u_j = σ_j v_j
    v1 = _normalised(w[..., 0])
    w2 = w[..., 1] - np.einsum("...i,...i->...", w[..., 1], v1)[..., None] * v1
    v2 = _normalised(w2)
    return u, sigma, np.stack([v1, v2], axis=-1)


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
