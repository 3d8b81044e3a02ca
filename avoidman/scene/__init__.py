"""Working objects, potential shells, points along links, exact link distances, collisions, and
moving objects."""

from avoidman.scene.closest import ClosestPoints
from avoidman.scene.dynamic import DynamicScene, MovingObject
from avoidman.scene.link_points import points_along_links
from avoidman.scene.motion import (
    ConstantVelocity,
    FunctionMotion,
    Motion,
    Pose,
    Stationary,
    Twist,
    Waypoints,
)
from avoidman.scene.polygon import Polygon
from avoidman.scene.scene import Collision, Scene
from avoidman.scene.shapes import Box, Mesh, Sphere
from avoidman.scene.shells import PotentialShells

__all__ = [
    "Box",
    "ClosestPoints",
    "Collision",
    "ConstantVelocity",
    "DynamicScene",
    "FunctionMotion",
    "Mesh",
    "Motion",
    "MovingObject",
    "Polygon",
    "Pose",
    "PotentialShells",
    "Scene",
    "Sphere",
    "Stationary",
    "Twist",
    "Waypoints",
    "points_along_links",
]
