"""The intervals and the paired tests of the study tables: Wilson, Student t (scipy), exact
McNemar, and the paired differences of a measure with the Wilcoxon signed-rank test (scipy)."""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

#: The 97.5 % standard normal quantile (two-sided 95 % intervals).
Z95 = 1.959963984540054


def wilson(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """95 % Wilson score interval of a binomial proportion ``successes / n``.

    .. math::

        \\frac{\\hat p + z^2/2n \\pm z\\sqrt{\\hat p(1-\\hat p)/n + z^2/4n^2}}{1 + z^2/n}

    ``(0, 1)`` for ``n = 0`` (nothing is known).
    """
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    denominator = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denominator
    half = z * math.sqrt(p * (1.0 - p) / n + z * z / (4 * n * n)) / denominator
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    return (low, 1.0 if successes == n else min(1.0, centre + half))


def mean_interval(values: Iterable[float]) -> tuple[float, float, float]:
    """The mean and its 95 % Student t interval ``(mean, low, high)`` (NaN for no values)."""
    from scipy import stats

    values = np.asarray(list(values), dtype=float)
    if values.size == 0:
        return math.nan, math.nan, math.nan
    mean = float(values.mean())
    if values.size < 2:
        return mean, mean, mean
    half = float(stats.t.ppf(0.975, values.size - 1) * values.std(ddof=1) / math.sqrt(values.size))
    return mean, mean - half, mean + half


def mcnemar(only_a: int, only_b: int) -> float:
    """Exact two-sided McNemar p-value of the discordant pairs (a binomial test at 1/2).

    p = min(1, 2 P[X <= min(only_a, only_b)]), X ~ B(only_a + only_b, 1/2).
    """
    n = only_a + only_b
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, k) for k in range(min(only_a, only_b) + 1)) / 2.0**n
    return float(min(1.0, 2.0 * tail))


def paired_differences(a: Iterable[float], b: Iterable[float]) -> dict:
    """The differences ``d_k = a_k − b_k`` of a measure on the same instances (pairs where either
    value is missing or not finite are left out): their count, mean with its 95 % Student t
    interval, how many are positive, negative and zero, and the two-sided Wilcoxon signed-rank p
    of the non-zero ones (exact for fewer than 50 without ties, as scipy decides; 1 when every
    difference is zero).
    """
    from scipy import stats

    pairs = [
        (float(x), float(y))
        for x, y in zip(a, b, strict=True)
        if x is not None and y is not None and math.isfinite(x) and math.isfinite(y)
    ]
    d = np.array([x - y for x, y in pairs], dtype=float)
    mean, low, high = mean_interval(d)
    nonzero = d[d != 0.0]
    p = float(stats.wilcoxon(nonzero).pvalue) if nonzero.size else 1.0
    return {
        "n": int(d.size),
        "mean": mean,
        "ci95": [low, high],
        "a_higher": int((d > 0).sum()),
        "b_higher": int((d < 0).sum()),
        "ties": int((d == 0).sum()),
        "wilcoxon_p": p,
    }
