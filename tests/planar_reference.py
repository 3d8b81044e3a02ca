"""Closed-form planar kinematics written independently of avoidman, for the tests."""

import numpy as np


def planar_tips(lengths, q):
    """Base point and tips (..., n + 1, 2) of a planar arm: p_i = Σ_{j≤i} l_j (cos θ_j, sin θ_j)."""
    theta = np.cumsum(q, axis=-1)
    steps = np.asarray(lengths) * np.stack([np.cos(theta), np.sin(theta)], axis=-1).swapaxes(-1, -2)
    points = np.cumsum(steps.swapaxes(-1, -2), axis=-2)
    return np.concatenate([np.zeros((*np.shape(q)[:-1], 1, 2)), points], axis=-2)


def planar_jacobians(lengths, q, heading=False):
    """J_i (..., n, m, n): column k ≤ i is Σ_{j=k..i} l_j (−sin θ_j, cos θ_j) (and 1 for heading)."""
    lengths = np.asarray(lengths, dtype=float)
    q = np.asarray(q, dtype=float)
    n = lengths.size
    theta = np.cumsum(q, axis=-1)
    m = 3 if heading else 2
    jac = np.zeros((*q.shape[:-1], n, m, n))
    for i in range(n):
        for k in range(i + 1):
            jac[..., i, 0, k] = -np.sum(lengths[k : i + 1] * np.sin(theta[..., k : i + 1]), axis=-1)
            jac[..., i, 1, k] = np.sum(lengths[k : i + 1] * np.cos(theta[..., k : i + 1]), axis=-1)
            if heading:
                jac[..., i, 2, k] = 1.0
    return jac
