"""Preparing the compiled kernels in a child process while the numpy engine computes."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import avoidman as am
from avoidman import engine
from avoidman.engine import select, warmup

pytestmark = pytest.mark.skipif(not engine.numba_available(), reason="numba is not installed")


@pytest.fixture
def auto(monkeypatch):
    monkeypatch.delenv(engine.ENGINE_VARIABLE, raising=False)
    assert select._held == 0


def test_a_hold_keeps_auto_on_numpy_but_not_an_explicit_numba(auto, monkeypatch):
    select.hold_compiled(True)
    try:
        assert engine.active_engine() == "numpy"
        with engine.use_engine("numba"):
            assert engine.compiled()
        monkeypatch.setenv(engine.ENGINE_VARIABLE, "numba")
        assert engine.compiled()
    finally:
        select.hold_compiled(False)
    monkeypatch.delenv(engine.ENGINE_VARIABLE)
    assert engine.active_engine() == "numba"
    select.hold_compiled(False)  # an extra release does not go below zero
    assert select._held == 0


def test_signatures_survive_pickling_and_load_them_again():
    robot = am.load_robot("planar4", load_geometry=False)
    q = robot.random_configurations(3, seed=1)
    with engine.use_engine("numba"):
        am.analyze(robot, q)
    table = warmup.signatures()
    assert "first.analyze_rows" in table and all(table.values())
    again = pickle.loads(pickle.dumps(table))
    assert again == table
    warmup.load(again)  # already there: nothing to compile
    assert warmup.signatures() == table


def test_forced_engines_need_no_preparation(monkeypatch):
    for name in ("numpy", "numba"):
        monkeypatch.setenv(engine.ENGINE_VARIABLE, name)
        with warmup.Warmup("planar_steps", "multiple") as prepared:
            assert prepared.ready.is_set() and prepared._process is None
            assert engine.active_engine() == name
            assert prepared.report() == f"engine: {name}"


def test_numpy_computes_until_the_child_has_prepared_the_kernels(auto):
    scenario = am.load_scenario("planar_steps")
    q = scenario.robot.random_configurations(4, seed=3)
    with warmup.Warmup("planar_steps", "multiple") as prepared:
        if not prepared.ready.is_set():
            assert engine.active_engine() == "numpy"
        before = am.analyze(scenario.robot, q)
        assert prepared.ready.wait(600), prepared.error
        assert prepared.error is None and prepared.seconds > 0
        assert engine.active_engine() == "numba"
        assert "numpy for the first" in prepared.report()
        # the kernels the run uses are loaded here: no compilation left for them
        table = warmup.signatures()
        for name in ("first.analyze_rows", "first.amsi_rows", "potential.potential_rows"):
            assert table.get(name), name
        after = am.analyze(scenario.robot, q)
    np.testing.assert_array_equal(after.rank, before.rank)
    scale = before.ee_singular_values[..., :1, None]
    assert np.all(np.abs(after.singular_values - before.singular_values) <= 1e-9 * scale)
    assert engine.active_engine() == "numba" and select._held == 0


def test_a_child_that_fails_leaves_the_run_on_numpy_until_closed(auto):
    with warmup.Warmup("no_such_scenario", "multiple") as prepared:
        prepared._thread.join(600)
        assert not prepared.ready.is_set()
        assert "exited with code" in prepared.error and "no_such_scenario" in prepared.error
        assert engine.active_engine() == "numpy"
        assert "could not be prepared" in prepared.report()
    assert engine.active_engine() == "numba" and select._held == 0


def test_close_stops_a_child_still_running(auto):
    prepared = warmup.Warmup("planar_steps", "multiple")
    prepared.close()
    assert prepared._process.poll() is not None
    assert engine.active_engine() == "numba" and select._held == 0
    prepared._thread.join(60)
    assert not prepared.ready.is_set()


def test_every_kernel_module_is_one_whose_signatures_are_reported():
    """A kernel module missing from KERNEL_MODULES would compile on the run's first call."""
    from pathlib import Path

    import avoidman.engine.kernels as kernels

    modules = {p.stem for p in Path(kernels.__file__).parent.glob("*.py") if p.stem != "__init__"}
    assert set(warmup.KERNEL_MODULES) == modules
