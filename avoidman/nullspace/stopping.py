"""The stopping test: can a link tip stay still whatever the end-effector does? (docs/theory.md §3)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .avoidance import first_avoidance_matrices, plural_avoidance_matrices, tolerance_for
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


def stoppable_after(
    jacobians: np.ndarray, order: Sequence[int], rtol: float = DEFAULT_RTOL
) -> np.ndarray:
    """Which link tips can be stopped for every EE velocity once the tips of ``order`` are.

    .. math::

        J_j\\, \\dot q_{<\\alpha}(\\dot r_{nd}) \\in R({}^\\alpha M_j)
        \\quad\\text{for every } \\dot r_{nd}

    where q̇_{<α} realizes the EE velocity and the stops of ``order`` (zero tip velocities, in
    priority order, :func:`avoidman.nullspace.realize`) and ᵅM_j is the matrix of the stage
    after them (docs/theory.md §3). The condition is linear in ṙ_nd, so it is checked on the m
    unit EE velocities, with the relative residual of :func:`stoppable` (to which it reduces
    for an empty order). A link of ``order`` counts as stoppable (its tip is stopped).

    Args:
        jacobians: (..., n, m, n).
        order: links (1-based) whose tips are stopped first, in priority order.

    Returns:
        Bool array (..., n): entry j - 1 for link j.
    """
    from .realize import realize  # realize builds on this layer's matrices

    order = [int(link) for link in order]
    m = jacobians.shape[-2]
    batch = jacobians.shape[:-3]
    stage = plural_avoidance_matrices(jacobians, order, rtol)[-1]
    zero = np.zeros((*batch, m))
    induced = np.zeros((*batch, jacobians.shape[-3], m, m))
    for k in range(m):
        unit = zero.copy()
        unit[..., k] = 1.0
        qdot = realize(jacobians, unit, [(link, zero) for link in order], rtol).joint_velocity
        induced[..., k] = np.einsum("...jmn,...n->...jm", jacobians, qdot)
    residual = induced - range_projector(stage.matrices, stage.tolerance[..., None]) @ induced
    size = np.maximum(np.linalg.norm(induced, axis=(-2, -1)), 1.0)
    out = np.linalg.norm(residual, axis=(-2, -1)) <= STOP_RTOL * size
    for link in order:
        out[..., link - 1] = True
    return out
