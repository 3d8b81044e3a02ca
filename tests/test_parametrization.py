"""Tests of the redundancy parametrization: closed-form planar IK and batched damped Newton."""

from __future__ import annotations

import numpy as np
import pytest

import avoidman as am
from avoidman.optimize.newton_ik import NewtonIK
from avoidman.optimize.parametrization import Parametrization
from avoidman.optimize.planar_ik import planar_ik, wrap_angle


def _reachable_pa10_cases(robot, count, seed):
    """Targets taken from random configurations' EE, with those configurations' free joints."""
    q = robot.random_configurations(count, seed=seed)
    return q, robot.task_position(q)


# ---------------------------------------------------------------------- defaults
def test_default_joints_of_the_bundled_robots(planar4, pa10):
    planar = Parametrization(planar4)
    assert planar.method == "closed_form"
    assert planar.ik_joints == (3, 4) and planar.free_joints == (1, 2)
    newton = Parametrization(pa10)
    assert newton.method == "newton"
    assert newton.ik_joints == (1, 2, 4)  # S1, S2, E1 solve
    assert newton.free_joints == (3, 5, 6, 7)  # S3, E2, W1, W2 are genes
    assert [pa10.joint_names[j - 1] for j in newton.ik_joints] == ["S1", "S2", "E1"]
    planar7 = Parametrization(am.load_robot("planar7"))
    assert planar7.method == "closed_form" and planar7.ik_joints == (6, 7)
    assert planar7.n_genes == 5


def test_default_ik_sub_jacobian_is_full_rank(pa10):
    par = Parametrization(pa10)
    q = pa10.random_configurations(50, seed=3)
    _, jacobians = pa10.kinematics(q)
    sub = jacobians[:, -1][:, :, par.ik_index]
    assert np.all(np.linalg.matrix_rank(sub) == pa10.m)


def test_singular_ik_joints_are_rejected(pa10):
    # S1, S2, S3 meet in the shoulder point: the EE can only move on a sphere about it.
    with pytest.raises(ValueError, match=r"sub-Jacobian has rank 2 < m = 3"):
        Parametrization(pa10, ik_joints=[1, 2, 3])


def test_free_joints_alone_determine_ik_joints(pa10):
    par = Parametrization(pa10, free_joints=[3, 5, 6, 7])
    assert par.ik_joints == (1, 2, 4)


# ---------------------------------------------------------------------- closed form
@pytest.mark.parametrize("branch", [1, -1])
def test_closed_form_puts_the_ee_on_the_target(planar4, branch):
    rng = np.random.default_rng(0)
    par = Parametrization(planar4, branch=branch)
    genes = rng.uniform(-np.pi, np.pi, size=(2000, 2))
    for target in ([1.0, 1.0], [0.3, -2.5], [-3.5, 0.2]):
        q, ok = par.decode(genes, target)
        assert ok.sum() > 50
        error = np.linalg.norm(planar4.task_position(q[ok]) - target, axis=-1)
        assert error.max() <= 1e-9
        assert np.all(branch * q[ok, 3] >= 0.0)
        assert np.all((q[ok] >= -np.pi) & (q[ok] < np.pi))
        assert np.all(np.isnan(q[~ok, 2:])) and np.all(q[~ok, :2] == genes[~ok])


@pytest.mark.parametrize("branch", [1, -1])
def test_closed_form_matches_planar_ik(planar4, branch):
    genes = np.random.default_rng(7).uniform(-np.pi, np.pi, size=(500, 2))
    q, ok = Parametrization(planar4, branch=branch).decode(genes, [1.2, -0.7])
    q_ref, ok_ref = planar_ik(planar4.planar_lengths, genes, np.array([1.2, -0.7]), branch)
    np.testing.assert_array_equal(ok, ok_ref)
    difference = wrap_angle(q[ok] - q_ref[ok])
    np.testing.assert_allclose(difference, 0.0, atol=1e-12)


def test_closed_form_per_row_targets(planar4):
    rng = np.random.default_rng(1)
    q_true = planar4.random_configurations(300, seed=1)
    targets = planar4.task_position(q_true)
    par = Parametrization(planar4)
    genes = rng.uniform(-np.pi, np.pi, size=(300, 2))
    q, ok = par.decode(genes, targets)
    error = np.linalg.norm(planar4.task_position(q[ok]) - targets[ok], axis=-1)
    assert error.max() <= 1e-9


