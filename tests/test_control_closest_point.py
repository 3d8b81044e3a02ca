"""Tests of avoidman.control.closest_point: Maciejewski and Klein's closest-point avoidance."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from wall_case import pa10_under_a_wall

import avoidman as am
from avoidman.control import (
    ClosestPoint,
    ControlContext,
    LoopState,
    arm_contacts,
    make_controller,
)
from avoidman.control.closest_point import damped_pinv
from avoidman.errors import InputError
from avoidman.scene import Box, Scene
from avoidman.sim.loop import simulate
from avoidman.sim.window import PreviewWindow

WALL = Scene(Box([0.45, 0.0, 0.45], [0.1, 1.0, 0.9]))


def pa10_state(pa10, seed):
    q = pa10.random_configurations(1, seed=seed)[0]
    rng = np.random.default_rng(seed)
    target = pa10.ee_position(q) + rng.normal(scale=0.01, size=3)
    return q, LoopState.compute(pa10, q, target, rng.normal(scale=0.05, size=3))


def controller_for(robot, scene, **params):
    controller = ClosestPoint(**params)
    controller.reset(ControlContext(robot, None, q0=np.zeros(robot.n)))
    return controller


class Window:
    """The least a controller reads: the visible scene."""

    def __init__(self, scene):
        self.scene = scene


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10**6))
def test_the_escape_velocity_lies_in_the_null_space_of_the_ee_task(pa10, seed):
    q, state = pa10_state(pa10, seed)
    controller = controller_for(pa10, WALL, influence_distance=2.0)
    command = controller.command(0.0, q, Window(WALL), state)
    v = command.null_velocity
    assert v is not None and np.linalg.norm(v) > 0
    # no projection by the loop needed: the EE velocity it adds is zero
    assert np.linalg.norm(state.ee_jacobian @ v) <= 1e-10 * max(1.0, np.linalg.norm(v))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10**6))
def test_the_critical_point_moves_as_maciejewski_and_klein_prescribe(pa10, seed):
    # Undamped and with J_c L_n of full row rank: J_c q̇ = J_c J_n⁺ ẋ + α (ẋ_c − J_c J_n⁺ ẋ).
    q, state = pa10_state(pa10, seed)
    controller = controller_for(
        pa10, WALL, influence_distance=2.0, damping=1e-12, compensation="full"
    )
    contacts = arm_contacts(pa10, WALL, state, reach=2.0, tool_length=controller.tool_length)
    c = int(np.argmin(contacts.distance))
    jc, normal = contacts.jacobian[c], contacts.normal[c]
    ee_pinv = np.linalg.pinv(state.ee_jacobian)
    projector = np.eye(7) - ee_pinv @ state.ee_jacobian
    if np.linalg.svd(jc @ projector, compute_uv=False)[-1] < 1e-3:
        return  # the critical point cannot move freely in the null space here
    v = controller.command(0.0, q, Window(WALL), state).null_velocity
    qdot = ee_pinv @ state.task_velocity + v
    alpha = min(1.0, 1.0 - contacts.distance[c] / 2.0)
    escape = controller.max_speed * alpha * normal
    task_motion = jc @ ee_pinv @ state.task_velocity
    np.testing.assert_allclose(jc @ qdot, task_motion + alpha * (escape - task_motion), atol=1e-8)


def test_no_command_outside_the_influence_distance_or_without_a_visible_object(pa10):
    q, state = pa10_state(pa10, 1)
    far = Scene(Box([5.0, 5.0, 5.0], [0.1, 0.1, 0.1]))
    controller = controller_for(pa10, far, influence_distance=0.3)
    assert controller.command(0.0, q, Window(far), state).null_velocity is None
    assert controller.command(0.0, q, Window(None), state).null_velocity is None
    # it reads the window's scene, not the context's: the context here has none
    near = controller_for(pa10, None, influence_distance=20.0)
    assert near.command(0.0, q, Window(far), state).null_velocity is not None


def test_the_normal_form_realizes_the_normal_speed(pa10):
    q, state = pa10_state(pa10, 3)
    controller = controller_for(
        pa10, WALL, influence_distance=2.0, damping=1e-12, compensation="normal"
    )
    contacts = arm_contacts(pa10, WALL, state, reach=2.0, tool_length=controller.tool_length)
    c = int(np.argmin(contacts.distance))
    ee_pinv = np.linalg.pinv(state.ee_jacobian)
    v = controller.command(0.0, q, Window(WALL), state).null_velocity
    rate = contacts.rows[c] @ (ee_pinv @ state.task_velocity + v)
    alpha = min(1.0, 1.0 - contacts.distance[c] / 2.0)
    own = contacts.rows[c] @ ee_pinv @ state.task_velocity
    assert rate == pytest.approx(own + alpha * (controller.max_speed * alpha - own), abs=1e-8)


def test_damped_inverse_is_the_pseudo_inverse_without_damping():
    a = np.random.default_rng(0).normal(size=(2, 5))
    np.testing.assert_allclose(damped_pinv(a, 0.0), np.linalg.pinv(a), atol=1e-12)
    lam = 0.3
    np.testing.assert_allclose(
        damped_pinv(a, lam), a.T @ np.linalg.inv(a @ a.T + lam**2 * np.eye(2)), atol=1e-12
    )


def test_planar_steps_passes_the_lip_where_the_minimum_norm_solution_collides(planar_steps):
    # no preview: link 4 enters the recess lip at 12.0 s; the closest point keeps clear
    hints = {"rate": 30}
    q0 = am.sim.initial_configuration(
        planar_steps.robot,
        planar_steps.path.position(0.0),
        planar_steps.scene,
        planar_steps.index_kwargs,
        0,
    )
    runs = {}
    for name in ("none", "closest"):
        runs[name] = simulate(
            planar_steps.robot,
            planar_steps.path,
            make_controller(name, hints),
            scene=planar_steps.scene,
            q0=q0,
            index_kwargs=planar_steps.index_kwargs,
            duration=16.0,
            progress=False,
        )
    assert runs["none"].collided.any()
    closest = runs["closest"]
    assert not closest.collided.any()
    assert np.max(closest.tracking_error) < 1e-3
    assert np.max(closest.null_leak) < 1e-9


def test_registered_and_bad_gains_are_refused():
    assert isinstance(make_controller("closest"), ClosestPoint)
    assert "ClosestPoint(influence_distance=0.3" in repr(ClosestPoint())
    assert ClosestPoint().compensation == "normal"
    for key, value in [
        ("influence_distance", 0.0),
        ("max_speed", -1.0),
        ("damping", np.nan),
        ("tool_length", -0.1),
        ("influence_distance", True),
    ]:
        with pytest.raises(InputError, match=key):
            ClosestPoint(**{key: value})
    with pytest.raises(InputError, match="compensation"):
        ClosestPoint(compensation="half")


def test_runs_on_the_pa10_along_a_wall_with_its_window(pa10):
    q0, path, wall = pa10_under_a_wall(pa10)
    log = simulate(
        pa10,
        path,
        ClosestPoint(),
        scene=wall,
        q0=q0,
        duration=3.0,
        progress=False,
        window_factory=PreviewWindow,
    )
    assert np.max(log.tracking_error) < 1e-3
    assert not log.collided.any()
