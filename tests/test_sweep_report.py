"""What a finished sweep writes beside its table: summary, Markdown table, figures."""

import json
from pathlib import Path

from avoidman.sweep import compare
from avoidman.sweep.report import report
from avoidman.sweep.runner import SweepResult
from avoidman.sweep.spec import ControllerSetting, SweepSpec


def _row(index, controller, params, success):
    return {
        "seed": 1,
        "index": index,
        "controller": controller,
        "params": json.dumps(params, sort_keys=True),
        **{f"param.{k}": v for k, v in params.items()},
        "success": success,
        "collided": not success,
        "first_collision_time_s": None if success else 3.0,
        "mean_S": 1000.0 * index,
        "min_non_ee_clearance_m": 0.05,
        "median_non_ee_clearance_m": 0.2,
        "mean_period_s": 0.002,
        "error": None,
    }


def test_report_writes_the_table_and_a_figure_per_swept_parameter(tmp_path: Path):
    kvs = (0.3, 0.5)
    rows = [
        _row(i, "multiple", {"kv": kv}, i % 2 == 0 or kv == 0.3) for kv in kvs for i in range(4)
    ]
    rows += [_row(i, "qp", {"xi": 0.1}, True) for i in range(4)]
    rows.append({**_row(9, "qp", {"xi": 0.1}, True), "error": "InputError: bad", "success": None})
    spec = SweepSpec(
        name="t",
        description="",
        source="t.toml",
        family="recess",
        seeds=(1,),
        indices=tuple(range(4)),
        family_settings=({},),
        settings=tuple(ControllerSetting(r["controller"]) for r in rows[:1]),
        swept=("param.kv", "param.xi"),
    )
    instances = [{"kept": True, "seed": 1, "index": i} for i in range(4)]
    summary = report(SweepResult(spec, tmp_path, instances, rows, 0, 1.0), quiet=True)
    assert summary["errors"] == 1 and summary["runs"] == len(rows)
    table = {r["controller"]: r for r in summary["table"]}
    assert table["multiple(kv=0.3)"]["successes"] == 4
    assert table["multiple(kv=0.5)"]["successes"] == 2
    assert table["qp(xi=0.1)"]["instances"] == 4  # the error row is left out
    assert (tmp_path / "vs_kv.png").stat().st_size > 0
    assert (tmp_path / "vs_xi.png").stat().st_size > 0
    assert "| multiple(kv=0.5) | 2 / 4" in (tmp_path / "table.md").read_text()
    assert json.loads((tmp_path / "summary.json").read_text())["figures"] == [
        "vs_kv.png",
        "vs_xi.png",
    ]
    assert compare.best_baseline(summary["table"]) is None  # labelled settings are not baselines
