"""Link measures V_i against ellipse areas and segment lengths computed independently."""

import numpy as np
import pytest
from planar_reference import planar_jacobians

import avoidman as am
from avoidman import indices as ix

RNG = np.random.default_rng(31)


def reference_singular_values(jacobians):
    """σ of ¹M_i = J_i (I − J_n⁺ J_n), from numpy's pinv and svd, configuration by configuration."""
    out = np.zeros(jacobians.shape[:-1])
    for index in np.ndindex(jacobians.shape[:-3]):
        jac = jacobians[index]
        projector = np.eye(jac.shape[-1]) - np.linalg.pinv(jac[-1]) @ jac[-1]
        out[index] = np.linalg.svd(jac @ projector, compute_uv=False)
    return out


def test_link_measures_are_ellipse_areas_and_segment_lengths(planar5):
    q = RNG.uniform(-np.pi, np.pi, (40, 5))
    sigma = reference_singular_values(planar_jacobians(planar5.planar_lengths, q))
    measures = ix.link_measures(planar5, q)
    assert measures.shape == (40, 5)
    for b in range(40):
        for i in range(5):
            s1, s2 = sigma[b, i]
            if s2 > 1e-8:  # complete ellipse: its area
                expected = np.pi * s1 * s2
            elif s1 > 1e-8:  # partial: a segment of length 2σ_1
                expected = 2.0 * s1
            else:
                expected = 0.0
            np.testing.assert_allclose(measures[b, i], expected, rtol=1e-9, atol=1e-12)


def test_planar4_has_segments_on_links_1_and_3_and_an_ellipse_on_link_2(planar4):
    q = RNG.uniform(-np.pi, np.pi, (30, 4))
    sigma = reference_singular_values(planar_jacobians(planar4.planar_lengths, q))
    measures = ix.link_measures(planar4, q)
    np.testing.assert_allclose(measures[:, 0], 2 * sigma[:, 0, 0], rtol=1e-10)
    np.testing.assert_allclose(measures[:, 1], np.pi * sigma[:, 1, 0] * sigma[:, 1, 1], rtol=1e-9)
    np.testing.assert_allclose(measures[:, 2], 2 * sigma[:, 2, 0], rtol=1e-10)
    np.testing.assert_array_equal(measures[:, 3], 0.0)


def test_strict_measure_is_zero_below_full_rank(planar4):
    q = RNG.uniform(-np.pi, np.pi, (30, 4))
    sigma = reference_singular_values(planar_jacobians(planar4.planar_lengths, q))
    strict = ix.link_measures(planar4, q, strict=True)
    np.testing.assert_allclose(strict[:, [0, 2, 3]], 0.0, atol=1e-12)
    np.testing.assert_allclose(strict[:, 1], np.pi * sigma[:, 1, 0] * sigma[:, 1, 1], rtol=1e-9)


def test_measures_equal_the_analysis_volume(planar5):
    q = RNG.uniform(-np.pi, np.pi, (20, 5))
    np.testing.assert_allclose(ix.link_measures(planar5, q), am.analyze(planar5, q).volume)


def test_length_unit_scales_by_the_power_of_the_rank(planar4):
    q = RNG.uniform(-np.pi, np.pi, (10, 4))
    metres = ix.link_measures(planar4, q)
    centimetres = ix.link_measures(planar4, q, length_unit=0.01)
    np.testing.assert_allclose(centimetres[:, [0, 2]], metres[:, [0, 2]] * 100, rtol=1e-12)
    np.testing.assert_allclose(centimetres[:, 1], metres[:, 1] * 100**2, rtol=1e-12)


def test_from_jacobians_equals_the_robot_version(planar5):
    q = RNG.uniform(-np.pi, np.pi, (10, 5))
    jacobians = planar_jacobians(planar5.planar_lengths, q)
    np.testing.assert_allclose(
        ix.link_measures_from_jacobians(jacobians, length_unit=0.5),
        ix.link_measures(planar5, q, length_unit=0.5),
        rtol=1e-10,
    )


def test_avoidance_singular_values_zero_past_the_rank(planar4):
    q = RNG.uniform(-np.pi, np.pi, (10, 4))
    sigma, rank = ix.avoidance_singular_values(planar4.jacobians(q))
    np.testing.assert_array_equal(rank, np.broadcast_to([1, 2, 1, 0], (10, 4)))
    assert np.all(sigma[:, [0, 2], 1] == 0) and np.all(sigma[:, 3] == 0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"q": [0.1, 0.2, 0.3]}, r"shape \(4,\)"),
        ({"q": [0.1, np.nan, 0.3, 0.4]}, "finite"),
        ({"q": [0.1, 0.2, 0.3, 0.4], "length_unit": 0.0}, "length_unit"),
        ({"q": [0.1, 0.2, 0.3, 0.4], "length_unit": -1}, "length_unit"),
    ],
)
def test_bad_inputs_give_clear_errors(planar4, kwargs, message):
    with pytest.raises(ValueError, match=message):
        ix.link_measures(planar4, **kwargs)


def test_a_malformed_jacobian_stack_is_rejected():
    with pytest.raises(ValueError, match=r"\(\.\.\., n, m, n\)"):
        ix.link_measures_from_jacobians(np.zeros((3, 2, 4)))
    with pytest.raises(ValueError, match="redundant"):
        ix.link_measures_from_jacobians(np.zeros((2, 2, 2)))
