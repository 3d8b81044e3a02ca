"""AMSI ¹E and the singular-value sum ¹E′ against direct sums of independently computed values."""

import numpy as np
import pytest
from planar_reference import planar_jacobians, planar_tips
from test_indices_measure import reference_singular_values

import avoidman as am
from avoidman import indices as ix

RNG = np.random.default_rng(5)


def reference_measures(sigma, threshold=1e-8):
    """V_i = π σ_1 σ_2, 2 σ_1 or 0 by the number of σ above ``threshold``."""
    rank = (sigma > threshold).sum(axis=-1)
    return np.select(
        [rank == 2, rank == 1], [np.pi * sigma[..., 0] * sigma[..., 1], 2 * sigma[..., 0]], 0.0
    )


def test_amsi_is_the_weighted_sum_of_link_measures(planar5):
    q = RNG.uniform(-np.pi, np.pi, (25, 5))
    sigma = reference_singular_values(planar_jacobians(planar5.planar_lengths, q))
    weights = np.array([0.5, 1.0, 2.0, 0.25])
    expected = reference_measures(sigma)[:, :4] @ weights
    np.testing.assert_allclose(ix.amsi(planar5, q, weights=weights), expected, rtol=1e-9)
    np.testing.assert_allclose(
        ix.amsi(planar5, q), reference_measures(sigma)[:, :4].sum(axis=1), rtol=1e-9
    )


def test_singular_value_sum_is_the_sum_of_non_zero_singular_values(planar5):
    q = RNG.uniform(-np.pi, np.pi, (25, 5))
    sigma = reference_singular_values(planar_jacobians(planar5.planar_lengths, q))
    expected = np.where(sigma > 1e-8, sigma, 0.0)[:, :4].sum(axis=(1, 2))
    np.testing.assert_allclose(ix.singular_value_sum(planar5, q), expected, rtol=1e-9)


def test_length_unit_rescales_singular_values_and_areas(planar5):
    q = RNG.uniform(-np.pi, np.pi, (10, 5))
    sigma = reference_singular_values(planar_jacobians(planar5.planar_lengths, q)) / 0.01
    np.testing.assert_allclose(
        ix.amsi(planar5, q, length_unit=0.01), reference_measures(sigma)[:, :4].sum(1), rtol=1e-9
    )
    np.testing.assert_allclose(
        ix.singular_value_sum(planar5, q, length_unit=0.01),
        100 * ix.singular_value_sum(planar5, q),
        rtol=1e-12,
    )


def test_single_configuration_gives_a_scalar_equal_to_the_batch_entry(planar5):
    q = RNG.uniform(-np.pi, np.pi, (4, 5))
    batch = ix.amsi(planar5, q)
    single = ix.amsi(planar5, q[2])
    assert np.ndim(single) == 0 and isinstance(single, float)
    np.testing.assert_allclose(single, batch[2], rtol=1e-13)


def test_amsi_is_zero_where_the_target_is_missed(planar5):
    q = RNG.uniform(-np.pi, np.pi, (6, 5))
    ee = planar_tips(planar5.planar_lengths, q)[:, -1]
    target = ee[0]
    values = ix.amsi(planar5, q, target=target)
    assert values[0] == pytest.approx(ix.amsi(planar5, q[0]))
    assert values[0] > 0
    far = np.linalg.norm(ee - target, axis=1) > 1e-3
    np.testing.assert_array_equal(values[far], 0.0)
    assert ix.singular_value_sum(planar5, q[1], target=target) == 0.0


def test_from_jacobians_matches_and_honours_the_reached_mask(planar5):
    q = RNG.uniform(-np.pi, np.pi, (6, 5))
    jacobians = planar_jacobians(planar5.planar_lengths, q)
    reached = np.array([True, False, True, True, False, True])
    np.testing.assert_allclose(
        ix.amsi_from_jacobians(jacobians, reached=reached),
        np.where(reached, ix.amsi(planar5, q), 0.0),
        rtol=1e-10,
    )
    np.testing.assert_allclose(
        ix.singular_value_sum_from_jacobians(jacobians, length_unit=0.1),
        ix.singular_value_sum(planar5, q, length_unit=0.1),
        rtol=1e-10,
    )


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"weights": [1, 1, 1]}, ValueError, r"weights must have one entry per link .*\(4,\)"),
        ({"weights": [1, 1, np.nan, 1]}, ValueError, "finite"),
        ({"weights": [1, -1, 1, 1]}, ValueError, "non-negative"),
        ({"length_unit": 0}, ValueError, "length_unit"),
        ({"target": [1.0, 2.0, 3.0]}, ValueError, r"target must have shape \(2,\)"),
        ({"target": [1.0, np.nan]}, ValueError, "finite"),
        ({"target": [1.0, 0.0], "target_tolerance": 0}, ValueError, "target_tolerance"),
    ],
)
def test_bad_inputs_give_clear_errors(planar5, kwargs, error, message):
    with pytest.raises(error, match=message):
        ix.amsi(planar5, np.zeros(5) + 0.3, **kwargs)


def test_a_wrong_robot_or_q_is_rejected(planar5):
    with pytest.raises(TypeError, match="Robot"):
        ix.amsi("planar4", np.zeros(4))
    with pytest.raises(ValueError, match=r"shape \(5,\) or \(B, 5\)"):
        ix.singular_value_sum(planar5, np.zeros((3, 4)))


def test_length_unit_needs_a_position_task():
    robot = am.load_robot("planar", lengths=[1, 1, 1, 1], task="xy+rz", load_geometry=False)
    assert ix.amsi(robot, [0.1, 0.2, 0.3, 0.4]) >= 0
    with pytest.raises(ValueError, match="position-only task"):
        ix.amsi(robot, [0.1, 0.2, 0.3, 0.4], length_unit=0.01)
