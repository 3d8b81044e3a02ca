"""Joint limits inside the control law: saturation in the null space.

A redundant arm that meets a joint limit need not leave its path: the EE task can be
re-solved with the joints that are still free. Over one integration step h from q, the joint
position and velocity limits bound the rate of every joint,

.. math::

    \\underline{\\dot q}_k = \\max\\bigl(-\\dot q_{k,\\max},\\ (q_{k,\\min} - q_k)/h\\bigr)
    \\ \\le\\ \\dot q_k\\ \\le\\
    \\overline{\\dot q}_k = \\min\\bigl(\\dot q_{k,\\max},\\ (q_{k,\\max} - q_k)/h\\bigr),

and :func:`limited_tracking_law` finds a q̇ inside these bounds after the saturation-in-the-
null-space scheme of Flacco, De Luca and Khatib (ICRA 2012), simplified: solve

.. math::

    \\dot q_F = J_F^+ (\\dot x - J_{\\bar F} \\dot q_{\\bar F}) + (I - J_F^+ J_F)\\, v_F

on the free joints F, with the clamped joints F̄ held at the bound they would cross; clamp the
joint that overshoots most and solve again, as long as J_F keeps the rank of J_n (the task is
then met exactly, and the shape motion still lies in the null space of the whole J_n, because
J_n q̇ = J_F q̇_F + J_F̄ q̇_F̄). When no joint can be clamped without losing the task, the shape
motion shrinks first (largest α ∈ [0, 1] on (I − J_F⁺J_F) v_F) and, only if the task alone
breaks a bound, the whole q̇ is scaled down (direction kept; the EE lags, and says so).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..nullspace import DEFAULT_RTOL
from .law import resolve_task

#: Overshoot (rad/s) below which a bound counts as met: rounding, not a violation.
BOUND_SLACK = 1e-12


@dataclass(frozen=True)
class LimitedRate:
    """The joint velocity of one step and how the limits shaped it.

    Attributes:
        qdot: (n,) joint velocity within its bounds.
        null_part: (n,) its shape part; ``J_n @ null_part`` is zero up to rounding.
        clamped: (n,) bool, joints held at a bound while the others solved the task.
        null_scale: α ∈ [0, 1], the share of the shape motion that was kept.
        task_scale: s ∈ (0, 1], the share of the EE task that was kept (< 1: the EE lags).
    """

    qdot: np.ndarray
    null_part: np.ndarray
    clamped: np.ndarray
    null_scale: float = 1.0
    task_scale: float = 1.0

    @property
    def limited(self) -> bool:
        """Whether any bound changed the joint velocity (a saturated step)."""
        return bool(self.clamped.any() or self.null_scale < 1.0 or self.task_scale < 1.0)


def joint_rate_bounds(
    q: np.ndarray, lower: np.ndarray, upper: np.ndarray, velocity_limit: np.ndarray, h: float
) -> tuple[np.ndarray, np.ndarray]:
    """Bounds on q̇ over a step h from q (module docstring): velocity and position limits.

    Both contain zero for q within its limits, so scaling a feasible q̇ keeps it feasible.
    """
    low = np.maximum(-velocity_limit, np.minimum(0.0, (lower - q) / h))
    high = np.minimum(velocity_limit, np.maximum(0.0, (upper - q) / h))
    return low, high


def limited_tracking_law(
    ee_jacobian: np.ndarray,
    task_velocity: np.ndarray,
    null_velocity: np.ndarray | None,
    low: np.ndarray,
    high: np.ndarray,
    rtol: float = DEFAULT_RTOL,
) -> LimitedRate:
    """``q̇ = J_n^+ ẋ + L_n v`` within ``low ≤ q̇ ≤ high`` (module docstring for the scheme).

    Args:
        ee_jacobian: J_n, (m, n).
        task_velocity: ẋ = ṙ_d + K_p (r_d − r), (m,).
        null_velocity: v, (n,), or ``None`` for the minimum-norm solution.
        low, high: (n,) bounds on q̇ (see :func:`joint_rate_bounds`); ``low ≤ 0 ≤ high``.
        rtol: rank tolerance of the pseudo-inverses.

    Returns:
        A :class:`LimitedRate`.
    """
    n = ee_jacobian.shape[1]
    v = np.zeros(n) if null_velocity is None else np.asarray(null_velocity, dtype=float)
    free = np.ones(n, dtype=bool)
    held = np.zeros(n)
    task, null, full_rank = resolve_task(ee_jacobian, task_velocity, v, rtol)
    unclamped = (task, null, free.copy())
    while True:
        qdot = task + null
        overshoot = np.maximum(qdot - high, low - qdot)
        overshoot[~free] = 0.0
        if overshoot.max() <= BOUND_SLACK:
            return LimitedRate(qdot, null, ~free)
        worst = int(np.argmax(overshoot))
        trial = free.copy()
        trial[worst] = False
        if trial.sum() < ee_jacobian.shape[0]:
            break  # fewer free joints than task rows: the task cannot be met by them
        trial_held = held.copy()
        trial_held[worst] = np.clip(qdot[worst], low[worst], high[worst])
        reduced = _resolve_free(ee_jacobian, task_velocity, v, trial, trial_held, rtol)
        if reduced[2] < full_rank:
            break  # clamping this joint would lose part of the EE task
        free, held = trial, trial_held
        task, null = reduced[0], reduced[1]
    return _shrink([(task, null, free), unclamped], low, high)


def _resolve_free(ee_jacobian, task_velocity, v, free, held, rtol):
    """The task on the free joints with the others held: embedded (task part, null part, rank)."""
    residual = task_velocity - ee_jacobian[:, ~free] @ held[~free]
    task_free, null_free, rank = resolve_task(ee_jacobian[:, free], residual, v[free], rtol)
    task = held.copy()
    task[free] = task_free
    null = np.zeros_like(held)
    null[free] = null_free
    return task, null, rank


def _shrink(candidates, low, high) -> LimitedRate:
    """Shape motion first, then (only if needed) the whole q̇, scaled into the bounds.

    ``candidates`` are (task part, null part, free joints) solutions of the EE task, the
    clamped one first and the unclamped minimum-norm one second: the first whose task part
    fits keeps the task whole and as much shape motion as fits; if none fits, the one that
    keeps the larger share of the task is scaled down.
    """
    for task, null, free in candidates:
        if np.all((task >= low - BOUND_SLACK) & (task <= high + BOUND_SLACK)):
            alpha = _largest_step(task, null, low, high)
            return LimitedRate(task + alpha * null, alpha * null, ~free, null_scale=alpha)
    scales = [_largest_step(np.zeros_like(task), task, low, high) for task, _, _ in candidates]
    best = int(np.argmax(scales))
    task, _, free = candidates[best]
    scale = scales[best]
    return LimitedRate(scale * task, np.zeros_like(task), ~free, 0.0, scale)


def _largest_step(start, direction, low, high) -> float:
    """The largest α ∈ [0, 1] with ``low ≤ start + α·direction ≤ high`` (start within them)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        up = np.where(direction > 0, (high - start) / direction, np.inf)
        down = np.where(direction < 0, (low - start) / direction, np.inf)
    return float(np.clip(min(up.min(), down.min()), 0.0, 1.0))
