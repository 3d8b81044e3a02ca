"""Controllers of the arm's shape: no preview, single and multiple preview, path planning."""

from .law import shape_error, tracking_law
from .planning import PathPlanning, Plan
from .preview import Command, ControlContext, Controller, MultiplePreview, NoPreview, SinglePreview

__all__ = [
    "Command",
    "ControlContext",
    "Controller",
    "MultiplePreview",
    "NoPreview",
    "PathPlanning",
    "Plan",
    "SinglePreview",
    "shape_error",
    "tracking_law",
]
