"""Geometry for the meshcat view: ellipsoid and segment transforms, polygon prisms, shell meshes."""

from __future__ import annotations

import numpy as np

from ..._validation import finite_array
from ...errors import InputError

# ---------------------------------------------------------------------------------- transforms


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Cross products of vectors (..., 3), component by component (no ``np.cross`` overhead)."""
    out = np.empty(np.broadcast_shapes(u.shape, v.shape))
    out[..., 0] = u[..., 1] * v[..., 2] - u[..., 2] * v[..., 1]
    out[..., 1] = u[..., 2] * v[..., 0] - u[..., 0] * v[..., 2]
    out[..., 2] = u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
    return out


def complete_rotations(columns: np.ndarray) -> np.ndarray:
    """:func:`complete_rotation` of a batch: columns (..., 3, k) to rotations (..., 3, 3)."""
    columns = np.asarray(columns, dtype=float)
    k = columns.shape[-1]
    if k == 3:
        return columns.copy()
    if k == 2:
        third = _cross(columns[..., 0], columns[..., 1])
        return np.concatenate([columns, third[..., None]], axis=-1)
    if k == 1:
        a = columns[..., 0]
        helper = np.eye(3)[np.argmin(np.abs(a), axis=-1)]
        b = _cross(a, helper)
        b /= np.sqrt(np.sum(b * b, axis=-1, keepdims=True))
        return np.stack([a, b, _cross(a, b)], axis=-1)
    return np.broadcast_to(np.eye(3), (*columns.shape[:-2], 3, 3)).copy()


def complete_rotation(columns: np.ndarray) -> np.ndarray:
    """A proper rotation (3, 3) whose first k columns are the given orthonormal columns (3, k).

    The missing columns are filled in with an orthonormal complement, oriented so that the
    determinant is +1 (for k = 3 the columns are returned as they are).
    """
    columns = np.asarray(columns, dtype=float).reshape(3, -1)
    return complete_rotations(columns)


def embed_axes(axes: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Embed p ellipsoid directions given in task coordinates into world space.

    Args:
        axes: (p, p) columns are directions in the coordinates ``rows`` of world space; a batch
            (..., p, p) gives rotations (..., 3, 3).
        rows: (p,) which world axes (0 = x, 1 = y, 2 = z) the task coordinates are.

    Returns:
        (3, 3) proper rotation; its first p columns are the embedded directions. For a planar
        arm (rows x, y) the third column is +z, so the ellipse lies in the xy-plane.
    """
    axes = np.asarray(axes, dtype=float)
    p = axes.shape[-1]
    columns = np.zeros((*axes.shape[:-2], 3, p))
    columns[..., np.asarray(rows), :] = axes
    return complete_rotations(columns)


def ellipsoid_matrix(center, rotation, radii) -> np.ndarray:
    """Homogeneous matrix mapping the unit sphere onto an ellipsoid.

    .. math::

        T = \\begin{bmatrix} R \\operatorname{diag}(r) & c \\\\ 0 & 1 \\end{bmatrix}

    Args:
        center: (3,) centre c.
        rotation: (3, 3) proper rotation R, columns the semi-axis directions.
        radii: (3,) semi-axis lengths r (positive; use a small thickness for missing axes).

    Batches work the same way: centres (..., 3), rotations (..., 3, 3) and radii (..., 3) give
    matrices (..., 4, 4).
    """
    center = np.asarray(center, dtype=float)
    rotation = np.asarray(rotation, dtype=float)
    radii = np.asarray(radii, dtype=float)
    shape = np.broadcast_shapes(center.shape[:-1], rotation.shape[:-2], radii.shape[:-1])
    matrix = np.zeros((*shape, 4, 4))
    matrix[..., :3, :3] = rotation * radii[..., None, :]
    matrix[..., :3, 3] = center
    matrix[..., 3, 3] = 1.0
    return matrix


