"""The deepest point of a segment inside a solid: where the nearest boundary feature changes."""

from __future__ import annotations

import numpy as np


def hyperplane_quadratics(
    start: np.ndarray, step: np.ndarray, points: np.ndarray, normals: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""Squared distance from :math:`x(s) = a + s e` to hyperplanes, as quadratics in s.

    For the hyperplane through p with unit normal n (a line in 2-D, a plane in 3-D),

    .. math::

        \big(n \cdot (a - p) + s\, n \cdot e\big)^2 = A s^2 + B s + C.

    Args:
        start: a, shape ``(S, d)``.
        step: e = b − a, shape ``(S, d)``.
        points: p, shape ``(P, d)``.
        normals: n, unit vectors, shape ``(P, d)``.

    Returns:
        ``(A, B, C)``, each of shape ``(S, P)``.
    """
    g0 = start @ normals.T - np.einsum("pd,pd->p", points, normals)
    g1 = step @ normals.T
    return g1 * g1, 2.0 * g1 * g0, g0 * g0


def axis_quadratics(
    start: np.ndarray, step: np.ndarray, points: np.ndarray, directions: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""Squared distance from :math:`x(s) = a + s e` to lines, as quadratics in s.

    For the line through p with unit direction u, with :math:`w_\perp = w - (w \cdot u) u`,

    .. math::

        \| (a - p)_\perp + s\, e_\perp \|^2 = A s^2 + B s + C.

    Args:
        start, step: a and e, shape ``(S, d)``.
        points: p, shape ``(P, d)``.
        directions: u, unit vectors, shape ``(P, d)``.

    Returns:
        ``(A, B, C)``, each of shape ``(S, P)``.
    """
    w0 = start[:, None, :] - points[None]
    w0 = w0 - np.einsum("spd,pd->sp", w0, directions)[..., None] * directions
    e = np.broadcast_to(step[:, None, :], w0.shape)
    e = e - np.einsum("spd,pd->sp", e, directions)[..., None] * directions
    return (
        np.einsum("spd,spd->sp", e, e),
        2.0 * np.einsum("spd,spd->sp", e, w0),
        np.einsum("spd,spd->sp", w0, w0),
    )


def point_quadratics(
    start: np.ndarray, step: np.ndarray, points: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""Squared distance from :math:`x(s) = a + s e` to points v, as quadratics in s.

    .. math::

        \| a - v + s e \|^2 = \|e\|^2 s^2 + 2 e \cdot (a - v)\, s + \|a - v\|^2.

    Args:
        start, step: a and e, shape ``(S, d)``.
        points: v, shape ``(P, d)``.

    Returns:
        ``(A, B, C)``, each of shape ``(S, P)``.
    """
    w0 = start[:, None, :] - points[None]
    a = np.broadcast_to(np.einsum("sd,sd->s", step, step)[:, None], w0.shape[:2])
    return a, 2.0 * np.einsum("sd,spd->sp", step, w0), np.einsum("spd,spd->sp", w0, w0)


def switch_points(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    r"""Candidate parameters of the deepest point of a segment inside a solid (docs/theory.md §10).

    Along the segment, the distance to the solid's boundary is
    :math:`f(s) = \min_k \sqrt{Q_k(s)}` over its boundary features, each
    :math:`\sqrt{Q_k}` (a hyperplane, line or point distance) convex in s. A local maximum of
    f inside [0, 1] is a point where the nearest feature changes,
    :math:`Q_k(s) = Q_l(s)` for two features — a root of a quadratic — or a flat piece whose
    ends are such points. So the maximum of f lies among s = 0, s = 1 and the real roots in
    [0, 1] of every pairwise difference :math:`Q_k - Q_l`; extra candidates are harmless
    (the caller evaluates the true distance at each).

    Args:
        a, b, c: coefficients of :math:`Q_k(s) = a s^2 + b s + c`, shape ``(S, P)``.

    Returns:
        Array of shape ``(S, K)``: 0, 1 and the roots of every pair, NaN where a pair has no
        root in [0, 1].
    """
    i, j = np.triu_indices(a.shape[1], k=1)
    da, db, dc = a[:, i] - a[:, j], b[:, i] - b[:, j], c[:, i] - c[:, j]
    # stable roots q / da and dc / q with q = -(db + sign(db) sqrt(disc)) / 2; a negative
    # discriminant (tangent features, rounding) is clamped: an extra candidate does no harm
    disc = np.sqrt(np.maximum(db * db - 4.0 * da * dc, 0.0))
    q = -0.5 * (db + np.where(db < 0.0, -disc, disc))
    with np.errstate(divide="ignore", invalid="ignore"):
        roots = np.concatenate([q / da, dc / q], axis=1)
    roots[~((roots >= 0.0) & (roots <= 1.0))] = np.nan
    ends = np.broadcast_to(np.array([0.0, 1.0]), (a.shape[0], 2))
    return np.concatenate([ends, roots], axis=1)
