"""scripts/plural_ellipsoids.py: the second ellipsoids after a task on a link, by geometry."""

import json
import sys
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import avoidman as am

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import plural_ellipsoids as script

ROBOT = am.load_robot("planar7", load_geometry=False)


@settings(max_examples=40, deadline=None)
@given(q=st.lists(st.floats(-3.0, 3.0), min_size=7, max_size=7), link=st.integers(1, 4))
def test_after_a_task_on_a_link_the_next_tip_can_only_turn_about_it(q, link):
    q = np.array(q)
    if min(abs(np.sin(q[1:]))) < 0.05:
        return  # near a fold or a stretch: the ranks change there
    stages = am.plural(ROBOT, q, order=[link])
    after = stages[1]
    assert after.rank[link - 1] == 0
    assert after.rank[link] == 1  # the next tip turns about the held one: a segment
    np.testing.assert_allclose(
        script.realizable_projector(after, link + 1),
        script.normal_projector(q, link + 1),
        atol=1e-8,
    )


def test_exact_degrees_give_the_printed_matrix_and_the_rounded_radians_do_not(tmp_path):
    out = tmp_path / "pe.json"
    assert script.main(["--out", str(tmp_path), "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    exact = np.array(data["exact degrees"]["projector_M4"])
    printed = np.array(data["printed radians"]["projector_M4"])
    assert np.max(np.abs(exact - script.PUBLISHED)) <= 5e-7
    assert 5e-4 < np.max(np.abs(printed - script.PUBLISHED)) < 2e-3
    assert data["exact degrees"]["first_ranks"] == [1, 2, 2, 2, 2, 1, 0]
    assert data["exact degrees"]["second_ranks"][2] == 0
    assert (tmp_path / "fig7_8_7_9.png").stat().st_size > 10_000
