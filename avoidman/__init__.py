"""avoidman: avoidance manipulability of redundant robot arms, on Pinocchio."""

from .analysis import AvoidanceAnalysis, SingularityWarning, analyze, plural
from .kinematics import Robot, available_robots, load_robot
from .nullspace import Ellipsoid

__version__ = "0.1.0"

__all__ = [
    "AvoidanceAnalysis",
    "Ellipsoid",
    "Robot",
    "SingularityWarning",
    "__version__",
    "analyze",
    "available_robots",
    "load_robot",
    "plural",
]
