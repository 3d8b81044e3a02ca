"""The compiled kernels against independent computations: LAPACK, finite differences, brute force."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import avoidman as am
from avoidman import engine

pytestmark = pytest.mark.skipif(not engine.numba_available(), reason="numba is not installed")

if engine.numba_available():
    from avoidman.engine import calls
    from avoidman.engine.kernels.first import ee_decomposition, null_basis
    from avoidman.engine.kernels.jacobi import jacobi_rows


def _matrix(rng, m, k, ratios):
    """U diag(σ) Vᵀ with σ_1 = 1 and σ_j = ratios[j − 1]: known singular values."""
    u, _ = np.linalg.qr(rng.standard_normal((m, m)))
    v, _ = np.linalg.qr(rng.standard_normal((k, m)))
    sigma = np.r_[1.0, ratios][:m]
    return (u * sigma) @ v.T, sigma


@pytest.mark.parametrize(("m", "k"), [(2, 2), (2, 4), (3, 3), (3, 7), (6, 7)])
def test_jacobi_gives_lapacks_singular_values_and_a_proper_rotation(m, k):
    rng = np.random.default_rng(m * 10 + k)
    for smallest in (1e-1, 1e-4, 1e-8, 1e-12):
        a, _ = _matrix(rng, m, k, np.geomspace(0.5, smallest, m - 1))
        rows, u, sigma = a.copy(), np.empty((m, m)), np.empty(m)
        jacobi_rows(rows, k, u, sigma, np.empty(m))
        reference = np.linalg.svd(a, compute_uv=False)
        np.testing.assert_allclose(sigma, reference, rtol=0, atol=1e-14)
        assert np.all(np.diff(sigma) <= 0)
        np.testing.assert_allclose(u @ u.T, np.eye(m), atol=1e-14)
        assert np.linalg.det(u) == pytest.approx(1.0)
        np.testing.assert_allclose(u @ rows, a, atol=1e-14)  # A = U · diag(σ) Vᵀ
        gram = rows @ rows.T
        np.testing.assert_allclose(gram - np.diag(np.diag(gram)), 0.0, atol=1e-15)


@settings(max_examples=40, deadline=None)
@given(
    st.integers(2, 4).flatmap(
        lambda m: st.tuples(
            st.just(m), st.integers(m + 1, 8), st.integers(0, 2**31 - 1), st.integers(0, m - 1)
        )
    )
)
def test_null_basis_is_orthonormal_and_spans_the_kernel_of_the_kept_rows(case):
    m, n, seed, deficiency = case
    rng = np.random.default_rng(seed)
    jacobian, _ = _matrix(rng, m, n, np.r_[np.geomspace(0.9, 0.1, m - 1 - deficiency), [0] * 9])
    ee_sigma, work = np.empty(m), np.empty((m, n))
    tolerance, _ = ee_decomposition(
        jacobian, 1e-10, 1e-6, ee_sigma, np.empty((m, m)), work, np.empty(m)
    )
    basis = np.empty((n, n))
    k = null_basis(work, ee_sigma, tolerance, basis, np.empty((n, m)), np.empty(m))
    rank = int(np.sum(np.linalg.svd(jacobian, compute_uv=False) > tolerance))
    assert k == n - rank
    basis = basis[:, :k]
    np.testing.assert_allclose(basis.T @ basis, np.eye(k), atol=1e-13)
    np.testing.assert_allclose(jacobian @ basis, 0.0, atol=1e-12)
    projector = np.eye(n) - np.linalg.pinv(jacobian, rcond=1e-10 * n) @ jacobian
    np.testing.assert_allclose(basis @ basis.T, projector, atol=1e-12)


MIXED = ("pa10", "panda", "planar7")


@pytest.mark.parametrize("name", MIXED)
def test_compiled_jacobians_match_finite_differences_of_the_compiled_tips(name):
    robot = am.load_robot(name, load_geometry=False)
    q = robot.random_configurations(5, seed=4)
    tips, jacobians = calls.kinematics(robot, q)
    h = 1e-6
    for k in range(robot.n):
        step = np.zeros(robot.n)
        step[k] = h
        plus, _ = calls.kinematics(robot, q + step)
        minus, _ = calls.kinematics(robot, q - step)
        derivative = (plus - minus)[:, 1:, :] / (2 * h)  # (B, n, 3)
        position_rows = [r for r, row in enumerate(robot.task_rows) if row < 3]
        expected = derivative[..., robot.task_rows[position_rows]]
        np.testing.assert_allclose(
            jacobians[:, :, position_rows, k], expected, atol=1e-7, err_msg=f"joint {k + 1}"
        )
    np.testing.assert_allclose(tips, robot.tip_positions(q), atol=1e-12)


def test_compiled_potential_equals_the_plain_sum_over_every_sample_point_and_links():
    from avoidman.scene import Box, Polygon, PotentialShells, Scene, Sphere

    shells = PotentialShells(0.07, values=(-900.0, -50.0, -7.0, -2.0, -1.0))
    scene = Scene(
        [
            Box([0.4, 0.0, 0.6], [0.3, 0.2, 0.4]),
            Sphere([-0.2, 0.3, 0.5], 0.15),
            Polygon([[-0.5, -0.5], [-0.1, -0.6], [0.0, -0.2], [-0.3, -0.1]]),
        ],
        shells,
        points_per_link=13,
    )
    robot = am.load_robot("pa10", load_geometry=False)
    tips = robot.tip_positions(robot.random_configurations(1500, seed=12))
    points = am.scene.points_along_links(tips, 13)
    brute = shells.value(scene.signed_distance(points)).sum(axis=(-1, -2))
    # plus v_0 for each link that meets an object with every sample point outside
    brute = brute + scene.link_collision_term(tips)
    np.testing.assert_array_equal(calls.potential(scene, tips), brute)
    assert len(np.unique(brute)) > 20


def test_compiled_newton_rows_converge_onto_their_targets():
    robot = am.load_robot("pa10", load_geometry=False)
    par = am.Parametrization(robot)
    targets = robot.task_position(robot.random_configurations(200, seed=1))
    genes = par.random_genes(200, np.random.default_rng(2))
    with engine.use_engine("numba"):
        q, ok = par.decode(genes, targets)
    assert ok.mean() > 0.5
    np.testing.assert_allclose(robot.task_position(q[ok]), targets[ok], atol=1e-9)
    np.testing.assert_array_equal(q[ok][:, par.free_index], genes[ok])


def _lanes_cases(robot, seed):
    """Near-singular configurations (on the PA10, upright with the elbow and wrist from 1e-1 to
    1e-12 rad off straight, and exactly straight), a NaN row and an infinite one, then random
    configurations."""
    rng = np.random.default_rng(seed)
    q = robot.random_configurations(90, seed=seed)
    near = np.repeat(q[:12], 2, axis=0)
    offsets = np.geomspace(1e-1, 1e-12, 12)
    near[::2, 1:] = np.r_[offsets, [0.0]][: near[::2].shape[0], None]  # all but the base joint
    near[1::2, 3:] = offsets[:, None] * rng.choice([-1.0, 1.0], (12, 1))
    bad = q[:2].copy()
    bad[0, 2], bad[1, -1] = np.nan, np.inf
    return np.ascontiguousarray(np.concatenate([near, bad, q]))


def _test_robot(name, task, tmp_path):
    from test_engine_dispatch import MIXED_URDF

    if name == "mixed":
        (tmp_path / "mixed.urdf").write_text(MIXED_URDF)
        return am.load_robot(tmp_path / "mixed.urdf", ee_frame="tool", load_geometry=False)
    return am.load_robot(name, task=task, load_geometry=False)


@pytest.mark.parametrize(
    ("name", "task"), [("pa10", None), ("pa10", "full"), ("panda", None), ("mixed", None)]
)
@pytest.mark.parametrize("count", [8, 9, 63, 64, 65, 116])
def test_the_side_by_side_kernel_is_the_one_at_a_time_kernel_bit_for_bit(
    name, task, count, tmp_path
):
    """The lanes kernel (batches of 8 and more) against the kernel of single configurations,
    on every output array, for batches that fill, overfill and underfill the lanes; "mixed" is
    a chain of revolute and prismatic joints on unaligned axes (tests/test_engine_dispatch.py)."""
    from avoidman.engine.kernels import first, lanes
    from avoidman.engine.pack import packed_chain

    robot = _test_robot(name, task, tmp_path)
    chain = packed_chain(robot)
    q = _lanes_cases(robot, seed=count)
    q = np.ascontiguousarray(q[:count])
    results = []
    for kernel in (first.analyze_rows, lanes.analyze_rows):
        out = calls.analysis_outputs(len(q), robot.n, chain.rows.size)
        for array in out.values():
            array.fill(-7)  # a value never written would show
        kernel(0, len(q), q, chain.joints, chain.parent, chain.offset, chain.rows, 1e-12, 1e-6,
               chain.coefficients, *out.values())  # fmt: skip
        results.append(out)
    flags = results[0]["flags"]
    assert np.any(flags == calls.NOT_FINITE) == (count > 24)
    if robot.name == "pa10" and task is None and count > 24:  # near-singular rows are flagged
        assert np.sum(flags[:24] == first.SINGULAR) >= 2
        assert np.sum(flags[:24] == first.NEAR_SINGULAR) >= 4
    for field in results[0]:
        np.testing.assert_array_equal(results[1][field], results[0][field], err_msg=field)


@pytest.mark.parametrize(
    ("name", "task"),
    [("pa10", None), ("pa10", "full"), ("panda", None), ("planar4", None), ("mixed", None)],
)
def test_the_five_argument_kernel_of_one_configuration_is_the_rows_kernel_bit_for_bit(
    name, task, tmp_path
):
    """``analyze_one`` (everything in two flat buffers, laid out by ``calls.SingleBuffers``)
    against ``analyze_rows`` on each configuration of the near-singular, non-finite and random
    cases: every output, and the configuration row it copies."""
    from avoidman.engine.kernels import first
    from avoidman.engine.pack import packed_chain

    robot = _test_robot(name, task, tmp_path)
    chain = packed_chain(robot)
    buffers = calls.SingleBuffers(chain)
    assert buffers.outputs.keys() == {key for key, _, _ in calls.ANALYSIS_FIELDS}
    q = _lanes_cases(robot, seed=5)
    out = calls.analysis_outputs(len(q), robot.n, chain.rows.size)
    first.analyze_rows(0, len(q), q, chain.joints, chain.parent, chain.offset, chain.rows,
                       1e-12, 1e-6, chain.coefficients, *out.values())  # fmt: skip
    for b in range(len(q)):
        for array in buffers.outputs.values():
            array.fill(-7)
        flag = first.analyze_one(q[b], 1e-12, 1e-6, buffers.floats, buffers.ints)
        assert flag == out["flags"][b] == buffers.outputs["flags"][0]
        np.testing.assert_array_equal(buffers.configuration[0], q[b])
        if flag == calls.NOT_FINITE:
            continue
        for field, array in buffers.outputs.items():
            np.testing.assert_array_equal(array[0], out[field][b], err_msg=f"{field}, row {b}")
    assert np.sum(out["flags"] == calls.NOT_FINITE) == 2


@pytest.mark.parametrize("name", ["pa10", "panda", "planar4", "planar7"])
@pytest.mark.parametrize("strict", [False, True])
@pytest.mark.parametrize("count", [8, 33, 64, 130])
def test_side_by_side_amsi_is_the_one_at_a_time_amsi_bit_for_bit(name, strict, count):
    """¹E of the lanes kernel (batches of 8 and more: the GA's populations, map cells) against
    :func:`amsi_one` one stack at a time, near-singular stacks and a zero weight included."""
    from avoidman.engine.kernels import first, lanes
    from avoidman.engine.pack import unit_ball_volumes

    robot = am.load_robot(name, load_geometry=False)
    q = robot.random_configurations(count, seed=count)
    q[: count // 4, 1:] = np.geomspace(1e-1, 1e-13, count // 4)[:, None]  # towards straight
    _, jacobians = calls.kinematics(robot, q)
    jacobians = np.ascontiguousarray(jacobians)
    weights = np.ones(robot.n - 1)
    weights[1] = 0.0
    energies = []
    for kernel in (first.amsi_rows, lanes.amsi_rows):
        energy = np.full(count, -7.0)
        kernel(0, count, jacobians, 1e-12, unit_ball_volumes(robot.m), weights, 100.0, strict,
               energy)  # fmt: skip
        energies.append(energy)
    assert np.all(energies[0] >= 0.0)
    np.testing.assert_array_equal(energies[1], energies[0])