def segment_matrices(starts, ends, radius) -> np.ndarray:
    """:func:`segment_matrix` of many segments in one numpy pass: (k, 4, 4) for starts, ends (k, 3).

    ``radius`` is one radius or one per segment (k,). The same frames as :func:`segment_matrix`
    (its cylinder axis a, then b = a × e_j for the world axis e_j least aligned with a), written
    out component by component.
    """
    starts = np.asarray(starts, dtype=float).reshape(-1, 3)
    ends = np.asarray(ends, dtype=float).reshape(-1, 3)
    x, y, z = (ends - starts).T
    length = np.sqrt(x * x + y * y + z * z)
    degenerate = length < 1e-12
    inverse = 1.0 / np.where(degenerate, 1.0, length)
    x, y, z = x * inverse, y * inverse, z * inverse
    ax, ay, az = np.abs(x), np.abs(y), np.abs(z)
    first = (ax <= ay) & (ax <= az)  # argmin |a|, ties to the lower index
    second = ~first & (ay <= az)
    third = ~(first | second)
    zero = np.zeros_like(x)
    bx = np.where(second, -z, np.where(third, y, zero))
    by = np.where(first, z, np.where(third, -x, zero))
    bz = np.where(first, -y, np.where(second, x, zero))
    norm = np.sqrt(bx * bx + by * by + bz * bz)
    norm[degenerate] = 1.0
    bx, by, bz = bx / norm, by / norm, bz / norm
    cx, cy, cz = y * bz - z * by, z * bx - x * bz, x * by - y * bx
    radius = np.broadcast_to(np.asarray(radius, dtype=float), length.shape)
    matrix = np.zeros((len(length), 4, 4))
    # columns: b r, a |d|, -(a × b) r (the cylinder's axis is its y axis)
    matrix[:, 0, 0], matrix[:, 1, 0], matrix[:, 2, 0] = bx * radius, by * radius, bz * radius
    matrix[:, 0, 1], matrix[:, 1, 1], matrix[:, 2, 1] = x * length, y * length, z * length
    matrix[:, 0, 2], matrix[:, 1, 2], matrix[:, 2, 2] = -cx * radius, -cy * radius, -cz * radius
    if np.any(degenerate):  # a point: an upright, flat cylinder
        matrix[degenerate, :3, :3] = np.eye(3) * radius[degenerate, None, None]
        matrix[degenerate, 1, 1] = 1e-9
    matrix[:, :3, 3] = (starts + ends) / 2.0
    matrix[:, 3, 3] = 1.0
    return matrix


def segment_matrix(start, end, radius: float) -> np.ndarray:
    """Homogeneous matrix mapping meshcat's unit cylinder (axis y, height 1) onto a segment.

    Args:
        start, end: (3,) end points.
        radius: cylinder radius.
    """
    return segment_matrices(np.asarray(start, float)[None], np.asarray(end, float)[None], radius)[0]