def test_closed_form_unreachable_target_is_not_ok(planar4):
    par = Parametrization(planar4)
    q, ok = par.decode(np.zeros((5, 2)), [4.5, 0.0])
    assert not ok.any()
    q, ok = par.decode(np.zeros(2), [2.5, 0.0])  # links 1, 2 end at (2, 0): 0.5 m to go
    assert ok and np.linalg.norm(planar4.task_position(q) - [2.5, 0.0]) <= 1e-12
    q, ok = par.decode(np.array([0.0, 0.0]), [2.0 + 2.0 + 1e-6, 0.0])
    assert not ok and np.all(np.isnan(q[2:]))


def test_planar_kinematics_match_the_robot(planar4):
    par = Parametrization(planar4)
    q = planar4.random_configurations(64, seed=2)
    tips, jacobians = par.kinematics(q)
    tips_ref, jacobians_ref = planar4.kinematics(q)
    np.testing.assert_allclose(tips, tips_ref, atol=1e-12)
    np.testing.assert_allclose(jacobians, jacobians_ref, atol=1e-12)


def test_best_branch_needs_an_explicit_branch_to_decode(planar4):
    par = Parametrization(planar4, branch="best")
    assert par.branches == (1, -1)
    with pytest.raises(ValueError, match="branch='best'"):
        par.decode(np.zeros(2), [1.0, 1.0])
    q, ok = par.decode(np.zeros(2), [1.0, 1.0], branch=-1)
    assert ok and q[3] <= 0


# ---------------------------------------------------------------------- Newton
def test_newton_puts_the_ee_on_the_target_wherever_ok(pa10):
    q_true, targets = _reachable_pa10_cases(pa10, 400, seed=5)
    par = Parametrization(pa10)
    rng = np.random.default_rng(5)
    genes = par.normalize_genes(par.genes_of(q_true) + rng.normal(0.0, 0.3, (400, 4)))
    q, ok = par.decode(genes, targets)
    assert ok.any()
    error = np.linalg.norm(pa10.task_position(q[ok]) - targets[ok], axis=-1)
    assert error.max() <= 1e-6
    assert np.all((q[ok] >= pa10.lower) & (q[ok] <= pa10.upper))
    np.testing.assert_array_equal(q[:, par.free_index], genes)


def test_newton_converges_on_reachable_targets(pa10):
    """Random genes (those of random configurations) at targets those configurations reach."""
    q_true, targets = _reachable_pa10_cases(pa10, 500, seed=11)
    par = Parametrization(pa10)
    q, ok = par.decode(par.genes_of(q_true), targets)  # cold start: no warm start given
    assert ok.mean() >= 0.95
    error = np.linalg.norm(pa10.task_position(q[ok]) - targets[ok], axis=-1)
    assert error.max() <= 1e-6


def test_newton_converges_one_by_one_as_well(pa10):
    q_true, targets = _reachable_pa10_cases(pa10, 60, seed=12)
    par = Parametrization(pa10)
    genes = par.genes_of(q_true)
    results = [par.decode(genes[i], targets[i]) for i in range(60)]
    ok = np.array([r[1] for r in results])
    assert ok.mean() >= 0.95
    for (q, good), target in zip(results, targets, strict=True):
        if good:
            assert np.linalg.norm(pa10.task_position(q) - target) <= 1e-6


def test_newton_unreachable_targets_are_not_ok(pa10):
    par = Parametrization(pa10)
    genes = par.genes_of(pa10.random_configurations(8, seed=0))
    q, ok = par.decode(genes, [3.0, 0.0, 0.5])  # 3 m away: the PA10 reaches about 1.3 m
    assert not ok.any()
    assert np.all(np.isnan(q[:, par.ik_index]))


def test_newton_warm_start_keeps_a_solution(pa10):
    q_true, targets = _reachable_pa10_cases(pa10, 32, seed=4)
    par = Parametrization(pa10)
    q, ok = par.decode(par.genes_of(q_true), targets)
    q, targets = q[ok], targets[ok]
    again, ok_again = par.decode(par.genes_of(q), targets, warm_start=q)
    assert ok_again.all()
    np.testing.assert_array_equal(again, q)
    assert par.solver.last_iterations == 0


def test_newton_remembers_the_last_solution_per_slot(pa10):
    q_true, targets = _reachable_pa10_cases(pa10, 16, seed=8)
    par = Parametrization(pa10)
    genes = par.genes_of(q_true)
    q, ok = par.decode(genes, targets)
    q_next, ok_next = par.decode(genes, targets + 1e-3)  # a small move: warm from last_q
    both = ok & ok_next
    assert both.sum() >= 12
    change = np.abs(q_next[both] - q[both]).max(axis=-1)
    assert change.max() < 0.2 and np.median(change) < 0.02  # the same solution, moved a little
    par.reset()
    assert par.last_q is None


