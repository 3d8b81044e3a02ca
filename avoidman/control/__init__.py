"""Controllers: no preview, single and multiple preview, path planning, the oracle, and the local
baselines (closest point, QP with velocity dampers), and the preview QP."""

from .base import Command, ControlContext, Controller, LoopState
from .closest_point import ClosestPoint
from .contacts import Contacts, arm_contacts
from .law import shape_error, tracking_law
from .planning import OraclePlanning, PathPlanning, Plan
from .preview import MultiplePreview, NoPreview, SinglePreview
from .preview_qp import PreviewQP
from .qp_damper import QPDamper
from .registry import (
    controller_class,
    controller_names,
    controller_parameters,
    make_controller,
    register_controller,
)

__all__ = [
    "ClosestPoint",
    "Command",
    "Contacts",
    "ControlContext",
    "Controller",
    "LoopState",
    "MultiplePreview",
    "NoPreview",
    "OraclePlanning",
    "PathPlanning",
    "Plan",
    "PreviewQP",
    "QPDamper",
    "SinglePreview",
    "arm_contacts",
    "controller_class",
    "controller_names",
    "controller_parameters",
    "make_controller",
    "register_controller",
    "shape_error",
    "tracking_law",
]
