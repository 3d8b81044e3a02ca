"""Exact signed distance between segments and a box or a sphere, in closed form."""

from __future__ import annotations

import numpy as np

from avoidman.scene.closest import ClosestPoints, scattered, unit_or
from avoidman.scene.shapes import Box, Sphere


def sphere_segment_distance(sphere: Sphere, start: np.ndarray, end: np.ndarray) -> ClosestPoints:
    r"""Exact signed distance of segments to a ball (docs/theory.md §10).

    .. math::

        s^* = \operatorname{clip}\Big(\frac{(c - a) \cdot e}{e \cdot e}, 0, 1\Big), \qquad
        D = \| a + s^* e - c \| - r, \qquad n = \frac{a + s^* e - c}{\| a + s^* e - c \|}

    (the point of the segment nearest the centre is the nearest to the surface outside and
    the deepest inside).

    Args:
        sphere: the object.
        start, end: segment ends, shape ``(S, 3)`` (trusted; a = b is a point).

    Returns:
        :class:`ClosestPoints`, ``object_index`` 0.
    """
    c = sphere.center
    e = end - start
    elen2 = np.einsum("sd,sd->s", e, e)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.einsum("sd,sd->s", c - start, e) / elen2
    s = np.clip(np.nan_to_num(s, nan=0.0, posinf=0.0, neginf=0.0), 0.0, 1.0)
    point = start + s[:, None] * e
    radial = point - c
    length = np.linalg.norm(radial, axis=1)
    normal = unit_or(radial, length, _perpendicular(e))
    return ClosestPoints(
        length - sphere.radius,
        s,
        point,
        c + sphere.radius * normal,
        normal,
        np.zeros(len(start), np.intp),
    )


