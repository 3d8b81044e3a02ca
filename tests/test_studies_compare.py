"""The study table's statistics and paired comparisons against independent computations."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy import stats

from avoidman.sweep import compare
from avoidman.sweep.stats import mcnemar, mean_interval, wilson


def test_wilson_interval_matches_known_values():
    low, high = wilson(8, 10)
    assert low == pytest.approx(0.4902, abs=1e-3)
    assert high == pytest.approx(0.9433, abs=1e-3)
    assert wilson(0, 20)[0] == 0.0
    assert wilson(20, 20)[1] == 1.0
    assert wilson(0, 0) == (0.0, 1.0)


@given(st.integers(0, 60), st.integers(0, 60))
def test_mcnemar_is_the_exact_two_sided_binomial_test(a, b):
    expected = 1.0 if a + b == 0 else stats.binomtest(a, a + b, 0.5).pvalue
    assert mcnemar(a, b) == pytest.approx(min(1.0, expected), rel=1e-9)


def test_mean_interval_is_the_t_interval():
    values = np.random.default_rng(0).normal(3.0, 2.0, size=17)
    mean, low, high = mean_interval(values)
    expected = stats.t.interval(0.95, 16, loc=values.mean(), scale=stats.sem(values))
    assert mean == pytest.approx(values.mean())
    assert (low, high) == pytest.approx(expected)
    assert math.isnan(mean_interval([])[0])


def _runs(outcomes: dict[str, list[bool]]) -> list[dict]:
    rows = []
    for name, successes in outcomes.items():
        for index, ok in enumerate(successes):
            rows.append(
                {
                    "seed": 0,
                    "index": index,
                    "controller": name,
                    "success": ok,
                    "collided": not ok,
                    "first_collision_time_s": None if ok else 10.0 + index,
                    "mean_S": 100.0 * index + (1000.0 if ok else 0.0),
                    "min_non_ee_clearance_m": 0.01 * (index + 1),
                    "median_non_ee_clearance_m": 0.02 * (index + 1),
                    "mean_period_s": 0.002,
                }
            )
    return rows


def test_table_counts_and_pairs_by_instance():
    outcomes = {
        "multiple": [True, False, True, False, True],
        "closest": [True, True, True, False, True],
        "qp": [True, True, False, False, False],
        "single": [False, False, True, True, True],
    }
    runs = _runs(outcomes)
    runs.append({**runs[0], "controller": "single", "index": 9, "error": "boom"})  # left out
    rows = compare.table(runs, list(outcomes))
    by = {r["controller"]: r for r in rows}
    assert by["multiple"]["successes"] == 3 and by["multiple"]["instances"] == 5
    assert by["single"]["instances"] == 5
    assert by["closest"]["median_min_non_ee_clearance_m"] == pytest.approx(0.03)
    assert by["multiple"]["success_ci95"] == pytest.approx(list(wilson(3, 5)))
    assert by["multiple"]["median_first_collision_s"] == pytest.approx(12.0)
    assert compare.best_baseline(rows) == "closest"
    pairs = {(c["a"], c["b"]): c for c in compare.comparisons(runs, rows)}
    assert set(pairs) == {
        ("closest", "multiple"),
        ("qp", "multiple"),
        ("single", "multiple"),
        ("multiple", "closest"),
        ("qp", "closest"),
        ("single", "closest"),
    }
    c = pairs["single", "multiple"]
    assert (c["a_only"], c["b_only"], c["both"], c["neither"]) == (1, 1, 2, 1)
    assert c["mcnemar_p"] == pytest.approx(1.0)
    assert pairs["closest", "multiple"]["a_only"] == 1
    text = compare.format_table(rows)
    assert "| closest | 4 / 5" in text
