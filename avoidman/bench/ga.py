"""One 1-step GA generation (population 32, AMSIP fitness) against an individual-by-individual GA."""

from __future__ import annotations

from ..engine import use_engine
from ..indices import amsip
from ..optimize.ga import OneStepGA
from ..scenario import load_scenario
from .baselines import LoopGA
from .core import NUMPY_ENGINE, Record, Settings, Timing, compiled_engine, interleaved, on_engine

SCENARIOS = {"planar": "planar_steps", "PA10": "pa10_corner"}
POPULATION = 32
#: Generation budgets (seconds) of the targets.
BUDGETS = {"planar": 0.3e-3, "PA10": 1.0e-3}


def check_fitness(ga: OneStepGA, scenario, target) -> float:
    """Largest relative difference between the batched fitness and ``amsip`` of one q at a time."""
    q, ok, fitness, _ = ga.evaluate(ga.genes(0), target)
    worst = 0.0
    for q_i, f_i in zip(q[ok], fitness[ok], strict=True):
        single = float(amsip(scenario.robot, q_i, scenario.scene, **scenario.index_kwargs))
        worst = max(worst, abs(single - f_i) / max(1.0, abs(single)))
    if worst > 1e-9:
        raise AssertionError(f"batched GA fitness differs from amsip(q) by {worst:.3g} (relative)")
    return worst


def run(settings: Settings, log=print) -> list[Record]:
    records = []
    for label, name in SCENARIOS.items():
        scenario = load_scenario(name)
        robot, target = scenario.robot, scenario.path.position(0.0)
        options = {"scene": scenario.scene, "fitness_kwargs": scenario.index_kwargs}
        ga = OneStepGA(robot, "amsip", population=POPULATION, seed=0, **options)
        loop = LoopGA(robot, population=POPULATION, seed=0, **options)
        for _ in range(settings.ga_warmup):
            ga.step(target)
            loop.step(target)
        worst = check_fitness(ga, scenario, target)
        agreement = f"batched fitness = amsip(q) one at a time (max relative Δ {worst:.1e})"
        log(f"  GA {label}: {agreement}")
        functions = {
            "avoidman": (lambda ga=ga, t=target: ga.step(t), settings.ga_generations, 1),
            "GA evaluating one individual at a time": (
                lambda g=loop, t=target: g.step(t),
                settings.ga_loop_generations,
                1,
            ),
        }
        if compiled_engine():
            reference = OneStepGA(robot, "amsip", population=POPULATION, seed=0, **options)
            with use_engine("numpy"):
                for _ in range(settings.ga_warmup):
                    reference.step(target)
            step = on_engine("numpy", lambda g=reference, t=target: g.step(t))
            functions[NUMPY_ENGINE] = (step, settings.ga_generations, 1)
        samples = interleaved(functions)
        ours = samples.pop("avoidman")
        record = Record(
            f"GA generation {label}, population {POPULATION} (per generation)",
            Timing(ours),
            {name: Timing(values) for name, values in samples.items()},
            notes=[
                f"scenario {name}, AMSIP fitness at r_d(0), after {settings.ga_warmup} "
                f"warm-up generations; {settings.ga_generations} timed generations "
                f"(OneStepGA.step), {settings.ga_loop_generations} of the loop GA; "
                f"{ga.parametrization.method} IK",
                agreement,
            ],
        )
        record.budget_target(BUDGETS[label], f"GA generation {label}")
        records.append(record)
    return records