def test_newton_tracks_a_moving_target_continuously(pa10):
    par = Parametrization(pa10)
    start = np.array([0.4, 0.6, 0.3, 1.2, 0.2, 0.8, 0.1])
    genes, origin = par.genes_of(start), pa10.task_position(start)
    q, ok = par.decode(genes, origin, warm_start=start)
    assert ok and np.abs(q - start).max() < 1e-12
    previous = q
    for t in np.linspace(0.0, 2.0, 41)[1:]:
        moved = origin + np.array([0.0, 0.05 * t, 0.0])
        q, ok = par.decode(genes, moved, warm_start=previous)
        assert ok
        assert np.abs(q - previous).max() < 0.05  # stays on the same IK solution
        previous = q


def test_newton_respects_joint_limits(pa10):
    par = Parametrization(pa10)
    genes = par.genes_of(pa10.random_configurations(200, seed=9))
    targets = pa10.task_position(pa10.random_configurations(200, seed=10))
    q, ok = par.decode(genes, targets)
    assert np.all((q[ok] >= pa10.lower) & (q[ok] <= pa10.upper))
    # a gene outside its joint's limits can never be ok
    genes_out = genes.copy()
    genes_out[:, 0] = pa10.upper[2] + 0.1
    _, ok_out = par.decode(genes_out, targets)
    assert not ok_out.any()


def test_newton_on_a_planar_arm_with_other_ik_joints(planar4):
    par = Parametrization(planar4, ik_joints=[1, 2])
    assert par.method == "newton" and par.free_joints == (3, 4)
    genes = np.random.default_rng(3).uniform(-np.pi, np.pi, size=(200, 2))
    q, ok = par.decode(genes, [1.0, 1.5])
    assert ok.mean() > 0.5
    error = np.linalg.norm(planar4.task_position(q[ok]) - [1.0, 1.5], axis=-1)
    assert error.max() <= 1e-6


def test_newton_rejects_orientation_tasks():
    robot = am.load_robot("planar", lengths=[1, 1, 1, 1], task="xy+rz")
    with pytest.raises(ValueError, match="orientation rows"):
        Parametrization(robot)


def test_newton_solver_validates_its_budget(pa10):
    with pytest.raises(ValueError, match="max_iterations"):
        NewtonIK(pa10, np.array([0, 1, 3]), max_iterations=0)


# ---------------------------------------------------------------------- validation
def test_bad_inputs_give_clear_errors(planar4, pa10):
    par = Parametrization(planar4)
    with pytest.raises(ValueError, match=r"genes must have shape \(2,\) or \(B, 2\)"):
        par.decode(np.zeros((3, 3)), [1.0, 1.0])
    with pytest.raises(ValueError, match=r"target must have shape \(2,\)"):
        par.decode(np.zeros((3, 2)), [1.0, 1.0, 0.0])
    with pytest.raises(ValueError, match="genes must be finite"):
        par.decode(np.array([[0.0, np.nan]]), [1.0, 1.0])
    with pytest.raises(ValueError, match="target must be finite"):
        par.decode(np.zeros(2), [np.nan, 1.0])
    newton = Parametrization(pa10)
    with pytest.raises(ValueError, match=r"warm_start must have shape"):
        newton.decode(np.zeros((2, 4)), [-0.8, -0.5, 0.6], warm_start=np.zeros((3, 7)))
    with pytest.raises(ValueError, match=r"genes must have shape \(4,\)"):
        newton.decode(np.zeros((2, 3)), [-0.8, -0.5, 0.6])
    with pytest.raises(ValueError, match="overlap"):
        Parametrization(pa10, free_joints=[1, 5, 6, 7], ik_joints=[1, 2, 4])
    with pytest.raises(ValueError, match="3 distinct"):
        Parametrization(pa10, ik_joints=[1, 2])
    with pytest.raises(ValueError, match="4 distinct"):
        Parametrization(pa10, free_joints=[3, 3, 6, 7])
    with pytest.raises(ValueError, match="between 1 and 7"):
        Parametrization(pa10, ik_joints=[0, 1, 2])
    with pytest.raises(ValueError, match="branch must be"):
        Parametrization(planar4, branch=2)
    with pytest.raises(ValueError, match="closed form needs a planar arm"):
        Parametrization(pa10, method="closed_form")
    with pytest.raises(ValueError, match="closed form only"):
        Parametrization(pa10, branch="best")


def test_repr_names_the_joints(pa10):
    text = repr(Parametrization(pa10))
    assert "free_joints=(3, 5, 6, 7)" in text and "ik_joints=(1, 2, 4)" in text
