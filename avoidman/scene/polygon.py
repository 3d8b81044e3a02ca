"""A planar working object: a simple polygon in the xy-plane and its signed distance."""

from __future__ import annotations

from functools import cached_property

import numpy as np

from avoidman._validation import check_extent, finite_array
from avoidman.errors import InputError, WrongTypeError
from avoidman.scene._validate import as_points

# Points are processed in blocks of this many, so that the per-edge temporaries stay in cache.
_BLOCK = 16384
# Up to this many (point, edge) pairs are evaluated in one numpy pass instead of edge by edge.
_FEW = 4096


class Polygon:
    r"""A simple polygon :math:`P \subset \mathbb{R}^2` in the plane z = 0: a working object.

    The polygon is given by its vertices :math:`p_0, \dots, p_{k-1}` (either orientation; they
    are stored counter-clockwise) and has the edges :math:`[p_i, p_{i+1}]` (indices mod k). The
    signed distance of a point x is

    .. math::

        d(x) = \sigma(x) \min_{i} \min_{t \in [0, 1]} \| x - p_i - t (p_{i+1} - p_i) \|,
        \qquad \sigma(x) = \begin{cases} -1 & x \in \operatorname{int} P \\
                                         +1 & \text{otherwise,} \end{cases}

    the Euclidean distance to the boundary, negative inside. Interior membership is decided by
    the winding number of the boundary around x (non-zero inside). For 3-D points the z
    coordinate is ignored: the object is the infinite prism :math:`P \times \mathbb{R}`, which is
    what a planar arm drawn in z = 0 sees.

    Args:
        vertices: Array of shape ``(k, 2)``, ``k >= 3``, finite, with no repeated consecutive
            vertex (do not repeat the first vertex at the end), describing a simple polygon
            (edges meet only at shared vertices) of non-zero area.
        name: Name of the object, used in collision reports.

    Raises:
        InputError: If the vertices have the wrong shape, are not finite, repeat a vertex,
            enclose zero area or make a self-intersecting boundary.
        WrongTypeError: If ``name`` is not a string.
    """

    def __init__(self, vertices: object, name: str = "object") -> None:
        if not isinstance(name, str):
            raise WrongTypeError(f"name must be a str, got {type(name).__name__}: {name!r}")
        v = check_extent(finite_array(vertices, "vertices"), "vertices")
        if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 3:
            raise InputError(f"vertices must have shape (k, 2) with k >= 3, got {v.shape}")
        v = np.array(v, dtype=float)  # private copy
        edges = np.roll(v, -1, axis=0) - v
        lengths = np.hypot(edges[:, 0], edges[:, 1])
        if np.any(lengths == 0.0):
            i = int(np.flatnonzero(lengths == 0.0)[0])
            j = (i + 1) % len(v)
            raise InputError(
                f"vertices {i} and {j} of polygon {name!r} coincide at {v[i].tolist()}; "
                "consecutive vertices must differ (do not repeat the first vertex at the end)"
            )
        area = _shoelace_area(v)
        scale = float(np.max(np.ptp(v, axis=0)))
        span = v - v[0]
        far = int(np.argmax(np.einsum("ij,ij->i", span, span)))
        off_line = span[far, 0] * span[:, 1] - span[far, 1] * span[:, 0]
        if np.max(np.abs(off_line)) <= 1e-12 * scale**2:
            raise InputError(
                f"polygon {name!r} has zero area: all its vertices are collinear, got {v.tolist()}"
            )
        crossing = _first_self_intersection(v)
        if crossing is not None:
            i, j = crossing
            raise InputError(
                f"polygon {name!r} is self-intersecting: edge {i} ({v[i].tolist()} -> "
                f"{v[(i + 1) % len(v)].tolist()}) meets edge {j} ({v[j].tolist()} -> "
                f"{v[(j + 1) % len(v)].tolist()}); the polygon must be simple"
            )
        if abs(area) <= 1e-12 * scale**2:  # pragma: no cover - a simple polygon has area > 0
            raise InputError(f"polygon {name!r} has zero area (area {area!r})")
        if area < 0.0:
            v = v[::-1].copy()
            area = -area
        self._setup(v, name, float(area))

    def _setup(self, v: np.ndarray, name: str, area: float) -> None:
        """Store trusted counter-clockwise vertices (the per-edge constants follow on first use:
        a moving object's predicted copies are often only packed for the compiled engine)."""
        v.setflags(write=False)
        self._vertices = v
        self._name = name
        self._area = area
        self._bounds = np.stack([v.min(axis=0), v.max(axis=0)])
        self._bounds.setflags(write=False)

    @cached_property
    def _edge_lists(self) -> tuple[list[float], ...]:
        """Per-edge scalars a_x, a_y, b_y, e_x, e_y, e_x/‖e‖², e_y/‖e‖² as Python floats: the
        inner loop runs over edges, vectorized over points."""
        v = self._vertices
        following = next_vertices(v)
        e = following - v
        inv_len2 = 1.0 / np.einsum("ij,ij->i", e, e)
        columns = (v[:, 0], v[:, 1], following[:, 1], e[:, 0], e[:, 1])
        return (
            *(c.tolist() for c in columns),
            (e[:, 0] * inv_len2).tolist(),
            (e[:, 1] * inv_len2).tolist(),
        )

    @cached_property
    def _edge_rows(self) -> tuple[np.ndarray, ...]:
        """The same per-edge scalars as arrays, for few points (all edges in one numpy pass)."""
        return tuple(np.array(c) for c in self._edge_lists)

    def _moved(self, rotation: np.ndarray, offset: np.ndarray) -> Polygon:
        """The polygon under the rigid map x -> R x + b (R about z, trusted): no re-validation,
        as a rigid motion keeps a simple counter-clockwise polygon simple and counter-clockwise."""
        moved = object.__new__(Polygon)
        moved._setup(self._vertices @ rotation[:2, :2].T + offset[:2], self._name, self._area)
        return moved

    @property
    def name(self) -> str:
        """Name of the object."""
        return self._name

    @property
    def vertices(self) -> np.ndarray:
        """Read-only vertices of shape ``(k, 2)``, counter-clockwise."""
        return self._vertices

    @property
    def area(self) -> float:
        """Enclosed area (positive)."""
        return self._area

    @property
    def bounds(self) -> np.ndarray:
        """Axis-aligned bounding box ``[[x_min, y_min], [x_max, y_max]]``, shape ``(2, 2)``."""
        return self._bounds

    def signed_distance(self, points: object) -> np.ndarray:
        r"""Signed Euclidean distance of points to the boundary, negative inside.

        .. math::

            d(x) = \sigma(x) \min_i \operatorname{dist}(x, [p_i, p_{i+1}])

        Args:
            points: Array of shape ``(..., 2)`` or ``(..., 3)``; a z coordinate is ignored.

        Returns:
            Array of shape ``(...)``.

        Raises:
            InputError: If the points have the wrong shape or are not finite.
        """
        pts = as_points(points, "points")
        return self._signed_distance(pts.reshape(-1, pts.shape[-1])).reshape(pts.shape[:-1])

    def contains(self, points: object) -> np.ndarray:
        r"""Whether points lie in the closed polygon, i.e. :math:`d(x) \le 0` (layer u_0).

        Args:
            points: Array of shape ``(..., 2)`` or ``(..., 3)``; a z coordinate is ignored.

        Returns:
            Boolean array of shape ``(...)``; points on the boundary count as inside.

        Raises:
            InputError: If the points have the wrong shape or are not finite.
        """
        return self.signed_distance(points) <= 0.0

    def _signed_distance(self, points: np.ndarray) -> np.ndarray:
        """Signed distance of trusted points of shape (p, 2) or (p, 3) -> (p,)."""
        return self._signed_distance_xy(
            np.ascontiguousarray(points[:, 0]), np.ascontiguousarray(points[:, 1])
        )

    def _signed_distance_xy(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Signed distance of trusted points given by contiguous coordinate arrays x, y (p,)."""
        d = np.sqrt(self._squared_distance(x, y))
        (lo_x, lo_y), (hi_x, hi_y) = self._bounds
        boxed = np.flatnonzero((x >= lo_x) & (x <= hi_x) & (y >= lo_y) & (y <= hi_y))
        if boxed.size:
            inside = boxed[self._winding(x[boxed], y[boxed]) != 0]
            d[inside] = -d[inside]
        return d

    def _squared_distance(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Squared distance of points (x, y) to the boundary: min over edges, clamped projection."""
        n = len(x)
        if n * len(self._vertices) <= _FEW:  # every (point, edge) pair at once, the same arithmetic
            ax, ay, _, ex, ey, fx, fy = self._edge_rows
            dx, dy = x[:, None] - ax, y[:, None] - ay
            t = dx * fx
            t += dy * fy
            np.clip(t, 0.0, 1.0, out=t)
            dx -= t * ex
            dy -= t * ey
            dx *= dx
            dy *= dy
            dx += dy
            return dx.min(axis=1) if n else np.empty(0)
        out = np.empty_like(x)
        size = min(_BLOCK, n)
        dx, dy, t, u = (np.empty(size) for _ in range(4))
        for s in range(0, n, _BLOCK):
            xs, ys = x[s : s + _BLOCK], y[s : s + _BLOCK]
            m = len(xs)
            if m < size:
                dx, dy, t, u = dx[:m], dy[:m], t[:m], u[:m]
            best = out[s : s + m]
            best.fill(np.inf)
            edge_x, edge_y, _, vec_x, vec_y, scaled_x, scaled_y = self._edge_lists
            for ax, ay, ex, ey, fx, fy in zip(
                edge_x, edge_y, vec_x, vec_y, scaled_x, scaled_y, strict=True
            ):
                np.subtract(xs, ax, out=dx)
                np.subtract(ys, ay, out=dy)
                np.multiply(dx, fx, out=t)
                np.multiply(dy, fy, out=u)
                t += u
                np.clip(t, 0.0, 1.0, out=t)
                np.multiply(t, ex, out=u)
                dx -= u
                np.multiply(t, ey, out=u)
                dy -= u
                np.multiply(dx, dx, out=dx)
                np.multiply(dy, dy, out=dy)
                dx += dy
                np.minimum(best, dx, out=best)
        return out

    def _winding(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Winding number of the boundary around points (x, y) (Sunday's edge-crossing rule)."""
        if len(x) * len(self._vertices) <= _FEW:  # every (point, edge) pair at once
            ax, ay, by, ex, ey, _, _ = self._edge_rows
            ys, xs = y[:, None], x[:, None]
            left = ex * (ys - ay) - ey * (xs - ax)
            up = (ay <= ys) & (ys < by) & (left > 0.0) & (ay <= by)
            down = (by <= ys) & (ys < ay) & (left < 0.0) & (ay > by)
            return up.sum(axis=1, dtype=np.int64) - down.sum(axis=1, dtype=np.int64)
        w = np.zeros(len(x), dtype=np.int64)
        for s in range(0, len(x), _BLOCK):
            xs, ys, ws = x[s : s + _BLOCK], y[s : s + _BLOCK], w[s : s + _BLOCK]
            for ax, ay, by, ex, ey in zip(*self._edge_lists[:5], strict=True):
                # cross(e, x - a) > 0: the point is left of the edge a -> b.
                left = ex * (ys - ay) - ey * (xs - ax)
                if ay <= by:  # only an upward crossing is possible
                    ws += (ay <= ys) & (ys < by) & (left > 0.0)
                else:  # only a downward crossing is possible
                    ws -= (by <= ys) & (ys < ay) & (left < 0.0)
        return w

    def __repr__(self) -> str:
        (x0, y0), (x1, y1) = self._bounds
        return (
            f"Polygon(name={self._name!r}, k={len(self._vertices)}, area={self._area:.6g}, "
            f"bounds=[[{x0:.6g}, {y0:.6g}], [{x1:.6g}, {y1:.6g}]])"
        )


def _shoelace_area(v: np.ndarray) -> float:
    """Signed area of a closed polygon (positive when counter-clockwise)."""
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _first_self_intersection(v: np.ndarray) -> tuple[int, int] | None:
    """First pair (i, j), i < j, of edges that meet other than at a shared vertex, or None."""
    k = len(v)
    a = v
    b = np.roll(v, -1, axis=0)
    e = b - a
    # Adjacent edges i, i + 1 share the vertex b_i; they overlap only when folding straight back.
    e_next = np.roll(e, -1, axis=0)
    cross = e[:, 0] * e_next[:, 1] - e[:, 1] * e_next[:, 0]
    dot = np.einsum("ij,ij->i", e, e_next)
    folded = np.flatnonzero((cross == 0.0) & (dot < 0.0))
    pairs = [(int(i), int((i + 1) % k)) for i in folded]
    # Non-adjacent edges must not meet at all.
    i, j = np.triu_indices(k, k=2)
    keep = ~((i == 0) & (j == k - 1))
    i, j = i[keep], j[keep]
    if i.size:
        meet = closed_segments_meet(a[i], b[i], a[j], b[j])
        pairs += [(int(p), int(q)) for p, q in zip(i[meet], j[meet], strict=True)]
    if not pairs:
        return None
    return min((min(p), max(p)) for p in pairs)


def next_vertices(v: np.ndarray) -> np.ndarray:
    """Vertex j + 1 (cyclically) at row j: ``np.roll(v, -1, axis=0)``, without its overhead."""
    return np.concatenate([v[1:], v[:1]])


def closed_segments_meet(p: np.ndarray, q: np.ndarray, r: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Whether the closed segments [p, q] and [r, s] meet (touching and collinear overlap count).

    The orientation test, broadcast over the leading axes of the (..., 2) end points.
    """

    def orient(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
        return np.sign(
            (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1])
            - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])
        )

    def within(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
        """c lies in the bounding box of [a, b] (c is known to be collinear with it)."""
        return np.all((c >= np.minimum(a, b)) & (c <= np.maximum(a, b)), axis=-1)

    o1, o2 = orient(p, q, r), orient(p, q, s)
    o3, o4 = orient(r, s, p), orient(r, s, q)
    meet = (o1 * o2 < 0) & (o3 * o4 < 0)
    meet |= (o1 == 0) & within(p, q, r)
    meet |= (o2 == 0) & within(p, q, s)
    meet |= (o3 == 0) & within(r, s, p)
    meet |= (o4 == 0) & within(r, s, q)
    return meet
