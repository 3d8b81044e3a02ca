"""Redundancy parametrization, inverse kinematics, distribution maps and the 1-step GA."""

from .ga import GAResult, OneStepGA, local_search
from .maps import DistributionMap, Peak, distribution_map
from .newton_ik import NewtonIK
from .parametrization import Parametrization
from .planar_ik import planar_chain_points, planar_ik, two_link_ik, wrap_angle

__all__ = [
    "DistributionMap",
    "GAResult",
    "NewtonIK",
    "OneStepGA",
    "Parametrization",
    "Peak",
    "distribution_map",
    "local_search",
    "planar_chain_points",
    "planar_ik",
    "two_link_ik",
    "wrap_angle",
]
