"""Controllers of the arm's shape: no preview, single and multiple preview, path planning, the oracle."""

from .base import Command, ControlContext, Controller, LoopState
from .law import shape_error, tracking_law
from .planning import OraclePlanning, PathPlanning, Plan
from .preview import MultiplePreview, NoPreview, SinglePreview
from .registry import (
    controller_class,
    controller_names,
    controller_parameters,
    make_controller,
    register_controller,
)

__all__ = [
    "Command",
    "ControlContext",
    "Controller",
    "LoopState",
    "MultiplePreview",
    "NoPreview",
    "OraclePlanning",
    "PathPlanning",
    "Plan",
    "SinglePreview",
    "controller_class",
    "controller_names",
    "controller_parameters",
    "make_controller",
    "register_controller",
    "shape_error",
    "tracking_law",
]
