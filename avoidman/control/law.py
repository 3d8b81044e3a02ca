"""The configuration control law: EE tracking plus a null-space velocity (docs/theory.md §6)."""

from __future__ import annotations

import numpy as np

from ..nullspace import DEFAULT_RTOL, rank_tolerance


def tracking_law(
    ee_jacobian: np.ndarray,
    ee_velocity: np.ndarray,
    ee_error: np.ndarray,
    null_velocity: np.ndarray | None = None,
    kp: float = 5.0,
    rtol: float = DEFAULT_RTOL,
) -> tuple[np.ndarray, np.ndarray]:
    """Joint velocity that tracks the EE path and moves the shape inside the null space.

    .. math::

        \\dot q_d = J_n^+ (\\dot r_d + K_p (r_d - r)) + L_n v,\\qquad L_n = I - J_n^+ J_n

    With K_p = 0 this is the published form; K_p keeps integration drift off the EE.

    Args:
        ee_jacobian: J_n, (m, n).
        ee_velocity: ṙ_d, (m,).
        ee_error: r_d − r, (m,).
        null_velocity: v, (n,), or ``None`` for the minimum-norm solution.
        kp: K_p (1/s).
        rtol: rank tolerance of the pseudo-inverse.

    Returns:
        ``(qdot, null_part)``: the joint velocity and its null-space part L_n v.
    """
    if null_velocity is None:
        null_velocity = np.zeros(ee_jacobian.shape[1])
    task, null_part, _ = resolve_task(ee_jacobian, ee_velocity + kp * ee_error, null_velocity, rtol)
    return task + null_part, null_part


def resolve_task(
    ee_jacobian: np.ndarray,
    task_velocity: np.ndarray,
    null_velocity: np.ndarray,
    rtol: float = DEFAULT_RTOL,
) -> tuple[np.ndarray, np.ndarray, int]:
    """The two parts of q̇: ``J^+ ẋ`` and ``(I − J^+ J) v``, from one SVD of J, and rank J.

    Both come from the factors (V of the SVD spans the row space), never from ``Jᵀ(JJᵀ)⁻¹``;
    singular values up to the tolerance of :func:`~avoidman.nullspace.rank_tolerance` count as
    zero, so near a singularity the pseudo-inverse does not divide by them.
    """
    u, sigma, vt = np.linalg.svd(ee_jacobian, full_matrices=False)  # signs do not matter here
    tolerance = rank_tolerance(sigma[0], ee_jacobian.shape, rtol)
    rank = int(np.count_nonzero(sigma > tolerance))  # σ descending: the first `rank` count
    kept = vt[:rank]
    task = kept.T @ ((u[:, :rank].T @ task_velocity) / sigma[:rank])
    null_part = null_velocity - kept.T @ (kept @ null_velocity)
    return task, null_part, rank


def shape_error(robot, target: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``q̃ − q``, the short way round for joints without limits (revolute, unbounded).

    ``target`` may be one configuration (n,) or several (..., n).
    """
    difference = np.asarray(target, dtype=float) - q
    wrap = robot.chain.unbounded
    difference[..., wrap] = (difference[..., wrap] + np.pi) % (2.0 * np.pi) - np.pi
    return difference
