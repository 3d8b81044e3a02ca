"""Generate URDF text for planar n-link arms with revolute-about-z joints."""

from __future__ import annotations

import math
import pathlib
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from lxml import etree

if TYPE_CHECKING:  # imported where a URDF is built: yourdfpy pulls trimesh and scipy (~1.3 s)
    import yourdfpy

from .._validation import check_positive, finite_array, shown
from ..errors import InputError

__all__ = ["planar_urdf", "write_planar_urdf"]

_PITCH_Z_ONTO_X = math.pi / 2.0  # turns a URDF cylinder (along z) onto +x
_MASS = 1.0
_EFFORT = 100.0
_TEXT_ATTRIBUTES = frozenset({"name", "type", "link", "filename"})
_LINK_COLORS = (
    (0.85, 0.45, 0.1, 1.0),
    (0.2, 0.45, 0.8, 1.0),
)
_JOINT_COLOR = (0.25, 0.25, 0.25, 1.0)
_BASE_COLOR = (0.5, 0.5, 0.5, 1.0)


#: Longest link accepted, metres (longer ones are a unit mistake; their products overflow).
MAX_LINK_LENGTH = 1e6


def _validate_lengths(lengths: Sequence[float]) -> np.ndarray:
    """The link lengths as a 1-D float array of at least two finite positive numbers.

    Raises:
        InputError: anything else (the message names the link).
    """
    arr = finite_array(lengths, "lengths", shape=(None,))
    if arr.size < 2:
        raise InputError(
            f"a planar arm needs at least 2 links, got {arr.size} length(s): {lengths!r}",
            name="lengths",
        )
    for k, value in enumerate(arr, start=1):
        if not 0.0 < value <= MAX_LINK_LENGTH:
            raise InputError(
                f"link length {k} must be a positive number of metres up to "
                f"{MAX_LINK_LENGTH:g}, got {float(value)!r} (lengths={shown(lengths)})",
                name="lengths",
            )
    return arr


