"""Brute-force references for the exact distance tests: dense sampling along each segment."""

import numpy as np


def dense_minimum(obj, a, b, count):
    """min over ``count`` evenly spread points of each segment of the point signed distance."""
    s = np.linspace(0.0, 1.0, count)
    pts = a[:, None, :] + s[None, :, None] * (b - a)[:, None, :]
    return obj.signed_distance(pts.reshape(-1, a.shape[1])).reshape(len(a), count).min(axis=1)


def assert_is_the_minimum_along(exact, obj, a, b, count, slack=1e-12):
    """Never more than dense sampling finds, and within the sampling's resolution of it (the
    point distance is 1-Lipschitz, so sampling at spacing h is off by at most h / 2)."""
    sampled = dense_minimum(obj, a, b, count)
    assert np.all(exact <= sampled + 1e-12)
    spacing = np.linalg.norm(b - a, axis=1) / (count - 1)
    assert np.all(sampled - exact <= spacing / 2 + slack)
    return sampled


def assert_closest_points_are_consistent(obj, result, a, b, h=1e-7):
    """The point is on the segment at its fraction and at distance D; the object point is on the
    surface, |D| away; the normal is the point distance's gradient (unit rate along it)."""
    np.testing.assert_allclose(result.point, a + result.fraction[:, None] * (b - a), atol=1e-12)
    np.testing.assert_allclose(obj.signed_distance(result.point), result.distance, atol=1e-12)
    np.testing.assert_allclose(obj.signed_distance(result.object_point), 0.0, atol=1e-12)
    gap = np.linalg.norm(result.point - result.object_point, axis=1)
    np.testing.assert_allclose(gap, np.abs(result.distance), atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(result.normal, axis=1), 1.0, atol=1e-12)
    ahead = obj.signed_distance(result.point + h * result.normal)
    np.testing.assert_allclose((ahead - result.distance) / h, 1.0, atol=1e-5)
