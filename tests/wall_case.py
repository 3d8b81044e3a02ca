"""A PA10 case shared by the baselines' tests: a short path under a wall above the EE."""

import numpy as np

from avoidman.scene import Box, Scene
from avoidman.sim.paths import Polyline


def pa10_under_a_wall(robot):
    """``(q0, path, scene)``: 15 cm along y at 5 cm/s, a 10 cm slab 25 cm above the EE."""
    q0 = np.array([0.3, 0.6, 0.2, 1.2, 0.1, 0.8, 0.0])
    start = robot.ee_position(q0)
    path = Polyline(np.array([start, start + np.array([0.0, 0.15, 0.0])]), speed=0.05)
    return q0, path, Scene(Box(start + np.array([0.0, 0.0, 0.25]), [1.0, 1.0, 0.1]))
