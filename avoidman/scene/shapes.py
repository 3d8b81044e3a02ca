"""Three-dimensional working objects (box, sphere, closed mesh) and their signed distances."""

from __future__ import annotations

import coal
import numpy as np

from avoidman._validation import check_extent, check_positive, finite_array
from avoidman.errors import InputError, WrongTypeError
from avoidman.scene._validate import as_points

# Winding numbers are evaluated on blocks of (points x triangles) of about this many entries.
_WINDING_BLOCK = 1 << 16


def _check_name(name: object) -> str:
    if not isinstance(name, str):
        raise WrongTypeError(f"name must be a str, got {type(name).__name__}: {name!r}")
    return name


def _vector3(value: object, name: str) -> np.ndarray:
    v = check_extent(finite_array(value, name, shape=(3,)), name).copy()
    v.setflags(write=False)
    return v


def _fmt(v: np.ndarray) -> str:
    return "[" + ", ".join(f"{x:.6g}" for x in v) + "]"


class _Shape3D:
    """Shared boundary code of the 3-D objects: name, bounds, point validation, ``contains``."""

    _name: str
    _bounds: np.ndarray

    @property
    def name(self) -> str:
        """Name of the object."""
        return self._name

    @property
    def bounds(self) -> np.ndarray:
        """Axis-aligned bounding box ``[[x_min, y_min, z_min], [x_max, y_max, z_max]]``."""
        return self._bounds

    def signed_distance(self, points: object) -> np.ndarray:
        """Signed distance of points of shape ``(..., 3)`` to the surface, negative inside.

        Args:
            points: Array of shape ``(..., 3)``.

        Returns:
            Array of shape ``(...)``.

        Raises:
            InputError: If the points have the wrong shape or are not finite.
        """
        pts = as_points(points, "points", dims=(3,))
        return self._signed_distance(pts.reshape(-1, 3)).reshape(pts.shape[:-1])

    def contains(self, points: object) -> np.ndarray:
        r"""Whether points lie in the closed object, i.e. :math:`d(x) \le 0` (layer u_0).

        Args:
            points: Array of shape ``(..., 3)``.

        Returns:
            Boolean array of shape ``(...)``; points on the surface count as inside.

        Raises:
            InputError: If the points have the wrong shape or are not finite.
        """
        return self.signed_distance(points) <= 0.0

    def _signed_distance(self, points: np.ndarray) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError


class Box(_Shape3D):
    r"""A solid rectangular box with centre c, full edge lengths s and orientation R.

    With half-extents :math:`h = s / 2` and the point in box coordinates
    :math:`q = R^\top (x - c)`, let :math:`a = |q| - h` (component-wise). The signed distance is

    .. math::

        d(x) = \| \max(a, 0) \| + \min\big(\max_i a_i,\ 0\big),

    the exact Euclidean distance to the surface outside and minus the distance to the nearest
    face inside. This equals ``coal.distance`` between ``coal.Box(*s)`` placed at (R, c) and a
    point (``coal.Sphere(0)``), which is negative (penetration depth) inside.

    Args:
        center: Centre c, shape ``(3,)``.
        size: Full edge lengths along the box axes, shape ``(3,)``, all positive
            (the convention of ``coal.Box``).
        rotation: Rotation matrix R of shape ``(3, 3)`` (orthonormal, determinant +1), whose
            columns are the box axes in the world frame; ``None`` for the identity.
        name: Name of the object, used in collision reports.

    Raises:
        InputError: If an argument has the wrong shape, is not finite, a size is not positive,
            or the rotation is not a proper rotation matrix.
        WrongTypeError: If ``name`` is not a string.
    """

    def __init__(
        self,
        center: object,
        size: object,
        rotation: object | None = None,
        name: str = "box",
    ) -> None:
        self._name = _check_name(name)
        self._center = _vector3(center, "center")
        self._size = _vector3(size, "size")
        if np.any(self._size <= 0.0):
            raise InputError(f"size must be positive in every axis, got {self._size.tolist()}")
        if rotation is None:
            r = np.eye(3)
        else:
            r = finite_array(rotation, "rotation")
            if r.shape != (3, 3):
                raise InputError(f"rotation must have shape (3, 3), got {r.shape}")
            err = float(np.max(np.abs(r.T @ r - np.eye(3))))
            if err > 1e-9 or np.linalg.det(r) <= 0.0:
                raise InputError(
                    "rotation must be a rotation matrix (R^T R = I within 1e-9, det R = +1), "
                    f"got R^T R - I up to {err:.3g} and det R = {np.linalg.det(r):.6g}"
                )
            r = r.copy()
        self._setup(r)

    def _setup(self, r: np.ndarray) -> None:
        r.setflags(write=False)
        self._rotation = r
        self._half = self._size / 2.0
        reach = np.abs(r) @ self._half
        self._bounds = np.stack([self._center - reach, self._center + reach])
        self._bounds.setflags(write=False)

    def _moved(self, rotation: np.ndarray, offset: np.ndarray) -> Box:
        """The box under the rigid map x -> R x + b (trusted, not re-validated)."""
        moved = object.__new__(Box)
        moved._name = self._name
        moved._size = self._size
        moved._center = rotation @ self._center + offset
        moved._center.setflags(write=False)
        moved._setup(rotation @ self._rotation)
        return moved

    @property
    def center(self) -> np.ndarray:
        """Centre, shape ``(3,)``."""
        return self._center

    @property
    def size(self) -> np.ndarray:
        """Full edge lengths, shape ``(3,)``."""
        return self._size

    @property
    def rotation(self) -> np.ndarray:
        """Rotation matrix whose columns are the box axes, shape ``(3, 3)``."""
        return self._rotation

    def to_coal(self) -> tuple[coal.Box, coal.Transform3s]:
        """The coal geometry and its placement in the world frame.

        Returns:
            ``(coal.Box(*size), coal.Transform3s(rotation, center))``.
        """
        return coal.Box(*self._size.tolist()), coal.Transform3s(
            np.array(self._rotation), np.array(self._center)
        )

    def _signed_distance(self, points: np.ndarray) -> np.ndarray:
        a = np.abs((points - self._center) @ self._rotation) - self._half
        outside = np.sqrt(np.sum(np.square(np.maximum(a, 0.0)), axis=-1))
        return outside + np.minimum(np.max(a, axis=-1), 0.0)

    def __repr__(self) -> str:
        rot = "" if np.array_equal(self._rotation, np.eye(3)) else ", rotated"
        return (
            f"Box(name={self._name!r}, center={_fmt(self._center)}, size={_fmt(self._size)}{rot})"
        )


