"""Realizing the EE task and prioritised link tasks, with a per-task verdict (docs/theory.md §3)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .avoidance import (
    avoidance_velocity_term,
    first_avoidance_matrices,
    next_stage,
    projector_rank,
    tolerance_for,
)
from .projector import pseudo_inverse
from .rank import DEFAULT_RTOL

#: A task whose residual is below this fraction of its velocity scale is realized fully.
REALIZED_RTOL = 1e-8


@dataclass(frozen=True)
class TaskVerdict:
    """What happened to one link task.

    Attributes:
        link: the link (1-based).
        status: ``"full"``, ``"partial"`` or ``"none"`` per configuration (...,).
        delta: the avoidance velocity Δᵅṙ that was asked, (..., m).
        realized: its realizable projection ᵅM ᵅM⁺ Δ, (..., m).
        residual: ``Δ − ᵅM ᵅM⁺ Δ``, (..., m).
        rank: rank of the task's matrix ᵅM (...,): m (complete) realizes any Δ, 0 none.
    """

    link: int
    status: np.ndarray
    delta: np.ndarray
    realized: np.ndarray
    residual: np.ndarray
    rank: np.ndarray

    def __repr__(self) -> str:
        return f"TaskVerdict(link={self.link}, status={self.status!r}, rank={self.rank!r})"


@dataclass(frozen=True)
class Realization:
    """Joint velocity meeting the EE task and the link tasks in priority order.

    Attributes:
        joint_velocity: q̇, (..., n).
        verdicts: one :class:`TaskVerdict` per task, in priority order.
        projector: the projector left after every task, ``L_n ∏_α (I − ᵅM⁺ ᵅM)`` (..., n, n);
            the next stage's matrices are ``J_j`` times it.
    """

    joint_velocity: np.ndarray
    verdicts: list[TaskVerdict]
    projector: np.ndarray

    @property
    def redundancy(self) -> np.ndarray:
        """Rank of :attr:`projector` (...,): the joint-velocity directions that still move no
        task; 0 means no redundancy is left."""
        return projector_rank(self.projector)

    def __repr__(self) -> str:
        return f"Realization(verdicts={self.verdicts!r}, redundancy={self.redundancy!r})"


def realize(
    jacobians: np.ndarray,
    ee_velocity: np.ndarray,
    link_tasks: Sequence[tuple[int, np.ndarray]] = (),
    rtol: float = DEFAULT_RTOL,
) -> Realization:
    """Joint velocity for an EE velocity plus prioritised link-tip velocities (the judgement flow).

    .. math::

        \\dot q = J_n^+ \\dot r_{nd} + L_n\\,{}^1M^+ \\Delta^1 \\dot r
                + L_n (I - {}^1M^+ {}^1M)\\,{}^2M^+ \\Delta^2 \\dot r + \\dots,\\qquad
        \\Delta^\\alpha \\dot r = \\dot r_{\\alpha d} - J_\\alpha \\dot q_{<\\alpha}

    For each task in order: compute its avoidance velocity Δ against what the joint velocity
    already does, test Δ ∈ R(ᵅM), realize Δ or its projection ᵅM ᵅM⁺ Δ, update the projector,
    go on. The EE velocity is met exactly whenever rank J_n = m.

    Args:
        jacobians: J_1 .. J_n, (..., n, m, n).
        ee_velocity: ṙ_nd, (..., m).
        link_tasks: ``(link, desired tip velocity (..., m))`` pairs in priority order, 1-based.
        rtol: rank tolerance.

    Returns:
        A :class:`Realization` with q̇ (..., n), one :class:`TaskVerdict` per task and the
        projector left after them.
    """
    tolerance = tolerance_for(jacobians, rtol)
    ee_pinv, _ = pseudo_inverse(jacobians[..., -1, :, :], tolerance)
    joint_velocity = np.einsum("...ij,...j->...i", ee_pinv, ee_velocity)
    stage = first_avoidance_matrices(jacobians, rtol)
    verdicts = []
    ee_speed = np.linalg.norm(ee_velocity, axis=-1)
    for link, tip_velocity in link_tasks:
        jacobian = jacobians[..., link - 1, :, :]
        induced = np.einsum("...ij,...j->...i", jacobian, joint_velocity)
        delta = tip_velocity - induced
        # the velocities Δ is made of: a Δ at their rounding level has nothing to realize
        scale = np.maximum.reduce(
            [ee_speed, np.linalg.norm(tip_velocity, axis=-1), np.linalg.norm(induced, axis=-1)]
        )
        matrix = stage.matrices[..., link - 1, :, :]
        l_min, realized, rank = avoidance_velocity_term(matrix, delta, tolerance)
        joint_velocity = joint_velocity + np.einsum("...ij,...j->...i", stage.projector, l_min)
        residual = delta - realized
        verdicts.append(
            TaskVerdict(
                link, _status(delta, realized, residual, scale), delta, realized, residual, rank
            )
        )
        stage = next_stage(jacobians, stage, link, rtol)
    return Realization(joint_velocity, verdicts, stage.projector)


def _status(delta, realized, residual, scale) -> np.ndarray:
    """``"full"`` where the residual is below ``REALIZED_RTOL`` of the task's velocity scale,
    ``"none"`` where the realized part is, ``"partial"`` otherwise.

    The scale is the largest of ‖Δ‖, the demanded tip velocity, the tip velocity the earlier
    terms induce and the EE velocity: a tip that stands still whatever the arm does (a link
    made rigid by earlier tasks) has a Δ of rounding noise, and its task is met.
    """
    size = np.maximum(np.linalg.norm(delta, axis=-1), scale)
    threshold = REALIZED_RTOL * np.maximum(size, np.finfo(float).tiny)
    full = np.linalg.norm(residual, axis=-1) <= threshold
    none = np.linalg.norm(realized, axis=-1) <= threshold
    return np.where(full, "full", np.where(none, "none", "partial")).astype(object)
