"""Tests of avoidman.control.qp_damper: QP differential IK with velocity dampers."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from wall_case import pa10_under_a_wall

import avoidman as am
from avoidman.control import ControlContext, LoopState, QPDamper, arm_contacts, make_controller
from avoidman.control.contacts import object_approach
from avoidman.control.law import resolve_task
from avoidman.control.limits import joint_rate_bounds
from avoidman.errors import InputError
from avoidman.scene import Box, Scene
from avoidman.scene.motion import Twist
from avoidman.sim.loop import simulate

STEPS = am.load_scenario("planar_steps")
PA10 = am.load_robot("pa10", load_geometry=False)
WALL = Scene(Box([0.45, 0.0, 0.45], [0.1, 1.0, 0.9]))


class Window:
    def __init__(self, scene, velocities=()):
        self.scene = scene
        self.velocities = velocities


class Recording(QPDamper):
    """Records, per period, the dampers it imposed: (link, object) -> (distance, bound)."""

    def reset(self, context):
        super().reset(context)
        self.dampers = {}

    def command(self, t, q, window, state=None):
        state = self.state_at(t, q, window, state)
        found = arm_contacts(
            self.context.robot,
            window.scene,
            state,
            per_object=True,
            reach=self.influence_distance,
            tool_length=self.tool_length,
        )
        self.dampers[round(t / self.context.dt)] = {
            (int(i), int(o)): (float(d), float(self.damper_bound(d)))
            for i, o, d in zip(found.link, found.object_index, found.distance, strict=True)
        }
        return super().command(t, q, window, state)


def solved(robot, scene, q, seed, velocities=(), **params):
    controller = QPDamper(**params)
    controller.reset(ControlContext(robot, None, q0=q.copy(), dt=1 / 30))
    rng = np.random.default_rng(seed)
    state = LoopState.compute(
        robot,
        q,
        robot.ee_position(q) + rng.normal(scale=0.01, size=3),
        rng.normal(scale=0.1, size=3),
    )
    command = controller.command(0.0, q, Window(scene, velocities), state)
    task = resolve_task(state.ee_jacobian, state.task_velocity, np.zeros(robot.n))[0]
    return controller, state, command, task + command.null_velocity


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10**6))
def test_one_solution_keeps_every_damper_and_every_bound(seed):
    q = PA10.random_configurations(1, seed=seed)[0]
    controller, state, command, qdot = solved(PA10, WALL, q, seed, influence_distance=1.0)
    assert not command.info["qp_failed"]
    # the QP's q̇ meets the EE task up to its slack (nonzero where the limits or the dampers
    # cannot all hold with it), so what it returns lies in the null space of J_n up to that
    slack = command.info["task_slack"]
    assert np.linalg.norm(state.ee_jacobian @ command.null_velocity) <= slack + 1e-6
    found = arm_contacts(
        PA10, WALL, state, per_object=True, reach=1.0, tool_length=controller.tool_length
    )
    slack = command.info.get("max_slack", 0.0)
    assert np.all(found.rows @ qdot >= controller.damper_bound(found.distance) - slack - 1e-6)
    low, high = joint_rate_bounds(q, PA10.lower, PA10.upper, PA10.velocity_limit, 1 / 30)
    assert np.all(qdot >= low - 1e-6) and np.all(qdot <= high + 1e-6)


@settings(max_examples=30)
@given(seed=st.integers(0, 10**6), speed=st.floats(0.02, 0.3))
def test_a_moving_object_counts_in_its_damper(seed, speed):
    """The wall moves at `speed` towards the arm (and turns): each damper bounds the distance's
    rate in the moving world, ḋ = nᵀ(J q̇ − v_o) ≥ −ξ(d − d_s)/(d_in − d_s), with v_o the
    velocity of the wall's point nearest the link, computed here from the twist directly."""
    q = PA10.random_configurations(1, seed=seed)[0]
    twist = Twist(
        np.array([-speed, 0.0, 0.0]), np.array([0.0, 0.0, 0.2]), np.array(WALL.objects[0].center)
    )
    controller, state, command, qdot = solved(
        PA10, WALL, q, seed, velocities=(twist,), influence_distance=1.0
    )
    assert not command.info["qp_failed"]
    found = arm_contacts(
        PA10, WALL, state, per_object=True, reach=1.0, tool_length=controller.tool_length
    )
    nearest = found.point - found.distance[:, None] * found.normal  # on the wall
    v_o = twist.linear + np.cross(twist.angular, nearest - twist.point)
    rate = found.rows @ qdot - np.einsum("kd,kd->k", found.normal, v_o)
    slack = command.info.get("max_slack", 0.0)
    assert np.all(rate >= controller.damper_bound(found.distance) - slack - 1e-6)
    np.testing.assert_allclose(
        object_approach(found, (twist,)), np.einsum("kd,kd->k", found.normal, v_o), atol=1e-12
    )


