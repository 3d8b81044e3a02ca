"""First and plural avoidance matrices, ranks, ellipsoids (pure array layer)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from planar_reference import planar_jacobians

from avoidman import nullspace as ns

RNG = np.random.default_rng(12)


def random_planar(n, count, heading=False, seed=0):
    rng = np.random.default_rng(seed)
    lengths = rng.uniform(0.2, 1.5, n)
    q = rng.uniform(-np.pi, np.pi, (count, n))
    return planar_jacobians(lengths, q, heading)


def test_projector_is_the_null_space_projector():
    jac = random_planar(5, 50)
    tolerance = ns.tolerance_for(jac)
    projector = ns.null_space_projector(jac[:, -1], tolerance)
    reference = np.eye(5) - np.linalg.pinv(jac[:, -1]) @ jac[:, -1]
    np.testing.assert_allclose(projector, reference, atol=1e-10)
    np.testing.assert_allclose(projector @ projector, projector, atol=1e-12)
    np.testing.assert_allclose(jac[:, -1] @ projector, 0.0, atol=1e-12)


@pytest.mark.parametrize(("rows", "cols"), [(2, 4), (2, 7), (3, 7), (6, 9)])
def test_singular_values_match_lapack(rows, cols):
    matrices = RNG.normal(size=(200, rows, cols))
    matrices[:20, 1] = 3.0 * matrices[:20, 0]  # rank-deficient ones
    np.testing.assert_allclose(
        ns.singular_values(matrices), np.linalg.svd(matrices, compute_uv=False), atol=1e-12
    )
    sigma, rotation = ns.left_singular_vectors(matrices)
    np.testing.assert_allclose(np.linalg.det(rotation), 1.0, atol=1e-12)
    identity = np.broadcast_to(np.eye(rows), rotation.shape)
    np.testing.assert_allclose(rotation @ np.swapaxes(rotation, -1, -2), identity, atol=1e-12)
    # U diag(σ²) Uᵀ = M Mᵀ: the directions belong to the singular values
    gram = matrices @ np.swapaxes(matrices, -1, -2)
    np.testing.assert_allclose(
        (rotation * sigma[:, None, :] ** 2) @ np.swapaxes(rotation, -1, -2), gram, atol=1e-10
    )


def test_pseudo_inverse_matches_numpy():
    matrices = RNG.normal(size=(100, 3, 6))
    tolerance = np.full(100, 1e-12)
    pinv, rank = ns.pseudo_inverse(matrices, tolerance)
    np.testing.assert_allclose(pinv, np.linalg.pinv(matrices), atol=1e-10)
    assert np.all(rank == 3)


def test_ee_avoidance_matrix_vanishes():
    jac = random_planar(6, 100, seed=3)
    stage = ns.first_avoidance_matrices(jac)
    assert np.abs(stage.matrices[:, -1]).max() < 1e-12
    _sigma, _axes, rank, kind = ns.avoidance_ellipsoids(
        stage.matrices, ns.tolerance_for(jac)[:, None]
    )
    assert np.all(rank[:, -1] == 0) and np.all(kind[:, -1] == "none")


def test_first_avoidance_matrix_is_jacobian_times_projector():
    jac = random_planar(5, 30, heading=True, seed=4)
    stage = ns.first_avoidance_matrices(jac)
    for b in range(30):
        projector = np.eye(5) - np.linalg.pinv(jac[b, -1]) @ jac[b, -1]
        for i in range(5):
            np.testing.assert_allclose(stage.matrices[b, i], jac[b, i] @ projector, atol=1e-10)


def test_rank_counts_singular_values_above_the_tolerance_and_kind_follows():
    jac = random_planar(7, 200, seed=5)
    matrices = ns.first_avoidance_matrices(jac).matrices
    tolerance = ns.tolerance_for(jac)
    sigma, axes, rank, kind = ns.avoidance_ellipsoids(matrices, tolerance[:, None])
    raw = np.linalg.svd(matrices, compute_uv=False)
    assert np.array_equal(rank, np.sum(raw > tolerance[:, None, None], axis=-1))
    assert np.all(sigma[rank == 0] == 0)
    expected = np.where(rank == 2, "complete", np.where(rank == 1, "partial", "none"))
    assert np.array_equal(kind.astype(str), expected)
    np.testing.assert_allclose(
        np.swapaxes(axes, -1, -2) @ axes, np.broadcast_to(np.eye(2), axes.shape), atol=1e-12
    )


def test_tolerance_rule_is_relative_to_the_ee_scale():
    jac = random_planar(4, 10, seed=6)
    scale = np.linalg.svd(jac[:, -1], compute_uv=False)[:, 0]
    np.testing.assert_allclose(ns.tolerance_for(jac, rtol=1e-8), 1e-8 * 4 * scale)
    with pytest.raises(ValueError, match="rtol"):
        ns.tolerance_for(jac, rtol=-1.0)


def test_ellipsoid_measure_counts_area_length_and_volume():
    sigma = np.array([[3.0, 2.0, 1.0], [3.0, 2.0, 0.0], [3.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    rank = np.array([3, 2, 1, 0])
    np.testing.assert_allclose(
        ns.ellipsoid_measure(sigma, rank), [4 / 3 * np.pi * 6, np.pi * 6, 6.0, 0.0]
    )
    np.testing.assert_allclose(ns.ellipsoid_measure(sigma, rank, strict=True), [8 * np.pi, 0, 0, 0])
    assert ns.unit_ball_volume(4) == pytest.approx(np.pi**2 / 2)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(3, 8), seed=st.integers(0, 10**6), data=st.data())
def test_plural_link_served_has_rank_zero_and_projectors_nest(n, seed, data):
    jac = random_planar(n, 20, seed=seed)
    order = data.draw(st.permutations(range(1, n)).map(lambda p: list(p)[: min(3, n - 1)]))
    stages = ns.plural_avoidance_matrices(jac, order)
    tolerance = ns.tolerance_for(jac)
    for k, link in enumerate(order, start=1):
        sigma = np.linalg.svd(stages[k].matrices[:, link - 1], compute_uv=False)
        assert np.all(sigma <= tolerance[:, None])
        previous, current = stages[k - 1].projector, stages[k].projector
        np.testing.assert_allclose(current @ current, current, atol=1e-9)
        np.testing.assert_allclose(previous @ current, current, atol=1e-9)
    # the second matrix of docs/theory.md §3, written out: ²M_j = J_j L_n (I − ¹M_i⁺ ¹M_i)
    first = stages[0].matrices[:, order[0] - 1]
    second = (
        jac
        @ (stages[0].projector @ (np.eye(n) - np.linalg.pinv(first, rcond=1e-9) @ first))[:, None]
    )
    np.testing.assert_allclose(stages[1].matrices, second, atol=1e-8)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(3, 9), seed=st.integers(0, 2**31), heading=st.booleans(), data=st.data())
def test_stage_projector_spans_the_motions_that_move_neither_the_ee_nor_the_served_tips(
    n, seed, heading, data
):
    jac = random_planar(n, 1, heading, seed)[0]
    m = jac.shape[-2]
    order = data.draw(st.lists(st.integers(1, n - 1), max_size=n - 1, unique=True))
    stages = ns.plural_avoidance_matrices(jac, order)
    scale = np.linalg.norm(jac[-1], 2)
    for k, stage in enumerate(stages):
        stacked = np.vstack([jac[-1], *[jac[link - 1] for link in order[:k]]])
        _, sigma, vt = np.linalg.svd(stacked)
        basis = vt[int(np.sum(sigma > 1e-9 * scale)) :].T
        # the projector is the orthogonal projector onto that null space, whatever the order
        np.testing.assert_allclose(stage.projector, basis @ basis.T, atol=1e-8)
        assert ns.projector_rank(stage.projector) == basis.shape[1]
    assert ns.projector_rank(stages[0].projector) == n - m
    rng = np.random.default_rng(seed)
    result = ns.realize(jac, rng.normal(size=m), [(link, np.zeros(m)) for link in order])
    assert result.redundancy == ns.projector_rank(stages[-1].projector)
    assert [v.rank for v in result.verdicts] == [
        int(np.linalg.matrix_rank(stages[k].matrices[link - 1], tol=1e-9 * scale))
        for k, link in enumerate(order)
    ]
