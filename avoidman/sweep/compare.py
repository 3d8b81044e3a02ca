"""Controllers compared on the same instances: the study table and the paired McNemar tests.

A *run* here is one row of a study or sweep table: a dict with at least ``seed``, ``index``
(the instance), ``controller``, ``success``, ``collided``, ``mean_S``,
``min_non_ee_clearance_m`` and ``mean_period_s`` (the summary of
:func:`avoidman.studies.run`); rows with an ``error`` are left out. Controllers are compared
instance by instance (paired): for every controller, against multiple preview and against the
best baseline (the local method of the field with the most successes, ties broken by mean S;
docs/theory.md §11), the instances where exactly one of the two succeeds and the exact
McNemar p of those discordant pairs, and the paired differences of mean S and of the smallest
non-EE clearance (:data:`MEASURES`) with their Wilcoxon signed-rank p.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

from .stats import mcnemar, mean_interval, paired_differences, wilson

#: The field's standard local methods (docs/theory.md §11), the baselines of every comparison.
BASELINES = ("closest", "qp")
#: The controller every other is compared with first.
REFERENCE = "multiple"
#: The measures compared instance by instance beside success (row field: label).
MEASURES = {"mean_S": "mean S", "min_non_ee_clearance_m": "min non-EE clearance"}


def _key(run: dict) -> tuple:
    return (run["seed"], run["index"])


def _valid(runs: Iterable[dict], controller: str) -> dict[tuple, dict]:
    return {_key(r): r for r in runs if r["controller"] == controller and not r.get("error")}


def _median(values) -> float | None:
    values = [v for v in values if v is not None and math.isfinite(v)]
    return float(np.median(values)) if values else None


def controller_row(runs: Iterable[dict], controller: str) -> dict:
    """One controller's line of the table: success with its Wilson interval, mean S with its t
    interval (and over the successful runs), collisions, the median over runs of the run's
    smallest non-EE clearance, the mean period."""
    done = list(_valid(runs, controller).values())
    n = len(done)
    wins = sum(bool(r["success"]) for r in done)
    collided = sum(bool(r["collided"]) for r in done)
    mean, low, high = mean_interval(r["mean_S"] for r in done)
    winners = [r["mean_S"] for r in done if r["success"]]
    return {
        "controller": controller,
        "instances": n,
        "successes": wins,
        "success_rate": wins / n if n else math.nan,
        "success_ci95": list(wilson(wins, n)),
        "collided": collided,
        "off_path": sum((not r["collided"]) and not r["success"] for r in done),
        "mean_S": mean,
        "mean_S_ci95": [low, high],
        "mean_S_successful_runs": float(np.mean(winners)) if winners else None,
        "median_min_non_ee_clearance_m": _median(r["min_non_ee_clearance_m"] for r in done),
        "median_median_non_ee_clearance_m": _median(
            r.get("median_non_ee_clearance_m") for r in done
        ),
        "median_first_collision_s": _median(
            r["first_collision_time_s"] for r in done if r["collided"]
        ),
        "mean_period_s": float(np.mean([r["mean_period_s"] for r in done])) if n else None,
    }


def table(runs: Sequence[dict], controllers: Sequence[str]) -> list[dict]:
    """The table's rows, in the order of ``controllers``."""
    return [controller_row(runs, name) for name in controllers]


def paired(runs: Sequence[dict], a: str, b: str, field: str = "success") -> dict:
    """``a`` against ``b`` on the instances both ran: the discordant and concordant counts of
    ``field`` (a boolean of the row) and the exact McNemar p; under ``differences``, the paired
    differences a − b of each of :data:`MEASURES` (:func:`~avoidman.sweep.stats.paired_differences`)."""
    ra, rb = _valid(runs, a), _valid(runs, b)
    common = sorted(set(ra) & set(rb))
    ok_a = [bool(ra[k][field]) for k in common]
    ok_b = [bool(rb[k][field]) for k in common]
    only_a = sum(x and not y for x, y in zip(ok_a, ok_b, strict=True))
    only_b = sum(y and not x for x, y in zip(ok_a, ok_b, strict=True))
    return {
        "a": a,
        "b": b,
        "instances": len(common),
        "a_only": only_a,
        "b_only": only_b,
        "both": sum(x and y for x, y in zip(ok_a, ok_b, strict=True)),
        "neither": sum(not x and not y for x, y in zip(ok_a, ok_b, strict=True)),
        "mcnemar_p": mcnemar(only_a, only_b),
        "differences": {
            measure: paired_differences(
                [ra[k].get(measure) for k in common], [rb[k].get(measure) for k in common]
            )
            for measure in MEASURES
        },
    }


def best_baseline(rows: Sequence[dict]) -> str | None:
    """The baseline row with the most successes (ties: the higher mean S), or ``None``."""
    candidates = [r for r in rows if r["controller"] in BASELINES and r["instances"]]
    if not candidates:
        return None
    return max(candidates, key=lambda r: (r["successes"], r["mean_S"]))["controller"]


def comparisons(runs: Sequence[dict], rows: Sequence[dict]) -> list[dict]:
    """Every controller of ``rows`` against multiple preview and against the best baseline."""
    names = [r["controller"] for r in rows]
    references = [REFERENCE] if REFERENCE in names else []
    best = best_baseline(rows)
    if best is not None and best not in references:
        references.append(best)
    return [paired(runs, name, ref) for ref in references for name in names if name != ref]


def _cm(value: float | None) -> str:
    return "-" if value is None else f"{100 * value:.1f} cm"


def format_table(rows: Sequence[dict]) -> str:
    """The table in Markdown (success with its 95 % Wilson interval, mean S with its 95 % t
    interval, median over runs of the smallest non-EE clearance, mean period)."""
    lines = [
        "| controller | success (95 % CI) | collided | mean S (95 % CI) | "
        "median min non-EE clearance | mean period |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        n, low, high = r["instances"], *r["success_ci95"]
        m_low, m_high = r["mean_S_ci95"]
        period = "-" if r["mean_period_s"] is None else f"{1e3 * r['mean_period_s']:.2f} ms"
        lines.append(
            f"| {r['controller']} | {r['successes']} / {n} ({100 * low:.0f}–{100 * high:.0f} %) "
            f"| {r['collided']} | {r['mean_S']:.0f} ({m_low:.0f} … {m_high:.0f}) "
            f"| {_cm(r['median_min_non_ee_clearance_m'])} | {period} |"
        )
    return "\n".join(lines)


def _difference(measure: str, d: dict) -> str:
    scale, unit, digits = (100.0, " cm", 1) if measure.endswith("_m") else (1.0, "", 0)
    low, high = (scale * v for v in d["ci95"])
    return (
        f"{MEASURES[measure]} a − b {scale * d['mean']:+.{digits}f}{unit} "
        f"({low:+.{digits}f} … {high:+.{digits}f}), a higher in {d['a_higher']}, b in "
        f"{d['b_higher']}, Wilcoxon p = {d['wilcoxon_p']:.3g}"
    )


def format_comparison(c: dict) -> str:
    """One paired comparison in a line: success (McNemar), then each measure's differences."""
    line = (
        f"{c['a']} vs {c['b']} ({c['instances']} instances): {c['a']} only {c['a_only']}, "
        f"{c['b']} only {c['b_only']}, both {c['both']}, neither {c['neither']}; exact McNemar "
        f"p = {c['mcnemar_p']:.3g}"
    )
    for measure, d in c.get("differences", {}).items():
        if d["n"]:
            line += f"; {_difference(measure, d)}"
    return line