class Sphere(_Shape3D):
    r"""A solid ball with centre c and radius r.

    .. math::

        d(x) = \| x - c \| - r

    Args:
        center: Centre c, shape ``(3,)``.
        radius: Radius r > 0.
        name: Name of the object, used in collision reports.

    Raises:
        InputError: If the centre has the wrong shape or either argument is not finite, or the
            radius is not positive.
        WrongTypeError: If ``name`` is not a string.
    """

    def __init__(self, center: object, radius: float, name: str = "sphere") -> None:
        self._name = _check_name(name)
        self._center = _vector3(center, "center")
        self._radius = float(check_extent(check_positive(radius, "radius", "metres"), "radius"))
        self._setup()

    def _setup(self) -> None:
        self._bounds = np.stack([self._center - self._radius, self._center + self._radius])
        self._bounds.setflags(write=False)

    def _moved(self, rotation: np.ndarray, offset: np.ndarray) -> Sphere:
        """The sphere under the rigid map x -> R x + b (trusted, not re-validated)."""
        moved = object.__new__(Sphere)
        moved._name = self._name
        moved._radius = self._radius
        moved._center = rotation @ self._center + offset
        moved._center.setflags(write=False)
        moved._setup()
        return moved

    @property
    def center(self) -> np.ndarray:
        """Centre, shape ``(3,)``."""
        return self._center

    @property
    def radius(self) -> float:
        """Radius."""
        return self._radius

    def to_coal(self) -> tuple[coal.Sphere, coal.Transform3s]:
        """The coal geometry and its placement in the world frame.

        Returns:
            ``(coal.Sphere(radius), coal.Transform3s(center))``.
        """
        return coal.Sphere(self._radius), coal.Transform3s(np.eye(3), np.array(self._center))

    def _signed_distance(self, points: np.ndarray) -> np.ndarray:
        return np.sqrt(np.sum(np.square(points - self._center), axis=-1)) - self._radius

    def __repr__(self) -> str:
        return (
            f"Sphere(name={self._name!r}, center={_fmt(self._center)}, radius={self._radius:.6g})"
        )


