"""Working objects, potential shells, points along links and the collision test."""

from avoidman.scene.link_points import points_along_links
from avoidman.scene.polygon import Polygon
from avoidman.scene.scene import Collision, Scene
from avoidman.scene.shapes import Box, Mesh, Sphere
from avoidman.scene.shells import PotentialShells

__all__ = [
    "Box",
    "Collision",
    "Mesh",
    "Polygon",
    "PotentialShells",
    "Scene",
    "Sphere",
    "points_along_links",
]
