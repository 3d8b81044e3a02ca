"""The singular-value sum ¹E′ = Σ_i Σ_j σ_ij, AMSI's easier but slenderness-blind rival (docs/theory.md §4)."""

from __future__ import annotations

import numpy as np

from .. import nullspace as ns
from ..kinematics import check_robot
from .checks import (
    DEFAULT_TARGET_TOLERANCE,
    check_jacobians,
    check_reached,
    check_weights,
    scalar_or_array,
    target_reached,
    unit_factor,
)
from .measure import avoidance_singular_values


def singular_value_sum_unchecked(jacobians, weights, length_unit, rtol, reached=None) -> np.ndarray:
    """¹E′ for trusted inputs."""
    sigma, _ = avoidance_singular_values(jacobians, rtol, links=slice(0, -1))
    values = sigma.sum(axis=-1) @ weights
    if length_unit != 1.0:
        values = values * (1.0 / length_unit)
    return values if reached is None else np.where(reached, values, 0.0)


def singular_value_sum_from_jacobians(
    jacobians,
    weights=None,
    length_unit: float = 1.0,
    rtol: float = ns.DEFAULT_RTOL,
    reached=None,
) -> np.ndarray:
    """¹E′ from a precomputed Jacobian stack; see :func:`singular_value_sum`.

    Args:
        jacobians: J_1 .. J_n, (..., n, m, n), SI units.
        weights: a_1 .. a_{n−1} (default ones).
        length_unit: metres per reporting unit.
        rtol: relative rank tolerance.
        reached: optional bool (...,): ¹E′ = 0 where False.

    Returns:
        (...,) ¹E′.
    """
    jacobians = check_jacobians(jacobians)
    weights = check_weights(weights, jacobians.shape[-1])
    unit_factor(length_unit)
    reached = check_reached(reached, jacobians.shape[:-3])
    return scalar_or_array(
        singular_value_sum_unchecked(jacobians, weights, length_unit, rtol, reached)
    )


def singular_value_sum(
    robot,
    q,
    weights=None,
    length_unit: float = 1.0,
    target=None,
    target_tolerance: float = DEFAULT_TARGET_TOLERANCE,
    rtol: float = ns.DEFAULT_RTOL,
):
    """Singular-value sum of the first avoidance matrices (docs/theory.md §4).

    .. math::

        {}^1E' = \\sum_{i=1}^{n-1} a_i \\sum_{j:\\ \\sigma_{ij} > \\tau} \\sigma_{ij}\\big({}^1M_i\\big)

    (a_i = 1 by default; ¹M_n = 0 adds nothing). Easier to compute than ¹E but blind to slender
    ellipsoids: a segment of length 2σ and a round ellipse with the same σ sum count alike.
    ¹E′ = 0 where a target is given and the EE misses it.

    Args:
        robot: a loaded :class:`~avoidman.kinematics.Robot`.
        q: configuration (n,) or batch (B, n).
        weights: a_1 .. a_{n−1}, finite and non-negative (default ones).
        length_unit: metres per reporting unit (σ / ℓ).
        target: optional desired EE task position (m,), metres.
        target_tolerance: distance (metres) within which the EE is on the target.
        rtol: relative rank tolerance.

    Returns:
        A numpy scalar for q (n,), an array (B,) for a batch.

    Raises:
        ValueError: as :func:`~avoidman.indices.amsi`.
    """
    robot = check_robot(robot)
    weights = check_weights(weights, robot.n)
    unit_factor(length_unit, robot.task_rows)
    tips, jacobians = robot.kinematics(robot.check_q(q))
    reached = None if target is None else target_reached(robot, tips, target, target_tolerance)
    return scalar_or_array(
        singular_value_sum_unchecked(jacobians, weights, length_unit, rtol, reached)
    )
