"""Placing meshcat's browser camera: at a point looking at a target, or framing some points."""

from __future__ import annotations

import math

import numpy as np
from meshcat.commands import SetProperty, SetTransform
from meshcat.path import Path as MeshcatPath

GRID_HALF = 10.0
"""Half the side of meshcat's grid (metres): the camera stays outside it."""


def camera_commands(
    root: MeshcatPath, position, target, fov_degrees: float | None, near: float | None
) -> list:
    """The meshcat commands that put the camera at ``position`` looking at ``target`` (z up).

    meshcat's orbit controls always look at (and turn around) the browser's origin, so the
    scene (``/meshcat``, the grid and the axes) is shifted by ``-target``; coordinates of the
    scene stay the robot's. The camera lives in a y-up frame rotated by +90° about x: an
    offset (x, y, z) is (x, z, -y) there.
    """
    offset = np.asarray(position, dtype=float) - np.asarray(target, dtype=float)
    local = [float(offset[0]), float(offset[2]), float(-offset[1])]
    camera = root.append("/Cameras/default/rotated/<object>")
    commands = [SetProperty("position", local, camera)]
    if fov_degrees is not None:
        commands.append(SetProperty("fov", float(fov_degrees), camera))
    if near is not None:
        commands.append(SetProperty("near", float(near), camera))
    shift = np.eye(4)
    shift[:3, 3] = -np.asarray(target, dtype=float)
    for node in ("/Grid", "/Axes", "/meshcat"):  # in this order in the scene tree
        commands.append(SetTransform(shift, root.append(node)))
    return commands


def framing(points: np.ndarray, direction, reach: float, max_fov_degrees: float = 50.0):
    r"""Camera position, target, vertical field of view and near distance framing ``points``.

    The target is the centre of the points' bounding box, of radius :math:`r` (at least a
    tenth of ``reach``, with 10 % margin); the camera stands at distance
    :math:`d = r / \sin(\mathrm{fov}_{max}/2)` along ``direction``, or further so that the
    whole grid lies in front of it (software renderers drop grid lines that cross the camera
    plane), the field of view narrowing to keep the framing, :math:`2 \arcsin(r/d)`.

    Returns:
        ``(position, target, fov_degrees, near)``.
    """
    low, high = points.min(axis=0), points.max(axis=0)
    target = (low + high) / 2.0
    radius = 1.1 * max(float(np.linalg.norm(high - low)) / 2.0, 0.1 * reach)
    direction = np.asarray(direction, dtype=float)
    direction = direction / np.linalg.norm(direction)
    distance = radius / math.sin(math.radians(max_fov_degrees) / 2.0)
    sides = (-GRID_HALF, GRID_HALF)
    corners = np.array([[x, y, 0.0] for x in sides for y in sides])
    distance = max(distance, float(np.max((corners - target) @ direction)) + 0.5)
    fov = 2.0 * math.degrees(math.asin(min(radius / distance, 0.95)))
    near = max(0.01, min(0.05 * distance, distance - 2.0 * radius))
    return target + distance * direction, target, fov, near


_CUBE_CORNERS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)


def box_corners(matrices: np.ndarray) -> np.ndarray:
    """The corners (8k, 3) of the boxes around k unit spheres mapped by ``matrices`` (k, 4, 4)."""
    corners = _CUBE_CORNERS @ matrices[:, :3, :3].transpose(0, 2, 1)
    return (corners + matrices[:, None, :3, 3]).reshape(-1, 3)
