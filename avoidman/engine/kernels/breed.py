"""One generation's breeding of the 1-step GA, compiled: tournaments, crossover, mutation."""

from __future__ import annotations

import math

from numba import njit

#: Crossover codes (``avoidman.optimize.ga.CROSSOVERS``).
BLEND, UNIFORM, NO_CROSSOVER = 0, 1, 2

_TWO_PI = 2.0 * math.pi


@njit(cache=True, nogil=True, inline="always")
def _wrap(angle):  # pragma: no cover
    """The angle wrapped into [-π, π), as ``avoidman.optimize.planar_ik.wrap_angle``."""
    return (angle + math.pi) % _TWO_PI - math.pi


@njit(cache=True, nogil=True, inline="always")
def _normalized(gene, wraps, lower, upper):  # pragma: no cover
    """``Parametrization.normalize_genes`` of one gene: wrapped when it wraps and lies outside
    [-π, π) (in-range genes stay bit-exact), then clipped into [lower, upper]."""
    if wraps and (gene < -math.pi or gene >= math.pi):
        gene = _wrap(gene)
    return min(max(gene, lower), upper)


@njit(cache=True, nogil=True, inline="always")
def _winner(entrants, fitness):  # pragma: no cover
    """The tournament's winner: the first of its fittest entrants (``numpy.argmax``)."""
    best = entrants[0]
    for e in range(1, entrants.shape[0]):
        if fitness[entrants[e]] > fitness[best]:
            best = entrants[e]
    return best


@njit(cache=True, nogil=True)
def breed_rows(
    genes,
    q,
    fitness,
    elite,
    entrants,
    uniform,
    normal,
    wraps,
    lower,
    upper,
    crossover,
    crossover_rate,
    blend,
    mutation_rate,
    mutation_scale,
    mutation_spread,
    out_genes,
    out_warm,
):  # pragma: no cover
    r"""The next population's elite and children (``OneStepGA._next_population``, whose random
    draws are made by the caller in its order and passed in; the arithmetic is the same).

    Rows ``[0, e)`` of the outputs are the elite (``elite``: their indices, best first), rows
    ``[e, e + c)`` the c children: parent 1 and parent 2 of child r are the winners of the
    tournaments ``entrants[r]`` and ``entrants[c + r]`` (the first fittest entrant wins); with
    probability ``crossover_rate`` (``uniform[r, 0]``) the child is crossed: blend,
    :math:`g_1 + u (g_2 - g_1)` with :math:`u = (1 + 2\alpha) U - \alpha` (the difference
    wrapped for wrapping genes), or uniform, gene j from parent 2 when ``uniform[r, 1 + j]`` <
    1/2; gene j mutates when ``uniform[r, w + 1 + j]`` < ``mutation_rate``, by
    :math:`\sigma\, s^{-U} N` with σ ``mutation_scale``, s ``mutation_spread``, U
    ``uniform[r, 2w + 1 + j]`` and N ``normal[r, j]``. Every gene is then normalized. ``out_warm``
    gets each row's warm start: the elite's own q, a child's first parent's q.
    """
    count, width = normal.shape
    n_elite = elite.shape[0]
    for r in range(n_elite):
        source = elite[r]
        for j in range(width):
            out_genes[r, j] = _normalized(genes[source, j], wraps[j], lower[j], upper[j])
        out_warm[r, :] = q[source, :]
    for r in range(count):
        first = _winner(entrants[r], fitness)
        second = _winner(entrants[count + r], fitness)
        crossing = uniform[r, 0] < crossover_rate
        for j in range(width):
            child = genes[first, j]
            if crossover == BLEND:
                difference = genes[second, j] - child
                if wraps[j]:
                    difference = _wrap(difference)
                u = uniform[r, 1 + j] * (1.0 + 2.0 * blend) - blend
                if crossing:
                    child = child + u * difference
            elif crossover == UNIFORM:
                if crossing and uniform[r, 1 + j] < 0.5:
                    child = genes[second, j]
            mutate = 1.0 if uniform[r, width + 1 + j] < mutation_rate else 0.0
            scale = mutation_scale * mutation_spread ** (-uniform[r, 2 * width + 1 + j])
            child = child + mutate * scale * normal[r, j]
            out_genes[n_elite + r, j] = _normalized(child, wraps[j], lower[j], upper[j])
        out_warm[n_elite + r, :] = q[first, :]
