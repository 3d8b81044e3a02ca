"""The stoppage controller: stopped tips stand still, the EE keeps its task, verdicts match ranks."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import avoidman as am
from avoidman.control import ControlContext, LoopState, controller_names, make_controller
from avoidman.control.stoppage import Stoppage
from avoidman.errors import InputError
from avoidman.scene import Scene, Sphere
from avoidman.sim import Polyline, simulate
from avoidman.sim.window import PreviewWindow


def null_basis(matrix: np.ndarray, scale: float) -> np.ndarray:
    """Orthonormal basis of the null space of a stacked matrix, by one plain SVD (singular
    values below 1e-9 of the EE Jacobian's scale count as zero)."""
    _, sigma, vt = np.linalg.svd(matrix)
    rank = int(np.sum(sigma > 1e-9 * scale))
    return vt[rank:].T


def zone_scene(tips: np.ndarray, links, factor: float = 1.25) -> Scene:
    """Spheres whose 1.25 r zones hold exactly the tips of ``links`` (radius 1 cm, centred
    0.5 cm off each tip: inside 1.25 r = 1.25 cm, far from every other tip)."""
    return Scene([Sphere(tips[k] + [0.005, 0.0, 0.0], 0.01, name=f"s{k}") for k in links])


def commanded(robot, q, scene, ee_velocity):
    controller = Stoppage()
    controller.reset(ControlContext(robot, scene))
    target = robot.ee_position(q)[robot.task_rows]
    state = LoopState.compute(robot, q, target, ee_velocity)
    window = PreviewWindow(Polyline([target, target + 1e-3], speed=1e-3), 0.0, 0.0, scene)
    return controller, state, controller.command(0.0, q, window, state)


@settings(max_examples=25, deadline=None)
@given(
    n=st.integers(4, 8),
    seed=st.integers(0, 2**31),
    picks=st.lists(st.integers(1, 7), min_size=1, max_size=4, unique=True),
)
def test_stopped_tips_stand_still_and_the_ee_keeps_its_velocity_where_verdicts_say_full(
    n, seed, picks
):
    rng = np.random.default_rng(seed)
    robot = am.load_robot("planar", lengths=rng.uniform(0.2, 0.6, n).tolist(), load_geometry=False)
    q = rng.uniform(-np.pi, np.pi, n)
    tips = robot.tip_positions(q)
    links = [k for k in picks if k < n]
    if not links:
        links = [1]
    close = np.min(
        np.linalg.norm(tips[1:-1, None, :2] - tips[None, 1:-1, :2], axis=-1) + 9 * np.eye(n - 1)
    )
    if close < 0.03:  # two tips in one zone: not the case this test builds
        return
    ee_velocity = rng.normal(size=2) * 0.1
    _, state, command = commanded(robot, q, zone_scene(tips, links), ee_velocity)
    qdot = command.joint_velocity
    assert command.add_task_law is False and command.null_velocity is None
    assert sorted(command.info["stopped"]) == sorted(links)
    np.testing.assert_allclose(state.jacobians[-1] @ qdot, ee_velocity, atol=1e-9)
    for link, status in zip(command.info["stopped"], command.info["verdicts"], strict=True):
        tip_velocity = state.jacobians[link - 1] @ qdot
        if status == "full":
            assert np.linalg.norm(tip_velocity) <= 1e-9 * max(1.0, np.linalg.norm(qdot))
    # the first stop is always served in full or in projection: what remains is the part of
    # the EE-induced tip velocity outside R(¹M_i)
    first = command.info["stopped"][0]
    jac = state.jacobians
    basis = null_basis(jac[-1], np.linalg.norm(jac[-1], 2))
    image = jac[first - 1] @ basis
    induced = jac[first - 1] @ np.linalg.pinv(jac[-1]) @ ee_velocity
    u, sigma, _ = np.linalg.svd(image)
    span = u[:, : int(np.sum(sigma > 1e-9 * np.linalg.norm(jac[-1], 2)))]
    residual = induced - span @ (span.T @ induced)
    np.testing.assert_allclose(jac[first - 1] @ qdot, residual, atol=1e-8)


@settings(max_examples=25, deadline=None)
@given(n=st.integers(4, 9), seed=st.integers(0, 2**31), count=st.integers(1, 5))
def test_verdicts_and_ranks_match_the_null_space_of_the_ee_and_the_stopped_tips(n, seed, count):
    rng = np.random.default_rng(seed)
    robot = am.load_robot("planar", lengths=rng.uniform(0.2, 0.6, n).tolist(), load_geometry=False)
    q = rng.uniform(-np.pi, np.pi, n)
    tips = robot.tip_positions(q)
    links = rng.permutation(np.arange(1, n))[: min(count, n - 1)].tolist()
    close = np.min(
        np.linalg.norm(tips[1:-1, None, :2] - tips[None, 1:-1, :2], axis=-1) + 9 * np.eye(n - 1)
    )
    if close < 0.03:
        return
    _, state, command = commanded(robot, q, zone_scene(tips, links), rng.normal(size=2) * 0.1)
    jac = state.jacobians
    order = list(command.info["stopped"])
    scale = np.linalg.norm(jac[-1], 2)
    for alpha, (link, status, rank) in enumerate(
        zip(order, command.info["verdicts"], command.info["task_ranks"], strict=True)
    ):
        # stage alpha: the joint velocities that move neither the EE nor the tips stopped before
        basis = null_basis(np.vstack([jac[-1], *[jac[k - 1] for k in order[:alpha]]]), scale)
        expected = (
            np.linalg.matrix_rank(jac[link - 1] @ basis, tol=1e-9 * scale) if basis.size else 0
        )
        assert rank == expected
        if rank == robot.m:
            assert status == "full"
        if rank == 0:
            assert status in ("none", "full")  # "full" only if nothing was left to cancel
    basis = null_basis(np.vstack([jac[-1], *[jac[k - 1] for k in order]]), scale)
    assert command.info["redundancy"] == basis.shape[1]
    expected_ranks = [
        np.linalg.matrix_rank(jac[j] @ basis, tol=1e-9 * scale) if basis.size else 0
        for j in range(n)
    ]
    assert list(command.info["ranks"]) == expected_ranks


def test_stopping_links_one_to_n_minus_m_leaves_no_redundancy_and_says_so():
    robot = am.load_robot("planar", lengths=[0.3, 0.3, 0.3, 0.3], load_geometry=False)
    q = np.array([0.9, -0.6, -0.7, -0.5])
    tips = robot.tip_positions(q)
    controller, _, command = commanded(robot, q, zone_scene(tips, [1, 2]), np.array([0.05, 0.0]))
    assert command.info["stopped"] == (1, 2)
    assert command.info["verdicts"] == ("full", "full")
    assert command.info["redundancy"] == 0
    assert list(command.info["ranks"]) == [0, 0, 0, 0]
    kinds = [e.kind for e in controller.events]
    assert kinds == ["stop", "stop", "exhausted"]
    assert controller.report()["no_redundancy_left_at_s"] == 0.0


def test_a_tip_next_to_the_ee_cannot_be_stopped_and_the_controller_says_so():
    # link n - 1 of a planar arm: ¹M has rank 1 (its tip turns about the EE); stopping it
    # against a sideways EE velocity is realizable only in projection
    robot = am.load_robot("planar", lengths=[0.3, 0.3, 0.3, 0.3], load_geometry=False)
    q = np.array([0.9, -0.6, -0.7, -0.5])
    tips = robot.tip_positions(q)
    controller, state, command = commanded(robot, q, zone_scene(tips, [3]), np.array([0.05, 0.02]))
    assert command.info["task_ranks"] == (1,)
    assert command.info["verdicts"] == ("partial",)
    assert [e.kind for e in controller.events] == ["stop", "unrealizable"]
    assert np.linalg.norm(state.jacobians[2] @ command.joint_velocity) > 1e-4


def test_a_run_of_the_published_7_11_case_holds_each_stopped_tip_and_tracks_the_ee():
    robot = am.load_robot("planar7")
    q0 = np.array([1.57, -0.532, -0.532, -0.532, -0.532, -0.532, -0.532])
    start = robot.ee_position(q0)[:2]
    scene = Scene(Sphere([0.31, 0.25, 0.0], 0.19))
    path = Polyline([start, start + 0.16 * np.array([-0.7071, -0.7071])], speed=0.02)
    controller = make_controller("stoppage")
    log = simulate(robot, path, controller, scene=scene, q0=q0, progress=False)
    stops = controller.stops
    assert [e.link for e in stops][:2] == [3, 4]
    assert stops[0].time == 0.0
    last = stops[-1].time
    upto = log.t <= last
    assert np.max(log.tracking_error[upto]) < 1e-3
    for event in stops:
        k = round(event.time / log.dt)
        tip = log.tips[k:, event.link, :2]
        assert np.max(np.linalg.norm(tip - tip[0], axis=-1)) < 1e-5, event
    assert not log.collided.any()


def test_the_controller_is_registered_and_rejects_bad_settings():
    assert "stoppage" in controller_names()
    assert isinstance(make_controller("stoppage", factor=1.5), Stoppage)
    for bad in ({"factor": 1.0}, {"factor": float("nan")}, {"margin": -0.1}, {"hold_gain": -1}):
        with pytest.raises(InputError):
            Stoppage(**bad)
    robot = am.load_robot("planar", lengths=[1, 1, 1, 1], task="xy+rz", load_geometry=False)
    with pytest.raises(InputError, match="position task"):
        Stoppage().reset(ControlContext(robot))