def decompose_many(matrices: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`decompose` of a batch (N, 4, 4): positions (N, 3), quaternions (N, 4), scales (N, 3)."""
    matrices = np.asarray(matrices, dtype=float)
    linear = matrices[..., :3, :3]
    scale = np.sqrt(np.sum(linear * linear, axis=-2))
    rotation = linear / np.where(scale > 0, scale, 1.0)[..., None, :]
    c0, c1, c2 = rotation[..., :, 0], rotation[..., :, 1], rotation[..., :, 2]
    det = np.sum(c0 * _cross(c1, c2), axis=-1)
    flip = det < 0
    if np.any(flip):
        scale[flip, 0] = -scale[flip, 0]
        rotation[flip, :, 0] = -rotation[flip, :, 0]
    return matrices[..., :3, 3].copy(), quaternions_xyzw(rotation), scale


def decompose(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Split ``T = [R diag(s) | t]`` into position t, quaternion (x, y, z, w) and scale s.

    This is what the browser does with a transform (three.js ``Matrix4.decompose``); an
    animation has to record the three parts as separate tracks.
    """
    position, quaternion, scale = decompose_many(np.asarray(matrix, dtype=float)[None])
    return position[0], quaternion[0], scale[0]


def quaternions_xyzw(rotations: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) as (x, y, z, w) of proper rotations (..., 3, 3) (Shepperd)."""
    m = np.asarray(rotations, dtype=float)
    shape = m.shape[:-2]
    m = m.reshape(-1, 3, 3)
    m00, m11, m22 = m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]
    trace = m00 + m11 + m22
    first = trace > 0
    second = ~first & (m00 > m11) & (m00 > m22)
    third = ~first & ~second & (m11 > m22)
    fourth = ~(first | second | third)
    q = np.empty((len(m), 4))
    for branch, pick in enumerate((first, second, third, fourth)):
        r = m[pick]
        if not len(r):
            continue
        d = r[:, (0, 1, 2), (0, 1, 2)]
        diff = (r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1])
        summ = (r[:, 0, 1] + r[:, 1, 0], r[:, 0, 2] + r[:, 2, 0], r[:, 1, 2] + r[:, 2, 1])
        if branch == 0:
            s = 2.0 * np.sqrt(d.sum(axis=1) + 1.0)
            columns = (diff[0] / s, diff[1] / s, diff[2] / s, s / 4)
        elif branch == 1:
            s = 2.0 * np.sqrt(1.0 + d[:, 0] - d[:, 1] - d[:, 2])
            columns = (s / 4, summ[0] / s, summ[1] / s, diff[0] / s)
        elif branch == 2:
            s = 2.0 * np.sqrt(1.0 + d[:, 1] - d[:, 0] - d[:, 2])
            columns = (summ[0] / s, s / 4, summ[2] / s, diff[1] / s)
        else:
            s = 2.0 * np.sqrt(1.0 + d[:, 2] - d[:, 0] - d[:, 1])
            columns = (summ[1] / s, summ[2] / s, s / 4, diff[2] / s)
        q[pick] = np.column_stack(columns)
    q /= np.sqrt(np.sum(q * q, axis=1, keepdims=True))
    return q.reshape(*shape, 4)


def quaternion_xyzw(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternion (x, y, z, w) of a proper rotation matrix (Shepperd's method)."""
    return quaternions_xyzw(np.asarray(rotation, dtype=float)[None])[0]


def resample_polyline(points: np.ndarray, count: int) -> np.ndarray:
    """``count`` points equally spaced by arc length along a polyline (k, 3), ends included."""
    points = np.asarray(points, dtype=float)
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(steps)])
    if arc[-1] <= 0:
        return np.repeat(points[:1], count, axis=0)
    s = np.linspace(0.0, arc[-1], count)
    return np.column_stack([np.interp(s, arc, points[:, k]) for k in range(points.shape[1])])


def as_points3(points, name: str = "points") -> np.ndarray:
    """Points (k, 2) or (k, 3) as (k, 3) floats, planar points put in z = 0."""
    p = finite_array(points, name)
    if p.ndim != 2 or p.shape[1] not in (2, 3):
        raise InputError(f"{name} must have shape (k, 2) or (k, 3), got {p.shape}", name=name)
    if p.shape[1] == 2:
        p = np.column_stack([p, np.zeros(len(p))])
    return p


# ---------------------------------------------------------------------------------- meshes


