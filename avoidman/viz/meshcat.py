"""The live meshcat view under the name the issues use: ``avoidman.viz.meshcat.Viewer``."""

from .meshcat_viewer import (
    COLOR_COMPLETE,
    COLOR_GHOST,
    COLOR_MANIPULABILITY,
    COLOR_OBJECT,
    COLOR_PARTIAL,
    COLOR_PATH,
    COLOR_WINDOW,
    Viewer,
    ViewerWarning,
)

__all__ = [
    "COLOR_COMPLETE",
    "COLOR_GHOST",
    "COLOR_MANIPULABILITY",
    "COLOR_OBJECT",
    "COLOR_PARTIAL",
    "COLOR_PATH",
    "COLOR_WINDOW",
    "Viewer",
    "ViewerWarning",
]
