"""Classical manipulability w_i = √det(J_i J_iᵀ) and its ellipsoids."""

import numpy as np
from planar_reference import planar_jacobians

from avoidman import indices as ix


def test_manipulability_is_the_root_of_the_gram_determinant(planar5):
    q = np.random.default_rng(2).uniform(-np.pi, np.pi, (30, 5))
    jac = planar_jacobians(planar5.planar_lengths, q)
    expected = np.sqrt(np.abs(np.linalg.det(jac @ np.swapaxes(jac, -1, -2))))
    w = ix.manipulability(planar5, q)
    assert w.shape == (30, 5)
    np.testing.assert_allclose(w, expected, rtol=1e-9, atol=1e-8)  # det(J Jᵀ) has eps noise
    np.testing.assert_allclose(w[:, 0], 0.0, atol=1e-14)  # J_1 has rank 1 < m
    np.testing.assert_allclose(ix.manipulability(planar5, q, length_unit=0.01), w * 1e4, rtol=1e-12)
    np.testing.assert_allclose(ix.manipulability_from_jacobians(jac), w, rtol=1e-9, atol=1e-14)


def test_manipulability_ellipsoids_have_the_jacobian_singular_values(planar5):
    q = np.array([0.3, -0.7, 1.1, 0.4, -0.2])
    jac = planar_jacobians(planar5.planar_lengths, q)
    ellipsoids = ix.manipulability_ellipsoids(planar5, q, length_unit=0.01)
    assert ellipsoids.kind.tolist() == ["partial"] + ["complete"] * 4
    for i in range(5):
        ellipsoid = ellipsoids.ellipsoid(i + 1)
        sigma = np.linalg.svd(jac[i], compute_uv=False)
        np.testing.assert_allclose(ellipsoid.radii, sigma[: ellipsoid.rank] * 100, rtol=1e-10)
        # the axes are the directions of J_i Jᵀ_i's eigenvectors
        gram = jac[i] @ jac[i].T
        axes = ellipsoid.rotation[:, : ellipsoid.rank]
        np.testing.assert_allclose(gram @ axes, axes * (sigma[: ellipsoid.rank] ** 2), atol=1e-10)
    assert "LinkEllipsoids" in repr(ellipsoids)
