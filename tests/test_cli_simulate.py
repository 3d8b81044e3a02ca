"""``avoidman simulate`` and ``avoidman demo``: outputs on disk, clear errors."""

import json

import numpy as np
import pytest

from avoidman.cli import main
from avoidman.cli.demo import DEFAULT_CONTROLLER

SUMMARY_KEYS = {
    "controller",
    "scenario",
    "duration_s",
    "steps",
    "collided",
    "first_collision_time_s",
    "collisions",
    "min_S",
    "mean_S",
    "max_tracking_error_m",
    "max_joint_speed_rad_s",
    "saturated_steps",
    "wall_time_s",
}


@pytest.mark.parametrize("controller", ["none", "multiple"])
def test_simulate_writes_summary_log_and_figures(tmp_path, controller, capsys):
    out = tmp_path / controller
    code = main(
        [
            "simulate",
            "planar_steps",
            "--controller",
            controller,
            "--out",
            str(out),
            "--duration",
            "2",
            "--quiet",
        ]
    )
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert SUMMARY_KEYS <= set(summary)
    assert summary["controller"] == controller and summary["steps"] == 61
    log = np.load(out / "log.npz")
    assert log["sv"].shape == (61, 4, 2)
    for name in ("t", "q", "S", "E", "U", "tracking_error"):
        assert log[name].shape[0] == 61
    np.testing.assert_allclose(log["S"], log["E"] + log["U"])
    for figure in ("S_over_time.png", "singular_values.png", "snapshots.png"):
        assert (out / figure).stat().st_size > 10_000
    assert '"controller"' in capsys.readouterr().out


def test_simulate_rejects_unknown_scenarios(tmp_path, capsys):
    assert main(["simulate", "nowhere", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "planar_steps" in err and "Traceback" not in err


def test_demo_without_viewer_writes_the_replay(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--no-viewer", "--out", str(out), "--duration", "1", "--quiet"]) == 0
    html = (out / "replay.html").read_text()
    assert "<script" in html and "http://" not in html.split("<script", 1)[1][:200]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"] == "planar_steps" and summary["controller"] == DEFAULT_CONTROLLER
    assert f"planar_steps, {DEFAULT_CONTROLLER}:" in capsys.readouterr().out


def test_demo_runs_the_controller_it_is_given(tmp_path, capsys):
    out = tmp_path / "demo"
    argv = ["demo", "--no-viewer", "--out", str(out), "--duration", "0.5", "--quiet"]
    assert main([*argv, "--controller", "closest"]) == 0
    assert json.loads((out / "summary.json").read_text())["controller"] == "closest"
    assert "planar_steps, closest:" in capsys.readouterr().out
    assert main([*argv, "--controller", "nosuch"]) == 2  # argparse: one line, the choices
    assert "nosuch" in capsys.readouterr().err


def test_simulate_can_record_an_html_replay(tmp_path):
    replay = tmp_path / "run.html"
    code = main(
        [
            "simulate",
            "planar_steps",
            "--controller",
            "none",
            "--out",
            str(tmp_path),
            "--duration",
            "1",
            "--quiet",
            "--export-html",
            str(replay),
        ]
    )
    assert code == 0
    assert replay.stat().st_size > 100_000
