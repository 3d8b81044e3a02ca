"""Tests of avoidman.scene.link_points: points spread evenly along the links."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from avoidman.errors import ResourceLimitError
from avoidman.scene import points_along_links


def test_count_and_shape_for_batched_tips():
    tips = np.random.default_rng(0).normal(size=(2, 3, 5, 3))  # 4 links
    pts = points_along_links(tips, per_link=7)
    assert pts.shape == (2, 3, 4, 7, 3)
    assert points_along_links(tips[0, 0]).shape == (4, 10, 3)


def test_endpoints_are_the_joints_exactly():
    tips = np.random.default_rng(1).normal(size=(6, 5, 3))
    pts = points_along_links(tips, per_link=9)
    np.testing.assert_array_equal(pts[:, :, 0], tips[:, :-1])
    np.testing.assert_array_equal(pts[:, :, -1], tips[:, 1:])


def test_two_points_per_link_are_the_joints():
    tips = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 2.0, 0.0]])
    pts = points_along_links(tips, per_link=2)
    np.testing.assert_array_equal(pts, [[tips[0], tips[1]], [tips[1], tips[2]]])


def test_planar_tips_with_two_coordinates_are_accepted():
    tips = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    pts = points_along_links(tips, per_link=3)
    np.testing.assert_allclose(pts[1], [[1.0, 0.0], [1.0, 0.5], [1.0, 1.0]])


finite = st.floats(-10.0, 10.0, allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(
    arrays(np.float64, st.tuples(st.integers(2, 6), st.just(3)), elements=finite),
    st.integers(2, 15),
)
def test_points_are_evenly_spaced_on_each_segment(tips, per_link):
    pts = points_along_links(tips, per_link)
    steps = np.diff(pts, axis=-2)  # (n, per_link - 1, 3)
    expected = (tips[1:] - tips[:-1])[:, None, :] / (per_link - 1)
    np.testing.assert_allclose(steps, np.broadcast_to(expected, steps.shape), atol=1e-12)


@pytest.mark.parametrize("per_link", [1, 0, -3, 2.5, True, "10"])
def test_bad_per_link_is_rejected(per_link):
    with pytest.raises(ValueError, match="per_link must be an integer >= 2"):
        points_along_links(np.zeros((3, 3)), per_link)


def test_points_per_link_beyond_the_bound_are_refused_before_any_allocation():
    with pytest.raises(ResourceLimitError, match="per_link = 10000000 is beyond the bound of 1000"):
        points_along_links(np.zeros((3, 3)), 10_000_000)


@pytest.mark.parametrize("tips", [np.zeros((1, 3)), np.zeros(3), np.zeros((3, 4))])
def test_bad_tip_shapes_are_rejected(tips):
    with pytest.raises(ValueError, match="tips must have shape"):
        points_along_links(tips)


def test_non_finite_tips_are_rejected():
    tips = np.zeros((3, 3))
    tips[1, 2] = np.nan
    with pytest.raises(ValueError, match="finite"):
        points_along_links(tips)
