"""Closed-form inverse kinematics of the last two links of a planar arm (both elbow branches)."""

from __future__ import annotations

import numpy as np


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped into [-π, π)."""
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi


def planar_chain_points(lengths: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Closed-form planar kinematics: joint points and absolute link angles, batched.

    .. math::

        \\theta_k = \\sum_{j \\le k} q_j,\\qquad p_k = \\sum_{j \\le k} l_j (\\cos\\theta_j, \\sin\\theta_j)

    Args:
        lengths: (k,) link lengths.
        q: (..., k) joint angles.

    Returns:
        ``(points, angles)``: (..., k + 1, 2) from the base (origin) to the last tip, and
        (..., k) absolute angles.
    """
    angles = np.cumsum(q, axis=-1)
    steps = lengths[:, None] * np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    origin = np.zeros((*q.shape[:-1], 1, 2))
    return np.concatenate([origin, np.cumsum(steps, axis=-2)], axis=-2), angles


def two_link_ik(
    start: np.ndarray,
    start_angle: np.ndarray,
    lengths: tuple[float, float],
    target: np.ndarray,
    branch: int = 1,
) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles of a planar two-link arm that put its tip on ``target``.

    .. math::

        \\cos q_b = \\frac{\\|d\\|^2 - l_a^2 - l_b^2}{2 l_a l_b},\\quad
        q_b = \\pm \\arccos(\\cdot),\\quad
        q_a = \\operatorname{atan2}(d) - \\operatorname{atan2}(l_b \\sin q_b, l_a + l_b \\cos q_b) - \\phi

    with ``d = target − start`` and φ the absolute angle of the link before the pair.

    Args:
        start: (..., 2) where the two-link pair starts.
        start_angle: (...,) absolute angle φ of the link before it (0 for the base).
        lengths: ``(l_a, l_b)``.
        target: (2,) or (..., 2).
        branch: ``+1`` (q_b ≥ 0, "elbow +") or ``-1``.

    Returns:
        ``(angles, ok)``: (..., 2) joint angles wrapped into [-π, π) (NaN where unreachable) and
        (...,) bool reachability.
    """
    l_a, l_b = lengths
    d = np.asarray(target) - start
    distance2 = np.einsum("...i,...i->...", d, d)
    cos_b = (distance2 - l_a**2 - l_b**2) / (2.0 * l_a * l_b)
    ok = np.abs(cos_b) <= 1.0
    q_b = branch * np.arccos(np.clip(cos_b, -1.0, 1.0))
    q_a = (
        np.arctan2(d[..., 1], d[..., 0])
        - np.arctan2(l_b * np.sin(q_b), l_a + l_b * np.cos(q_b))
        - start_angle
    )
    angles = wrap_angle(np.stack([q_a, q_b], axis=-1))
    return np.where(ok[..., None], angles, np.nan), ok


def planar_ik(
    lengths: np.ndarray, free: np.ndarray, target: np.ndarray, branch: int = 1
) -> tuple[np.ndarray, np.ndarray]:
    """Full configurations of a planar n-link arm from its first n − 2 joints and an EE target.

    Args:
        lengths: (n,) link lengths.
        free: (..., n − 2) angles of joints 1..n − 2.
        target: (2,) EE position.
        branch: elbow branch of the last joint, ``+1`` or ``-1``.

    Returns:
        ``(q, ok)``: (..., n) configurations (NaN in the last two joints where unreachable),
        (...,) bool.
    """
    lengths = np.asarray(lengths, dtype=float)
    points, angles = planar_chain_points(lengths[:-2], free)
    start_angle = angles[..., -1] if free.shape[-1] else np.zeros(free.shape[:-1])
    last_two, ok = two_link_ik(points[..., -1, :], start_angle, tuple(lengths[-2:]), target, branch)
    return np.concatenate([free, last_two], axis=-1), ok


def planar_jacobians_from_tips(tips: np.ndarray) -> np.ndarray:
    """Position Jacobians J_1 .. J_n of a planar arm from its points (B, n + 1, 2).

    .. math::

        J_i[:, k] = \\hat z \\times (p_i - p_{k-1}) = \\big(-(y_i - y_{k-1}),\\ x_i - x_{k-1}\\big),
        \\quad k \\le i;\\qquad J_i[:, k] = 0,\\quad k > i

    (joint k sits at the tip p_{k−1} of link k − 1; p_0 is the base).

    Returns:
        (B, n, 2, n).
    """
    batch, points, _ = tips.shape
    n = points - 1
    jacobians = np.zeros((batch, n, 2, n))
    for i in range(1, n + 1):
        lever = tips[:, i, None, :] - tips[:, :i, :]
        jacobians[:, i - 1, 0, :i] = -lever[..., 1]
        jacobians[:, i - 1, 1, :i] = lever[..., 0]
    return jacobians
