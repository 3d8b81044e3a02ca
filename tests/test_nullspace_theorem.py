"""The theorem of docs/theory.md §3 over thousands of random planar configurations."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from planar_reference import planar_jacobians

from avoidman import nullspace as ns


@settings(max_examples=300, deadline=None)
@given(
    n=st.integers(3, 9),
    heading=st.booleans(),
    lengths=st.lists(st.floats(0.05, 3.0), min_size=9, max_size=9),
    angles=st.lists(st.floats(-np.pi, np.pi), min_size=9, max_size=9),
    seed=st.integers(0, 2**32 - 1),
)
def test_ranks_lie_in_predicted_bands_and_links_can_stop(n, heading, lengths, angles, seed):
    m = 3 if heading else 2
    if n <= m:
        n = m + 1
    lengths = np.array(lengths[:n])
    # one hypothesis-chosen configuration (edge values: zeros, ±π) plus 20 random ones
    rng = np.random.default_rng(seed)
    q = np.vstack([np.array(angles[:n]), rng.uniform(-np.pi, np.pi, (20, n))])
    jac = planar_jacobians(lengths, q, heading)
    part = ns.part_non_singular(jac)
    full = ns.all_non_singular(jac)
    assert np.all(part[full]), "all-non-singular must imply part-non-singular"
    stage = ns.first_avoidance_matrices(jac)
    _, _, rank, _ = ns.avoidance_ellipsoids(stage.matrices, ns.tolerance_for(jac)[:, None])
    bands = ns.predicted_rank_bands(n, m)
    holds = part | full
    in_band = (rank >= bands[:, 0]) & (rank <= bands[:, 1])
    assert np.all(in_band[holds]), (rank[holds], bands)
    stop = ns.stoppable(jac)
    assert np.all(stop[holds][:, : n - m])


def test_planar_four_link_assumptions_match_the_joint_conditions():
    lengths = np.ones(4)
    generic = np.array([0.3, 0.5, 0.7, 0.9])
    jac = planar_jacobians(
        lengths,
        np.array([generic, [0.3, 0.0, 0.7, 0.9], [0.3, 0.5, 0.0, 0.9], [0.3, 0.5, 0.7, 0.0]]),
    )
    assert ns.part_non_singular(jac).tolist() == [True, False, True, False]  # q2 ≠ 0 and q4 ≠ 0
    assert ns.all_non_singular(jac).tolist() == [True, False, False, False]  # q2, q3, q4 ≠ 0


def test_predicted_bands_follow_both_cases():
    np.testing.assert_array_equal(
        ns.predicted_rank_bands(7, 2), [[1, 1], [2, 2], [2, 2], [2, 2], [2, 2], [1, 2], [0, 0]]
    )
    np.testing.assert_array_equal(
        ns.predicted_rank_bands(5, 3), [[1, 1], [2, 2], [2, 2], [1, 2], [0, 0]]
    )
    np.testing.assert_array_equal(ns.predicted_rank_bands(4, 3), [[1, 1], [1, 1], [1, 1], [0, 0]])


def test_a_many_configuration_sweep_of_the_theorem():
    """Ten thousand configurations per (n, m): the theorem holds wherever an assumption does."""
    rng = np.random.default_rng(2024)
    checked = 0
    for n in range(3, 10):
        for heading in (False, True):
            m = 3 if heading else 2
            if n <= m:
                continue
            lengths = rng.uniform(0.1, 2.0, n)
            q = rng.uniform(-np.pi, np.pi, (10_000, n))
            jac = planar_jacobians(lengths, q, heading)
            holds = ns.part_non_singular(jac) | ns.all_non_singular(jac)
            stage = ns.first_avoidance_matrices(jac)
            _, _, rank, _ = ns.avoidance_ellipsoids(stage.matrices, ns.tolerance_for(jac)[:, None])
            bands = ns.predicted_rank_bands(n, m)
            in_band = np.all((rank >= bands[:, 0]) & (rank <= bands[:, 1]), axis=-1)
            assert np.all(in_band[holds])
            assert np.all(ns.stoppable(jac)[holds][:, : n - m])
            checked += int(holds.sum())
    assert checked > 100_000