def box_segments_meet(box: Box, start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Whether closed segments meet the closed box (the slab test in box coordinates).

    Args:
        box: the object.
        start, end: segment ends, shape ``(S, 3)`` (trusted).

    Returns:
        Boolean array of shape ``(S,)``.
    """
    u0, du = _box_frame(box, start, end)
    t_in, t_out = _slab(u0, du, box.size / 2.0)
    return t_in <= t_out


def box_segment_distance(box: Box, start: np.ndarray, end: np.ndarray) -> ClosestPoints:
    r"""Exact signed distance of segments to a box (docs/theory.md §10).

    In box coordinates :math:`u(s) = R^\top (a + s e - c)` with half-extents h, the signed
    distance is :math:`d = \|\max(|u| - h, 0)\| + \min(\max_i (|u_i| - h_i), 0)`.

    - A segment that meets the box (slab test: :math:`s \in [s_{in}, s_{out}]` inside) has
      there :math:`d(s) = \max_j f_j(s)`, the largest of the six affine functions
      :math:`\pm u_i(s) - h_i`: convex and piecewise linear, so its minimum is at
      :math:`s_{in}`, :math:`s_{out}` or where two of them cross.
    - A segment that misses it has the convex, piecewise quadratic
      :math:`d(s)^2 = \sum_i \max(|u_i(s)| - h_i, 0)^2`, whose pieces end where
      :math:`u_i(s) = \pm h_i`: its minimum is at such a break or at a piece's stationary point.

    Either way the candidates are few and the signed distance is evaluated at each.

    Args:
        box: the object.
        start, end: segment ends, shape ``(S, 3)`` (trusted; a = b is a point).

    Returns:
        :class:`ClosestPoints`, ``object_index`` 0.
    """
    half = box.size / 2.0
    u0, du = _box_frame(box, start, end)
    t_in, t_out = _slab(u0, du, half)
    meet = t_in <= t_out
    result = _box_outside(box, start, end, u0, du, half)
    if meet.any():
        result = scattered(
            result,
            meet,
            _box_inside(
                box, start[meet], end[meet], u0[meet], du[meet], half, t_in[meet], t_out[meet]
            ),
        )
    return result


def _box_frame(box: Box, start: np.ndarray, end: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Segment start and step in box coordinates."""
    r = box.rotation
    return (start - box.center) @ r, (end - start) @ r


def _slab(u0: np.ndarray, du: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The parameter interval [t_in, t_out] of the segment inside the box (empty: t_in > t_out)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (-half - u0) / du
        t2 = (half - u0) / du
    parallel = du == 0.0
    inside = np.abs(u0) <= half
    lo = np.where(parallel, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
    hi = np.where(parallel, np.inf, np.maximum(t1, t2))
    return np.maximum(lo.max(axis=1), 0.0), np.minimum(hi.min(axis=1), 1.0)


def _box_signed(u: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Signed distance of points in box coordinates (..., 3)."""
    a = np.abs(u) - half
    outside = np.sqrt(np.sum(np.square(np.maximum(a, 0.0)), axis=-1))
    return outside + np.minimum(np.max(a, axis=-1), 0.0)


def _pick(box, start, end, u0, du, s, half) -> tuple[np.ndarray, ...]:
    """Evaluate candidates s (S, K): the best one's parameter, point, box-frame point, distance."""
    u = u0[:, None, :] + s[..., None] * du[:, None, :]
    d = _box_signed(u, half)
    j = np.argmin(d, axis=1)
    rows = np.arange(len(s))
    best = s[rows, j]
    return best, start + best[:, None] * (end - start), u[rows, j], d[rows, j]


def _box_outside(box, start, end, u0, du, half) -> ClosestPoints:
    """Nearest points of segments that miss the box (also fine for any segment's ends)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        breaks = np.concatenate([(-half - u0) / du, (half - u0) / du], axis=1)
    breaks = np.where(np.isfinite(breaks), np.clip(breaks, 0.0, 1.0), 0.0)
    knots = np.sort(np.concatenate([np.zeros((len(u0), 1)), np.ones((len(u0), 1)), breaks], 1), 1)
    # on each piece every axis is above h, below -h or within: d^2 is one quadratic there
    mid = 0.5 * (knots[:, 1:] + knots[:, :-1])
    um = u0[:, None, :] + mid[..., None] * du[:, None, :]
    offset = np.where(um > half, half, np.where(um < -half, -half, np.nan))  # active bound
    active = ~np.isnan(offset)
    g0 = np.where(active, u0[:, None, :] - np.nan_to_num(offset), 0.0)
    g1 = np.where(active, np.broadcast_to(du[:, None, :], um.shape), 0.0)
    a = np.sum(g1 * g1, axis=-1)
    b = np.sum(g1 * g0, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        stationary = np.where(a > 0.0, -b / a, mid)
    stationary = np.clip(stationary, knots[:, :-1], knots[:, 1:])
    s, point, u, d = _pick(box, start, end, u0, du, np.concatenate([knots, stationary], 1), half)
    surface = np.clip(u, -half, half)
    target = box.center + surface @ box.rotation.T
    normal = unit_or(point - target, d, _face_normal(box, u, half))
    return ClosestPoints(d, s, point, target, normal, np.zeros(len(s), np.intp))


def _box_inside(box, start, end, u0, du, half, t_in, t_out) -> ClosestPoints:
    """Deepest points of segments that meet the box (the six affine functions, module doc)."""
    slope = np.concatenate([du, -du], axis=1)  # f_j = slope_j s + icpt_j
    icpt = np.concatenate([u0 - half, -u0 - half], axis=1)
    i, j = np.triu_indices(6, k=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        cross = (icpt[:, j] - icpt[:, i]) / (slope[:, i] - slope[:, j])
    lo, hi = t_in[:, None], t_out[:, None]
    cross = np.where((cross >= lo) & (cross <= hi), cross, lo)
    candidates = np.concatenate([lo, hi, cross], axis=1)
    s, point, u, d = _pick(box, start, end, u0, du, candidates, half)
    d = np.minimum(d, 0.0)
    normal = _face_normal(box, u, half)
    surface = u.copy()
    axis = np.argmax(np.abs(u) - half, axis=1)
    rows = np.arange(len(s))
    surface[rows, axis] = np.where(u[rows, axis] < 0.0, -half[axis], half[axis])
    target = box.center + surface @ box.rotation.T
    return ClosestPoints(d, s, point, target, normal, np.zeros(len(s), np.intp))


def _face_normal(box: Box, u: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Outward normal of the face nearest to box-frame points u (for points on the surface)."""
    axis = np.argmax(np.abs(u) - half, axis=1)
    rows = np.arange(len(u))
    side = np.where(u[rows, axis] < 0.0, -1.0, 1.0)
    return side[:, None] * box.rotation[:, axis].T


def _perpendicular(e: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to each row of e (any unit vector for e = 0)."""
    trial = np.where(np.abs(e[:, :1]) < 0.9 * np.linalg.norm(e, axis=1, keepdims=True), 1.0, 0.0)
    basis = np.concatenate([trial, 1.0 - trial, np.zeros_like(trial)], axis=1)
    out = np.cross(e, basis)
    return unit_or(out, np.linalg.norm(out, axis=1), np.array([0.0, 0.0, 1.0]))
