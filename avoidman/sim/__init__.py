"""Simulation: desired EE paths, the camera window, the control loop and its log."""

from .log import CollisionEvent, SimulationLog
from .loop import initial_configuration, simulate
from .paths import (
    FunctionPath,
    PA10Path,
    Path,
    PathSamples,
    Polyline,
    Reach,
    ReachViolation,
    check_path_reach,
    first_time,
    path_reach_violation,
    path_times,
    reach_bounds,
    sample,
)
from .window import PreviewWindow

__all__ = [
    "CollisionEvent",
    "FunctionPath",
    "PA10Path",
    "Path",
    "PathSamples",
    "Polyline",
    "PreviewWindow",
    "Reach",
    "ReachViolation",
    "SimulationLog",
    "check_path_reach",
    "first_time",
    "initial_configuration",
    "path_reach_violation",
    "path_times",
    "reach_bounds",
    "sample",
    "simulate",
]
