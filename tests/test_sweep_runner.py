"""Sweeps on a Dask LocalCluster: one row per run, errors recorded, resumable, exact for any
number of workers, and clear errors for a foreign DIR or a silent scheduler."""

import json
import socket

import pytest

from avoidman.cli import main as cli_main
from avoidman.errors import InputError, MissingDependencyError
from avoidman.studies import make_family, run
from avoidman.sweep.runner import MEASURED, connect, run_sweep
from avoidman.sweep.spec import load_spec
from avoidman.sweep.store import read_rows, write_table

SMALL = """
[sweep]
name = "small"
[instances]
family = "recess"
seeds = [0]
n = 2
options = { start_generations = 20, map_step_deg = 30.0 }
[runs]
duration = 1.0
[[controllers]]
name = "none"
[[controllers]]
name = "multiple"
grid = { kv = [0.3, 0.6] }
[[controllers]]
name = "multiple"
params = { population = 1 }
"""


@pytest.fixture(scope="module")
def client():
    with connect(workers=2) as client:
        yield client


@pytest.fixture
def spec(tmp_path):
    path = tmp_path / "small.toml"
    path.write_text(SMALL)
    return load_spec(path)


def comparable(rows):
    return [{k: v for k, v in r.items() if k not in MEASURED} for r in rows]


def test_one_row_per_run_errors_recorded_and_a_rerun_computes_nothing(
    spec, tmp_path, client, capsys
):
    result = run_sweep(spec, tmp_path / "out", client=client, progress=False)
    assert len(result.instances) == 2 and all(r["kept"] for r in result.instances)
    assert result.submitted == 2 + 2 * 4
    assert [(r["index"], r["controller"], json.loads(r["params"])) for r in result.runs] == [
        (i, c, p)
        for i in (0, 1)
        for c, p in (
            ("none", {}),
            ("multiple", {"kv": 0.3}),
            ("multiple", {"kv": 0.6}),
            ("multiple", {"population": 1}),
        )
    ]
    failed = [r for r in result.runs if r["error"]]
    assert len(failed) == 2 and all("population" in r["error"] for r in failed)
    assert all(r["success"] is None for r in failed)
    assert all(r["avoidman_version"] and r["wall_s"] > 0 for r in result.runs)
    # the row is the run of the library on the same instance
    instance = make_family("recess", start_generations=20, map_step_deg=30.0).instance(0, 1)
    instance = instance.with_start(json.loads(result.instances[1]["q0"]))
    import dataclasses

    direct = run(dataclasses.replace(instance, duration=1.0), "multiple", {"kv": 0.6})
    row = result.runs[6]
    for key in ("mean_S", "min_non_ee_clearance_m", "max_tracking_error_m", "success"):
        assert row[key] == direct[key], key
    again = run_sweep(spec, tmp_path / "out", client=client, progress=False)
    assert again.submitted == 0
    assert comparable(again.runs) == comparable(result.runs)
    # --status reports the table without computing
    arguments = ["sweep", spec.source, "--out", str(tmp_path / "out"), "--status", "--no-figures"]
    assert cli_main(arguments) == 0
    assert "2 of 2 instances kept, 8 runs" in capsys.readouterr().out


def test_a_partial_table_is_completed_and_equals_a_one_worker_sweep(spec, tmp_path, client):
    whole = run_sweep(spec, tmp_path / "a", workers=1, progress=False)
    # an interrupted sweep: half the runs in a part, no compacted table
    out = tmp_path / "b"
    run_sweep(spec, out, client=client, progress=False)
    rows = read_rows(out, "runs", "task_id")
    (out / "runs.parquet").unlink()
    write_table(rows[::2], out / "runs" / "part-old-00000.parquet")
    resumed = run_sweep(spec, out, client=client, progress=False)
    assert resumed.submitted == len(rows) - len(rows[::2])
    assert len({r["task_id"] for r in resumed.runs}) == len(resumed.runs) == 8
    assert comparable(resumed.runs) == comparable(whole.runs)


def test_a_dir_of_another_spec_is_refused(spec, tmp_path):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "sweep.json").write_text(json.dumps({"digest": "x", "name": "other"}))
    with pytest.raises(InputError, match="another spec"):
        run_sweep(spec, tmp_path / "out", progress=False)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_scheduler_that_does_not_answer_is_a_clear_error():
    with pytest.raises(InputError, match="no Dask scheduler answers"):
        with connect(f"tcp://127.0.0.1:{free_port()}", timeout=2.0):
            pass
    with pytest.raises(InputError, match="tcp://HOST:PORT"):
        with connect("127.0.0.1:8786"):
            pass


def test_the_command_line_reports_bad_input_in_one_line(spec, tmp_path, capsys):
    code = cli_main(
        ["sweep", spec.source, "--out", str(tmp_path / "o"), "--scheduler", "localhost"]
    )
    assert code == 2
    assert "--scheduler" in capsys.readouterr().err
    bad = tmp_path / "bad.toml"
    bad.write_text(SMALL.replace("kv = [0.3, 0.6]", "gain = [1]"))
    assert cli_main(["sweep", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "takes no parameter 'gain'" in capsys.readouterr().err


@pytest.mark.parametrize("absent", ["distributed", "pyarrow"])
def test_without_the_sweep_extra_the_error_names_the_missing_package(
    absent, spec, tmp_path, capsys, monkeypatch
):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == absent else real(name, *a)
    )
    assert cli_main(["sweep", spec.source, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pip install 'avoidman[sweep]'" in err
    assert ("dask[distributed]" if absent == "distributed" else "pyarrow") in err
    assert not (tmp_path / "o").exists()  # refused before anything ran or was written
    with pytest.raises(MissingDependencyError, match=r"avoidman\[sweep\]"):
        run_sweep(spec, tmp_path / "o2")
    with pytest.raises(ImportError):  # a MissingDependencyError is an ImportError too
        run_sweep(spec, tmp_path / "o2")
