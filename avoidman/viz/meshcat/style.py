"""The view's legend: what each colour means, and the materials drawn with them."""

from __future__ import annotations

import meshcat.geometry as g

COLOR_COMPLETE = 0x2CA02C
"""Green: a complete avoidance ellipsoid (rank m, every avoidance velocity is realizable)."""
COLOR_PARTIAL = 0xD62AD6
"""Magenta: a partial ellipsoid (0 < rank < m: a disc or a segment; only its span is realizable)."""
COLOR_MANIPULABILITY = 0x17BECF
"""Cyan, translucent: the classical manipulability ellipsoid of J_i at the same tip."""
COLOR_OBJECT = 0x8C564B
"""Brown: working objects; their potential shells in the same colour, translucent."""
COLOR_PATH = 0x333333
"""Dark grey line: the desired end-effector path."""
COLOR_WINDOW = 0xE41A1C
"""Red tube: the part of the path inside the camera window."""
COLOR_GHOST = 0x7F7F7F
"""Translucent grey: ghost arms (the GA's future optimal shapes)."""
COLOR_FOV = 0x1F77B4
"""Blue, translucent: the camera's field of view (the tube around the visible path)."""
COLOR_SEEN = 0xFFB000
"""Amber, translucent halo: an object the controller's camera sees at that time."""
COLOR_STICKS = 0x999999
"""Grey: the links of a robot without geometry, drawn as sticks."""

ROBOT_OPACITY = 0.35
"""The robot's geometry is drawn this opaque, so that ellipsoids inside its links show."""

LEGEND = {
    "complete avoidance ellipsoid (rank m)": COLOR_COMPLETE,
    "partial avoidance ellipsoid (0 < rank < m: disc or segment)": COLOR_PARTIAL,
    "manipulability ellipsoid of J_i (optional)": COLOR_MANIPULABILITY,
    "working object and its potential shells": COLOR_OBJECT,
    "desired end-effector path": COLOR_PATH,
    "path inside the camera window": COLOR_WINDOW,
    "ghost arms: future optimal shapes": COLOR_GHOST,
    "camera's field of view (moving worlds)": COLOR_FOV,
    "halo: an object the camera sees now": COLOR_SEEN,
}
"""What each colour means (the README legend)."""


def rgb(color: int) -> tuple[float, float, float]:
    """A colour 0xRRGGBB as RGB in [0, 1]."""
    return ((color >> 16) & 255) / 255.0, ((color >> 8) & 255) / 255.0, (color & 255) / 255.0


def _scaled(color: int, factor: float) -> int:
    r, gr, b = (color >> 16) & 255, (color >> 8) & 255, color & 255
    return (int(r * factor) << 16) | (int(gr * factor) << 8) | int(b * factor)


def material(color: int, *, opacity: float = 1.0, emissive: float = 0.45) -> g.MeshLambertMaterial:
    """Lambert shading with part of the colour emitted, so the hue survives the lighting."""
    return g.MeshLambertMaterial(
        color=color,
        emissive=_scaled(color, emissive),
        opacity=opacity,
        transparent=opacity < 1.0,
        side=0,
        depthWrite=opacity >= 1.0,
    )


def shell_material(layers: int) -> g.MeshBasicMaterial:
    """The translucent material of potential shells (fainter when there are many layers)."""
    return g.MeshBasicMaterial(
        color=COLOR_OBJECT,
        opacity=min(0.5, 0.6 / max(layers, 1)),
        transparent=True,
        depthWrite=False,
    )
