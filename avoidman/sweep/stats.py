"""The intervals and the paired test of the study tables: Wilson, Student t (scipy), exact
McNemar."""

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
