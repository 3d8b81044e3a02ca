"""Pseudo-inverses and orthogonal projectors with the rank rule of :mod:`avoidman.nullspace.rank`."""

from __future__ import annotations

import numpy as np

from .svd import left_singular_vectors


def pseudo_inverse(matrices: np.ndarray, tolerance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Truncated Moore–Penrose pseudo-inverse, batched (..., m, k) -> (..., k, m).

    .. math::

        A^+ = A^\\top U \\,\\mathrm{diag}(w)\\, U^\\top,\\qquad
        w_j = \\begin{cases} 1/\\sigma_j^2 & \\sigma_j > \\tau \\\\ 0 & \\text{otherwise}\\end{cases}

    which equals ``V diag(1/σ) Uᵀ`` over the singular values above the tolerance τ.

    Args:
        matrices: (..., m, k) with m ≤ k.
        tolerance: τ per matrix (...,).

    Returns:
        ``(pinv, rank)``: (..., k, m) and (...,) ints.
    """
    sigma, u = left_singular_vectors(matrices)
    keep = sigma > np.asarray(tolerance)[..., None]
    weights = np.divide(1.0, sigma**2, out=np.zeros_like(sigma), where=keep)
    inner = (u * weights[..., None, :]) @ np.swapaxes(u, -1, -2)
    return np.swapaxes(matrices, -1, -2) @ inner, keep.sum(axis=-1)


def complement_projector(matrices: np.ndarray, tolerance: np.ndarray) -> np.ndarray:
    """``I − A⁺A``: the orthogonal projector onto the null space of A, batched (..., k, k)."""
    pinv, _ = pseudo_inverse(matrices, tolerance)
    size = matrices.shape[-1]
    return np.eye(size) - pinv @ matrices


def null_space_projector(ee_jacobian: np.ndarray, tolerance: np.ndarray) -> np.ndarray:
    """Null-space projector of the end-effector task (DESIGN §3).

    .. math::

        L_n = I_n - J_n^+ J_n,\\qquad \\operatorname{rank} L_n = n - m \\text{ when } \\operatorname{rank} J_n = m

    Args:
        ee_jacobian: J_n, (..., m, n).
        tolerance: rank tolerance per configuration (...,).

    Returns:
        L_n, (..., n, n).
    """
    return complement_projector(ee_jacobian, tolerance)
