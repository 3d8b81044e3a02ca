"""A bundled scenario as a study family: the instance is the scenario, run as simulate runs it."""

import pickle

import numpy as np
import pytest

from avoidman.cli.simulate import controller_hints
from avoidman.control import make_controller
from avoidman.errors import InputError, ScenarioError
from avoidman.scenario import load_scenario
from avoidman.sim.loop import initial_configuration, simulate
from avoidman.studies import make_family, run
from avoidman.sweep.spec import load_spec


def test_planar_steps_as_a_family_runs_as_simulate_does():
    family = make_family("scenario", scenario="planar_steps")
    instance = family.draw(0, 0)
    scenario = load_scenario("planar_steps")
    q0 = initial_configuration(
        scenario.robot, scenario.path.position(0.0), scenario.scene, scenario.index_kwargs, 0
    )
    np.testing.assert_array_equal(instance.q0, q0)
    assert instance.rate == scenario.controller["rate"] and instance.run_seed == 0
    back = pickle.loads(pickle.dumps(instance))
    np.testing.assert_array_equal(back.q0, q0)
    short = back.__class__(**{**back.__dict__, "duration": 1.0})
    summary = run(short, "multiple")
    log = simulate(
        scenario.robot,
        scenario.path,
        make_controller("multiple", controller_hints(scenario)),
        scene=scenario.scene,
        duration=1.0,
        dt=1.0 / scenario.controller["rate"],
        q0=q0,
        index_kwargs=scenario.index_kwargs,
        seed=0,
        progress=False,
    )
    assert summary["mean_S"] == log.summary()["mean_S"]
    assert summary["steps"] == log.steps


def test_unknown_scenarios_and_non_string_names_are_refused(tmp_path):
    with pytest.raises(InputError, match="scenario"):
        make_family("scenario", scenario="planar_stepz")
    with pytest.raises(InputError, match=r"none\.toml: no such file"):
        make_family("scenario", scenario=str(tmp_path / "none.toml"))
    with pytest.raises(InputError, match="must be a string"):
        make_family("scenario", scenario=3.0)
    spec = tmp_path / "s.toml"
    spec.write_text(
        '[instances]\nfamily = "scenario"\nseeds = [0]\nn = 1\n'
        'grid = { scenario = ["planar_steps", "planar_stepz"] }\n[[controllers]]\nname = "none"\n'
    )
    with pytest.raises(ScenarioError, match="planar_stepz") as info:
        load_spec(spec)
    assert info.value.key == "instances.grid.scenario"
