"""The study table's statistics and paired comparisons against independent computations."""

import itertools
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy import stats

from avoidman.sweep import compare
from avoidman.sweep.stats import mcnemar, mean_interval, paired_differences, wilson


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


def _signed_rank_p_by_enumeration(d: np.ndarray) -> float:
    """Two-sided exact signed-rank p by listing all 2^n sign patterns (no ties, no zeros)."""
    ranks = stats.rankdata(np.abs(d))
    observed = ranks[d > 0].sum()
    totals = np.array(
        [
            sum(r for r, s in zip(ranks, signs, strict=True) if s)
            for signs in itertools.product((False, True), repeat=d.size)
        ]
    )
    tail = min((totals <= observed).mean(), (totals >= observed).mean())
    return min(1.0, 2.0 * tail)


@settings(max_examples=60)
@given(st.lists(st.floats(-5, 5, allow_nan=False), min_size=2, max_size=9, unique=True))
def test_paired_differences_match_an_enumerated_signed_rank_test(a):
    a = np.array(a)
    b = np.zeros_like(a) + 0.123456
    assume(np.all(a != b))  # no zero difference
    d = a - b
    result = paired_differences(a, b)
    assert result["n"] == a.size
    assert result["mean"] == pytest.approx(d.mean())
    assert (result["a_higher"], result["b_higher"], result["ties"]) == (
        int((d > 0).sum()),
        int((d < 0).sum()),
        0,
    )
    if np.unique(np.abs(d)).size == d.size:  # no tied magnitudes: the exact distribution
        assert result["wilcoxon_p"] == pytest.approx(_signed_rank_p_by_enumeration(d), rel=1e-9)


def test_paired_differences_leave_out_missing_pairs_and_count_ties():
    result = paired_differences([1.0, 2.0, None, math.nan, 5.0], [1.0, 1.0, 3.0, 4.0, 4.0])
    assert result["n"] == 3 and result["ties"] == 1 and result["a_higher"] == 2
    assert result["mean"] == pytest.approx(2.0 / 3.0)
    assert paired_differences([1.0, 2.0], [1.0, 2.0])["wilcoxon_p"] == 1.0
    assert paired_differences([], [])["n"] == 0


def test_comparisons_carry_the_paired_differences_of_s_and_clearance():
    outcomes = {"multiple": [True, False, True, True], "qp": [True, True, True, True]}
    runs = _runs(outcomes)
    for r in runs:  # qp: 50 more S on every instance, 1 cm less clearance
        if r["controller"] == "qp":
            r["mean_S"] += 50.0
            r["min_non_ee_clearance_m"] -= 0.01
    rows = compare.table(runs, list(outcomes))
    pair = {(c["a"], c["b"]): c for c in compare.comparisons(runs, rows)}["qp", "multiple"]
    s = pair["differences"]["mean_S"]
    by_instance = {(r["controller"], r["index"]): r["mean_S"] for r in runs}
    expected = np.mean([by_instance["qp", i] - by_instance["multiple", i] for i in range(4)])
    assert s["mean"] == pytest.approx(expected) and s["a_higher"] == 4
    clearance = pair["differences"]["min_non_ee_clearance_m"]
    assert clearance["mean"] == pytest.approx(-0.01) and clearance["b_higher"] == 4
    line = compare.format_comparison(pair)
    assert "mean S a − b" in line and "-1.0 cm" in line and "Wilcoxon p" in line
