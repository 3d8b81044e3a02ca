"""avoidman.analyze and avoidman.plural on the bundled robots."""

import warnings

import numpy as np
import pytest

import avoidman as am


def test_pa10_links_on_axes_and_at_the_ee_have_no_avoidance(pa10):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", am.SingularityWarning)
        result = am.analyze(pa10, pa10.random_configurations(500, seed=7))
    ranks = result.rank
    assert np.all(ranks[:, [0, 1, 5, 6]] == 0)  # links 1, 2, 6, 7
    assert np.all(ranks[:, 2:5] > 0)  # links 3 to 5
    assert np.all(result.kind[:, 0] == "none")


def test_analysis_fields_have_the_documented_shapes(pa10):
    q = pa10.random_configurations(1, seed=1)[0]
    result = am.analyze(pa10, q)
    n, m = pa10.n, pa10.m
    assert result.M.shape == (n, m, n)
    assert result.rank.shape == (n,)
    assert result.singular_values.shape == (n, m)
    assert result.axes.shape == (n, m, m)
    assert result.kind.shape == (n,)
    assert result.volume.shape == (n,)
    assert np.all(np.diff(result.singular_values, axis=-1) <= 0)
    for i in range(n):
        assert np.all(result.singular_values[i, result.rank[i] :] == 0)
    np.testing.assert_allclose(np.linalg.det(result.axes), 1.0)
    ellipsoid = result.ellipsoid(3)
    assert ellipsoid.rank == result.rank[2] and ellipsoid.kind == result.kind[2]


def test_batched_analysis_equals_one_by_one():
    robot = am.load_robot("planar7", load_geometry=False)
    q = robot.random_configurations(8, seed=4)
    batch = am.analyze(robot, q)
    for b in range(8):
        single = am.analyze(robot, q[b])
        np.testing.assert_allclose(batch.M[b], single.M, atol=1e-14)
        np.testing.assert_array_equal(batch.rank[b], single.rank)
        np.testing.assert_allclose(batch.volume[b], single.volume, atol=1e-14)


def test_volume_is_the_ellipse_area_or_segment_length():
    robot = am.load_robot("planar4", load_geometry=False)
    result = am.analyze(robot, [0.3, 0.5, 0.7, 0.9])
    for i in range(4):
        sigma = np.linalg.svd(result.M[i], compute_uv=False)
        expected = {2: np.pi * sigma[0] * sigma[1], 1: 2 * sigma[0], 0: 0.0}[int(result.rank[i])]
        assert result.volume[i] == pytest.approx(expected)


def test_plural_stages_follow_the_order():
    robot = am.load_robot("planar7", load_geometry=False)
    q = robot.random_configurations(1, seed=11)[0]
    stages = am.plural(robot, q, order=[3, 5])
    assert len(stages) == 3
    assert stages[0].done == () and stages[1].done == (3,) and stages[2].done == (3, 5)
    assert stages[1].rank[2] == 0 and stages[2].rank[2] == 0 and stages[2].rank[4] == 0
    assert np.all(stages[1].rank <= stages[0].rank)
    with pytest.raises(ValueError, match="between 1 and 7"):
        am.plural(robot, q, order=[0])
    with pytest.raises(ValueError, match="repeat"):
        am.plural(robot, q, order=[2, 2])


def test_singular_ee_is_reported_not_hidden():
    robot = am.load_robot("planar4", load_geometry=False)
    with pytest.warns(am.SingularityWarning, match="singular"):
        result = am.analyze(robot, np.zeros(4))  # fully stretched
    assert result.ee_rank == 1
