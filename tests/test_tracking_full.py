"""Whole runs on the bundled scenarios: the EE stays on the path (collisions aside)."""

import numpy as np
import pytest

from avoidman.control import MultiplePreview, NoPreview, PathPlanning, SinglePreview
from avoidman.sim import simulate

CONTROLLERS = [NoPreview, SinglePreview, MultiplePreview, PathPlanning]


def run(scenario, controller):
    return simulate(
        scenario.robot,
        scenario.path,
        controller,
        scene=scenario.scene,
        index_kwargs=scenario.index_kwargs,
        progress=False,
    )


@pytest.mark.parametrize("make", CONTROLLERS, ids=lambda c: c.__name__)
def test_planar_steps_whole_run_tracks_within_a_millimetre(planar_steps, make):
    log = run(planar_steps, make())
    assert log.steps == 1501
    assert np.max(log.tracking_error) < 1e-3
    assert np.max(log.null_leak) < 1e-9


@pytest.mark.parametrize("make", CONTROLLERS, ids=lambda c: c.__name__)
def test_pa10_corner_whole_run_tracks_within_a_millimetre(pa10_corner, make):
    log = run(pa10_corner, make())
    robot = pa10_corner.robot
    assert np.max(log.tracking_error) < 1e-3
    assert np.max(log.null_leak) < 1e-9
    assert np.all(log.q <= robot.upper) and np.all(log.q >= robot.lower)
    assert np.all(np.abs(log.qdot) <= robot.velocity_limit * (1 + 1e-9))
    if make is not NoPreview:  # the minimum-norm shape is not steered away from the wall
        assert not log.collided.any()
        # published: the avoidance ability of links 3-5 grows as the EE comes nearer the base
        # (failed for multiple preview while it averaged joint vectors of different copies of
        # a shape: correlation +0.89)
        after = log.t >= 20.0
        shoulder = np.array([0.0, 0.0, 0.317])
        distance = np.linalg.norm(log.tips[after, -1] - shoulder, axis=1)
        assert np.corrcoef(log.sv[after, 2, 0], distance)[0, 1] < -0.9
