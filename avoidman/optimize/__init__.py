"""Redundancy parametrization, inverse kinematics, distribution maps and the 1-step GA."""

from .maps import DistributionMap, Peak, distribution_map
from .planar_ik import planar_chain_points, planar_ik, two_link_ik, wrap_angle

__all__ = [
    "DistributionMap",
    "Peak",
    "distribution_map",
    "planar_chain_points",
    "planar_ik",
    "two_link_ik",
    "wrap_angle",
]
