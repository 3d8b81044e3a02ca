"""The 1-step GA following a moving EE target on the planar 4-link arm.

    python scripts/ga_tracking.py [--seeds 10] [--map-every 15] [--out DIR]

Links of 100 cm, fitness ¹E in centimetres. The EE target moves along the straight 75 cm segment
from (100, 100) cm to (175, 100) cm in 15 s; the controller runs at 30 periods per second
(451 periods, t = 0, 1/30, …, 15 s) and the GA runs exactly one generation per period against that
period's target — no restarts, no extra generations; the population starts random at t = 0.
Seeds 0..S−1 run side by side as S population slots of one ``OneStepGA(seed=0).step_many`` call
per period (slot s is the GA seeded with s); seed 0 is the run drawn in the figure, the band shows
the spread over the seeds.

Reference at each period: the optimum of ¹E at that period's target, found as in
``ga_convergence.py`` (distribution-map peaks polished by local search). A 1° map (both branches)
is computed at every ``--map-every``-th period only (default 15, i.e. every 0.5 s: 31 maps); at
every period the reference polishes the peaks of the nearest maps before and after it together
with the previous period's reference optimum, so it follows the moving optimum continuously and
still sees a peak that overtakes it between two maps.

Writes ``tracking.png`` (fitness of the GA's best and the optimum over time, and their ratio) and
``tracking.npz`` to DIR (default ``out/ga_tracking/``); prints the median and 5th percentile of
the ratio over all periods and after the first second, and its minimum.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from ga_convergence import UNIT, polish
from tqdm.auto import tqdm

import avoidman as am
from avoidman.optimize.ga import OneStepGA
from avoidman.optimize.maps import distribution_map
from avoidman.viz.plots import new_figure, save_figure

START_CM = np.array([100.0, 100.0])
END_CM = np.array([175.0, 100.0])
DURATION = 15.0  # s
RATE = 30.0  # periods per second


def map_peaks(robot, target, count=6):
    grid = distribution_map(
        robot, target, "amsi", branch="best", step_deg=1.0, length_unit=UNIT, progress=False
    )
    return [(peak.q[: robot.n - 2], peak.branch) for peak in grid.peaks(count)]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10, help="seeds 0..S-1, run side by side")
    parser.add_argument("--population", type=int, default=32)
    parser.add_argument("--map-every", type=int, default=15, help="periods between two maps")
    parser.add_argument("--out", default="out/ga_tracking", help="output directory")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    robot = am.load_robot("planar", lengths=[1, 1, 1, 1])
    periods = round(DURATION * RATE) + 1
    times = np.arange(periods) / RATE
    targets = (START_CM + np.outer(times / DURATION, END_CM - START_CM)) * UNIT

    # the GA: one generation per period
    ga = OneStepGA(
        robot,
        fitness="amsi",
        fitness_kwargs={"length_unit": UNIT},
        seed=0,
        population=args.population,
    )
    fitness = np.empty((periods, args.seeds))
    genes = np.empty((periods, args.seeds, robot.n - 2))
    for k in tqdm(range(periods), desc="GA periods", unit="period"):
        results = ga.step_many(np.tile(targets[k], (args.seeds, 1)))
        fitness[k] = [r.fitness for r in results]
        genes[k] = [r.genes for r in results]

    # the reference optimum at every period
    mapped = np.unique(np.r_[np.arange(0, periods, args.map_every), periods - 1])
    peaks = {
        int(k): map_peaks(robot, targets[k])
        for k in tqdm(mapped, desc="reference maps", unit="map")
    }
    optimum = np.empty(periods)
    optimum_q = np.empty((periods, robot.n))
    previous = []
    for k in tqdm(range(periods), desc="reference optima", unit="period"):
        before = mapped[mapped <= k].max()
        after = mapped[mapped >= k].min()
        starts = [*peaks[int(before)], *peaks[int(after)], *previous]
        value, q, branch = polish(robot, targets[k], starts)
        optimum[k], optimum_q[k] = value, q
        previous = [(q[: robot.n - 2], branch)]
    ratio = fitness / optimum[:, None]
    settled = times >= 1.0

    figure = new_figure(8.0, 6.5)
    top, bottom = figure.subplots(2, 1, sharex=True)
    top.plot(times, optimum, color="k", lw=1.2, label="optimum of E")
    top.plot(times, fitness[:, 0], color="tab:blue", lw=1.0, label="GA best, seed 0")
    top.set_ylabel("E [cm², cm]")
    top.set_title("1-step GA tracking, EE from (100, 100) to (175, 100) cm in 15 s, 30 Hz")
    top.legend(loc="lower left")
    top.grid(alpha=0.3)
    if args.seeds > 1:
        bottom.fill_between(
            times,
            ratio.min(axis=1),
            ratio.max(axis=1),
            color="tab:blue",
            alpha=0.25,
            label=f"all {args.seeds} seeds (min–max)",
        )
    bottom.plot(times, ratio[:, 0], color="tab:blue", lw=1.0, label="seed 0")
    bottom.axhline(0.99, color="k", ls="--", lw=0.8, label="99 %")
    bottom.set_ylim(max(0.8, float(ratio.min()) - 0.01), 1.002)
    bottom.set_xlabel("time [s]")
    bottom.set_ylabel("GA best / optimum")
    bottom.legend(loc="lower right")
    bottom.grid(alpha=0.3)
    save_figure(figure, out / "tracking.png")
    np.savez(
        out / "tracking.npz",
        times=times,
        targets=targets,
        fitness=fitness,
        genes=genes,
        optimum=optimum,
        optimum_q=optimum_q,
        ratio=ratio,
    )

    print(
        f"planar 4-link arm, links 100 cm, fitness E; EE from {START_CM.tolist()} cm to "
        f"{END_CM.tolist()} cm (75 cm, reachable all along) in {DURATION:g} s"
    )
    print(
        f"  {periods} periods at {RATE:g} Hz, one GA generation each (population "
        f"{args.population}, seeds 0..{args.seeds - 1}, no restarts)"
    )
    print(
        f"  reference: 1 deg maps (both branches) at {mapped.size} periods (every "
        f"{args.map_every}), peaks + previous optimum polished by local search at every period"
    )
    print(f"  optimum of E along the path: {optimum.min():.6g} .. {optimum.max():.6g}")
    print("  ratio GA best / optimum per period (median, 5th percentile, min):")
    for who, columns in (("seed 0", slice(0, 1)), (f"all {args.seeds} seeds", slice(None))):
        for label, rows in (("all periods", slice(None)), ("after the first second", settled)):
            values = ratio[rows, columns]
            print(
                f"    {who:<13} {label:<22}: {np.median(values):.5f}  "
                f"{np.percentile(values, 5):.5f}  {values.min():.5f}"
            )
        below = np.flatnonzero((ratio[:, columns] < 0.99).any(axis=1))
        last = f", the last at {times[below[-1]]:.2f} s" if below.size else ""
        print(f"    {who:<13} periods below 99 %: {below.size} of {periods}{last}")
    print(f"\nwrote {out / 'tracking.png'} and {out / 'tracking.npz'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
