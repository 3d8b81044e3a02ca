"""Robots on Pinocchio: loading, tip frames, task selectors and batched tip Jacobians."""

from .link_point import PointJacobian, segment_point_jacobian
from .loading import MAX_JOINTS, available_robots, load_robot
from .planar_urdf import planar_urdf
from .robot import Robot, check_robot
from .tasks import TASK_ROWS, task_rows
from .urdf_validation import UrdfTree, read_urdf, validate_urdf
from .zoo import ZOO, ZooRobot, robots_directory

__all__ = [
    "MAX_JOINTS",
    "TASK_ROWS",
    "ZOO",
    "PointJacobian",
    "Robot",
    "UrdfTree",
    "ZooRobot",
    "available_robots",
    "check_robot",
    "load_robot",
    "planar_urdf",
    "read_urdf",
    "robots_directory",
    "segment_point_jacobian",
    "task_rows",
    "validate_urdf",
]
