"""Time one 1-step GA generation (population 32): batched against individual by individual.

    python scripts/bench_ga.py [--runs 2000] [--loop-runs 200]

Two problems, as in the GA experiments:

- planar 4-link arm (links 100 cm), fitness ¹E in cm, EE at (100, 100) cm, closed-form IK
  (target ≤ 0.5 ms per generation);
- PA10, fitness ¹E, EE at (−0.8, −0.5, 0.6) m (the start of the published path), damped Newton IK
  on S1, S2, E1 with the GA's default budget (target ≤ 5 ms per generation).

"Batched" is ``OneStepGA.step``: one decode of the whole population (numpy over the batch), one
call of the index on the feasible configurations, then selection, crossover and mutation. The
"loop" evaluates the same generation individual by individual — ``Parametrization.decode`` of one
gene vector (with the same warm start) and ``avoidman.indices.amsi`` of one configuration, 32
times — and then breeds the same way. Both are timed after 30 warm-up generations, so the
population is in its steady state (elite converged, children near their parents); each timed
generation is a new one. Reported: the median over the runs, with the 10th–90th percentiles.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from tqdm.auto import tqdm

import avoidman as am
from avoidman.indices import amsi
from avoidman.optimize.ga import OneStepGA

UNIT = 0.01


def loop_generation(ga: OneStepGA, target: np.ndarray, kwargs: dict) -> None:
    """One generation of slot 0 with decode + fitness called per individual."""
    slot = ga._slots[0]
    par = ga.parametrization
    size = ga.population
    q = np.full((size, ga.robot.n), np.nan)
    ok = np.zeros(size, dtype=bool)
    fitness = np.zeros(size)
    for i in range(size):
        warm = slot.warm[i] if np.all(np.isfinite(slot.warm[i])) else None
        q_i, ok_i = par.decode(slot.genes[i], target, warm_start=warm)
        if ok_i:
            q[i], ok[i] = q_i, True
            fitness[i] = float(amsi(ga.robot, q_i, **kwargs))
    if ok.any():
        fitness[~ok] = min(0.0, fitness[ok].min()) - ga.unfit_margin
    slot.generation += 1
    slot.genes, slot.warm = ga._next_population(slot.rng, slot.genes, q, fitness)


def timings(function, runs: int, label: str) -> np.ndarray:
    out = np.empty(runs)
    for k in tqdm(range(runs), desc=label, unit="gen", leave=False):
        start = time.perf_counter()
        function()
        out[k] = time.perf_counter() - start
    return out * 1e3


def describe(values: np.ndarray) -> str:
    p10, p50, p90 = np.percentile(values, [10, 50, 90])
    return f"{p50:8.3f} ms  ({p10:.3f}–{p90:.3f})"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=2000, help="timed batched generations")
    parser.add_argument("--loop-runs", type=int, default=200, help="timed loop generations")
    parser.add_argument("--population", type=int, default=32)
    args = parser.parse_args(argv)

    problems = [
        (
            "planar 4-link, closed form",
            am.load_robot("planar", lengths=[1, 1, 1, 1]),
            np.array([1.0, 1.0]),
            {"length_unit": UNIT},
            0.5,
        ),
        (
            "PA10, Newton IK (S1, S2, E1)",
            am.load_robot("pa10"),
            np.array([-0.8, -0.5, 0.6]),
            {},
            5.0,
        ),
    ]
    print(f"one GA generation, population {args.population}, median (10th–90th percentile)")
    for name, robot, target, kwargs, budget in problems:
        ga = OneStepGA(
            robot, fitness="amsi", fitness_kwargs=kwargs, seed=0, population=args.population
        )
        for _ in range(30):
            ga.step(target)
        batched = timings(lambda ga=ga, target=target: ga.step(target), args.runs, "batched")
        looped = timings(
            lambda ga=ga, target=target, kwargs=kwargs: loop_generation(ga, target, kwargs),
            args.loop_runs,
            "loop",
        )
        ratio = np.median(looped) / np.median(batched)
        verdict = "within" if np.median(batched) <= budget else "OVER"
        print(f"\n  {name}: {ga.parametrization}")
        print(
            f"    batched (OneStepGA.step):      {describe(batched)}   "
            f"[{verdict} the {budget:g} ms target]"
        )
        print(f"    individual by individual loop: {describe(looped)}")
        print(f"    loop / batched:                {ratio:8.1f} x")
        print(
            f"    feasible individuals in the last generation: {ga.best().feasible}"
            f" / {args.population}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
