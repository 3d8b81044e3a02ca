"""A scene of working objects: signed distances, the potential U of an arm shape, collisions."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from functools import cache

import numpy as np

from avoidman._validation import check_count, finite_array
from avoidman.errors import InputError, WrongTypeError
from avoidman.scene._validate import as_points, check_time, reference_point
from avoidman.scene.closest import ClosestPoints, empty_closest, nearer
from avoidman.scene.link_points import MAX_POINTS_PER_LINK, _points_along_links
from avoidman.scene.motion import Twist
from avoidman.scene.polygon import Polygon
from avoidman.scene.segment_distance import object_segment_distance, object_segments_meet
from avoidman.scene.shapes import Box, Mesh, Sphere
from avoidman.scene.shells import PotentialShells

WorkingObject = Polygon | Box | Sphere | Mesh
"""Any working object a scene can hold."""

DEFAULT_THICKNESS = 0.1
"""Shell thickness in metres used when a scene is built without shells (a tenth of a 1 m link)."""

_OBJECT_TYPES = (Polygon, Box, Sphere, Mesh)

# Batches are processed in blocks of about this many links (measured: 2-3x faster than one pass).
_LINKS_PER_BLOCK = 24576


@dataclass(frozen=True)
class Collision:
    r"""A link segment of an arm that enters a working object (docs/theory.md §10).

    Attributes:
        link: Link number i, 1-based as in the equations.
        fraction: Parameter s in [0, 1] of the link's deepest point in the object, 0 at the
            link's start joint and 1 at its tip.
        position: Coordinates of that point, :math:`r_{i-1} + s (r_i - r_{i-1})`.
        object_name: Name of the object the link enters.
        depth: Penetration depth :math:`-\min_s d(x(s)) \ge 0` of the deepest point.
    """

    link: int
    fraction: float
    position: tuple[float, ...]
    object_name: str
    depth: float

    def __repr__(self) -> str:
        pos = ", ".join(f"{x:.6g}" for x in self.position)
        return (
            f"Collision(link={self.link}, fraction={self.fraction:.6g}, position=({pos}), "
            f"object_name={self.object_name!r}, depth={self.depth:.6g})"
        )


def still_twist(obj) -> Twist:
    """The zero twist of an object, about its reference point (docs/theory.md §9)."""
    zero = np.zeros(3)
    return Twist(zero, zero, reference_point(obj))


@cache
def link_fractions(points_per_link: int) -> np.ndarray:
    """(N,) the sample fractions j / (N − 1) along a link (read-only, shared by every scene and
    by the compiled engine's packed scenes)."""
    t = np.linspace(0.0, 1.0, points_per_link)
    t.setflags(write=False)
    return t


def _checked_shells(shells, none_allowed: bool = False) -> PotentialShells:
    if not isinstance(shells, PotentialShells):
        what = "a PotentialShells or None" if none_allowed else "a PotentialShells"
        raise WrongTypeError(f"shells must be {what}, got {type(shells).__name__}: {shells!r}")
    return shells


class SceneSettings:
    """What a static and a moving scene share: the potential shells, the sample points per link
    and whether the scene is planar (set by the subclass as ``_shells``, ``_points_per_link``,
    ``_planar``)."""

    _shells: PotentialShells
    _points_per_link: int
    _planar: bool

    @property
    def shells(self) -> PotentialShells:
        """The potential shells."""
        return self._shells

    @property
    def points_per_link(self) -> int:
        """Number of sample points per link, joints included."""
        return self._points_per_link

    @property
    def planar(self) -> bool:
        """True when every object is a Polygon (a scene for a planar arm in z = 0)."""
        return self._planar


class Scene(SceneSettings):
    r"""Working objects around an arm and the potential of the arm's shape (docs/theory.md §4).

    The signed distance of a point to the scene is the minimum over its objects,
    :math:`d(x) = \min_o d_o(x)`. For an arm shape with sample points :math:`s_{ij}`
    (``points_along_links(tips, points_per_link)``) the potential is

    .. math::

        U = \sum_{i=1}^{n} \sum_{j} a\big(d(s_{ij})\big),

    with :math:`a` the layer value of the potential shells (plus one :math:`v_0` per link that
    enters an object between its sample points, :meth:`potential`). Collisions and clearance are
    exact for whole link segments (docs/theory.md §10): the shape collides when some link's
    signed distance :math:`D_i = \min_{x \in \text{link } i} d(x) \le 0`
    (:meth:`link_distances`, :meth:`in_collision`, :meth:`collisions`).

    Args:
        objects: One working object or a non-empty sequence of them (``Polygon``, ``Box``,
            ``Sphere``, ``Mesh``). Polygons ignore the z coordinate.
        shells: The potential shells; ``None`` gives
            ``PotentialShells(DEFAULT_THICKNESS)`` (0.1 m, the published values).
        points_per_link: Number of sample points per link, joints included, >= 2.

    Raises:
        WrongTypeError: If an object is not a working object or ``shells`` is not a
            ``PotentialShells``.
        InputError: If there is no object or ``points_per_link`` is not an integer >= 2.
    """

    def __init__(
        self,
        objects: WorkingObject | Iterable[WorkingObject],
        shells: PotentialShells | None = None,
        points_per_link: int = 10,
    ) -> None:
        if isinstance(objects, _OBJECT_TYPES):
            objs: tuple[WorkingObject, ...] = (objects,)
        else:
            try:
                objs = tuple(objects)
            except TypeError as exc:
                raise WrongTypeError(
                    "objects must be a working object (Polygon, Box, Sphere, Mesh) or a sequence "
                    f"of them, got {type(objects).__name__}"
                ) from exc
        if not objs:
            raise InputError(
                "objects must hold at least one working object, got none", name="objects"
            )
        for i, obj in enumerate(objs):
            if not isinstance(obj, _OBJECT_TYPES):
                raise WrongTypeError(
                    f"objects[{i}] must be a Polygon, Box, Sphere or Mesh, got "
                    f"{type(obj).__name__}: {obj!r}"
                )
        shells = (
            PotentialShells(DEFAULT_THICKNESS)
            if shells is None
            else _checked_shells(shells, none_allowed=True)
        )
        points_per_link = check_count(
            points_per_link, "points_per_link", minimum=2, limit=MAX_POINTS_PER_LINK
        )
        self._setup(objs, shells, points_per_link, all(isinstance(o, Polygon) for o in objs))

    def _setup(self, objs, shells: PotentialShells, points_per_link: int, planar: bool) -> None:
        self._objects = objs
        self._shells = shells
        self._points_per_link = points_per_link
        self._t = link_fractions(points_per_link)[:, None]
        self._planar = planar

    @classmethod
    def from_trusted(
        cls, objs: tuple, shells: PotentialShells, points_per_link: int, planar: bool
    ) -> Scene:
        """A scene of trusted objects, possibly none (what a camera sees, a world at time t): no
        checks, for objects taken from scenes that passed them."""
        scene = object.__new__(cls)
        scene._setup(objs, shells, points_per_link, planar)
        return scene

    def with_shells(self, shells: PotentialShells) -> Scene:
        """The same objects with other potential shells (e.g. ``self.shells.widened(δ)``).

        Raises:
            WrongTypeError: ``shells`` is not a PotentialShells.
        """
        return Scene.from_trusted(
            self._objects, _checked_shells(shells), self._points_per_link, self._planar
        )

    @property
    def objects(self) -> tuple[WorkingObject, ...]:
        """The working objects."""
        return self._objects

    @property
    def moving(self) -> bool:
        """False: nothing in a static scene moves, appears or vanishes (docs/theory.md §9)."""
        return False

    def at(self, t: float) -> Scene:
        """The scene at time t: a static scene is the same at every time, so itself.

        Args:
            t: Time in seconds, finite.

        Returns:
            This scene.

        Raises:
            InputError: ``t`` is not a finite number.
        """
        check_time(t)
        return self

    def velocity_at(self, t: float) -> tuple[Twist, ...]:
        """The twists of the objects at time t: every object of a static scene stands still.

        Args:
            t: Time in seconds, finite.

        Returns:
            One zero :class:`~avoidman.scene.motion.Twist` per object, in object order, about
            its reference point (docs/theory.md §9).

        Raises:
            InputError: ``t`` is not a finite number.
        """
        check_time(t)
        return tuple(still_twist(o) for o in self._objects)

    # -- boundary -------------------------------------------------------------------------------

    def _dims(self) -> tuple[int, ...]:
        return (2, 3) if self._planar else (3,)

    def _tips(self, tips: object, batched: bool = True) -> np.ndarray:
        r = as_points(tips, "tips", dims=self._dims())
        d = r.shape[-1]
        if batched:
            if r.ndim < 2 or r.shape[-2] < 2:
                raise InputError(
                    f"tips must have shape (..., n + 1, {d}) with n >= 1 links, got {r.shape}",
                    name="tips",
                )
        elif r.ndim != 2 or r.shape[0] < 2:
            raise InputError(
                f"tips must have shape (n + 1, {d}) with n >= 1 links (one configuration), "
                f"got {r.shape}",
                name="tips",
            )
        return r

    # -- public ---------------------------------------------------------------------------------

    def signed_distance(self, points: object) -> np.ndarray:
        r"""Signed distance to the scene, :math:`d(x) = \min_o d_o(x)`, negative inside an object.

        Args:
            points: Array of shape ``(..., 3)`` (``(..., 2)`` is accepted for a planar scene).

        Returns:
            Array of shape ``(...)``.

        Raises:
            InputError: If the points have the wrong shape or are not finite.
        """
        pts = as_points(points, "points", dims=self._dims())
        flat = pts.reshape(-1, pts.shape[-1])
        d = np.full(len(flat), np.inf)
        for obj in self._objects:
            np.minimum(d, obj._signed_distance(flat), out=d)
        return d.reshape(pts.shape[:-1])

    def points(self, tips: object) -> np.ndarray:
        """The sample points :math:`s_{ij}` of arm shapes, ``points_along_links(tips, N)``.

        Args:
            tips: Array of shape ``(..., n + 1, 3)``: base point, then the tip of links 1..n.

        Returns:
            Array of shape ``(..., n, N, 3)`` with N = ``points_per_link``.

        Raises:
            InputError: If ``tips`` has the wrong shape or is not finite.
        """
        return _points_along_links(self._tips(tips), self._points_per_link)

    def point_distances(self, tips: object) -> np.ndarray:
        r"""Signed distances :math:`d(s_{ij})` of the sample points of arm shapes.

        Args:
            tips: Array of shape ``(..., n + 1, 3)``: base point, then the tip of links 1..n.

        Returns:
            Array of shape ``(..., n, N)`` with N = ``points_per_link``.

        Raises:
            InputError: If ``tips`` has the wrong shape or is not finite.
        """
        pts = self.points(tips)
        return self.signed_distance(pts)

    def potential(self, tips: object) -> np.ndarray:
        r"""Potential :math:`U` of arm shapes: the sample points' layer values (docs/theory.md §4, §10).

        .. math::

            U = \sum_{i=1}^{n} \Big( \sum_{j=0}^{N-1} a\big(d(s_{ij})\big)
                + v_0\, [\,D_i \le 0 \text{ and no } d(s_{ij}) \le 0\,] \Big) \le 0

        with :math:`D_i = \min_{x \in \text{link } i} d(x)` the exact distance of link i's
        segment (:meth:`link_distances`): a link that enters an object between its sample
        points counts one :math:`v_0`, as if one of its points were inside, so that a shape
        that collides always has a collision term (and S < 0 when :math:`|v_0|` exceeds
        :math:`k_e E`). Only the sample points inside an object's bounding box widened by the
        outer shell radius are evaluated; every other point has :math:`a = 0` exactly. The
        points are those of ``points_along_links``, computed by the same formula, so the sample
        sum equals the plain sum over all points.

        Args:
            tips: Array of shape ``(..., n + 1, 3)``: base point, then the tip of links 1..n.

        Returns:
            Array of shape ``(...)``, one potential per configuration.

        Raises:
            InputError: If ``tips`` has the wrong shape or is not finite.
        """
        r = self._tips(tips)
        reach = self._shells.outer_radius
        flat = r.reshape(-1, *r.shape[-2:])
        links = flat.shape[1] - 1
        u = np.zeros(len(flat))
        for s in range(0, len(flat), self._block(flat)):
            block = flat[s : s + self._block(flat)]
            seg, coords, _ = self._near_points(block, reach)
            if seg.size:
                a = self._shells._value(self._culled_distance(coords, reach))
                u[s : s + len(block)] = np.bincount(seg // links, weights=a, minlength=len(block))
        return u.reshape(r.shape[:-2]) + self.link_collision_term(r)

    def link_collision_term(self, tips: object) -> np.ndarray:
        r"""The potential's term for links that enter an object between their sample points.

        .. math::

            U_{\text{links}} = v_0\, \#\{\, i : D_i \le 0 \text{ and } d(s_{ij}) > 0
                \ \forall j \,\}

        (docs/theory.md §9); :meth:`potential` is the sample sum plus this term.

        Args:
            tips: Array of shape ``(..., n + 1, 3)``: base point, then the tip of links 1..n.

        Returns:
            Array of shape ``(...)``: 0, or a multiple of :math:`v_0`.

        Raises:
            InputError: If ``tips`` has the wrong shape or is not finite.
        """
        r = self._tips(tips)
        flat = r.reshape(-1, *r.shape[-2:])
        links = flat.shape[1] - 1
        out = np.zeros(len(flat))
        for s in range(0, len(flat), self._block(flat)):
            block = flat[s : s + self._block(flat)]
            every = np.arange(len(block) * links)
            hit = every[self._segments_meet(block, every)]
            if not hit.size:
                continue
            cfg, link = np.divmod(hit, links)
            ends = np.stack([block[cfg, link], block[cfg, link + 1]], axis=1)
            pts = _points_along_links(ends, self._points_per_link)[:, 0]  # the sample points
            d = self.signed_distance(pts)
            between = ~np.any(d <= 0.0, axis=1)
            u = self._shells.collision_value * np.bincount(cfg[between], minlength=len(block))
            out[s : s + len(block)] = u
        return out.reshape(r.shape[:-2])

    def in_collision(self, tips: object) -> np.ndarray:
        r"""Whether arm shapes collide: some link segment meets an object, :math:`D_i \le 0`.

        The test is exact for whole segments (docs/theory.md §10), not for sample points.

        Args:
            tips: Array of shape ``(..., n + 1, 3)``: base point, then the tip of links 1..n.

        Returns:
            Boolean array of shape ``(...)``.

        Raises:
            InputError: If ``tips`` has the wrong shape or is not finite.
        """
        r = self._tips(tips)
        flat = r.reshape(-1, *r.shape[-2:])
        links = flat.shape[1] - 1
        out = np.zeros(len(flat), dtype=bool)
        for s in range(0, len(flat), self._block(flat)):
            block = flat[s : s + self._block(flat)]
            every = np.arange(len(block) * links)
            out[s + every[self._segments_meet(block, every)] // links] = True
        return out.reshape(r.shape[:-2])

    def collisions(self, tips: object) -> list[Collision]:
        """The link segments of one arm shape that enter an object, one record per object.

        Each record gives the link's deepest point in the object and its depth (exact for the
        whole segment, docs/theory.md §10).

        Args:
            tips: Array of shape ``(n + 1, 3)`` for one configuration.

        Returns:
            Collisions sorted by link and object order; empty when collision-free.

        Raises:
            InputError: If ``tips`` has the wrong shape or is not finite.
        """
        r = self._tips(tips, batched=False)
        start, end = r[:-1], r[1:]
        records: list[tuple[int, int, Collision]] = []
        for k, obj in enumerate(self._objects):
            meet = np.flatnonzero(object_segments_meet(obj, start, end))
            if not meet.size:
                continue
            found = object_segment_distance(obj, start[meet], end[meet])
            for row, i in enumerate(meet):
                rec = Collision(
                    link=int(i) + 1,
                    fraction=float(found.fraction[row]),
                    position=tuple(float(x) for x in found.point[row]),
                    object_name=obj.name,
                    depth=float(-found.distance[row]),
                )
                records.append((int(i), k, rec))
        records.sort(key=lambda item: item[:2])
        return [item[2] for item in records]

    def link_distances(
        self, tips: object, radius: object = 0.0, per_object: bool = False
    ) -> ClosestPoints:
        r"""Exact signed distance of every link segment (or capsule) to the scene (docs/theory.md §10).

        .. math::

            D_i = \min_o \min_{s \in [0, 1]} d_o\big(r_{i-1} + s (r_i - r_{i-1})\big) - \rho_i

        Args:
            tips: Array of shape ``(..., n + 1, 3)``: base point, then the tip of links 1..n.
            radius: Capsule radius :math:`\rho_i \ge 0` of the links, a number or an array that
                broadcasts to ``(..., n)`` (e.g. one per link); 0 for bare segments.
            per_object: also keep the objects apart: one result per link and object.

        Returns:
            :class:`~avoidman.scene.closest.ClosestPoints` of shape ``(..., n)`` (``(..., n, K)``
            for K objects with ``per_object``): per link the distance, its closest (or deepest)
            point, the object point and the unit normal.

        Raises:
            InputError: If ``tips`` has the wrong shape or is not finite, or a radius is negative
                or not finite.
        """
        r = self._tips(tips)
        return self._segments(r[..., :-1, :], r[..., 1:, :], radius, per_object)

    def segment_distance(
        self, start: object, end: object, radius: object = 0.0, per_object: bool = False
    ) -> ClosestPoints:
        r"""Exact signed distance of segments (or capsules) to the scene (docs/theory.md §10).

        .. math::

            D = \min_o \min_{s \in [0, 1]} d_o\big(a + s (b - a)\big) - \rho

        Args:
            start, end: Segment ends a, b, arrays of the same shape ``(..., 3)`` (``(..., 2)``
                for a planar scene).
            radius: Capsule radius :math:`\rho \ge 0`, a number or an array that broadcasts to
                ``(...)``.
            per_object: also keep the objects apart: one result per segment and object.

        Returns:
            :class:`~avoidman.scene.closest.ClosestPoints` of shape ``(...)`` (``(..., K)`` for
            K objects with ``per_object``).

        Raises:
            InputError: If the ends have the wrong or different shapes or are not finite, or a
                radius is negative or not finite.
        """
        a = as_points(start, "start", dims=self._dims())
        b = as_points(end, "end", dims=self._dims())
        if a.shape != b.shape:
            raise InputError(
                f"start and end must have the same shape, got {a.shape} and {b.shape}", name="end"
            )
        return self._segments(a, b, radius, per_object)

    def point_distance(self, points: object) -> ClosestPoints:
        r"""Signed distance of points to the scene with its gradient (docs/theory.md §10).

        .. math::

            d(x) = \min_o d_o(x), \qquad n = \nabla d(x)

        The normal n is the unit vector from the nearest surface point towards x outside, and
        out of the object from there inside (where the nearest surface point is not unique, one
        of them is taken: n is then a one-sided gradient).

        Args:
            points: Array of shape ``(..., 3)`` (``(..., 2)`` for a planar scene).

        Returns:
            :class:`~avoidman.scene.closest.ClosestPoints` of shape ``(...)`` (``fraction`` 0).

        Raises:
            InputError: If the points have the wrong shape or are not finite.
        """
        x = as_points(points, "points", dims=self._dims())
        return self._segments(x, x, 0.0)

    # -- inner ----------------------------------------------------------------------------------

    @staticmethod
    def _block(flat: np.ndarray) -> int:
        """Configurations per block, so that the per-link temporaries stay in cache."""
        return max(1, _LINKS_PER_BLOCK // (flat.shape[1] - 1))

    def _margin(self, reach: float) -> float:
        # Widen the bounding-box cull a little so that rounding never drops a point at d == reach.
        return reach * (1.0 + 1e-9) + 1e-12

    def _segments(
        self, a: np.ndarray, b: np.ndarray, radius: object, per_object: bool = False
    ) -> ClosestPoints:
        """Segment distances for validated ends (..., d) and a radius to check."""
        shape, dim = a.shape[:-1], a.shape[-1]
        rho = finite_array(radius, "radius")
        if np.any(rho < 0.0):
            raise InputError(f"radius must be >= 0, got {rho.tolist()}", name="radius")
        try:
            rho = np.broadcast_to(rho, shape).reshape(-1)
        except ValueError:
            raise InputError(
                f"radius must broadcast to shape {shape}, got shape {rho.shape}", name="radius"
            ) from None
        fa, fb = a.reshape(-1, dim), b.reshape(-1, dim)
        found = [object_segment_distance(obj, fa, fb) for obj in self._objects]
        if per_object:
            count = len(found)
            return ClosestPoints(
                np.stack([f.distance - rho for f in found], axis=-1),
                np.stack([f.fraction for f in found], axis=-1),
                np.stack([f.point for f in found], axis=-2),
                np.stack([f.object_point for f in found], axis=-2),
                np.stack([f.normal for f in found], axis=-2),
                np.broadcast_to(np.arange(count), (len(fa), count)).copy(),
            ).reshape((*shape, count))
        best = empty_closest(len(fa), dim)
        for k, result in enumerate(found):
            best = nearer(best, result, k)
        best = ClosestPoints(
            best.distance - rho,
            best.fraction,
            best.point,
            best.object_point,
            best.normal,
            best.object_index,
        )
        return best.reshape(shape)

    def _segments_meet(self, r: np.ndarray, segments: np.ndarray) -> np.ndarray:
        """Whether the given links (flat indices into tips r (b, n + 1, d)) meet some object.

        Links whose bounding box misses an object's box are not tested against it.
        """
        links = r.shape[1] - 1
        cfg, link = np.divmod(segments, links)
        a, b = r[cfg, link], r[cfg, link + 1]
        out = np.zeros(len(segments), dtype=bool)
        for obj in self._objects:
            lo, hi = obj.bounds
            k = lo.size
            near = np.all(
                (np.maximum(a[:, :k], b[:, :k]) >= lo) & (np.minimum(a[:, :k], b[:, :k]) <= hi),
                axis=1,
            )
            idx = np.flatnonzero(near & ~out)
            if idx.size:
                out[idx] = object_segments_meet(obj, a[idx], b[idx])
        return out

    def _near_points(
        self, r: np.ndarray, reach: float
    ) -> tuple[np.ndarray, list[np.ndarray], np.ndarray]:
        """Sample points of tips ``r`` (b, n + 1, d) in some object's box widened by ``reach``.

        Link i is the segment p + t e, t in [0, 1], and its sample points have t = j / (N - 1).
        The segment lies in the box [lo, hi] for t in the intersection, over the axes k, of the
        intervals where lo_k <= p_k + t e_k <= hi_k (slab test); only the points with t in the
        hull of these intervals over the objects are generated (a little generously, so that
        rounding never drops one), by the formula of points_along_links.

        Returns the flat link index (configuration * n + link - 1) of each point, its
        coordinates axis by axis (x, y for a planar scene, else x, y, z), each of shape (p,),
        and the flat indices of every link that meets some widened box (with or without points).
        """
        dim = 2 if self._planar else 3
        flat = np.moveaxis(r[..., :dim], -1, 0)
        start = [flat[k, :, :-1].reshape(-1) for k in range(dim)]
        end = [flat[k, :, 1:].reshape(-1) for k in range(dim)]
        step = [e - s for s, e in zip(start, end, strict=True)]
        with np.errstate(divide="ignore"):
            inv = [1.0 / e for e in step]
        margin = self._margin(reach)
        t_lo = np.full(start[0].shape, np.inf)
        t_hi = np.full(start[0].shape, -np.inf)
        for obj in self._objects:
            lo, hi = obj.bounds
            t_in = np.zeros_like(t_lo)
            t_out = np.ones_like(t_lo)
            for k in range(lo.size):
                with np.errstate(invalid="ignore"):
                    t1 = (lo[k] - margin - start[k]) * inv[k]
                    t2 = (hi[k] + margin - start[k]) * inv[k]
                parallel = step[k] == 0.0
                if np.any(parallel):
                    # Parallel to the slab: inside it for every t ([-inf, inf]), or for none
                    # ([inf, inf], empty once intersected with [0, 1]).
                    inside = (start[k] >= lo[k] - margin) & (start[k] <= hi[k] + margin)
                    t1[parallel] = np.where(inside[parallel], -np.inf, np.inf)
                    t2[parallel] = np.inf
                np.maximum(t_in, np.minimum(t1, t2), out=t_in)
                np.minimum(t_out, np.maximum(t1, t2), out=t_out)
            meets = t_in <= t_out
            np.minimum(t_lo, np.where(meets, t_in, np.inf), out=t_lo)
            np.maximum(t_hi, np.where(meets, t_out, -np.inf), out=t_hi)
        seg = np.flatnonzero(t_lo <= t_hi)
        last = self._points_per_link - 1
        j_lo = np.maximum(np.ceil(t_lo[seg] * last - 1e-6), 0).astype(np.intp)
        j_hi = np.minimum(np.floor(t_hi[seg] * last + 1e-6), last).astype(np.intp)
        counts = np.maximum(j_hi - j_lo + 1, 0)
        point_seg = np.repeat(seg, counts)
        j = np.arange(point_seg.size) - np.repeat(np.cumsum(counts) - counts - j_lo, counts)
        w1 = self._t[j, 0]
        w0 = 1.0 - w1
        coords = [w0 * a[point_seg] + w1 * b[point_seg] for a, b in zip(start, end, strict=True)]
        return point_seg, coords, seg

    def _culled_distance(self, coords: list[np.ndarray], reach: float) -> np.ndarray:
        """Scene signed distance of points given axis by axis, exact where d <= reach.

        Points outside every object's bounding box widened by ``reach`` get +inf.
        """
        if len(self._objects) == 1:  # the points are already inside its widened box
            return self._object_distance(self._objects[0], coords)
        margin = self._margin(reach)
        d = np.full(coords[0].shape, np.inf)
        for obj in self._objects:
            lo, hi = obj.bounds
            mask = (coords[0] >= lo[0] - margin) & (coords[0] <= hi[0] + margin)
            for k in range(1, lo.size):
                mask &= coords[k] >= lo[k] - margin
                mask &= coords[k] <= hi[k] + margin
            idx = np.flatnonzero(mask)
            if not idx.size:
                continue
            dist = self._object_distance(obj, [c[idx] for c in coords])
            d[idx] = np.minimum(d[idx], dist)
        return d

    @staticmethod
    def _object_distance(obj: WorkingObject, coords: list[np.ndarray]) -> np.ndarray:
        """Signed distance to one object of points given axis by axis."""
        if isinstance(obj, Polygon):
            return obj._signed_distance_xy(coords[0], coords[1])
        return obj._signed_distance(np.stack(coords, axis=1))

    def __repr__(self) -> str:
        objs = ", ".join(repr(o) for o in self._objects)
        return (
            f"Scene(objects=[{objs}], shells={self._shells!r}, "
            f"points_per_link={self._points_per_link}, planar={self._planar})"
        )
