"""avoidman: avoidance manipulability of redundant robot arms, on Pinocchio."""

from . import errors
from .analysis import AvoidanceAnalysis, SingularityWarning, analyze, plural
from .errors import AvoidmanError, ScenarioError
from .indices import amsi, amsip, link_measures, manipulability, potential, singular_value_sum
from .kinematics import Robot, available_robots, load_robot
from .nullspace import Ellipsoid
from .optimize import OneStepGA, Parametrization, distribution_map
from .scenario import Scenario, available_scenarios, load_scenario

__version__ = "0.1.0"

__all__ = [
    "AvoidanceAnalysis",
    "AvoidmanError",
    "Ellipsoid",
    "OneStepGA",
    "Parametrization",
    "Robot",
    "Scenario",
    "ScenarioError",
    "SingularityWarning",
    "__version__",
    "amsi",
    "amsip",
    "analyze",
    "available_robots",
    "available_scenarios",
    "distribution_map",
    "errors",
    "link_measures",
    "load_robot",
    "load_scenario",
    "manipulability",
    "plural",
    "potential",
    "singular_value_sum",
]
