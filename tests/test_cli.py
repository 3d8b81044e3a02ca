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


def test_analyze_order_prints_every_stage_as_the_library_computes_it(capsys):
    import numpy as np

    import avoidman as am

    q = ["40", "80", "-110", "120", "-110", "100", "-100"]
    assert main(["analyze", "planar7", "--q", *q, "--deg", "--order", "3,4", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    stages = am.plural(
        am.load_robot("planar7", load_geometry=False), np.deg2rad([float(x) for x in q]), [3, 4]
    )
    assert [s["after"] for s in data["stages"]] == [[], [3], [3, 4]]
    for printed, stage in zip(data["stages"], stages, strict=True):
        assert [link["rank"] for link in printed["links"]] == stage.rank.tolist()
        assert [link["stoppable"] for link in printed["links"]] == stage.stoppable.tolist()
    # a task on a link of a planar arm costs the rank of its matrix: 5, then 3, then 2 left
    assert [s["redundancy"] for s in data["stages"]] == [5, 3, 2]
    assert main(["analyze", "planar7", "--q", *q, "--deg", "--order", "3", "4"]) == 0
    out = capsys.readouterr().out
    assert "stage 3 (after tasks on links 3, 4): redundancy left 2" in out
    assert "task done" in out


@pytest.mark.parametrize(
    ("order", "words"),
    [
        (["7"], ["between 1 and 6"]),
        (["3,3"], ["twice"]),
        (["x"], ["integers"]),
        ([","], ["at least one"]),
    ],
)
def test_analyze_bad_order_is_one_clear_line(order, words, capsys):
    argv = ["analyze", "planar7", "--q", "0.1", "0.2", "0.3", "0.4", "0.5", "0.6", "0.7"]
    assert main([*argv, "--order", *order]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    for word in words:
        assert word in err


def test_view_order_draws_the_stage_after_the_tasks_and_hides_the_served_links():
    import numpy as np

    import avoidman as am
    from avoidman.cli.view import stage_to_show
    from avoidman.viz.meshcat import Viewer

    robot = am.load_robot("planar7")
    q = np.deg2rad([40, 80, -110, 120, -110, 100, -100])
    assert stage_to_show(robot, q, None) is None
    stage = stage_to_show(robot, q, ["3,4"])
    assert stage.done == (3, 4)
    viewer = Viewer(robot, live=False, quiet=True)
    try:
        viewer.display(q, stage, force=True)
        for link in (3, 4):  # the served links have no ellipsoid left
            assert not viewer.node_visible(f"avoidance/link_{link}/complete")
            assert not viewer.node_visible(f"avoidance/link_{link}/partial")
        # link 5 keeps a segment (its tip turns about the held tip 4); link 2 keeps one too
        assert viewer.node_visible("avoidance/link_5/partial")
        assert viewer.node_visible("avoidance/link_2/partial")
        viewer.display(q, force=True)  # the first stage: links 3 and 4 complete again
        assert viewer.node_visible("avoidance/link_3/complete")
    finally:
        viewer.close()
