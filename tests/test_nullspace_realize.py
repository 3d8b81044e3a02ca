"""Realizing the EE task and prioritised link tasks; the stopping test; compact SVD."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from planar_reference import planar_jacobians

from avoidman import nullspace as ns


@pytest.mark.parametrize(("rows", "cols"), [(2, 4), (2, 9), (3, 7)])
def test_compact_svd_reconstructs_with_orthonormal_factors(rows, cols):
    rng = np.random.default_rng(rows * cols)
    matrices = rng.normal(size=(300, rows, cols))
    matrices[:30, -1] = matrices[:30, 0] + 1e-7 * rng.normal(
        size=(30, cols)
    )  # nearly rank-deficient
    u, sigma, v = ns.compact_svd(matrices)
    np.testing.assert_allclose(
        (u * sigma[:, None, :]) @ np.swapaxes(v, -1, -2), matrices, atol=1e-10
    )
    np.testing.assert_allclose(
        np.swapaxes(v, -1, -2) @ v, np.broadcast_to(np.eye(rows), (300, rows, rows)), atol=1e-9
    )
    np.testing.assert_allclose(np.linalg.det(u), 1.0, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(4, 9),
    seed=st.integers(0, 2**31),
    heading=st.booleans(),
    tasks=st.lists(st.integers(1, 8), min_size=1, max_size=4, unique=True),
)
def test_realize_meets_the_ee_exactly_and_each_task_as_its_verdict_says(n, seed, heading, tasks):
    rng = np.random.default_rng(seed)
    m = 3 if heading else 2
    tasks = [t for t in tasks if t < n] or [1]
    jac = planar_jacobians(rng.uniform(0.2, 1.5, n), rng.uniform(-np.pi, np.pi, n), heading)
    ee_velocity = rng.normal(size=m)
    link_tasks = [(link, rng.normal(size=m)) for link in tasks]
    result = ns.realize(jac, ee_velocity, link_tasks)
    qdot = result.joint_velocity
    np.testing.assert_allclose(jac[-1] @ qdot, ee_velocity, atol=1e-9)
    for verdict in result.verdicts:
        np.testing.assert_allclose(verdict.realized + verdict.residual, verdict.delta, atol=1e-12)
        if verdict.status == "full":
            assert np.linalg.norm(verdict.residual) <= 1e-7 * max(
                np.linalg.norm(verdict.delta), 1e-12
            )
        elif verdict.status == "none":
            assert np.linalg.norm(verdict.realized) <= 1e-7 * np.linalg.norm(verdict.delta)
    # the first task is met to the extent its verdict says: J_i q̇ = ṙ_id − residual
    first = result.verdicts[0]
    np.testing.assert_allclose(
        jac[first.link - 1] @ qdot, link_tasks[0][1] - first.residual, atol=1e-8
    )


def test_realize_verdicts_on_a_planar_four_link_arm():
    jac = planar_jacobians(np.ones(4), np.array([0.3, 0.5, 0.7, 0.9]))
    # link 2 has a complete ellipse: any velocity is realizable
    full = ns.realize(jac, np.array([0.1, 0.0]), [(2, np.array([0.3, -0.2]))])
    assert full.verdicts[0].status == "full"
    np.testing.assert_allclose(jac[1] @ full.joint_velocity, [0.3, -0.2], atol=1e-10)
    # link 1 has a segment (rank 1): a velocity along the link is realizable only in projection
    partial = ns.realize(jac, np.zeros(2), [(1, np.array([1.0, 1.0]))])
    assert partial.verdicts[0].status == "partial"
    # after link 2 takes the whole null space, link 3 can do nothing more
    none = ns.realize(jac, np.zeros(2), [(2, np.zeros(2)), (3, np.array([0.5, 0.5]))])
    assert none.verdicts[1].status == "none"


def test_stopping_a_link_holds_for_random_ee_velocities():
    rng = np.random.default_rng(5)
    jac = planar_jacobians(np.ones(5), rng.uniform(-3, 3, (50, 5)))
    stop = ns.stoppable(jac)
    for b in np.flatnonzero(stop[:, 0]):
        result = ns.realize(jac[b], rng.normal(size=2), [(1, np.zeros(2))])
        np.testing.assert_allclose(jac[b, 0] @ result.joint_velocity, 0.0, atol=1e-9)
    assert not np.any(stop[:, -1])  # the EE can never stop while it moves


def test_a_stretched_arm_breaks_the_assumption():
    # q2 = q3 = 0 stretches the arm: J_n loses rank, so part-non-singular must not hold
    jac = planar_jacobians(np.array([1.0, 1.0, 1.0]), np.array([0.4, 0.0, 0.0]))
    assert not ns.part_non_singular(jac)


@settings(max_examples=20, deadline=None)
@given(n=st.integers(3, 8), seed=st.integers(0, 2**31), data=st.data())
def test_stopping_after_earlier_stops_matches_the_verdict_of_a_stop_for_random_ee_velocities(
    n, seed, data
):
    rng = np.random.default_rng(seed)
    jac = planar_jacobians(rng.uniform(0.2, 1.0, n), rng.uniform(-np.pi, np.pi, (10, n)))
    held = data.draw(st.lists(st.integers(1, n - 1), max_size=n - 2, unique=True))
    stoppable = ns.stoppable_after(jac, held)
    assert np.all(stoppable[:, [s - 1 for s in held]])
    velocity = rng.normal(size=(10, 2))
    for link in range(1, n):
        if link in held:
            continue
        tasks = [(s, np.zeros((10, 2))) for s in held] + [(link, np.zeros((10, 2)))]
        verdict = ns.realize(jac, velocity, tasks).verdicts[-1]
        # a stoppable link's stop is realized in full for any EE velocity, and the test says
        # "not stoppable" only where a random EE velocity leaves a residual
        assert np.all(verdict.status[stoppable[:, link - 1]] == "full")
        assert np.all(verdict.status[~stoppable[:, link - 1]] != "full")
