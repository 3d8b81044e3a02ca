"""Convergence of the 1-step GA on the planar 4-link arm, EE fixed at (100, 100) cm.

    python scripts/ga_convergence.py [--seeds 100] [--generations 200] [--out DIR]

Links of 100 cm (``load_robot("planar", lengths=[1, 1, 1, 1])``), fitness ¹E in centimetres
(``fitness_kwargs={"length_unit": 0.01}``), population 32, elite 2, the GA's default operators.

Reference: the distribution map of ¹E over (q1, q2) at 1° with both elbow branches
(``branch="best"``); its best peaks are polished by a local compass search
(:func:`avoidman.optimize.ga.local_search`), so the reference is the true optimum rather than the
best grid cell (the grid maximum is printed beside it). For every seed s = 0..S−1 and generation
k = 1..K the GA's best fitness is divided by that reference. The S seeds run as S population slots
of one ``OneStepGA(seed=0).step_many`` call per generation (slot s draws from
``default_rng(0 + s)``, exactly the GA seeded with s), so each generation is one batched
evaluation of S × 32 individuals.

The GA decodes with the default branch +1. The optimum has a mirror image on branch −1 (reflecting
the arm about the line from the base through the target flips every joint angle and keeps every
ellipse), so both branches have the same optimum value.

Writes ``ratio.png`` (median, 5–95 % band and worst seed against k) and ``ratios.npz`` to DIR
(default ``out/ga_convergence/``); prints the reference, the generations needed to reach 99 % in
the median seed and in the 95th percentile, and the ratio quantiles at a few k.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

import avoidman as am
from avoidman.indices import amsi
from avoidman.optimize.ga import OneStepGA, local_search
from avoidman.optimize.maps import distribution_map
from avoidman.optimize.parametrization import Parametrization
from avoidman.viz.plots import new_figure, save_figure

TARGET_CM = (100.0, 100.0)
UNIT = 0.01  # metres per centimetre
LEVEL = 0.99


def reference_optimum(robot, target, step_deg=1.0, peaks=6, extra=()):
    """The best ¹E at ``target``: the best peaks of the map (both branches), polished locally.

    Args:
        robot: planar arm.
        target: (2,) metres.
        step_deg: grid step of the map.
        peaks: how many map peaks to polish.
        extra: further ``(genes, branch)`` starts to polish (e.g. the last optimum when tracking).

    Returns:
        ``(value, q, branch, grid_max)``.
    """
    grid = distribution_map(
        robot, target, "amsi", branch="best", step_deg=step_deg, length_unit=UNIT, progress=False
    )
    starts = [(peak.q[: robot.n - 2], peak.branch) for peak in grid.peaks(peaks)]
    value, q, branch = polish(robot, target, [*starts, *extra])
    return value, q, branch, float(grid.values.max())


def polish(robot, target, starts):
    """Polish ``(genes, branch)`` starts by local search; the best ``(value, q, branch)``."""
    par = Parametrization(robot, branch="best")

    def fitness(q):
        return amsi(robot, q, length_unit=UNIT)

    best = (-np.inf, None, None)
    for branch in (1, -1):
        genes = [g for g, b in starts if b == branch]
        if not genes:
            continue
        _, values, q = local_search(
            par, fitness, np.array(genes), target, branch=branch, step=np.deg2rad(1.0)
        )
        k = int(np.argmax(values))
        if values[k] > best[0]:
            best = (float(values[k]), q[k], branch)
    return best


def first_reach(ratios: np.ndarray, level: float) -> np.ndarray:
    """Per seed, the first generation (1-based) whose ratio is ≥ level (inf if never)."""
    hit = ratios >= level
    first = np.argmax(hit, axis=0).astype(float) + 1.0
    first[~hit.any(axis=0)] = np.inf
    return first


def describe_generations(value: float) -> str:
    return "not within the run" if not np.isfinite(value) else f"{value:.0f}"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=100)
    parser.add_argument("--generations", type=int, default=200)
    parser.add_argument("--population", type=int, default=32)
    parser.add_argument("--out", default="out/ga_convergence", help="output directory")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    robot = am.load_robot("planar", lengths=[1, 1, 1, 1])
    target = np.array(TARGET_CM) * UNIT
    optimum, q_opt, branch, grid_max = reference_optimum(robot, target)

    ga = OneStepGA(
        robot,
        fitness="amsi",
        fitness_kwargs={"length_unit": UNIT},
        seed=0,
        population=args.population,
    )
    targets = np.tile(target, (args.seeds, 1))
    best = np.empty((args.generations, args.seeds))
    for k in tqdm(range(args.generations), desc="generations", unit="gen"):
        best[k] = [result.fitness for result in ga.step_many(targets)]
    ratios = best / optimum

    first = first_reach(ratios, LEVEL)
    median_first = np.percentile(first, 50, method="higher")
    p95_first = np.percentile(first, 95, method="higher")

    figure = new_figure(7.5, 4.5)
    ax = figure.subplots()
    k = np.arange(1, args.generations + 1)
    ax.fill_between(
        k,
        np.percentile(ratios, 5, axis=1),
        np.percentile(ratios, 95, axis=1),
        color="tab:blue",
        alpha=0.25,
        label="5–95 % of seeds",
    )
    ax.plot(k, np.median(ratios, axis=1), color="tab:blue", label="median seed")
    ax.plot(k, ratios.min(axis=1), color="tab:red", lw=0.8, label="worst seed")
    ax.axhline(LEVEL, color="k", ls="--", lw=0.8, label="99 %")
    ax.set_xscale("log")
    ax.set_ylim(0.8, 1.005)
    ax.set_xlabel("generation k")
    ax.set_ylabel("GA best / optimum of E")
    ax.set_title(f"1-step GA, planar 4-link, EE at {TARGET_CM} cm, {args.seeds} seeds")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="lower right")
    save_figure(figure, out / "ratio.png")
    np.savez(out / "ratios.npz", ratios=ratios, optimum=optimum, grid_max=grid_max)

    print(f"planar 4-link arm, links 100 cm, EE at {TARGET_CM} cm, fitness E [cm^2 and cm]")
    print(f"  grid maximum (1 deg, both branches): {grid_max:.6g}")
    print(
        f"  optimum (best peaks polished):      {optimum:.6g}   q = ["
        + ", ".join(f"{x:.2f}" for x in np.rad2deg(q_opt))
        + f"] deg, branch {branch:+d}"
    )
    print(
        f"  GA: population {args.population}, elite {ga.elite}, {args.seeds} seeds, "
        f"{args.generations} generations"
    )
    print(f"  generations to reach {LEVEL:.0%} of the optimum:")
    print(f"    median seed:     {describe_generations(median_first)}")
    print(f"    95th percentile: {describe_generations(p95_first)}")
    for limit in (10, 50, 100, 200):
        if limit <= args.generations:
            print(
                f"    seeds at {LEVEL:.0%} within {limit:3d} generations: "
                f"{int(np.sum(first <= limit))} / {args.seeds}"
            )
    print("  ratio GA best / optimum (median, 5th percentile, worst seed):")
    for generation in (1, 2, 5, 10, 20, 50, 100, 200):
        if generation <= args.generations:
            row = ratios[generation - 1]
            print(
                f"    k = {generation:3d}: {np.median(row):.4f}  {np.percentile(row, 5):.4f}  "
                f"{row.min():.4f}"
            )
    stuck = np.flatnonzero(~np.isfinite(first))
    if stuck.size:
        print(
            f"  seeds never at {LEVEL:.0%}: {stuck.tolist()} (final ratios "
            + ", ".join(f"{ratios[-1, s]:.4f}" for s in stuck)
            + ")"
        )
    print(f"\nwrote {out / 'ratio.png'} and {out / 'ratios.npz'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
