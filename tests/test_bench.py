"""The benchmark framework (avoidman.bench): a tiny run, the JSON records, agreement of baselines."""

from __future__ import annotations

import builtins
import json
import warnings

import numpy as np
import pytest

import avoidman as am
from avoidman.bench import Record, Settings, Timing
from avoidman.bench.__main__ import main
from avoidman.bench.analysis import ROBOTS, check_agreement
from avoidman.bench.baselines import (
    BaselineUnavailable,
    LoopGA,
    PinocchioLoop,
    RTBLoop,
    numpy_map,
    plain_avoidance,
    rtb_tip_chains,
)
from avoidman.bench.core import format_seconds, format_table, interleaved
from avoidman.bench.maps import TARGET
from avoidman.optimize.maps import distribution_map
from avoidman.scenario import load_scenario


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    path = tmp_path_factory.mktemp("bench") / "records.json"
    assert main(["--tiny", "--json", str(path)]) == 0
    return json.loads(path.read_text())


def test_tiny_run_writes_one_record_per_workload_with_the_schema(tiny_run):
    names = [r["workload"] for r in tiny_run]
    assert len(names) == len(set(names))
    for family in ("analysis pa10", "analysis planar7", "analysis panda", "AMSIP map"):
        assert any(name.startswith(family) for name in names)
    for family in ("GA generation", "multiple-preview control period", "experiment"):
        assert sum(name.startswith(family) for name in names) == 2
    for record in tiny_run:
        assert {"workload", "avoidman_s", "baselines", "ratios"} <= set(record)
        assert isinstance(record["workload"], str)
        assert record["avoidman_s"] > 0
        assert set(record["ratios"]) == set(record["baselines"])
        for name, seconds in record["baselines"].items():
            assert seconds > 0
            assert record["ratios"][name] == pytest.approx(seconds / record["avoidman_s"])


def test_tiny_run_times_every_workload_against_its_baselines(tiny_run):
    by_name = {r["workload"]: r for r in tiny_run}
    for name, record in by_name.items():
        if name.startswith("experiment"):
            assert record["baselines"] == {}
        else:
            assert record["baselines"], name
        if name.startswith("analysis"):
            assert "Pinocchio loop" in record["baselines"]
        if name.startswith("multiple-preview control period"):
            assert record["targets"] and "period" in record["targets"][0]["target"]


