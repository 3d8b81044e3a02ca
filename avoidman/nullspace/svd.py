"""Batched singular value decompositions of small matrices, with a closed form for two rows."""

from __future__ import annotations

import numpy as np

from .jacobi import jacobi_size, jacobi_svd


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
    if jacobi_size(matrices):
        return jacobi_svd(matrices, want_v=False)[1]
    return np.linalg.svd(matrices, compute_uv=False)


def left_singular_vectors(matrices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Singular values and left singular vectors U (..., m, m) as proper rotations (det U = +1).

    The columns of U are the directions of the ellipsoid axes, in the order of the singular
    values; where det U would be −1 the last column is negated (it is either a null direction or
    the smallest axis, whose sign is arbitrary).
    """
    if _two_rows(matrices):
        return _two_row_singular_values(matrices), _two_row_left_vectors(matrices)
    if jacobi_size(matrices):
        u, sigma, _ = jacobi_svd(matrices, want_v=False)
        return sigma, u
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
        if jacobi_size(matrices):
            return jacobi_svd(matrices)
        u, sigma, vt = np.linalg.svd(matrices, full_matrices=False)
        flip = np.linalg.det(u) < 0
        sign = np.where(flip[..., None], np.r_[np.ones(u.shape[-1] - 1), -1.0], 1.0)
        return u * sign[..., None, :], sigma, np.swapaxes(vt, -1, -2) * sign[..., None, :]
    first, second = _columns(matrices)
    gram = _gram(first, second)
    sigma = _sigma(first, second, gram)
    cos, sin = _rotation(gram)
    # Aᵀ u_j = σ_j v_j, one column entry at a time: (k, ...) each
    v1 = _normalised(first * cos + second * sin)
    w2 = second * cos - first * sin
    w2 -= np.sum(w2 * v1, axis=0) * v1
    v2 = _normalised(w2)
    v = np.moveaxis(np.stack([v1, v2], axis=-1), 0, -2)
    return _rotation_matrix(cos, sin), sigma, v


#: Fewest two-row matrices for which the closed forms beat LAPACK (per-call overhead).
TWO_ROW_MIN_BATCH = 64


def _two_rows(matrices: np.ndarray) -> bool:
    rows, columns = matrices.shape[-2:]
    count = matrices.size // max(rows * columns, 1)
    return rows == 2 and columns >= 2 and count >= TWO_ROW_MIN_BATCH


def _columns(matrices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The two rows of (..., 2, k) matrices as (k, ...) arrays, contiguous along the batch.

    The closed forms below then run as a few element-wise passes over long contiguous arrays,
    which is several times faster than reductions over the short last axes of the stack.
    """
    rows = np.ascontiguousarray(np.moveaxis(matrices, (-2, -1), (0, 1)))
    return rows[0], rows[1]


def _gram(first: np.ndarray, second: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Entries ``a, b, c`` of ``M Mᵀ = [[a, b], [b, c]]`` from the rows given as (k, ...)."""
    a = first[0] * first[0]
    b = first[0] * second[0]
    c = second[0] * second[0]
    for j in range(1, first.shape[0]):
        a += first[j] * first[j]
        b += first[j] * second[j]
        c += second[j] * second[j]
    return a, b, c


def _sigma(first: np.ndarray, second: np.ndarray, gram) -> np.ndarray:
    """σ_1 from the Gram matrix, σ_1 σ_2 from the 2 × 2 minors (Cauchy–Binet): (..., 2)."""
    a, b, c = gram
    largest = np.sqrt(0.5 * (a + c) + np.sqrt((0.5 * (a - c)) ** 2 + b * b))
    product = np.zeros_like(largest)
    for j in range(first.shape[0]):
        for k in range(j + 1, first.shape[0]):
            minor = first[j] * second[k]
            minor -= first[k] * second[j]
            minor *= minor
            product += minor
    np.sqrt(product, out=product)
    smallest = np.divide(product, largest, out=np.zeros_like(largest), where=largest > 0)
    return np.stack([largest, np.minimum(smallest, largest)], axis=-1)


def _rotation(gram) -> tuple[np.ndarray, np.ndarray]:
    """Cosine and sine of the angle of the first eigenvector of ``[[a, b], [b, c]]``."""
    a, b, c = gram
    angle = 0.5 * np.arctan2(2.0 * b, a - c)
    return np.cos(angle), np.sin(angle)


def _rotation_matrix(cos: np.ndarray, sin: np.ndarray) -> np.ndarray:
    return np.stack([np.stack([cos, -sin], -1), np.stack([sin, cos], -1)], -2)


def _normalised(vectors: np.ndarray) -> np.ndarray:
    """Unit vectors along axis 0 (zero where the vector is zero)."""
    norm = np.sqrt(np.sum(vectors * vectors, axis=0))
    return np.divide(vectors, norm, out=np.zeros_like(vectors), where=norm > 0)


def _proper(u: np.ndarray) -> np.ndarray:
    flip = np.linalg.det(u) < 0
    u = u.copy()
    u[..., :, -1] = np.where(flip[..., None], -u[..., :, -1], u[..., :, -1])
    return u


def _two_row_left_vectors(matrices: np.ndarray) -> np.ndarray:
    return _rotation_matrix(*_rotation(_gram(*_columns(matrices))))


def _two_row_singular_values(matrices: np.ndarray) -> np.ndarray:
    first, second = _columns(matrices)
    return _sigma(first, second, _gram(first, second))
