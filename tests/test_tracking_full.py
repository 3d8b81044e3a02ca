"""Whole runs on the bundled scenarios: the EE stays on the path (collisions aside)."""

import numpy as np
import pytest

import avoidman as am
from avoidman.control import MultiplePreview, NoPreview, PathPlanning, SinglePreview
from avoidman.sim import simulate

PLANAR = [NoPreview, SinglePreview, MultiplePreview, PathPlanning]


@pytest.fixture(scope="module")
def planar_steps():
    return am.load_scenario("planar_steps")


@pytest.fixture(scope="module")
def pa10_corner():
    return am.load_scenario("pa10_corner")


def run(scenario, controller):
    return simulate(
        scenario.robot,
        scenario.path,
        controller,
        scene=scenario.scene,
        index_kwargs=scenario.index_kwargs,
        progress=False,
    )


@pytest.mark.parametrize("make", PLANAR, ids=lambda c: c.__name__)
def test_planar_steps_whole_run_tracks_within_a_millimetre(planar_steps, make):
    log = run(planar_steps, make())
    assert log.steps == 1501
    assert np.max(log.tracking_error) < 1e-3
    assert np.max(log.null_leak) < 1e-9


@pytest.mark.parametrize("make", [SinglePreview, MultiplePreview], ids=lambda c: c.__name__)
def test_pa10_corner_whole_run_tracks_within_a_millimetre(pa10_corner, make):
    log = run(pa10_corner, make())
    assert np.max(log.tracking_error) < 1e-3
    assert not log.collided.any()
    assert np.all(log.q <= pa10_corner.robot.upper) and np.all(log.q >= pa10_corner.robot.lower)


@pytest.mark.xfail(
    strict=True,
    reason="known: the minimum-norm solution drifts towards the "
    "stretched singularity at the corner, saturates S1/S2 and the EE lags by cm",
)
def test_pa10_corner_no_preview_tracks_within_a_millimetre(pa10_corner):
    log = run(pa10_corner, NoPreview())
    assert np.max(log.tracking_error) < 1e-3
