"""The potential U of an arm shape near the working objects (docs/theory.md §4)."""

from __future__ import annotations

import numpy as np

from ..errors import WrongTypeError
from ..kinematics import check_robot
from ..scene import Scene
from .checks import scalar_or_array


def check_scene(scene) -> Scene:
    if not isinstance(scene, Scene):
        raise WrongTypeError(
            f"scene must be an avoidman.scene.Scene (working objects and potential shells), "
            f"got {type(scene).__name__}"
        )
    return scene


def potential_from_tips(tips, scene) -> np.ndarray:
    """U from precomputed tip positions (..., n + 1, 3); see :func:`potential`."""
    return scalar_or_array(check_scene(scene).potential(tips))


def potential(robot, q, scene):
    """Potential of the arm's shape in the shells around the working objects.

    .. math::

        U = \\sum_{i=1}^{n} \\sum_{j} a(s_{ij}),\\qquad
        a(s) = \\begin{cases} v_k & s \\in u_k \\\\ 0 & \\text{otherwise} \\end{cases},
        \\qquad v_0 < v_1 < \\dots < v_K < 0

    (docs/theory.md §4) over the points s_ij spread evenly along every link, joints included
    (``scene.points_per_link`` per link). U = 0 far from every object; a point in u_0 (inside an
    object) is a collision and adds v_0.

    Args:
        robot: a loaded :class:`~avoidman.kinematics.Robot`.
        q: configuration (n,) or batch (B, n).
        scene: an :class:`avoidman.scene.Scene`, in metres.

    Returns:
        A numpy scalar for q (n,), an array (B,) for a batch.

    Raises:
        WrongTypeError: ``scene`` is not a Scene.
        ValueError: q of the wrong shape or with NaN.
    """
    robot = check_robot(robot)
    scene = check_scene(scene)
    return scalar_or_array(scene.potential(robot.tip_positions(robot.check_q(q))))
