"""Indices of a configuration: V_i, AMSI ¹E, the singular-value sum ¹E′, manipulability, U, AMSIP."""

from .amsi import amsi, amsi_from_jacobians
from .amsip import amsip, amsip_from_kinematics
from .manipulability import (
    LinkEllipsoids,
    manipulability,
    manipulability_ellipsoids,
    manipulability_from_jacobians,
)
from .measure import (
    avoidance_singular_values,
    link_measures,
    link_measures_from_jacobians,
    measures_from_singular_values,
)
from .potential import potential, potential_from_tips
from .sv_sum import singular_value_sum, singular_value_sum_from_jacobians

__all__ = [
    "LinkEllipsoids",
    "amsi",
    "amsi_from_jacobians",
    "amsip",
    "amsip_from_kinematics",
    "avoidance_singular_values",
    "link_measures",
    "link_measures_from_jacobians",
    "manipulability",
    "manipulability_ellipsoids",
    "manipulability_from_jacobians",
    "measures_from_singular_values",
    "potential",
    "potential_from_tips",
    "singular_value_sum",
    "singular_value_sum_from_jacobians",
]