def test_a_standing_object_has_no_approach_term():
    q = PA10.random_configurations(1, seed=3)[0]
    _, state, _, _ = solved(PA10, WALL, q, 3)
    found = arm_contacts(PA10, WALL, state, per_object=True, reach=1.0)
    still = Twist(np.zeros(3), np.zeros(3), np.zeros(3))
    assert np.all(object_approach(found, (still,)) == 0.0)
    assert np.all(object_approach(found, None) == 0.0) and object_approach(found, ()).size == len(
        found
    )


def test_far_from_every_object_it_is_the_minimum_norm_ee_law():
    q = PA10.random_configurations(1, seed=4)[0]
    far = Scene(Box([9.0, 9.0, 9.0], [0.1, 0.1, 0.1]))
    _, state, command, qdot = solved(PA10, far, q, 4)
    expected = np.linalg.pinv(state.ee_jacobian) @ state.task_velocity
    low, high = joint_rate_bounds(q, PA10.lower, PA10.upper, PA10.velocity_limit, 1 / 30)
    assert np.all((expected > low) & (expected < high))
    np.testing.assert_allclose(qdot, expected, atol=1e-6)
    assert command.info["dampers"] == 0


def test_the_dampers_hold_along_planar_steps_and_the_ee_tracks():
    # every damper of a period, measured at the next period: d never falls faster than
    # -xi (d - d_s) / (d_i - d_s), up to the integration of one period
    q0 = am.sim.initial_configuration(
        STEPS.robot, STEPS.path.position(0.0), STEPS.scene, STEPS.index_kwargs, 0
    )
    controller = Recording()
    log = simulate(
        STEPS.robot,
        STEPS.path,
        controller,
        scene=STEPS.scene,
        q0=q0,
        index_kwargs=STEPS.index_kwargs,
        duration=16.0,
        progress=False,
    )
    assert not log.collided.any()
    assert np.max(log.tracking_error) < 1e-3
    checked, worst = 0, np.inf
    for k, dampers in controller.dampers.items():
        if k + 1 >= log.steps or not dampers:
            continue
        after = arm_contacts(
            STEPS.robot,
            STEPS.scene,
            LoopState.compute(STEPS.robot, log.q[k + 1]),
            per_object=True,
            tool_length=controller.tool_length,
        )
        now = {
            (int(i), int(o)): float(d)
            for i, o, d in zip(after.link, after.object_index, after.distance, strict=True)
        }
        for key, (distance, bound) in dampers.items():
            if key in now:
                worst = min(worst, (now[key] - distance) / log.dt - bound)
                checked += 1
    assert checked > 100
    assert worst >= -1e-3  # m/s


def test_joint_limits_hold_on_the_pa10_against_a_wall():
    q0, path, wall = pa10_under_a_wall(PA10)
    log = simulate(
        PA10, path, QPDamper(posture_weight=0.1), scene=wall, q0=q0, duration=3.0, progress=False
    )
    assert np.all(log.q <= PA10.upper + 1e-12) and np.all(log.q >= PA10.lower - 1e-12)
    assert np.all(np.abs(log.qdot) <= PA10.velocity_limit * (1 + 1e-9))
    assert np.max(log.tracking_error) < 1e-3 and not log.collided.any()


def test_registered_and_bad_gains_are_refused():
    assert isinstance(make_controller("qp"), QPDamper)
    assert repr(QPDamper()).startswith("QPDamper(influence_distance=0.3")
    for key, value in [
        ("xi", 0.0),
        ("influence_distance", -1.0),
        ("damping", np.inf),
        ("posture_weight", -1.0),
        ("tool_length", "long"),
    ]:
        with pytest.raises(InputError, match=key):
            QPDamper(**{key: value})
    with pytest.raises(InputError, match="safety_distance"):
        QPDamper(influence_distance=0.1, safety_distance=0.2)
    with pytest.raises(InputError, match="not installed"):
        QPDamper(solver="no-such-solver")
