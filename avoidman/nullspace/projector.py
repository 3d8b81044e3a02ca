"""Pseudo-inverses and orthogonal projectors with the rank rule of :mod:`avoidman.nullspace.rank`."""

from __future__ import annotations

import numpy as np

from .svd import compact_svd


def _kept(sigma: np.ndarray, tolerance: np.ndarray) -> np.ndarray:
    return sigma > np.asarray(tolerance)[..., None]


def pseudo_inverse(matrices: np.ndarray, tolerance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Truncated Moore–Penrose pseudo-inverse, batched (..., m, k) -> (..., k, m).

    .. math::

        A^+ = \\sum_{\\sigma_j > \\tau} \\frac{1}{\\sigma_j}\\, v_j u_j^\\top

    Args:
        matrices: (..., m, k) with m ≤ k.
        tolerance: τ per matrix (...,).

    Returns:
        ``(pinv, rank)``: (..., k, m) and (...,) ints.
    """
    u, sigma, v = compact_svd(matrices)
    keep = _kept(sigma, tolerance)
    weights = np.divide(1.0, sigma, out=np.zeros_like(sigma), where=keep)
    return (v * weights[..., None, :]) @ np.swapaxes(u, -1, -2), keep.sum(axis=-1)


def range_projector(matrices: np.ndarray, tolerance: np.ndarray) -> np.ndarray:
    """``A A⁺ = Σ_{σ_j > τ} u_j u_jᵀ``: the orthogonal projector onto the range R(A), (..., m, m)."""
    u, sigma, _ = compact_svd(matrices)
    keep = _kept(sigma, tolerance)
    return (u * keep[..., None, :]) @ np.swapaxes(u, -1, -2)


def complement_projector(matrices: np.ndarray, tolerance: np.ndarray) -> np.ndarray:
    """``I − A⁺A = I − Σ_{σ_j > τ} v_j v_jᵀ``: the projector onto the null space of A, (..., k, k)."""
    _, sigma, v = compact_svd(matrices)
    keep = _kept(sigma, tolerance)
    return np.eye(matrices.shape[-1]) - (v * keep[..., None, :]) @ np.swapaxes(v, -1, -2)


def null_space_projector(ee_jacobian: np.ndarray, tolerance: np.ndarray) -> np.ndarray:
    """Null-space projector of the end-effector task (docs/theory.md §3).

    .. math::

        L_n = I_n - J_n^+ J_n,\\qquad \\operatorname{rank} L_n = n - m \\text{ when } \\operatorname{rank} J_n = m

    Args:
        ee_jacobian: J_n, (..., m, n).
        tolerance: rank tolerance per configuration (...,).

    Returns:
        L_n, (..., n, n).
    """
    return complement_projector(ee_jacobian, tolerance)
