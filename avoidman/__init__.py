"""avoidman: avoidance manipulability of redundant robot arms, on Pinocchio."""

from .analysis import AvoidanceAnalysis, SingularityWarning, analyze, plural
from .indices import amsi, amsip, link_measures, manipulability, potential, singular_value_sum
from .kinematics import Robot, available_robots, load_robot
from .nullspace import Ellipsoid

__version__ = "0.1.0"

__all__ = [
    "AvoidanceAnalysis",
    "Ellipsoid",
    "Robot",
    "SingularityWarning",
    "__version__",
    "amsi",
    "amsip",
    "analyze",
    "available_robots",
    "link_measures",
    "load_robot",
    "manipulability",
    "plural",
    "potential",
    "singular_value_sum",
]
