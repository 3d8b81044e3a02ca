"""Robots on Pinocchio: loading, tip frames, task selectors and batched tip Jacobians."""

from .loading import available_robots, load_robot, robots_directory
from .planar_urdf import planar_urdf
from .robot import Robot
from .tasks import TASK_ROWS, task_rows

__all__ = [
    "TASK_ROWS",
    "Robot",
    "available_robots",
    "load_robot",
    "planar_urdf",
    "robots_directory",
    "task_rows",
]