def _signed_area(v: np.ndarray) -> float:
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def triangulate_polygon(vertices) -> np.ndarray:
    """Triangles (k - 2, 3) of a simple polygon (k, 2) by ear clipping, counter-clockwise.

    Raises:
        ValueError: fewer than 3 vertices.
    """
    v = np.asarray(vertices, dtype=float)[:, :2]
    if len(v) < 3:
        raise InputError(f"a polygon needs at least 3 vertices, got {len(v)}")
    order = list(range(len(v)))
    if _signed_area(v) < 0:
        order.reverse()
    scale = float(np.max(np.ptp(v, axis=0))) or 1.0
    eps = 1e-12 * scale * scale
    triangles: list[tuple[int, int, int]] = []
    start = 0
    while len(order) > 3:
        count = len(order)
        for step in range(count):
            k = (start + step) % count
            i0, i1, i2 = order[k - 1], order[k], order[(k + 1) % count]
            a, b, c = v[i0], v[i1], v[i2]
            cross = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0])
            if cross <= eps:
                continue  # reflex or flat corner: not an ear
            others = [j for j in order if j not in (i0, i1, i2)]
            if others and _any_inside(v[others], a, b, c, eps):
                continue
            triangles.append((i0, i1, i2))
            del order[k]
            start = k % len(order)
            break
        else:  # no ear (degenerate input): clip the current corner anyway
            k = start % count
            triangles.append((order[k - 1], order[k], order[(k + 1) % count]))
            del order[k]
    triangles.append((order[0], order[1], order[2]))
    return np.asarray(triangles, dtype=np.int64)


def _any_inside(points: np.ndarray, a, b, c, eps: float) -> bool:
    def side(p, q):
        return (q[0] - p[0]) * (points[:, 1] - p[1]) - (q[1] - p[1]) * (points[:, 0] - p[0])

    return bool(np.any((side(a, b) >= -eps) & (side(b, c) >= -eps) & (side(c, a) >= -eps)))


def prism_mesh(vertices, z_low: float, z_high: float) -> tuple[np.ndarray, np.ndarray]:
    """A polygon (k, 2) extruded between two heights: vertices (2k, 3) and faces (t, 3)."""
    v = np.asarray(vertices, dtype=float)[:, :2]
    k = len(v)
    top = triangulate_polygon(v)
    points = np.vstack(
        [np.column_stack([v, np.full(k, z_low)]), np.column_stack([v, np.full(k, z_high)])]
    )
    faces = [top + k, top[:, ::-1]]
    ccw = _signed_area(v) > 0
    for i in range(k):
        j = (i + 1) % k
        quad = [[i, j, j + k], [i, j + k, i + k]] if ccw else [[j, i, i + k], [j, i + k, j + k]]
        faces.append(np.asarray(quad))
    return points, np.vstack(faces).astype(np.int64)


def flat_mesh(vertices, z: float) -> tuple[np.ndarray, np.ndarray]:
    """A polygon (k, 2) as a flat mesh at height z: vertices (k, 3) and faces (k - 2, 3)."""
    v = np.asarray(vertices, dtype=float)[:, :2]
    return np.column_stack([v, np.full(len(v), z)]), triangulate_polygon(v)


