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
    if matrices.shape[-2] == 2 and matrices.shape[-1] >= 2:
        return _two_row_singular_values(matrices)
    return np.linalg.svd(matrices, compute_uv=False)


def left_singular_vectors(matrices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Singular values and left singular vectors U (..., m, m) as proper rotations (det U = +1).

    The columns of U are the directions of the ellipsoid axes, in the order of the singular
    values; where det U would be −1 the last column is negated (it is either a null direction or
    the smallest axis, whose sign is arbitrary).
    """
    if matrices.shape[-2] == 2 and matrices.shape[-1] >= 2:
        sigma = _two_row_singular_values(matrices)
        gram = matrices @ np.swapaxes(matrices, -1, -2)
        a, b, c = gram[..., 0, 0], gram[..., 0, 1], gram[..., 1, 1]
        angle = 0.5 * np.arctan2(2.0 * b, a - c)
        cos, sin = np.cos(angle), np.sin(angle)
        rotation = np.stack([np.stack([cos, -sin], -1), np.stack([sin, cos], -1)], -2)
        return sigma, rotation
    u, sigma, _ = np.linalg.svd(matrices, full_matrices=True)
    flip = np.linalg.det(u) < 0
    u = u.copy()
    u[..., :, -1] = np.where(flip[..., None], -u[..., :, -1], u[..., :, -1])
    return sigma, u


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
