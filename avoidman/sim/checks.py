"""What :func:`~avoidman.sim.simulate` checks before a run: the arm, the path, the numbers.

A run that cannot succeed is refused before any work: an arm that is not redundant, a path of
the wrong dimension or faster than the arm can follow, a bad duration, gain or seed, and more
control periods than :data:`MAX_STEPS` (a bound on rate × duration).
"""

from __future__ import annotations

import math

import numpy as np

from .._validation import (
    check_count,
    check_nonnegative,
    check_positive,
    check_seed,
    finite_array,
)
from ..errors import InputError, ResourceLimitError
from ..kinematics import check_robot
from .paths import Path, path_times

#: The most control periods one run may take (the log holds every one of them): 10⁶ periods
#: are 9.3 hours of simulated time at 30 Hz.
MAX_STEPS = 1_000_000

#: The most integration steps per control period.
MAX_SUBSTEPS = 1000


def simulation_steps(duration: float, dt: float, name: str = "duration") -> int:
    """The number of control periods of a run, ``round(duration / dt) + 1``.

    Raises:
        InputError: a duration or period that is not a finite positive number.
        ResourceLimitError: more than :data:`MAX_STEPS` periods (rate × duration too large).
    """
    duration = check_positive(duration, name, "seconds")
    dt = check_positive(dt, "dt", "seconds")
    ratio = duration / dt
    if not ratio < MAX_STEPS:  # also catches an overflow to inf
        raise ResourceLimitError(
            f"control periods ({name} {duration:g} s × rate {1.0 / dt:g} Hz)",
            f"{ratio:.6g}",
            MAX_STEPS,
        )
    return round(ratio) + 1


def ee_speed_bound(robot) -> float:
    """An upper bound of the EE speed the arm can reach within its joint velocity limits.

    .. math::

        \\|\\dot r\\| = \\Big\\|\\sum_j J_{:,j}\\, \\dot q_j\\Big\\|
        \\le \\sum_j \\bar{\\dot q}_j\\, \\rho_j,

    with :math:`\\bar{\\dot q}_j` the velocity limit of joint j and :math:`\\rho_j` its lever
    arm: for a revolute joint the length of the chain from its origin to the EE (the sum of the
    distances between consecutive joint origins and the EE offset, docs/theory.md §2; a
    prismatic joint further out adds its stroke), 1 for a prismatic joint. ``inf`` when a limit
    is unbounded.
    """
    chain = robot.chain
    revolute = np.asarray(chain.revolute, dtype=bool)
    stroke = np.where(revolute, 0.0, np.maximum(np.abs(robot.lower), np.abs(robot.upper)))
    segments = [
        float(np.linalg.norm(chain.placement_translation[k + 1])) + stroke[k + 1]
        for k in range(robot.n - 1)
    ]
    segments.append(float(np.linalg.norm(chain.tip_offset[-1])))
    lever = np.cumsum(segments[::-1])[::-1]  # from joint j's origin to the EE
    arms = np.where(revolute, lever, 1.0)
    return float(np.sum(np.asarray(robot.velocity_limit, dtype=float) * arms))


def check_robot_and_path(robot, path) -> None:
    """The arm must be redundant and the path an avoidman path of the task's dimension.

    Raises:
        InputError: a non-redundant arm, a path that is not a :class:`~avoidman.sim.Path`, or of
            the wrong dimension.
    """
    check_robot(robot).require_redundant()
    if not isinstance(path, Path):
        raise InputError(
            f"must be an avoidman path (Polyline, PA10Path, ...), got {type(path).__name__}",
            name="path",
        )
    if path.dimension != robot.m:
        raise InputError(
            f"the path has {path.dimension} coordinates but the robot's task {robot.task!r} has "
            f"m = {robot.m}",
            name="path",
        )


def check_path_speed(robot, path, duration: float) -> None:
    """The EE must be able to follow the path over [0, duration] within the joint velocity
    limits: its speed ‖ṙ_d‖ at most :func:`ee_speed_bound` (a necessary condition).

    Raises:
        InputError: the path is faster than the bound somewhere (naming the time and speed).
    """
    bound = ee_speed_bound(robot)
    if not math.isfinite(bound):
        return
    times = path_times(path, min(duration, path.duration))
    speed = np.hypot.reduce(np.atleast_2d(path.velocity(times)), axis=-1)  # no overflow
    fastest = int(np.argmax(speed))
    if not speed[fastest] <= bound:
        raise InputError(
            f"the path moves at {speed[fastest]:.6g} m/s at t = {times[fastest]:.6g} s, faster "
            f"than the end-effector of {robot.name} can move within its joint velocity limits "
            f"(at most {bound:.6g} m/s): the arm cannot follow it",
            name="path speed",
        )


def check_gain(kp, m: int, name: str = "kp"):
    """K_p: a finite number ≥ 0, or m of them; returned as a float or an (m,) array."""
    gains = finite_array(kp, name)
    if gains.ndim == 0:
        return check_nonnegative(float(gains), name, "1/s")
    if gains.shape != (m,):
        raise InputError(f"must be one number or {m} numbers, got shape {gains.shape}", name=name)
    if np.any(gains < 0.0):
        raise InputError(f"must be >= 0, got {gains.tolist()}", name=name)
    return gains


def check_run(robot, path, *, duration, dt, kp, seed, substeps):
    """Every check of :func:`~avoidman.sim.simulate` before its first period.

    Returns:
        ``(duration, steps, kp, seed, substeps)``, validated (duration defaults to the path's).
    """
    check_robot_and_path(robot, path)
    duration = path.duration if duration is None else duration
    steps = simulation_steps(duration, dt)
    check_path_speed(robot, path, duration)
    return (
        float(duration),
        steps,
        check_gain(kp, robot.m),
        check_seed(seed, "seed", optional=False),
        check_count(substeps, "substeps", minimum=1, limit=MAX_SUBSTEPS),
    )