def rounded_box_mesh(
    size, radius: float, rotation=None, center=None, segments: int = 6
) -> tuple[np.ndarray, np.ndarray]:
    """The set of points within ``radius`` of a box, as a closed triangle mesh.

    A cube of half-size h + r is gridded (with grid lines through ±h) and each vertex v is moved
    to ``c + r (v − c) / ‖v − c‖`` with c = clip(v, −h, h), the nearest box point: flat faces
    stay, edges become quarter cylinders and corners eighth spheres.

    Args:
        size: (3,) full box lengths.
        radius: offset distance r > 0.
        rotation: (3, 3) box orientation (identity if None).
        center: (3,) box centre (origin if None).
        segments: grid steps across each rounded part.

    Returns:
        ``(vertices (V, 3), faces (F, 3))``.
    """
    half = np.asarray(size, dtype=float) / 2.0
    outer = half + radius
    vertices: list[np.ndarray] = []
    faces: list[np.ndarray] = []
    for axis in range(3):
        u_axis, v_axis = (axis + 1) % 3, (axis + 2) % 3
        us = _rounded_grid(half[u_axis], radius, segments)
        vs = _rounded_grid(half[v_axis], radius, segments)
        uu, vv = np.meshgrid(us, vs, indexing="ij")
        for sign in (-1.0, 1.0):
            grid = np.zeros((*uu.shape, 3))
            grid[..., axis] = sign * outer[axis]
            grid[..., u_axis] = uu
            grid[..., v_axis] = vv
            base = sum(len(x) for x in vertices)
            vertices.append(grid.reshape(-1, 3))
            nu, nv = uu.shape
            idx = base + np.arange(nu * nv).reshape(nu, nv)
            a, b = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel()
            c, d = idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
            quads = np.stack([np.stack([a, b, c], 1), np.stack([a, c, d], 1)], 1).reshape(-1, 3)
            faces.append(quads if sign > 0 else quads[:, ::-1])
    points = np.vstack(vertices)
    nearest = np.clip(points, -half, half)
    offset = points - nearest
    norm = np.linalg.norm(offset, axis=1, keepdims=True)
    points = nearest + radius * offset / np.where(norm > 0, norm, 1.0)
    if rotation is not None:
        points = points @ np.asarray(rotation, dtype=float).T
    if center is not None:
        points = points + np.asarray(center, dtype=float)
    return points, np.vstack(faces).astype(np.int64)


def _rounded_grid(half: float, radius: float, segments: int) -> np.ndarray:
    outer = half + radius
    ramp = np.linspace(half, outer, segments + 1)
    return np.concatenate([-ramp[::-1], ramp])


def offset_outline(signed_distance, bounds, distance: float, resolution: int = 160) -> np.ndarray:
    """The outer boundary of ``{x : d(x) ≤ distance}`` of a planar object, a closed loop (k, 2).

    Traced as a contour of the signed distance sampled on a grid (marching squares), then
    thinned to at most a few hundred vertices.

    Args:
        signed_distance: function of points (N, 2) returning (N,) signed distances.
        bounds: (2, 2) lower and upper corner of the object.
        distance: offset distance (> 0).
        resolution: grid points along the longer side.
    """
    import contourpy

    low = np.asarray(bounds, dtype=float)[0, :2] - 1.3 * distance
    high = np.asarray(bounds, dtype=float)[1, :2] + 1.3 * distance
    step = float(np.max(high - low)) / resolution
    xs = np.arange(low[0], high[0] + step, step)
    ys = np.arange(low[1], high[1] + step, step)
    xx, yy = np.meshgrid(xs, ys)
    d = np.asarray(signed_distance(np.column_stack([xx.ravel(), yy.ravel()])), dtype=float)
    lines = contourpy.contour_generator(xs, ys, d.reshape(xx.shape)).lines(distance)
    if not lines:
        return np.zeros((0, 2))
    loop = max(lines, key=lambda line: abs(_signed_area(np.asarray(line))))
    loop = np.asarray(loop, dtype=float)
    if len(loop) > 1 and np.allclose(loop[0], loop[-1]):
        loop = loop[:-1]
    return _thin_loop(loop, tolerance=step / 20.0)


def _thin_loop(loop: np.ndarray, tolerance: float) -> np.ndarray:
    """Drop loop vertices that lie within ``tolerance`` of the line through their neighbours."""
    keep = loop
    for _ in range(8):
        if len(keep) <= 8:
            break
        prev, nxt = np.roll(keep, 1, axis=0), np.roll(keep, -1, axis=0)
        chord = nxt - prev
        length = np.linalg.norm(chord, axis=1)
        deviation = np.abs(
            chord[:, 0] * (keep[:, 1] - prev[:, 1]) - chord[:, 1] * (keep[:, 0] - prev[:, 0])
        ) / np.where(length > 0, length, 1.0)
        drop = deviation < tolerance
        drop[1::2] = False  # never drop two neighbours in one pass
        if not np.any(drop):
            break
        keep = keep[~drop]
    return keep
