"""AMSIP: AMSI with the potential penalty of the working objects, ¹S = k_e ¹E + k_u U (docs/theory.md §4)."""

from __future__ import annotations

import numpy as np

from .. import engine
from .. import nullspace as ns
from ..errors import InputError
from ..kinematics import check_robot
from .amsi import amsi_unchecked
from .checks import (
    DEFAULT_TARGET_TOLERANCE,
    check_gain,
    check_jacobians,
    check_reached,
    check_weights,
    scalar_or_array,
    target_reached,
    unit_factor,
)
from .potential import check_scene


def amsip_unchecked(
    tips, jacobians, scene, ke, ku, weights, length_unit, strict, rtol, reached=None
):
    """¹S for trusted inputs (the array layer that maps and the GA call)."""
    values = ku * engine.potential(scene, tips)
    if ke != 0.0:
        values = values + ke * amsi_unchecked(
            jacobians, weights, length_unit, strict, rtol, reached
        )
    return values


def amsip_from_kinematics(
    tips,
    jacobians,
    scene,
    ke: float = 1.0,
    ku: float = 1.0,
    weights=None,
    length_unit: float = 1.0,
    strict: bool = False,
    rtol: float = ns.DEFAULT_RTOL,
    reached=None,
) -> np.ndarray:
    """¹S from precomputed tips (..., n + 1, 3) and Jacobians (..., n, m, n); see :func:`amsip`.

    Args:
        tips: base point and link tips, metres.
        jacobians: J_1 .. J_n, SI units.
        scene: an :class:`avoidman.scene.Scene`.
        ke, ku: gains k_e, k_u (finite, non-negative).
        weights, length_unit, strict, rtol: as :func:`~avoidman.indices.amsi`.
        reached: optional bool (...,): ¹E = 0 where False (U still counts).

    Returns:
        (...,) ¹S.
    """
    jacobians = check_jacobians(jacobians)
    scene = check_scene(scene)
    weights = check_weights(weights, jacobians.shape[-1])
    unit_factor(length_unit)
    ke, ku = check_gain(ke, "ke"), check_gain(ku, "ku")
    tips = np.asarray(tips, dtype=float)
    if tips.shape[:-2] != jacobians.shape[:-3] or tips.shape[-2] != jacobians.shape[-1] + 1:
        raise InputError(
            f"tips must have shape {(*jacobians.shape[:-3], jacobians.shape[-1] + 1, 3)} to match "
            f"jacobians {jacobians.shape}, got shape {tips.shape}"
        )
    reached = check_reached(reached, jacobians.shape[:-3])
    values = amsip_unchecked(
        tips, jacobians, scene, ke, ku, weights, length_unit, bool(strict), rtol, reached
    )
    return scalar_or_array(values)


def amsip(
    robot,
    q,
    scene,
    ke: float = 1.0,
    ku: float = 1.0,
    weights=None,
    length_unit: float = 1.0,
    strict: bool = False,
    target=None,
    target_tolerance: float = DEFAULT_TARGET_TOLERANCE,
    rtol: float = ns.DEFAULT_RTOL,
):
    """Avoidance manipulability shape index with potential (AMSIP), docs/theory.md §4.

    .. math::

        {}^1S = k_e\\, {}^1E + k_u\\, U,\\qquad
        {}^1E = \\sum_{i=1}^{n-1} a_i V_i,\\qquad U = \\sum_{ij} a(s_{ij}) \\le 0

    S < 0 marks a shape that is too close to an object or collides with it. ¹E is in
    ``length_unit`` (see :func:`~avoidman.indices.amsi`); U is a plain number, so the balance of
    the two terms depends on the unit (the published values use centimetres). Where a target is
    given and missed, ¹E = 0 and S = k_u U.

    Args:
        robot: a loaded :class:`~avoidman.kinematics.Robot`.
        q: configuration (n,) or batch (B, n).
        scene: an :class:`avoidman.scene.Scene`, in metres.
        ke, ku: gains k_e, k_u (default 1, finite, non-negative).
        weights, length_unit, strict, target, target_tolerance, rtol: as
            :func:`~avoidman.indices.amsi`.

    Returns:
        A numpy scalar for q (n,), an array (B,) for a batch.

    Raises:
        TypeError: ``scene`` is not a Scene.
        ValueError: as :func:`~avoidman.indices.amsi`, or a negative or non-finite gain.
    """
    robot = check_robot(robot)
    scene = check_scene(scene)
    weights = check_weights(weights, robot.n)
    unit_factor(length_unit, robot.task_rows)
    ke, ku = check_gain(ke, "ke"), check_gain(ku, "ku")
    tips, jacobians = engine.kinematics(robot, robot.check_q(q))
    reached = None if target is None else target_reached(robot, tips, target, target_tolerance)
    values = amsip_unchecked(
        tips, jacobians, scene, ke, ku, weights, length_unit, bool(strict), rtol, reached
    )
    return scalar_or_array(values)