@pytest.mark.parametrize("name", ROBOTS)
def test_avoidman_and_the_pinocchio_loop_give_the_same_analysis(name):
    robot = am.load_robot(name, load_geometry=False)
    configurations = robot.random_configurations(8, seed=3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", am.SingularityWarning)
        loops = [PinocchioLoop(robot), PinocchioLoop(robot, stacked=True)]
        assert check_agreement(robot, configurations, loops) <= 1e-9


@pytest.mark.parametrize("name", ROBOTS)
def test_robotics_toolbox_chains_end_on_avoidmans_tips_and_agree(name):
    pytest.importorskip("roboticstoolbox")
    robot = am.load_robot(name, load_geometry=False)
    chains = rtb_tip_chains(robot)  # raises if a chain misses its tip
    assert len(chains) == robot.n
    q = robot.random_configurations(1, seed=4)[0]
    for engine in ("dh", "ets"):
        loop = RTBLoop(robot, engine)
        np.testing.assert_allclose(loop.jacobians(q), robot.jacobians(q), atol=1e-12)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", am.SingularityWarning)
        configurations = robot.random_configurations(4, seed=5)
        loops = [RTBLoop(robot, "dh"), RTBLoop(robot, "ets")]
        assert check_agreement(robot, configurations, loops) <= 1e-9


def test_robotics_toolbox_missing_makes_its_baseline_unavailable_with_a_reason(monkeypatch):
    real_import = builtins.__import__

    def no_rtb(name, *args, **kwargs):
        if name.startswith("roboticstoolbox"):
            raise ImportError("No module named 'roboticstoolbox'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_rtb)
    robot = am.load_robot("pa10", load_geometry=False)
    with pytest.raises(BaselineUnavailable, match=r"avoidman\[bench\]"):
        RTBLoop(robot)


def test_plain_avoidance_stacked_and_per_link_agree():
    jacobians = am.load_robot("panda", load_geometry=False).jacobians(np.full(7, 0.3))
    stacked, per_link = (plain_avoidance(jacobians, stacked=s) for s in (True, False))
    np.testing.assert_allclose(stacked.singular_values, per_link.singular_values, atol=1e-14)
    np.testing.assert_array_equal(stacked.rank, per_link.rank)
    np.testing.assert_allclose(stacked.volume, per_link.volume, rtol=1e-12)
    assert stacked.axes is None and stacked.rank[-1] == 0


def test_plain_avoidance_matches_analyze_including_axes_and_volumes():
    robot = am.load_robot("pa10", load_geometry=False)
    q = robot.random_configurations(1, seed=7)[0]
    ours = am.analyze(robot, q)
    plain = plain_avoidance(robot.jacobians(q), axes=True)
    np.testing.assert_allclose(plain.singular_values, ours.singular_values, atol=1e-12)
    np.testing.assert_array_equal(plain.rank, ours.rank)
    np.testing.assert_allclose(plain.volume, ours.volume, rtol=1e-9, atol=1e-15)
    for i in np.flatnonzero(ours.rank > 0):  # axes up to sign, on the non-zero semi-axes
        r = ours.rank[i]
        overlap = np.abs(np.sum(plain.axes[i][:, :r] * ours.axes[i][:, :r], axis=0))
        np.testing.assert_allclose(overlap, 1.0, atol=1e-8)


def test_numpy_map_baseline_matches_distribution_map():
    scenario = load_scenario("planar_steps")
    unit = scenario.index_kwargs["length_unit"]
    robot = scenario.robot
    ours = distribution_map(robot, TARGET, "amsi", branch="+", length_unit=unit, step_deg=10.0)
    np.testing.assert_allclose(numpy_map(robot, None, TARGET, unit, 10.0), ours.values, atol=1e-8)


def test_loop_ga_finds_feasible_shapes_on_the_planar_scenario():
    scenario = load_scenario("planar_steps")
    ga = LoopGA(
        scenario.robot,
        scene=scenario.scene,
        fitness_kwargs=scenario.index_kwargs,
        population=8,
        seed=0,
    )
    target = scenario.path.position(0.0)
    results = [ga.step(target) for _ in range(3)]
    assert results[-1].ok
    assert np.allclose(scenario.robot.task_position(results[-1].q), target, atol=1e-8)
    assert results[-1].fitness >= results[0].fitness  # the elite survives


def test_ratio_is_baseline_over_avoidman_and_the_table_shows_it():
    record = Record(
        "w (per thing)",
        Timing(np.array([1e-3, 2e-3, 3e-3])),
        {"loop": Timing(np.array([10e-3]))},
    )
    assert record.ratios == {"loop": pytest.approx(5.0)}
    record.ratio_target("loop", 10.0, "w vs loop")
    record.budget_target(1e-3, "w")
    assert [t.passed for t in record.targets] == [False, False]
    table = format_table([record])
    assert "2.00 ms" in table and "loop 10.0 ms (5.0×)" in table
    assert record.to_json()["ratios"] == {"loop": pytest.approx(5.0)}


def test_format_seconds_picks_a_readable_unit():
    assert format_seconds(0.1664) == "166 ms"
    assert format_seconds(1.23e-5) == "12.3 µs"
    assert format_seconds(2.5) == "2.50 s"
    assert format_seconds(4e-8) == "40.0 ns"


def test_interleaved_timing_alternates_and_respects_repeats():
    calls = []
    samples = interleaved(
        {
            "a": (lambda: calls.append("a"), 3, 1),
            "b": (lambda: calls.append("b"), 2, 10),
        }
    )
    assert calls == ["a", "b", "a", "b", "a"]
    assert samples["a"].size == 3 and samples["b"].size == 2


def test_settings_by_name():
    assert Settings.named("quick").name == "quick"
    assert Settings.named("full").batch == 10_000
    with pytest.raises(ValueError, match="unknown settings"):
        Settings.named("huge")