def _origin(xyz: Sequence[float] = (0.0, 0.0, 0.0), pitch: float = 0.0) -> np.ndarray:
    """Homogeneous 4x4 transform: a rotation by ``pitch`` about y, then a translation ``xyz``."""
    c, s = math.cos(pitch), math.sin(pitch)
    transform = np.eye(4)
    transform[:3, :3] = [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
    transform[:3, 3] = xyz
    return transform


def _material(name: str, rgba: Sequence[float]) -> yourdfpy.Material:
    import yourdfpy

    return yourdfpy.Material(name=name, color=yourdfpy.Color(rgba=np.asarray(rgba, dtype=float)))


def _arm_link(k: int, length: float, radius: float) -> yourdfpy.Link:
    """Link ``link_k``: a cylinder along local +x from 0 to ``length``, a sphere at its joint."""
    import yourdfpy

    rod = yourdfpy.Geometry(cylinder=yourdfpy.Cylinder(radius=radius, length=length))
    ball = yourdfpy.Geometry(sphere=yourdfpy.Sphere(radius=1.3 * radius))
    rod_origin = _origin((length / 2.0, 0.0, 0.0), _PITCH_Z_ONTO_X)
    rod_material = _material(f"link_color_{(k - 1) % 2}", _LINK_COLORS[(k - 1) % 2])
    # Solid cylinder of mass 1 along x, about its centre of mass at x = l/2.
    i_axial = 0.5 * _MASS * radius**2
    i_transverse = _MASS * (3.0 * radius**2 + length**2) / 12.0
    inertial = yourdfpy.Inertial(
        origin=_origin((length / 2.0, 0.0, 0.0)),
        mass=_MASS,
        inertia=np.diag([i_axial, i_transverse, i_transverse]),
    )
    return yourdfpy.Link(
        name=f"link_{k}",
        inertial=inertial,
        visuals=[
            yourdfpy.Visual(
                name=f"link_{k}_rod", origin=rod_origin, geometry=rod, material=rod_material
            ),
            yourdfpy.Visual(
                name=f"link_{k}_joint",
                origin=_origin(),
                geometry=ball,
                material=_material("joint_color", _JOINT_COLOR),
            ),
        ],
        collisions=[
            yourdfpy.Collision(name=f"link_{k}_rod", origin=rod_origin, geometry=rod),
            yourdfpy.Collision(name=f"link_{k}_joint", origin=_origin(), geometry=ball),
        ],
    )


def _format_number(value: float) -> str:
    """Shortest round-trip text of a number: ``0`` for ±0, ``1`` for 1.0, ``0.03`` for 0.03."""
    value = float(value)
    if value == 0.0:
        return "0"
    text = repr(value)
    return text[:-2] if text.endswith(".0") else text


def _normalize_numbers(root: etree._Element) -> None:
    """Rewrite every numeric attribute in one stable format (yourdfpy writes ``-0.0`` etc.)."""
    for element in root.iter(tag=etree.Element):
        for attribute, text in element.attrib.items():
            if attribute in _TEXT_ATTRIBUTES:
                continue
            try:
                values = [float(token) for token in text.split()]
            except ValueError:
                continue
            element.set(attribute, " ".join(_format_number(v) for v in values))


def planar_urdf(
    lengths: Sequence[float],
    name: str = "planar",
    radius: float | None = None,
    velocity_limit: float = 1.5708,
) -> str:
    r"""Build the URDF text of a planar n-link arm moving in the world xy plane.

    The root link ``base`` is fixed. Joint ``joint_k`` (k = 1..n) is a ``continuous`` joint about
    z; ``joint_1`` sits at the base origin and ``joint_k`` (k ≥ 2) at x = ``lengths[k-2]`` in the
    frame of ``link_{k-1}``. Each link lies along its local +x. Fixed joints ``tip_k_joint`` put
    an empty link ``tip_k`` at the tip of ``link_k`` and ``ee_joint`` an empty link ``ee`` at the
    tip of ``link_n``, so that the forward kinematics of the end-effector is

    .. math::

        x = \sum_{k=1}^{n} l_k \cos(q_1 + \dots + q_k), \qquad
        y = \sum_{k=1}^{n} l_k \sin(q_1 + \dots + q_k).

    The output is deterministic: the same arguments give byte-identical text.

    Args:
        lengths: Link lengths l_1..l_n in metres, n ≥ 2, each finite and positive.
        name: Robot name written in ``<robot name=...>``.
        radius: Radius of the link cylinders in metres; defaults to 0.03 · max(lengths).
        velocity_limit: Velocity limit of every joint in rad/s.

    Returns:
        The URDF document as a string (UTF-8 XML with declaration, pretty-printed).

    Raises:
        InputError: If ``lengths`` is not a 1-D sequence of at least two finite positive numbers
            up to :data:`MAX_LINK_LENGTH`, if ``radius`` or ``velocity_limit`` is not finite and
            positive, or if ``name`` is empty.
    """
    import yourdfpy

    arr = _validate_lengths(lengths)
    if not isinstance(name, str) or not name:
        raise InputError(f"name must be a non-empty string, got {name!r}", name="name")
    if radius is None:
        radius = 0.03 * float(arr.max())
    radius = check_positive(radius, "radius", "metres")
    velocity_limit = check_positive(velocity_limit, "velocity_limit", "rad/s")
    ls = [float(x) for x in arr]
    n = len(ls)

    base = yourdfpy.Link(
        name="base",
        visuals=[
            yourdfpy.Visual(
                name="base_plate",
                origin=_origin((0.0, 0.0, -1.5 * radius)),
                geometry=yourdfpy.Geometry(
                    cylinder=yourdfpy.Cylinder(radius=2.0 * radius, length=radius)
                ),
                material=_material("base_color", _BASE_COLOR),
            )
        ],
    )
    links = [base]
    joints = []
    z_axis = np.array([0.0, 0.0, 1.0])
    for k in range(1, n + 1):
        links.append(_arm_link(k, ls[k - 1], radius))
        joints.append(
            yourdfpy.Joint(
                name=f"joint_{k}",
                type="continuous",
                parent="base" if k == 1 else f"link_{k - 1}",
                child=f"link_{k}",
                origin=_origin((0.0 if k == 1 else ls[k - 2], 0.0, 0.0)),
                axis=z_axis,
                limit=yourdfpy.Limit(effort=_EFFORT, velocity=velocity_limit),
            )
        )
    for k in range(1, n + 1):
        links.append(yourdfpy.Link(name=f"tip_{k}"))
        joints.append(
            yourdfpy.Joint(
                name=f"tip_{k}_joint",
                type="fixed",
                parent=f"link_{k}",
                child=f"tip_{k}",
                origin=_origin((ls[k - 1], 0.0, 0.0)),
            )
        )
    links.append(yourdfpy.Link(name="ee"))
    joints.append(
        yourdfpy.Joint(
            name="ee_joint",
            type="fixed",
            parent=f"link_{n}",
            child="ee",
            origin=_origin((ls[-1], 0.0, 0.0)),
        )
    )

    robot = yourdfpy.Robot(name=name, links=links, joints=joints)
    urdf = yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)
    tree = urdf.write_xml()
    root = tree.getroot()
    _normalize_numbers(root)
    root.addprevious(
        etree.Comment(
            f" Planar {n}-link arm generated by avoidman.kinematics.planar_urdf; "
            f"link lengths [m]: {' '.join(_format_number(x) for x in ls)}. "
            "Do not edit by hand. "
        )
    )
    text = etree.tostring(tree, xml_declaration=True, encoding="UTF-8", pretty_print=True)
    return text.decode("utf-8")


def write_planar_urdf(
    lengths: Sequence[float],
    path: str | pathlib.Path,
    name: str = "planar",
    radius: float | None = None,
    velocity_limit: float = 1.5708,
) -> pathlib.Path:
    """Write :func:`planar_urdf` output to a file, creating its parent folder if needed.

    Args:
        lengths: Link lengths in metres (see :func:`planar_urdf`).
        path: Destination file.
        name: Robot name.
        radius: Link cylinder radius in metres; defaults to 0.03 · max(lengths).
        velocity_limit: Velocity limit of every joint in rad/s.

    Returns:
        The path written, as a :class:`pathlib.Path`.

    Raises:
        InputError: If the arguments are invalid (see :func:`planar_urdf`).
    """
    text = planar_urdf(lengths, name=name, radius=radius, velocity_limit=velocity_limit)
    out = pathlib.Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_bytes(text.encode("utf-8"))
    return out
