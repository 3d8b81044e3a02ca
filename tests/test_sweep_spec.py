"""Sweep specs: expansion into tasks, stable identities, and a clear error for every bad spec."""

import pytest

from avoidman.errors import ScenarioError
from avoidman.sweep import tasks
from avoidman.sweep.spec import available_specs, load_spec

HEAD = """
[instances]
family = "recess"
seeds = [0, 1]
n = 2
"""


def write(tmp_path, text, name="spec.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_grids_and_draws_expand_into_every_setting(tmp_path):
    spec = load_spec(
        write(
            tmp_path,
            HEAD
            + """
[[controllers]]
name = "none"
[[controllers]]
name = "multiple"
params = { horizon = 4.0 }
grid = { kv = [0.3, 0.5], population = [16, 32] }
draws = { n = 3, seed = 7, ranges = { kv = [0.2, 0.8] } }
""",
        )
    )
    assert spec.name == "spec" and spec.seeds == (0, 1) and spec.indices == (0, 1)
    names = [(s.name, s.params) for s in spec.settings]
    assert names[0] == ("none", {})
    assert len(names) == 1 + 4 + 3
    assert {"horizon": 4.0, "kv": 0.5, "population": 16} in [p for _, p in names]
    drawn = [p["kv"] for _, p in names[5:]]
    assert all(0.2 <= kv <= 0.8 for kv in drawn) and len(set(drawn)) == 3
    assert spec.swept == ("param.kv", "param.population")
    draws = tasks.draw_tasks(spec)
    assert [(d["seed"], d["index"]) for d in draws] == [(0, 0), (0, 1), (1, 0), (1, 1)]
    runs = tasks.run_tasks(spec, draws[0], [0.0] * 4)
    assert len(runs) == 8 and runs[1]["params"] == {"horizon": 4.0, "kv": 0.3, "population": 16}
    # identities: stable, distinct, independent of the start shape
    ids = [tasks.task_id(tasks._identity(r)) for r in runs]
    assert len(set(ids)) == len(ids)
    again = tasks.run_tasks(load_spec(tmp_path / "spec.toml"), draws[0], [1.0] * 4)
    assert [tasks.task_id(tasks._identity(r)) for r in again] == ids
    assert load_spec(tmp_path / "spec.toml").digest == spec.digest


def test_bundled_specs_load():
    assert {"static_study", "sensitivity"} <= set(available_specs())
    study = load_spec("static_study")
    assert study.indices == tuple(range(100)) and study.seeds == (0,)
    assert [s.name for s in study.settings][:4] == ["none", "single", "multiple", "planning"]
    assert load_spec("sensitivity").seeds != (0,)
    for name in available_specs():  # every bundled spec is valid, and not on an evaluation seed
        spec = load_spec(name)
        assert spec.settings, name
        if name.endswith("_development"):
            assert 0 not in spec.seeds, name


@pytest.mark.parametrize(
    ("body", "key", "message"),
    [
        ('[[controllers]]\nname = "multiple"\nparams = { gain = 1.0 }', "params.gain", "gain"),
        (
            '[[controllers]]\nname = "multiple"\ngrid = { kv = [] }',
            "controllers[0].grid.kv",
            "non-empty",
        ),
        (
            '[[controllers]]\nname = "multiple"\ngrid = { gain = [1.0] }',
            "grid.gain",
            "no parameter",
        ),
        ('[[controllers]]\nname = "multipel"', "controllers[0].name", "unknown controller"),
        ('[[controllers]]\nname = "single"\nparams = { weights = [1.0] }', "weights", "weights"),
        ('[[controllers]]\nname = "none"\n[[controllers]]\nname = "none"', "controllers", "twice"),
        ('[runs]\nduration = -1\n[[controllers]]\nname = "none"', "runs.duration", "> 0"),
        (
            '[[controllers]]\nname = "none"\ndraws = { n = 20000, seed = 0, ranges = { step = [0, 1] } }',
            "controllers[0].draws.n",
            "at most",
        ),
        (
            '[[controllers]]\nname = "multiple"\ngrid = { kv = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, '
            "0.8, 0.9, 1.0], population = [2, 3, 4, 5, 6, 7, 8, 9, 10, 11], elite = [0, 1, 2, 3, 4, "
            "5, 6, 7, 8, 9], blend = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0], "
            "tournament = [2, 3, 4, 5, 6, 7, 8, 9, 10, 11], mutation_rate = [0.1, 0.2, 0.3, 0.4, "
            "0.5, 0.6, 0.7, 0.8, 0.9, 1.0] }",  # 10^6 settings
            "controllers[0].grid",
            "combinations",
        ),
        ('[[controllers]]\nname = "qp"\nfoo = 1', "controllers[0].foo", "unknown key"),
    ],
)
def test_bad_controller_settings_name_the_key(tmp_path, body, key, message):
    with pytest.raises(ScenarioError, match=message) as info:
        load_spec(write(tmp_path, HEAD + body))
    assert key in info.value.key
    assert str(tmp_path / "spec.toml") in str(info.value)


@pytest.mark.parametrize(
    ("instances", "key"),
    [
        ('family = "recesss"\nseeds = [0]\nn = 1', "instances.family"),
        ('family = "recess"\nseeds = []\nn = 1', "instances.seeds"),
        ('family = "recess"\nseeds = [0]', "instances"),
        ('family = "recess"\nseeds = [0]\nn = 0', "instances.n"),
        (
            'family = "recess"\nseeds = [0]\nn = 1\noptions = { speed = 1 }',
            "instances.options.speed",
        ),
        ('family = "recess"\nseeds = [0]\nn = 1\ngrid = { map_step_deg = [] }', "instances.grid"),
    ],
)
def test_bad_instances_name_the_key(tmp_path, instances, key):
    with pytest.raises(ScenarioError) as info:
        load_spec(write(tmp_path, f'[instances]\n{instances}\n[[controllers]]\nname = "none"\n'))
    assert info.value.key.startswith(key)


def test_unreadable_specs(tmp_path):
    with pytest.raises(ScenarioError, match="bundled"):
        load_spec(tmp_path / "missing.toml")
    with pytest.raises(ScenarioError, match="cannot read"):
        load_spec(write(tmp_path, "[instances\n"))
    with pytest.raises(ScenarioError, match="missing"):
        load_spec(write(tmp_path, HEAD))
