"""Boundary checks and small helpers shared by the index modules."""

from __future__ import annotations

import numpy as np

from .._validation import (
    as_float_array,
    check_finite,
    check_nonnegative,
    check_positive,
    check_vector,
)
from ..errors import InputError
from ..kinematics import Robot

#: Default distance (metres) within which the EE counts as on its target.
DEFAULT_TARGET_TOLERANCE = 1e-6


def position_task(rows: np.ndarray) -> bool:
    """Whether the task selector picks position rows only (rows 0..2 of [v; ω])."""
    return bool(np.all(np.asarray(rows) < 3))


def unit_factor(length_unit: float, rows: np.ndarray | None = None) -> float:
    """``1 / length_unit`` after validating it; the scale of a singular value in the new unit.

    Raises:
        InputError: ``length_unit`` is not finite and positive, or it is not 1 for a task with
            orientation rows (whose singular values mix metres and radians).
    """
    length_unit = check_positive(length_unit, "length_unit")
    if rows is not None and length_unit != 1.0 and not position_task(rows):
        raise InputError(
            f"length_unit={length_unit!r} needs a position-only task (its singular values are "
            "in metres per radian); this task has orientation rows, so use length_unit=1.0"
        )
    return 1.0 / length_unit


def check_weights(weights, n: int) -> np.ndarray:
    """Per-link weights a_1..a_{n−1}: ones by default; finite and non-negative."""
    if weights is None:
        return np.ones(n - 1)
    array = as_float_array(weights, "weights")
    if array.shape != (n - 1,):
        raise InputError(
            f"weights must have one entry per link 1..n-1, shape ({n - 1},), got shape "
            f"{array.shape}",
            name="weights",
        )
    check_finite(array, "weights")
    if np.any(array < 0):
        raise InputError(f"weights must be non-negative, got {array.tolist()}", name="weights")
    return array


def check_gain(value: float, name: str) -> float:
    """A finite, non-negative scalar gain."""
    return check_nonnegative(value, name)


def check_jacobians(jacobians, name: str = "jacobians") -> np.ndarray:
    """A Jacobian stack (..., n, m, n) with 0 < m < n, finite."""
    array = as_float_array(jacobians, name)
    if array.ndim < 3 or array.shape[-1] != array.shape[-3] or not 0 < array.shape[-2]:
        raise InputError(f"{name} must have shape (..., n, m, n), got shape {array.shape}")
    if array.shape[-2] >= array.shape[-1]:
        raise InputError(f"{name} must belong to a redundant arm (m < n), got shape {array.shape}")
    return check_finite(array, name)


def target_reached(
    robot: Robot, tips: np.ndarray, target, tolerance: float = DEFAULT_TARGET_TOLERANCE
) -> np.ndarray:
    """Whether the EE of each configuration is within ``tolerance`` (metres) of ``target``.

    Args:
        robot: the robot (its task rows say which EE coordinates the target gives).
        tips: (..., n + 1, 3) tip positions.
        target: (m,) task coordinates of the desired EE position, metres.
        tolerance: distance allowed, metres.

    Raises:
        InputError: a task with orientation rows, a target of the wrong shape or not finite, or a
            tolerance that is not positive.
    """
    if not position_task(robot.task_rows):
        raise InputError(
            f"target needs a position-only task; the task {robot.task!r} has orientation rows"
        )
    target = check_vector(target, robot.m, "target")
    if target.ndim != 1:
        raise InputError(f"target must have shape ({robot.m},), got shape {target.shape}")
    tolerance = check_positive(tolerance, "target_tolerance")
    ee = tips[..., -1, :][..., robot.task_rows]
    return np.linalg.norm(ee - target, axis=-1) <= tolerance


def check_reached(reached, batch: tuple[int, ...]) -> np.ndarray | None:
    """Validate an optional "EE reached its target" mask of the batch shape."""
    if reached is None:
        return None
    reached = np.asarray(reached, dtype=bool)
    if reached.shape != batch:
        raise InputError(f"reached must have shape {batch}, got shape {reached.shape}")
    return reached


def scalar_or_array(values: np.ndarray):
    """A 0-d result as a numpy scalar, anything else unchanged."""
    return values[()] if np.ndim(values) == 0 else values
