"""Non-singular configuration assumptions and the ranks the theorem predicts (docs/theory.md §3)."""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from .avoidance import tolerance_for
from .rank import DEFAULT_RTOL, numerical_rank


def _rank(matrices: np.ndarray, tolerance: np.ndarray) -> np.ndarray:
    return numerical_rank(np.linalg.svd(matrices, compute_uv=False), tolerance)


def part_non_singular(jacobians: np.ndarray, rtol: float = DEFAULT_RTOL) -> np.ndarray:
    """Part-non-singular assumption.

    .. math::

        \\text{(a) } \\operatorname{rank} J_n^{\\,n-m+1 \\to n} = m,\\qquad
        \\text{(b) } \\operatorname{rank} J_i = \\min(i, m),\\ 1 \\le i \\le n - 1

    Args:
        jacobians: (..., n, m, n).

    Returns:
        Bool (...,).
    """
    m, n = jacobians.shape[-2:]
    tolerance = tolerance_for(jacobians, rtol)
    holds = _rank(jacobians[..., -1, :, n - m :], tolerance) == m
    expected = np.minimum(np.arange(1, n), m)
    ranks = _rank(jacobians[..., :-1, :, :], tolerance[..., None])
    return holds & np.all(ranks == expected, axis=-1)


def all_non_singular(jacobians: np.ndarray, rtol: float = DEFAULT_RTOL) -> np.ndarray:
    """All-non-singular assumption (implies part-non-singular).

    .. math::

        \\operatorname{rank} J_i^{\\,\\nu \\to \\nu+m-1} = \\min(i, m),\\quad
        \\nu = \\max(i - m + 1, 1),\\quad 1 \\le i \\le n

    Returns:
        Bool (...,).
    """
    m, n = jacobians.shape[-2:]
    tolerance = tolerance_for(jacobians, rtol)
    holds = np.ones(jacobians.shape[:-3], dtype=bool)
    for i in range(1, n + 1):
        start = max(i - m + 1, 1) - 1
        block = jacobians[..., i - 1, :, start : start + m]
        holds &= _rank(block, tolerance) == min(i, m)
    return holds


def predicted_rank_bands(n: int, m: int) -> np.ndarray:
    """Bands [low, high] that the theorem predicts for rank ¹M_i under either assumption.

    If n ≥ 2m: i for i < m; m for m ≤ i ≤ n − m; between n − i and m for n − m < i ≤ n − 1.
    If m < n < 2m: i for i < n − m; n − m for n − m ≤ i ≤ m; between n − i and n − m for
    m < i ≤ n − 1. Link n: 0.

    Returns:
        Int array (n, 2); row i - 1 is link i.
    """
    if not 0 < m < n:
        raise InputError(f"the theorem needs a redundant arm, 0 < m < n; got n = {n}, m = {m}")
    bands = np.zeros((n, 2), dtype=int)
    for i in range(1, n):
        if n >= 2 * m:
            band = (i, i) if i < m else (m, m) if i <= n - m else (n - i, m)
        else:
            band = (i, i) if i < n - m else (n - m, n - m) if i <= m else (n - i, n - m)
        bands[i - 1] = band
    return bands
