"""Avoidance matrices: first (¹M_i = J_i L_n) and plural, prioritised ones (docs/theory.md §3)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .projector import complement_projector, pseudo_inverse, range_projector
from .rank import DEFAULT_RTOL, rank_tolerance, velocity_scale
from .svd import compact_svd


@dataclass(frozen=True)
class AvoidanceStage:
    """The avoidance matrices of every link after the tasks of earlier stages are realized.

    Attributes:
        matrices: ᵅM_1 .. ᵅM_n, (..., n, m, n).
        projector: the projector they are built on, ``L_n ∏_β (I − ᵝM⁺ ᵝM)``, (..., n, n).
        done: links whose tasks came before this stage (1-based).
        tolerance: the rank tolerance of each configuration (...,).
        ee_singular_values: singular values of J_n, (..., m).
    """

    matrices: np.ndarray
    projector: np.ndarray
    done: tuple[int, ...]
    tolerance: np.ndarray
    ee_singular_values: np.ndarray

    def __repr__(self) -> str:
        return f"AvoidanceStage(shape={self.matrices.shape}, done={self.done})"


def tolerance_for(jacobians: np.ndarray, rtol: float = DEFAULT_RTOL) -> np.ndarray:
    """The rank tolerance of each configuration of a Jacobian stack (..., n, m, n)."""
    m, n = jacobians.shape[-2:]
    return rank_tolerance(velocity_scale(jacobians), (m, n), rtol)


def first_avoidance_matrices(jacobians: np.ndarray, rtol: float = DEFAULT_RTOL) -> AvoidanceStage:
    """First avoidance matrices of all links.

    .. math::

        {}^1M_i = J_i L_n = J_i (I_n - J_n^+ J_n),\\qquad i = 1..n

    (¹M_n = 0 up to rounding.) The SVD of J_n is taken once and gives the rank tolerance, the
    projector ``L_n = I − Σ_{σ_j > τ} v_j v_jᵀ`` and the EE singular values.

    Args:
        jacobians: J_1 .. J_n, (..., n, m, n).
        rtol: rank tolerance (see :func:`avoidman.nullspace.rank.rank_tolerance`).

    Returns:
        The first :class:`AvoidanceStage`.
    """
    m, n = jacobians.shape[-2:]
    _, sigma, v = compact_svd(jacobians[..., -1, :, :])
    tolerance = rank_tolerance(sigma[..., 0], (m, n), rtol)
    kept = v * (sigma > tolerance[..., None])[..., None, :]
    projector = np.eye(n) - kept @ np.swapaxes(v, -1, -2)
    matrices = jacobians @ projector[..., None, :, :]
    return AvoidanceStage(matrices, projector, (), tolerance, sigma)


def next_stage(
    jacobians: np.ndarray, stage: AvoidanceStage, link: int, rtol: float = DEFAULT_RTOL
) -> AvoidanceStage:
    """The stage after a task on ``link`` (1-based) has been realized.

    .. math::

        {}^{\\alpha+1}M_j = J_j\\, P_\\alpha\\,(I - {}^\\alpha M_i^+\\, {}^\\alpha M_i),\\qquad
        P_{\\alpha+1} = P_\\alpha (I - {}^\\alpha M_i^+ {}^\\alpha M_i)

    For α = 1 this is ²M_j = J_j L_n (I − ¹M_i⁺ ¹M_i). The link just served gets rank 0.
    """
    matrix = stage.matrices[..., link - 1, :, :]
    projector = stage.projector @ complement_projector(matrix, stage.tolerance)
    return AvoidanceStage(
        jacobians @ projector[..., None, :, :],
        projector,
        (*stage.done, int(link)),
        stage.tolerance,
        stage.ee_singular_values,
    )


def plural_avoidance_matrices(
    jacobians: np.ndarray, order: Sequence[int], rtol: float = DEFAULT_RTOL
) -> list[AvoidanceStage]:
    """All stages for a priority order of links (1-based): ``len(order) + 1`` stages.

    ``stages[0]`` holds ¹M; ``stages[k]`` holds the (k+1)-th matrices after the tasks on
    ``order[0..k-1]``.
    """
    stages = [first_avoidance_matrices(jacobians, rtol)]
    for link in order:
        stages.append(next_stage(jacobians, stages[-1], link, rtol))
    return stages


def avoidance_velocity_term(
    matrix: np.ndarray, delta: np.ndarray, tolerance: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum-norm ¹l = ¹M⁺ Δ, the realizable part ¹M ¹M⁺ Δ (= Σ u_j u_jᵀ Δ) and rank ¹M,
    batched."""
    pinv, rank = pseudo_inverse(matrix, tolerance)
    l_min = np.einsum("...ij,...j->...i", pinv, delta)
    realized = np.einsum("...ij,...j->...i", range_projector(matrix, tolerance), delta)
    return l_min, realized, rank


def projector_rank(projector: np.ndarray) -> np.ndarray:
    r"""Rank of a stage's projector P_α (...,): the redundancy left after its tasks.

    .. math::

        \operatorname{rank} P_\alpha = \operatorname{tr} P_\alpha

    P_α projects orthogonally onto N(J_n) ∩ N(J_{i_1}) ∩ … (docs/theory.md §3: each factor
    removes the row space of ᵅM_i, which lies inside R(P_α)), so its eigenvalues are 0 or 1 and
    the rounded trace is its rank.
    """
    return np.rint(np.trace(projector, axis1=-2, axis2=-1)).astype(int)
