"""Quick checks of the experiment scripts (planar tracking, PA10 tracking; the randomized study's
family: tests/test_studies_recess.py)."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from avoidman.cli.simulate import controller_hints
from avoidman.control import make_controller
from avoidman.sim.loop import simulate

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"
sys.path.insert(0, str(SCRIPTS))

import pa10_tracking  # noqa: E402
import planar_tracking  # noqa: E402


@pytest.fixture(scope="module")
def pa10_log(pa10_corner):
    scenario = pa10_corner
    return simulate(
        scenario.robot,
        scenario.path,
        make_controller("multiple", controller_hints(scenario)),
        scene=scenario.scene,
        duration=4.0,
        index_kwargs=scenario.index_kwargs,
        progress=False,
    )


def test_pa10_multiple_preview_tracks_the_first_seconds_within_a_millimetre(pa10_log):
    assert pa10_log.steps == 121
    assert np.max(pa10_log.tracking_error) < 1e-3
    assert not pa10_log.collided.any()


def test_pa10_links_1_2_6_7_have_no_avoidance_ability_throughout(pa10_log):
    sv = pa10_log.sv
    for link in (1, 2, 6, 7):
        assert np.all(sv[:, link - 1, :] <= 1e-9), link
    for link in (3, 4, 5):
        assert np.all(sv[:, link - 1, 0] > 1e-3), link


def test_pa10_unturned_variant_is_the_bundled_one_turned_back_by_half_a_turn():
    bundled, turned = pa10_tracking.make_variant("bundled"), pa10_tracking.make_variant("unturned")
    t = np.linspace(0.0, 36.0, 37)
    np.testing.assert_allclose(
        turned.path.position(t) @ turned.to_world.T, bundled.path.position(t), atol=1e-12
    )
    points = np.random.default_rng(0).uniform(-1.2, 1.2, size=(200, 3))
    np.testing.assert_allclose(
        turned.scene.signed_distance(points @ pa10_tracking.HALF_TURN.T),
        bundled.scene.signed_distance(points),
        atol=1e-12,
    )


def test_planar_experiment_runs_its_first_seconds(tmp_path):
    code = planar_tracking.main(
        [
            "--out",
            str(tmp_path),
            "--duration",
            "1",
            "--map-step",
            "12",
            "--no-peaks",
            "--controllers",
            "none",
            "multiple",
            "preview_qp",
            "--quiet",
        ]
    )
    assert code == 0
    report = json.loads((tmp_path / "outcomes.json").read_text())
    assert [r["controller"] for r in report["outcomes"]] == ["none", "multiple", "preview_qp"]
    for row in report["outcomes"]:
        assert not row["collided"]
        assert row["max_tracking_error_m"] < 1e-3
    for name in ("S_over_time.png", "S_maps.png", "snapshots_multiple.png", "none/log.npz"):
        assert (tmp_path / name).is_file(), name


def test_the_experiments_run_every_registered_controller_and_the_elbow_scenario():
    from avoidman.control import controller_names

    assert set(planar_tracking.CONTROLLERS) == set(controller_names())
    assert set(pa10_tracking.CONTROLLERS) == set(controller_names())
    elbow = pa10_tracking.make_variant("elbow")
    assert [o.name for o in elbow.scene.objects] == ["post", "wall"]
    assert elbow.scenario_name == "pa10_elbow (elbow)"
