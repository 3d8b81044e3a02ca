"""The live meshcat view: robot, avoidance ellipsoids, scene, path, camera window and ghosts.

One module per concept: :mod:`.server` (the local server, ``python -m``), :mod:`.transport`
(the non-blocking connection), :mod:`.encoder` (msgpack in numpy passes), :mod:`.recording`
(the bounded animation), :mod:`.pacing` (real time), :mod:`.viewer` (the :class:`Viewer`) and
the pieces it draws with (:mod:`.robot_layer`, :mod:`.overlays`, :mod:`.objects`,
:mod:`.camera`, :mod:`.style`, :mod:`.shapes`).
"""

import importlib
import warnings

with warnings.catch_warnings():  # meshcat's server module imports a deprecated pyzmq module
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat  # noqa: F401

# names resolved on first use, so that ``python -m avoidman.viz.meshcat.server`` runs the
# server module without importing it (and the viewer) first
_SOURCES = {
    "WINDOW_SEGMENTS": "overlays",
    "Pacer": "pacing",
    "DEFAULT_BUDGET": "recording",
    "Recording": "recording",
    "COLOR_COMPLETE": "style",
    "COLOR_FOV": "style",
    "COLOR_SEEN": "style",
    "COLOR_GHOST": "style",
    "COLOR_MANIPULABILITY": "style",
    "COLOR_OBJECT": "style",
    "COLOR_PARTIAL": "style",
    "COLOR_PATH": "style",
    "COLOR_WINDOW": "style",
    "LEGEND": "style",
    "ViewerWarning": "transport",
    "Viewer": "viewer",
    "WorldView": "world",
}


def __getattr__(name: str):
    if name in _SOURCES:
        module = importlib.import_module(f"{__name__}.{_SOURCES[name]}")
        value = globals()[name] = getattr(module, name)
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "COLOR_COMPLETE",
    "COLOR_FOV",
    "COLOR_GHOST",
    "COLOR_MANIPULABILITY",
    "COLOR_OBJECT",
    "COLOR_PARTIAL",
    "COLOR_PATH",
    "COLOR_SEEN",
    "COLOR_WINDOW",
    "DEFAULT_BUDGET",
    "LEGEND",
    "WINDOW_SEGMENTS",
    "Pacer",
    "Recording",
    "Viewer",
    "ViewerWarning",
    "WorldView",
]
