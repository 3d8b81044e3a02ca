"""Tests of avoidman.scene.envelope: the switch points hold the envelope's maximum."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from avoidman.scene.envelope import (
    axis_quadratics,
    hyperplane_quadratics,
    point_quadratics,
    switch_points,
)


def unit(rows):
    return rows / np.linalg.norm(rows, axis=1, keepdims=True)


def features(seed, count):
    rng = np.random.default_rng(seed)
    return (
        rng.normal(size=(count, 3)),
        unit(rng.normal(size=(count, 3))),
        rng.normal(size=(count, 3)),
        unit(rng.normal(size=(count, 3))),
        rng.normal(size=(count, 3)),
    )


def test_quadratics_are_the_squared_distances():
    rng = np.random.default_rng(0)
    a, e = rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
    p, n, q, u, v = features(1, 4)
    s = rng.uniform(0.0, 1.0)
    x = a + s * e  # (5, 3)
    plane = ((x[:, None, :] - p) * n).sum(-1) ** 2
    w = x[:, None, :] - q
    line = (w * w).sum(-1) - (w * u).sum(-1) ** 2
    point = ((x[:, None, :] - v) ** 2).sum(-1)
    for (qa, qb, qc), expected in [
        (hyperplane_quadratics(a, e, p, n), plane),
        (axis_quadratics(a, e, q, u), line),
        (point_quadratics(a, e, v), point),
    ]:
        np.testing.assert_allclose(qa * s * s + qb * s + qc, expected, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10**6), count=st.integers(1, 6))
def test_the_maximum_of_the_lower_envelope_is_a_candidate(seed, count):
    # f(s) = min_k sqrt(Q_k(s)) over planes, lines and points: the largest value of f at the
    # candidates equals its maximum on a fine grid (up to the grid's resolution).
    rng = np.random.default_rng(seed)
    a, e = rng.normal(size=(1, 3)), 2.0 * rng.normal(size=(1, 3))
    p, n, q, u, v = features(seed + 1, count)
    parts = [
        hyperplane_quadratics(a, e, p, n),
        axis_quadratics(a, e, q, u),
        point_quadratics(a, e, v),
    ]
    qa, qb, qc = (np.concatenate([part[i] for part in parts], axis=1) for i in range(3))

    def envelope(s):
        return np.sqrt(np.maximum(qa * s[:, None] ** 2 + qb * s[:, None] + qc, 0.0)).min(axis=1)

    candidates = switch_points(qa, qb, qc)[0]
    candidates = candidates[~np.isnan(candidates)]
    assert np.all((candidates >= 0.0) & (candidates <= 1.0))
    grid = np.linspace(0.0, 1.0, 200001)
    best_grid = envelope(grid).max()
    best = envelope(candidates).max()
    lipschitz = np.linalg.norm(e)
    assert best >= best_grid - 1e-9
    assert best <= best_grid + lipschitz * 0.5 / 200000 + 1e-12
