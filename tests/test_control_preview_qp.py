"""Tests of avoidman.control.preview_qp: the preview's reference under velocity dampers."""

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import avoidman as am
from avoidman.cli import main
from avoidman.control import (
    Command,
    ControlContext,
    LoopState,
    MultiplePreview,
    PreviewQP,
    arm_contacts,
    make_controller,
)
from avoidman.control.law import resolve_task
from avoidman.control.limits import joint_rate_bounds
from avoidman.errors import InputError
from avoidman.scene import Box, Polygon, Scene, Sphere
from avoidman.sim.loop import simulate
from avoidman.sim.paths import Polyline

PA10 = am.load_robot("pa10", load_geometry=False)
PLANAR = am.load_robot("planar", lengths=[1.0, 1.0, 1.0, 1.0], load_geometry=False)
WALL = Scene(Box([0.45, 0.0, 0.45], [0.1, 1.0, 0.9]))
DT = 1 / 30


class Window:
    """What a camera would show: the scene, a fixed target (the preview reads it ahead)."""

    def __init__(self, scene, target, velocity=None):
        self.scene = scene
        self.velocities = ()  # the objects stand still
        self.target = np.asarray(target, dtype=float)
        self.speed = np.zeros_like(self.target) if velocity is None else velocity

    def position(self, t):
        t = np.asarray(t, dtype=float)
        return np.broadcast_to(self.target, t.shape + self.target.shape).copy()

    def velocity(self, t):
        return self.speed

    def predict(self, t):
        return self.scene


class FixedReference:
    """Stands in for the preview: a constant null-space velocity v_ref."""

    def __init__(self, velocity):
        self.velocity = np.asarray(velocity, dtype=float)

    def reset(self, context):
        pass

    def command(self, t, q, window, state=None):
        return Command(self.velocity.copy())


def controller_at(robot, q, seed=0, reference=None, **params):
    controller = PreviewQP(**params)
    controller.reset(ControlContext(robot, None, q0=q.copy(), dt=DT, seed=seed))
    if reference is not None:
        controller.preview = FixedReference(reference)
    return controller


def random_state(robot, q, seed):
    rng = np.random.default_rng(seed)
    return LoopState.compute(
        robot,
        q,
        robot.ee_position(q)[robot.task_rows] + rng.normal(scale=0.01, size=robot.m),
        rng.normal(scale=0.1, size=robot.m),
    )


def applied(state, command):
    task = resolve_task(state.ee_jacobian, state.task_velocity, np.zeros(state.q.size))[0]
    return task + command.null_velocity


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10**6))
def test_null_space_dampers_and_bounds_hold_for_random_pa10_shapes(seed):
    rng = np.random.default_rng(seed)
    q = PA10.random_configurations(1, seed=seed)[0]
    reference = rng.normal(scale=0.5, size=PA10.n)
    controller = controller_at(PA10, q, reference=reference, influence_distance=1.0)
    state = random_state(PA10, q, seed)
    command = controller.command(0.0, q, Window(WALL, state.target), state)
    assert not command.info["qp_failed"]
    # in the null space of J_n up to the EE task's slack
    slack = command.info["task_slack"]
    assert np.linalg.norm(state.ee_jacobian @ command.null_velocity) <= slack + 1e-6
    qdot = applied(state, command)
    found = arm_contacts(PA10, WALL, state, per_object=True, reach=1.0, tool_length=0.1)
    damper_slack = command.info.get("max_slack", 0.0)
    bound = controller.qp.damper_bound(found.distance)
    assert np.all(found.rows @ qdot >= bound - damper_slack - 1e-6)
    low, high = joint_rate_bounds(q, PA10.lower, PA10.upper, PA10.velocity_limit, DT)
    assert np.all(qdot >= low - 1e-6) and np.all(qdot <= high + 1e-6)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10**6), planar=st.booleans())
def test_the_fast_path_is_the_qps_solution(seed, planar):
    robot = PLANAR if planar else PA10
    rng = np.random.default_rng(seed)
    q = robot.random_configurations(1, seed=seed)[0]
    controller = controller_at(robot, q)
    state = random_state(robot, q, seed)
    target = rng.normal(scale=0.3, size=robot.n)
    qp = controller.qp
    closed = qp.unconstrained(state.ee_jacobian, state.task_velocity, target, 1.0)
    low, high = np.full(robot.n, -1e3), np.full(robot.n, 1e3)
    solved = qp._solve_qp(state.ee_jacobian, state.task_velocity, target, 1.0, None, low, high)
    np.testing.assert_allclose(closed, solved[: robot.n], atol=1e-7)
    # the stationarity condition the closed form solves, checked on its own
    residual = state.task_velocity - state.ee_jacobian @ closed
    gradient = (closed - target) - qp.task_weight * state.ee_jacobian.T @ residual
    assert np.linalg.norm(gradient) < 1e-6 * max(1.0, np.linalg.norm(target))


def test_the_fast_path_runs_only_when_nothing_binds():
    q = np.array([0.3, 0.6, 0.2, 1.2, 0.1, 0.8, 0.0])
    state = random_state(PA10, q, 1)
    far = Scene(Sphere([9.0, 9.0, 9.0], 0.1))
    command = controller_at(PA10, q, reference=np.zeros(7)).command(
        0.0, q, Window(far, state.target), state
    )
    assert command.info["fast"] and command.info["dampers"] == 0
    near = controller_at(PA10, q, reference=np.zeros(7), influence_distance=2.0)
    command = near.command(0.0, q, Window(WALL, state.target), state)
    assert not command.info["fast"] and command.info["dampers"] > 0
    fast = controller_at(PA10, q, reference=np.full(7, 100.0))  # beyond the velocity limits
    command = fast.command(0.0, q, Window(far, state.target), state)
    assert not command.info["fast"]
    low, high = joint_rate_bounds(q, PA10.lower, PA10.upper, PA10.velocity_limit, DT)
    qdot = applied(state, command)
    assert np.all(qdot >= low - 1e-6) and np.all(qdot <= high + 1e-6)


