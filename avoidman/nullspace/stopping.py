"""The stopping test: can a link tip stay still whatever the end-effector does? (docs/theory.md §3)."""

from __future__ import annotations

import numpy as np

from .avoidance import first_avoidance_matrices, tolerance_for
from .projector import pseudo_inverse, range_projector
from .rank import DEFAULT_RTOL

#: Relative residual below which the stopping condition holds.
STOP_RTOL = 1e-8


def stoppable(jacobians: np.ndarray, rtol: float = DEFAULT_RTOL) -> np.ndarray:
    """Which link tips can be stopped (¹ṙ_id = 0) for every EE velocity.

    .. math::

        J_i J_n^+ = {}^1M_i\\, {}^1M_i^+\\, J_i J_n^+

    i.e. the tip velocity the EE task induces, ``J_i J_n⁺ ṙ_nd``, always lies in R(¹M_i). The
    relative residual ``‖(I − ¹M_i ¹M_i⁺) J_i J_n⁺‖ / max(‖J_i J_n⁺‖, 1)`` is compared with
    ``STOP_RTOL``. The EE (link n) is never stoppable unless J_n = 0.

    Args:
        jacobians: (..., n, m, n).

    Returns:
        Bool array (..., n): entry i - 1 for link i.
    """
    tolerance = tolerance_for(jacobians, rtol)
    ee_pinv, _ = pseudo_inverse(jacobians[..., -1, :, :], tolerance)
    induced = jacobians @ ee_pinv[..., None, :, :]  # J_i J_n⁺, (..., n, m, m)
    matrices = first_avoidance_matrices(jacobians, rtol).matrices
    residual = induced - range_projector(matrices, tolerance[..., None]) @ induced
    size = np.maximum(np.linalg.norm(induced, axis=(-2, -1)), 1.0)
    return np.linalg.norm(residual, axis=(-2, -1)) <= STOP_RTOL * size
