"""The controller interface: the loop's state handed to controllers, and joint-velocity commands."""

import numpy as np
import pytest

from avoidman.control import Command, Controller, LoopState, NoPreview
from avoidman.control.law import resolve_task
from avoidman.sim.loop import simulate
from avoidman.sim.paths import Polyline


@pytest.fixture(scope="module")
def pa10_case(pa10):
    robot = pa10
    q0 = np.array([0.3, 0.6, 0.2, 1.2, 0.1, 0.8, 0.0])
    start = robot.ee_position(q0)
    path = Polyline(np.array([start, start + np.array([0.0, 0.1, -0.05])]), speed=0.05)
    return robot, q0, path


class Recorder(Controller):
    """Records every state it is given; commands the minimum-norm solution."""

    name = "recorder"

    def __init__(self):
        self.states = []

    def command(self, t, q, window, state=None):
        self.states.append((t, q.copy(), state))
        return Command()


class OwnLaw(Controller):
    """Solves the EE task itself from the loop's state: q̇ = J_n⁺(ṙ_d + K_p(r_d − r))."""

    name = "own-law"

    def command(self, t, q, window, state=None):
        state = self.state_at(t, q, window, state)
        qdot, _, _ = resolve_task(state.ee_jacobian, state.task_velocity, np.zeros(q.size))
        return Command(joint_velocity=qdot)


class ZeroOnTopOfTheLaw(Controller):
    name = "zero-on-top"

    def command(self, t, q, window, state=None):
        return Command(joint_velocity=np.zeros(q.size), add_task_law=True)


class Violent(Controller):
    name = "violent-joint"

    def command(self, t, q, window, state=None):
        return Command(joint_velocity=np.full(q.size, 100.0))


def test_the_loop_hands_its_own_forward_pass_to_the_controller(pa10_case):
    robot, q0, path = pa10_case
    recorder = Recorder()
    log = simulate(robot, path, recorder, q0=q0, duration=1.0, progress=False, kp=7.0)
    assert recorder.context.kp == 7.0
    assert len(recorder.states) == log.steps
    for (t, q, state), logged_q in zip(recorder.states, log.q, strict=True):
        assert isinstance(state, LoopState)
        np.testing.assert_array_equal(state.q, logged_q)
        expected = LoopState.compute(robot, q, path.position(t), path.velocity(t), kp=7.0)
        np.testing.assert_allclose(state.tips, expected.tips, atol=1e-12)
        np.testing.assert_allclose(state.jacobians, expected.jacobians, atol=1e-12)
        np.testing.assert_allclose(state.ee_jacobian, state.jacobians[-1])
        np.testing.assert_allclose(state.ee_position, robot.ee_position(q)[robot.task_rows])
        np.testing.assert_allclose(state.target, path.position(t))
        np.testing.assert_allclose(state.task_velocity, path.velocity(t) + 7.0 * state.ee_error)


def test_zero_joint_velocity_on_top_of_the_law_is_the_minimum_norm_run(pa10_case):
    robot, q0, path = pa10_case
    reference = simulate(robot, path, NoPreview(), q0=q0, duration=2.0, progress=False)
    log = simulate(robot, path, ZeroOnTopOfTheLaw(), q0=q0, duration=2.0, progress=False)
    np.testing.assert_allclose(log.q, reference.q, atol=1e-12)


def test_a_controller_that_solves_the_task_itself_tracks_the_path(pa10_case):
    robot, q0, path = pa10_case
    log = simulate(robot, path, OwnLaw(), q0=q0, duration=2.0, progress=False)
    # one q̇ held over the period (first order) with K_p feedback: sub-millimetre tracking
    assert np.max(log.tracking_error) < 1e-4
    reference = simulate(robot, path, NoPreview(), q0=q0, duration=2.0, progress=False)
    assert np.max(np.abs(log.q - reference.q)) < 1e-3  # the same minimum-norm motion


def test_a_joint_velocity_beyond_the_limits_is_clipped_and_logged(pa10_case):
    robot, q0, path = pa10_case
    log = simulate(robot, path, Violent(), q0=q0, duration=1.0, progress=False)
    assert log.summary()["saturated_steps"] == log.steps
    assert np.all(np.abs(log.qdot) <= robot.velocity_limit * (1 + 1e-9))
    assert np.all(log.q <= robot.upper + 1e-12) and np.all(log.q >= robot.lower - 1e-12)


def test_a_command_holds_one_kind_of_velocity():
    with pytest.raises(ValueError, match="not both"):
        Command(null_velocity=np.zeros(3), joint_velocity=np.zeros(3))


def test_the_controller_base_class_is_abstract():
    with pytest.raises(TypeError):
        Controller()


def test_state_at_outside_the_loop_reads_the_path_through_the_window(pa10_case):
    from avoidman.control import ControlContext
    from avoidman.sim.window import PreviewWindow

    robot, q0, path = pa10_case
    controller = OwnLaw()
    controller.reset(ControlContext(robot, kp=3.0))
    state = controller.state_at(0.5, q0, PreviewWindow(path, 0.5, 0.0), None)
    np.testing.assert_allclose(state.target, path.position(0.5))
    np.testing.assert_allclose(state.target_velocity, path.velocity(0.5))
    assert state.kp == 3.0


class Diagnostic(Controller):
    """Reports a number every period, an array every other period, and a string."""

    name = "diagnostic"

    def command(self, t, q, window, state=None):
        info = {"time_twice": 2.0 * t, "label": "plain"}
        if round(t * 30) % 2 == 0:
            info["pair"] = np.array([t, -t])
        return Command(info=info)


def test_the_controllers_diagnostics_are_logged_per_period(pa10_case, tmp_path):
    robot, q0, path = pa10_case
    log = simulate(robot, path, Diagnostic(), q0=q0, duration=0.5, progress=False)
    np.testing.assert_allclose(log.info_time_twice, 2.0 * log.t)
    assert log.info_pair.shape == (log.steps, 2)
    even = np.round(log.t * 30) % 2 == 0
    np.testing.assert_allclose(log.info_pair[even, 0], log.t[even])
    assert np.all(np.isnan(log.info_pair[~even]))
    assert "info_label" not in log.arrays and log.info[0]["label"] == "plain"
    saved = np.load(log.save(tmp_path) / "log.npz")
    np.testing.assert_allclose(saved["info_time_twice"], 2.0 * log.t)
