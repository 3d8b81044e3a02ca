"""Reused output arrays: a result (or any view of it) that is alive is never overwritten."""

from __future__ import annotations

import gc

import numpy as np
import pytest

import avoidman as am
from avoidman import engine
from avoidman.engine.workspace import Workspace

pytestmark = pytest.mark.skipif(not engine.numba_available(), reason="numba is not installed")


def _make():
    buffer = np.zeros(7)
    arrays = {"a": buffer[:3], "b": buffer[3:].reshape(2, 2)}
    row = arrays["b"][0]
    return (arrays, {"row": row}), (*arrays.values(), row, buffer)


def test_a_set_comes_back_only_when_nothing_refers_to_it():
    workspace = Workspace(_make, size=2)
    first = workspace.take()
    held = workspace.take()  # ``first`` is still bound: a second set
    assert held is not first
    del first
    again = workspace.take()
    assert again is workspace.sets[0]  # free again: the first set
    row = again[1]["row"]
    del again
    assert workspace.take() is not workspace.sets[0]  # a view of it is still alive
    del row
    gc.collect()
    assert workspace.take() is workspace.sets[0]
    element = workspace.sets[0][0]["a"][1:]  # a view of a view: it refers to the buffer
    assert workspace.take() is not workspace.sets[0]
    del element
    assert workspace.take() is workspace.sets[0]


def test_sets_beyond_the_size_are_made_for_one_use():
    workspace = Workspace(_make, size=1)
    kept = [workspace.take() for _ in range(3)]
    assert len({id(entry) for entry in kept}) == 3 and len(workspace.sets) == 1


def _fresh(robot, q):
    with engine.use_engine("numpy"):
        return am.analyze(robot, q)


@pytest.mark.parametrize("name", ["pa10", "planar4"])
def test_single_results_stay_as_computed_while_they_are_held(name):
    robot = am.load_robot(name, load_geometry=False)
    qs = robot.random_configurations(6, seed=4)
    with engine.use_engine("numba"):
        held = [am.analyze(robot, q) for q in qs[:3]]
        sigma = am.analyze(robot, qs[3]).singular_values  # only a view of its result survives
        for q in qs[4:]:
            am.analyze(robot, q)  # dropped at once: their arrays are reused
        later = am.analyze(robot, qs[5])
    for analysis, q in zip(held, qs[:3], strict=True):
        reference = _fresh(robot, q)
        np.testing.assert_array_equal(analysis.q, q)
        np.testing.assert_array_equal(analysis.rank, reference.rank)
        np.testing.assert_allclose(analysis.singular_values, reference.singular_values, atol=1e-9)
        np.testing.assert_allclose(analysis.tips, reference.tips, atol=1e-12)
        assert analysis.tolerance == pytest.approx(float(reference.tolerance), rel=1e-12)
    np.testing.assert_allclose(sigma, _fresh(robot, qs[3]).singular_values, atol=1e-9)
    np.testing.assert_allclose(
        later.singular_values, _fresh(robot, qs[5]).singular_values, atol=1e-9
    )
    arrays = {id(a.M.base) for a in held} | {id(sigma.base), id(later.M.base)}
    assert len(arrays) == 5  # no two live results share arrays


def test_a_dropped_result_gives_its_arrays_to_the_next_call():
    robot = am.load_robot("pa10", load_geometry=False)
    q = robot.random_configurations(2, seed=8)
    with engine.use_engine("numba"):
        first = am.analyze(robot, q[0])
        base = id(first.M.base)  # its id: a reference would keep the array in use
        del first
        second = am.analyze(robot, q[1])
    assert id(second.M.base) == base
    np.testing.assert_allclose(
        second.singular_values, _fresh(robot, q[1]).singular_values, atol=1e-9
    )


def test_the_lean_path_checks_what_the_full_one_checks():
    robot = am.load_robot("pa10", load_geometry=False)
    q = robot.random_configurations(1, seed=9)[0]
    with engine.use_engine("numba"):
        for bad in (np.r_[q[:6], np.nan], np.r_[q[:6], np.inf]):
            with pytest.raises(am.errors.InputError, match="q must be finite"):
                am.analyze(robot, bad)
        with pytest.raises(am.errors.InputError, match="rtol"):
            am.analyze(robot, q, rtol=-1.0)
        loose = am.analyze(robot, q, rtol=1e-3)
    with engine.use_engine("numpy"):
        reference = am.analyze(robot, q, rtol=1e-3)
    assert loose.rtol == 1e-3
    assert loose.tolerance == pytest.approx(float(reference.tolerance), rel=1e-12)
    np.testing.assert_array_equal(loose.rank, reference.rank)


def test_out_refills_a_single_result_whole_its_tolerance_included():
    robot = am.load_robot("pa10", load_geometry=False)
    q = robot.random_configurations(2, seed=10)
    q[1] *= 3.0  # another scale of J_n: another rank tolerance
    for name in ("numba", "numpy"):
        with engine.use_engine(name):
            first = am.analyze(robot, q[0])
            again = am.analyze(robot, q[1], out=first)
            looser = am.analyze(robot, q[1], rtol=1e-4)
        assert again is first
        reference = _fresh(robot, q[1])
        assert again.tolerance == pytest.approx(float(reference.tolerance), rel=1e-12)
        np.testing.assert_allclose(again.singular_values, reference.singular_values, atol=1e-9)
        np.testing.assert_array_equal(again.q, q[1])
        with engine.use_engine(name):
            am.analyze(robot, q[1], rtol=1e-4, out=again)
        assert again.rtol == 1e-4 and again.tolerance == pytest.approx(float(looser.tolerance))
