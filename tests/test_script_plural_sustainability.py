"""scripts/plural_sustainability.py: the segment prediction and the plural stopping test."""

import json
import sys
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import avoidman as am
from avoidman import nullspace as ns

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import plural_sustainability as script


def test_segments_partition_the_links_at_the_held_tips():
    assert script.segments([], 5) == [(0, 5)]
    assert script.segments([3, 1], 7) == [(0, 1), (1, 3), (3, 7)]
    assert script.segments([6], 7) == [(0, 6), (6, 7)]


@settings(max_examples=30, deadline=None)
@given(n=st.integers(3, 9), seed=st.integers(0, 2**31), data=st.data())
def test_planar_plural_ranks_are_the_first_stage_ranks_of_the_segments(n, seed, data):
    rng = np.random.default_rng(seed)
    robot = am.load_robot("planar", lengths=rng.uniform(0.2, 1.0, n).tolist(), load_geometry=False)
    q = script.configurations(robot, 20, seed, singular=0.3)
    jac = robot.jacobians(q)
    held = data.draw(st.lists(st.integers(1, n - 1), max_size=n - 1, unique=True))
    stage = ns.plural_avoidance_matrices(jac, held)[-1]
    actual, _ = script.ranks_of(stage.matrices, stage.tolerance)
    predicted, *_ = script.segment_ranks(jac, held, stage.tolerance)
    np.testing.assert_array_equal(actual, predicted)


def test_a_small_study_writes_its_table_and_finds_no_planar_segment_mismatch(tmp_path):
    out = tmp_path / "study.json"
    args = ["--orders", "4", "--configs", "20", "--arms", "planar5", "pa10"]
    assert script.main([*args, "--out", str(tmp_path), "--json", str(out), "--quiet"]) == 0
    report = json.loads(out.read_text())
    planar, pa10 = report["rows"]
    assert planar["B_equal_pct"] == 100.0
    assert planar["C_outside_band_pct"] == 0.0
    assert planar["order_independence_max_gap"] < 1e-9
    assert pa10["m"] == 3 and pa10["pairs"] > 0
    assert (tmp_path / "rates.png").is_file()