class Mesh(_Shape3D):
    r"""A solid bounded by a closed, consistently oriented triangle mesh in the world frame.

    The unsigned distance to the surface is computed by coal: ``coal.distance`` between the
    mesh as a ``coal.BVHModelOBBRSS`` and a point (``coal.Sphere(0)``). Coal treats a mesh as a
    triangle soup, so this distance is never negative; the sign comes from the generalized
    winding number of the surface around x, the sum of the solid angles of its triangles
    (Van Oosterom and Strackee), with :math:`a, b, c` the triangle's vertices minus x:

    .. math::

        w(x) = \frac{1}{4\pi} \sum_{\triangle} 2 \operatorname{atan2}\big(a \cdot (b \times c),\
            |a||b||c| + (a \cdot b)|c| + (b \cdot c)|a| + (c \cdot a)|b|\big),

    which is 1 inside and 0 outside a closed outward-oriented surface. Then

    .. math::

        d(x) = \begin{cases} -\operatorname{dist}(x, \partial M) & w(x) > 1/2 \\
                             +\operatorname{dist}(x, \partial M) & \text{otherwise.} \end{cases}

    Inside is negative; a point on the surface has d = 0. The triangles may be given in either
    orientation; an inward-oriented mesh (negative enclosed volume) is flipped to outward.

    Args:
        vertices: Array of shape ``(v, 3)``, finite.
        triangles: Integer array of shape ``(t, 3)`` of vertex indices, ``t >= 4``. Every edge
            must be shared by exactly two triangles that traverse it in opposite directions
            (a closed, consistently oriented, manifold surface).
        name: Name of the object, used in collision reports.

    Raises:
        InputError: If an array has the wrong shape or values, the surface is not closed or not
            consistently oriented, or it encloses zero volume.
        WrongTypeError: If ``name`` is not a string.
    """

    def __init__(self, vertices: object, triangles: object, name: str = "mesh") -> None:
        self._name = _check_name(name)
        v = check_extent(finite_array(vertices, "vertices"), "vertices")
        if v.ndim != 2 or v.shape[1] != 3 or v.shape[0] < 4:
            raise InputError(
                f"vertices must have shape (v, 3) with v >= 4, got {v.shape}", name="vertices"
            )
        tri = np.asarray(triangles)
        if tri.ndim != 2 or tri.shape[1] != 3 or tri.shape[0] < 4:
            raise InputError(
                f"triangles must have shape (t, 3) with t >= 4, got {tri.shape}", name="triangles"
            )
        if not np.issubdtype(tri.dtype, np.integer):
            raise InputError(
                f"triangles must hold integer vertex indices, got dtype {tri.dtype}",
                name="triangles",
            )
        tri = tri.astype(np.int64)
        bad = (tri < 0) | (tri >= len(v))
        if np.any(bad):
            row = int(np.argwhere(bad)[0][0])
            raise InputError(
                f"triangles must index vertices 0..{len(v) - 1}, got triangle {row} = "
                f"{tri[row].tolist()}",
                name="triangles",
            )
        repeated = (tri[:, 0] == tri[:, 1]) | (tri[:, 1] == tri[:, 2]) | (tri[:, 2] == tri[:, 0])
        if np.any(repeated):
            row = int(np.flatnonzero(repeated)[0])
            raise InputError(
                f"triangle {row} = {tri[row].tolist()} repeats a vertex; triangles must have "
                "three distinct vertices",
                name="triangles",
            )
        _check_closed(tri, len(v))
        volume = (
            float(np.sum(np.einsum("ij,ij->i", v[tri[:, 0]], np.cross(v[tri[:, 1]], v[tri[:, 2]]))))
            / 6.0
        )
        scale = float(np.max(np.ptp(v, axis=0)))
        if abs(volume) <= 1e-12 * scale**3:
            raise InputError(
                f"mesh {name!r} encloses zero volume (volume {volume!r})", name="triangles"
            )
        if volume < 0.0:
            tri = tri[:, ::-1].copy()
            volume = -volume
        v = np.array(v, dtype=float)
        v.setflags(write=False)
        tri.setflags(write=False)
        self._vertices = v
        self._triangles = tri
        self._volume = volume
        # the mesh as given is the body frame; a moved copy keeps it and its BVH model and
        # places them (world x = R x_body + p); the queries are mapped into the body frame
        self._placement: tuple[np.ndarray, np.ndarray] | None = None
        self._used = np.unique(tri)
        self._bounds = np.stack([v[self._used].min(axis=0), v[self._used].max(axis=0)])
        self._bounds.setflags(write=False)
        self._corners = v[tri]  # (t, 3, 3), body frame
        model = coal.BVHModelOBBRSS()
        model.beginModel(len(tri), len(v))
        model.addVertices(np.array(v))
        model.addTriangles(np.array(tri))
        model.endModel()
        self._model = model
        self._point = coal.Sphere(0.0)
        self._compute = coal.ComputeDistance(self._model, self._point)
        self._body_bounds = self._bounds

    def _moved(self, rotation: np.ndarray, offset: np.ndarray) -> Mesh:
        """The mesh under the rigid map x -> R x + b (trusted): the same body-frame geometry and
        BVH model, placed by the composition of that map with this mesh's placement."""
        moved = object.__new__(Mesh)
        moved.__dict__.update(self.__dict__)
        r0, p0 = self._placement if self._placement is not None else (np.eye(3), np.zeros(3))
        r, p = rotation @ r0, rotation @ p0 + offset
        moved._placement = (r, p)
        world = self._vertices[self._used] @ r.T + p
        moved._bounds = np.stack([world.min(axis=0), world.max(axis=0)])
        moved._bounds.setflags(write=False)
        return moved

    def _to_body(self, points: np.ndarray) -> np.ndarray:
        if self._placement is None:
            return points
        r, p = self._placement
        return (points - p) @ r

    @property
    def vertices(self) -> np.ndarray:
        """Vertices in the world frame, shape ``(v, 3)``."""
        if self._placement is None:
            return self._vertices
        r, p = self._placement
        world = self._vertices @ r.T + p
        world.setflags(write=False)
        return world

    @property
    def triangles(self) -> np.ndarray:
        """Triangles as vertex indices, outward oriented, shape ``(t, 3)``."""
        return self._triangles

    @property
    def volume(self) -> float:
        """Enclosed volume (positive)."""
        return self._volume

    def to_coal(self) -> tuple[coal.BVHModelOBBRSS, coal.Transform3s]:
        """The coal geometry and its placement in the world frame (the identity).

        Returns:
            ``(coal.BVHModelOBBRSS, coal.Transform3s(R, p))``, the identity unless the mesh was
            moved.
        """
        if self._placement is None:
            return self._model, coal.Transform3s()
        r, p = self._placement
        return self._model, coal.Transform3s(np.array(r), np.array(p))

    def winding_number(self, points: object) -> np.ndarray:
        r"""Generalized winding number :math:`w(x)` of the surface around points.

        Args:
            points: Array of shape ``(..., 3)``.

        Returns:
            Array of shape ``(...)``: about 1 inside, about 0 outside.

        Raises:
            InputError: If the points have the wrong shape or are not finite.
        """
        pts = as_points(points, "points", dims=(3,))
        return self._winding(self._to_body(pts.reshape(-1, 3))).reshape(pts.shape[:-1])

    def _unsigned_distance(self, points: np.ndarray) -> np.ndarray:
        out = np.empty(len(points))
        identity = coal.Transform3s()
        placement = coal.Transform3s()
        request = coal.DistanceRequest()
        result = coal.DistanceResult()
        for i, p in enumerate(points):
            placement.setTranslation(p)
            result.clear()
            out[i] = self._compute(identity, placement, request, result)
        return out

    def _winding(self, points: np.ndarray) -> np.ndarray:
        out = np.empty(len(points))
        block = max(1, _WINDING_BLOCK // len(self._corners))
        for s in range(0, len(points), block):
            rel = self._corners[None, :, :, :] - points[s : s + block, None, None, :]
            a, b, c = rel[:, :, 0], rel[:, :, 1], rel[:, :, 2]
            la, lb, lc = (np.linalg.norm(x, axis=-1) for x in (a, b, c))
            num = np.einsum("ptj,ptj->pt", a, np.cross(b, c))
            den = (
                la * lb * lc
                + np.einsum("ptj,ptj->pt", a, b) * lc
                + np.einsum("ptj,ptj->pt", b, c) * la
                + np.einsum("ptj,ptj->pt", c, a) * lb
            )
            out[s : s + block] = np.sum(np.arctan2(num, den), axis=1) / (2.0 * np.pi)
        return out

    def _signed_distance(self, points: np.ndarray) -> np.ndarray:
        points = self._to_body(points)
        d = self._unsigned_distance(points)
        lo, hi = self._body_bounds
        boxed = np.flatnonzero(np.all((points >= lo) & (points <= hi), axis=1) & (d > 0.0))
        if boxed.size:
            inside = boxed[self._winding(points[boxed]) > 0.5]
            d[inside] = -d[inside]
        return d

    def __repr__(self) -> str:
        return (
            f"Mesh(name={self._name!r}, vertices={len(self._vertices)}, "
            f"triangles={len(self._triangles)}, volume={self._volume:.6g})"
        )


def _check_closed(tri: np.ndarray, nv: int) -> None:
    """Raise unless every directed edge occurs once and its reverse occurs once."""
    start = tri.reshape(-1)
    end = tri[:, [1, 2, 0]].reshape(-1)
    keys = start * nv + end
    uniq, counts = np.unique(keys, return_counts=True)
    if np.any(counts > 1):
        k = int(uniq[np.flatnonzero(counts > 1)[0]])
        raise InputError(
            f"mesh edge ({k // nv}, {k % nv}) is traversed in the same direction by "
            f"{int(counts[counts > 1][0])} triangles; the mesh must be consistently oriented "
            "and manifold (each edge shared by exactly two triangles)",
            name="triangles",
        )
    reverse = end * nv + start
    missing = ~np.isin(reverse, uniq)
    if np.any(missing):
        i = int(np.flatnonzero(missing)[0])
        raise InputError(
            f"mesh edge ({int(start[i])}, {int(end[i])}) of triangle {i // 3} has no opposite "
            "triangle; the mesh must be closed (each edge shared by exactly two triangles, "
            "traversing it in opposite directions)",
            name="triangles",
        )