@pytest.mark.parametrize("scene", [None, Scene(Sphere([9.0, 9.0, 9.0], 0.1))])
def test_with_no_object_near_it_is_multiple_preview(scene):
    # the same GA (same seed, same start) offers the same shapes: the command is the preview
    # law's null-space velocity L_n v_ref, to the EE task's weight (1e-6)
    q = np.array([0.3, 0.6, 0.2, 1.2, 0.1, 0.8, 0.0])
    context = ControlContext(PA10, scene, q0=q.copy(), dt=DT, seed=3, index_kwargs={})
    ours, theirs = PreviewQP(), MultiplePreview()
    ours.reset(context)
    theirs.reset(context)
    state = random_state(PA10, q, 2)
    window = Window(scene, state.target)
    for period in range(3):
        t = period * DT
        mine, reference = ours.command(t, q, window, state), theirs.command(t, q, window, state)
        expected = resolve_task(state.ee_jacobian, state.task_velocity, reference.null_velocity)
        np.testing.assert_allclose(mine.null_velocity, expected[1], atol=1e-6)
        np.testing.assert_allclose(mine.future_shapes, reference.future_shapes)
        assert mine.info["fast"]


def planar_approach():
    """A planar arm, a square beside link 2's tip, a short slow path."""
    q0 = np.array([1.2, -0.6, -0.8, -0.6])
    tips = PLANAR.tip_positions(q0)
    normal = np.array([np.cos(q0[0] + q0[1] + np.pi / 2), np.sin(q0[0] + q0[1] + np.pi / 2)])
    centre = tips[2, :2] - 0.3 * normal  # a 10 cm square 25 cm beside joint 3, inside d_in
    square = centre + 0.05 * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]])
    ee = tips[-1, :2]
    path = Polyline(np.array([ee, ee + np.array([0.02, 0.0])]), speed=0.005)
    return q0, path, Scene(Polygon(square))


@pytest.mark.parametrize("xi, duration", [(0.1, 4.0), (None, 20.0)])  # None: the default
def test_the_dampers_hold_on_a_constructed_approach(xi, duration):
    q0, path, scene = planar_approach()
    # the reference pushes every joint to move link 2 towards the square
    state = LoopState.compute(PLANAR, q0)
    contacts = arm_contacts(PLANAR, scene, state, per_object=True, tool_length=0.1)
    towards = -contacts.rows[np.argmin(contacts.distance)]
    null = resolve_task(state.ee_jacobian, np.zeros(2), towards)[1]
    controller = PreviewQP() if xi is None else PreviewQP(xi=xi)
    controller.preview = FixedReference(3.0 * null / np.linalg.norm(null))
    log = simulate(PLANAR, path, controller, scene=scene, q0=q0, duration=duration, progress=False)
    assert not log.collided.any()
    qp = controller.qp
    distance = log.clearance_non_ee
    # the free reference would reach the square within a second; the dampers slow the
    # approach to -xi (d - d_s) / (d_i - d_s) and stop it at d_s
    rates = np.diff(distance) / log.dt
    allowed = qp.damper_bound(distance[:-1])
    inside = distance[:-1] < qp.influence_distance
    assert inside.sum() > 30
    assert np.all(rates[inside] >= allowed[inside] - 2e-3)
    assert distance.min() >= qp.safety_distance - 2e-3
    # it did approach: the reference was followed where the dampers allowed it
    assert distance[-1] < qp.safety_distance + 0.03
    assert np.max(log.tracking_error) < 1e-3


def test_registered_with_the_preview_hints_and_bad_settings_are_refused():
    hints = {"multiple_horizon": 4.0, "single_horizon": 10.0, "kv": 0.7, "weights": (1.0, 1.0)}
    made = make_controller("preview_qp", hints)
    # the preview's weights and K_v from the scenario, its own preview step (not multiple's)
    default = PreviewQP().preview.step_ahead
    assert isinstance(made, PreviewQP) and made.preview.step_ahead == default != 4.0
    assert made.preview.kv == 0.7 and made.preview.weights.tolist() == [0.5, 0.5]
    assert made.horizon == pytest.approx(2 * default)
    assert repr(made).startswith(f"PreviewQP(horizon={default:g}")
    assert make_controller("preview_qp", hints, horizon=4.0).preview.step_ahead == 4.0
    with pytest.raises(InputError, match="reference_weight"):
        PreviewQP(reference_weight=0.0)
    with pytest.raises(InputError, match="xi"):
        PreviewQP(xi=-1.0)
    with pytest.raises(InputError, match="weights"):
        PreviewQP(weights=(1.0, -1.0))


@pytest.mark.parametrize("scenario", ["planar_steps", "pa10_corner"])
def test_simulate_cli_runs_it(tmp_path, scenario):
    out = tmp_path / scenario
    arguments = ["simulate", scenario, "--controller", "preview_qp", "--out", str(out)]
    assert main([*arguments, "--duration", "1.5", "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["controller"] == "preview_qp" and not summary["collided"]
    assert summary["max_tracking_error_m"] < 1e-3
    assert "info_dampers" in np.load(out / "log.npz")
