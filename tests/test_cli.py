"""The avoidman command: robots, analyze (text and JSON), clear errors."""

import json
import subprocess
import sys

import pytest

from avoidman.cli import main


def test_robots_lists_the_bundled_and_example_arms(capsys):
    assert main(["robots"]) == 0
    out = capsys.readouterr().out
    for name in ("pa10", "planar4", "planar7", "planar", "panda", "ur5"):
        assert name in out


def test_analyze_prints_every_link_and_the_assumptions(capsys):
    assert main(["analyze", "planar4", "--q", "20", "30", "40", "50", "--deg"]) == 0
    out = capsys.readouterr().out
    assert "part-non-singular assumption: holds" in out
    assert "all-non-singular assumption:  holds" in out
    assert (
        len(
            [line for line in out.splitlines() if line.strip().startswith(("1 ", "2 ", "3 ", "4 "))]
        )
        == 4
    )
    assert "end-effector position" in out


def test_analyze_json_matches_the_library(capsys):
    import numpy as np

    import avoidman as am

    assert (
        main(["analyze", "pa10", "--q", "0.1", "0.5", "0", "1.0", "0", "0.7", "0", "--json"]) == 0
    )
    data = json.loads(capsys.readouterr().out)
    result = am.analyze(am.load_robot("pa10", load_geometry=False), [0.1, 0.5, 0, 1.0, 0, 0.7, 0])
    assert [link["rank"] for link in data["links"]] == result.rank.tolist()
    np.testing.assert_allclose(data["links"][2]["singular_values"], result.singular_values[2, :2])
    np.testing.assert_allclose(data["ee_position"], result.ee_position)
    assert data["part_non_singular"] is False


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["analyze", "pa10", "--q", "1", "2"], ["shape (7,)"]),
        (["analyze", "nothing", "--q", "1"], ["unknown robot", "pa10"]),
        (["analyze", "planar:1,x", "--q", "1"], ["numbers"]),
        (["analyze", "pa10", "--task", "abc", "--q", "1"], ["unknown task"]),
    ],
)
def test_bad_input_is_one_clear_line(argv, words, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    for word in words:
        assert word in err


def test_console_script_runs():
    out = subprocess.run(
        [sys.executable, "-m", "avoidman", "analyze", "planar7", "--q", *["0.3"] * 7],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert "planar7" in out
