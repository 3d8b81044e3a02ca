"""AMSI: the avoidance manipulability shape index ¹E = Σ a_i V_i (docs/theory.md §4)."""

from __future__ import annotations

import numpy as np

from .. import engine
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
from .measure import avoidance_singular_values, measures_from_singular_values


def amsi_unchecked(jacobians, weights, length_unit, strict, rtol, reached=None) -> np.ndarray:
    """¹E for trusted inputs (the array layer that maps and the GA call), on the engine in force."""
    values = engine.amsi_values(jacobians, weights, length_unit, strict, rtol)
    if values is None:
        sigma, rank = avoidance_singular_values(jacobians, rtol, links=slice(0, -1))
        values = measures_from_singular_values(sigma, rank, length_unit, strict) @ weights
    return values if reached is None else np.where(reached, values, 0.0)


def amsi_from_jacobians(
    jacobians,
    weights=None,
    length_unit: float = 1.0,
    strict: bool = False,
    rtol: float = ns.DEFAULT_RTOL,
    reached=None,
) -> np.ndarray:
    """¹E from a precomputed Jacobian stack; see :func:`amsi`.

    .. math::

        {}^1E = \\sum_{i=1}^{n-1} a_i V_i

    Args:
        jacobians: J_1 .. J_n, (..., n, m, n), SI units.
        weights: a_1 .. a_{n−1} (default ones).
        length_unit: metres per reporting unit.
        strict: strict measure (see :func:`~avoidman.indices.link_measures`).
        rtol: relative rank tolerance.
        reached: optional bool (...,): ¹E = 0 where False (the EE missed its target).

    Returns:
        (...,) ¹E.

    Raises:
        ValueError: a malformed stack, weights of the wrong length, a bad ``length_unit`` or a
            ``reached`` mask of the wrong shape.
    """
    jacobians = check_jacobians(jacobians)
    weights = check_weights(weights, jacobians.shape[-1])
    unit_factor(length_unit)
    reached = check_reached(reached, jacobians.shape[:-3])
    return scalar_or_array(
        amsi_unchecked(jacobians, weights, length_unit, bool(strict), rtol, reached)
    )


def amsi(
    robot,
    q,
    weights=None,
    length_unit: float = 1.0,
    strict: bool = False,
    target=None,
    target_tolerance: float = DEFAULT_TARGET_TOLERANCE,
    rtol: float = ns.DEFAULT_RTOL,
):
    """Avoidance manipulability shape index (AMSI) of a configuration or a batch (docs/theory.md §4).

    .. math::

        {}^1E = \\sum_{i=1}^{n-1} a_i V_i,\\qquad
        V_i = c_r \\prod_{j=1}^{r} \\sigma_{ij}\\big({}^1M_i\\big),\\qquad
        {}^1M_i = J_i (I_n - J_n^+ J_n)

    and ¹E = 0 where a target is given and the EE misses it. Values are in ``length_unit``:
    singular values scale by 1/ℓ, V_i by (1/ℓ)^r, so ``length_unit=0.01`` gives the published
    centimetre values for links of 100 cm.

    Args:
        robot: a loaded :class:`~avoidman.kinematics.Robot`.
        q: configuration (n,) or batch (B, n).
        weights: a_1 .. a_{n−1}, finite and non-negative (default ones).
        length_unit: metres per reporting unit (e.g. 0.01 for centimetres).
        strict: strict measure V_i = c_m ∏_{j≤m} σ_ij (zero when rank ¹M_i < m).
        target: optional desired EE task position (m,), metres.
        target_tolerance: distance (metres) within which the EE is on the target.
        rtol: relative rank tolerance (see :func:`avoidman.nullspace.rank_tolerance`).

    Returns:
        A numpy scalar for q (n,), an array (B,) for a batch.

    Raises:
        ValueError: q of the wrong shape or with NaN, weights not of length n − 1, a
            non-positive ``length_unit``, or a target of the wrong dimension or with NaN.
    """
    robot = check_robot(robot)
    weights = check_weights(weights, robot.n)
    unit_factor(length_unit, robot.task_rows)
    tips, jacobians = engine.kinematics(robot, robot.check_q(q))
    reached = None if target is None else target_reached(robot, tips, target, target_tolerance)
    return scalar_or_array(
        amsi_unchecked(jacobians, weights, length_unit, bool(strict), rtol, reached)
    )
