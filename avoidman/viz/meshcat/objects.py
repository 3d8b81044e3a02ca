"""Drawing a scene's working objects and their potential shells as meshcat geometry."""

from __future__ import annotations

import re

import meshcat
import meshcat.geometry as g
import numpy as np

from . import shapes
from .style import COLOR_OBJECT, COLOR_PATH, shell_material


def draw_scene(vis: meshcat.Visualizer, scene, thickness: float, reach: float) -> np.ndarray:
    """Draw the objects of ``scene`` below ``vis`` (``scene/objects/<k>_<name>``).

    Duck-typed: ``scene.objects`` holds polygons (``.vertices`` (k, 2), drawn as thin prisms
    in z = 0), boxes (``.center``, ``.size``, optional ``.rotation``), spheres (``.center``,
    ``.radius``) and meshes (``.vertices`` (V, 3), ``.triangles``); with ``scene.shells``
    (``.thickness``, ``.values`` = v_0..v_K, optional ``.margin`` δ) the K shells
    {d ≤ k Δh + δ} are drawn around each
    polygon, box and sphere (not around meshes). A single object is accepted too.

    Args:
        vis: the visualizer whose ``scene`` node receives the objects.
        scene: the scene (or one object).
        thickness: half the height of a polygon's prism (metres).
        reach: the arm's reach (sets the small offsets between shell layers).

    Returns:
        Points (k, 3) spanning the objects and their shells (for framing the camera).

    Raises:
        TypeError: an object of none of these kinds.
    """
    objects = getattr(scene, "objects", None)
    objects = [scene] if objects is None else list(objects)
    shells = getattr(scene, "shells", None)
    step = getattr(shells, "thickness", None)
    widening = float(getattr(shells, "margin", 0.0))
    values = getattr(shells, "values", None)
    layers = len(values) - 1 if step is not None and values is not None else 0
    vis["scene"].delete()
    extent = [np.zeros((0, 3))]
    solid = g.MeshLambertMaterial(color=COLOR_OBJECT)
    for k, obj in enumerate(objects):
        name = f"scene/objects/{k}_{node_name(getattr(obj, 'name', 'object'))}"
        node = vis[name]
        vertices = getattr(obj, "vertices", None)
        if vertices is not None and np.asarray(vertices).shape[-1] == 2:
            points, faces = shapes.prism_mesh(vertices, -thickness, thickness)
            node.set_object(g.TriangularMeshGeometry(points, faces), solid)
            for layer in range(1, layers + 1):
                outline = shapes.offset_outline(
                    obj.signed_distance, _bounds(obj, vertices), layer * step + widening
                )
                if len(outline) >= 3:
                    points, faces = shapes.flat_mesh(outline, -0.002 * reach * layer)
                    node[f"shell_{layer}"].set_object(
                        g.TriangularMeshGeometry(points, faces), shell_material(layers)
                    )
        elif vertices is not None and hasattr(obj, "triangles"):
            mesh = g.TriangularMeshGeometry(np.asarray(vertices), np.asarray(obj.triangles))
            node.set_object(mesh, solid)
        elif hasattr(obj, "radius") and hasattr(obj, "center"):
            node.set_object(g.Sphere(float(obj.radius)), solid)
            node.set_transform(_translation(obj.center))
            for layer in range(1, layers + 1):
                node[f"shell_{layer}"].set_object(
                    g.Sphere(float(obj.radius) + layer * step + widening), shell_material(layers)
                )
        elif hasattr(obj, "size") and hasattr(obj, "center"):
            matrix = np.eye(4)
            matrix[:3, :3] = np.asarray(getattr(obj, "rotation", np.eye(3)), dtype=float)
            matrix[:3, 3] = obj.center
            node.set_object(g.Box(np.asarray(obj.size, dtype=float).tolist()), solid)
            node.set_transform(matrix)
            for layer in range(1, layers + 1):
                points, faces = shapes.rounded_box_mesh(obj.size, layer * step + widening)
                node[f"shell_{layer}"].set_object(
                    g.TriangularMeshGeometry(points, faces), shell_material(layers)
                )
        else:
            raise TypeError(f"cannot draw scene object {obj!r}: not a polygon, box, sphere or mesh")
        bounds = getattr(obj, "bounds", None)
        if bounds is not None:
            grow = layers * (step or 0.0) + (widening if layers else 0.0)
            box = np.asarray(bounds, dtype=float) + np.array([[-grow], [grow]])
            extent.append(shapes.as_points3(box))
    return np.vstack(extent)


def draw_path(vis: meshcat.Visualizer, points) -> np.ndarray:
    """Draw a path, points (k, 3) or planar (k, 2), as a line at ``path``; returns its points."""
    p = shapes.as_points3(points, "points")
    line = g.Line(g.PointsGeometry(p.T.astype(np.float32)), g.LineBasicMaterial(color=COLOR_PATH))
    vis["path"].set_object(line)
    return p


def node_name(name) -> str:
    """A name usable as one meshcat path entry."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", str(name)) or "object"


def _translation(point) -> np.ndarray:
    matrix = np.eye(4)
    matrix[:3, 3] = np.asarray(point, dtype=float)
    return matrix


def _bounds(obj, vertices) -> np.ndarray:
    bounds = getattr(obj, "bounds", None)
    if bounds is not None:
        return np.asarray(bounds, dtype=float)
    v = np.asarray(vertices, dtype=float)
    return np.stack([v.min(axis=0), v.max(axis=0)])
