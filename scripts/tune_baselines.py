"""Tune the two local baselines' gains on ``planar_steps`` only, by a grid, and print the table.

    python scripts/tune_baselines.py [--controllers closest qp] [--jobs 2] [--out DIR]

The gains of ``ClosestPoint`` (Maciejewski and Klein) and ``QPDamper`` (velocity dampers) are
tuned on the bundled ``planar_steps`` scenario and nowhere else (docs/theory.md §11): every grid
point runs the whole 50 s path from the same start shape (the 1-step GA run for 300 generations
at A, seed 0, as ``scripts/planar_tracking.py`` starts every controller), at the scenario's rate
and K_p. A run *succeeds* when no link segment enters the object (exact distance,
docs/theory.md §10) and the EE stays within 1 mm of the path. The chosen setting is the
successful grid point best on both measures the study compares: the smallest sum of its ranks
in mean S and in median non-EE clearance (ties: the higher mean S). Ranking by mean S alone
would pick the least avoidance that still clears ``planar_steps`` (the smallest influence
distance), by clearance alone the most; the table lists every point with its success, mean S,
minimum and median non-EE clearance and the largest tracking error.

Grids:

- closest: influence distance d0 in {0.2, 0.3, 0.4} m, escape speed v_max in {0.1, 0.2, 0.4}
  m/s, compensation "full" (Maciejewski and Klein's vector form) or "normal".
- qp: influence distance d_i in {0.2, 0.3, 0.4} m, ξ in {0.1, 0.2, 0.5} m/s, posture weight
  in {0, 0.01, 0.1}.

Both keep the tool length (the last 10 cm of the chain before the EE, not avoided) and the
other parameters at their defaults.

Runs are spread over ``--jobs`` spawned single-threaded worker processes (the pool of
``scripts/preview_study.py``). Writes ``tuning.json`` to DIR (default ``out/tune_baselines/``).
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import time
from concurrent.futures import as_completed
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

GRIDS = {
    "closest": {
        "influence_distance": (0.2, 0.3, 0.4),
        "max_speed": (0.1, 0.2, 0.4),
        "compensation": ("full", "normal"),
    },
    "qp": {
        "influence_distance": (0.2, 0.3, 0.4),
        "xi": (0.1, 0.2, 0.5),
        "posture_weight": (0.0, 0.01, 0.1),
    },
}
SUCCESS_TRACKING_M = 1e-3


def start_shape() -> np.ndarray:
    from avoidman.scenario import load_scenario
    from avoidman.sim.loop import initial_configuration

    scenario = load_scenario("planar_steps")
    return initial_configuration(
        scenario.robot, scenario.path.position(0.0), scenario.scene, scenario.index_kwargs, 0
    )


def run(job) -> dict:
    """One grid point: the whole run on planar_steps; the numbers of the table."""
    from avoidman.cli.simulate import controller_hints
    from avoidman.control import make_controller
    from avoidman.scenario import load_scenario
    from avoidman.sim.loop import simulate

    name, params, q0 = job
    scenario = load_scenario("planar_steps")
    hints = controller_hints(scenario)
    timing = {"dt": 1.0 / hints["rate"]} if "rate" in hints else {}
    if "kp" in hints:
        timing["kp"] = hints["kp"]
    log = simulate(
        scenario.robot,
        scenario.path,
        make_controller(name, hints, **params),
        scene=scenario.scene,
        q0=np.asarray(q0),
        index_kwargs=scenario.index_kwargs,
        seed=0,
        progress=False,
        scenario_name=scenario.name,
        **timing,
    )
    summary = log.summary()
    return {
        "controller": name,
        "params": params,
        "success": bool(
            not summary["collided"] and summary["max_tracking_error_m"] <= SUCCESS_TRACKING_M
        ),
        "collided": summary["collided"],
        "first_collision_time_s": summary["first_collision_time_s"],
        "mean_S": summary["mean_S"],
        "min_non_ee_clearance_m": summary["min_non_ee_clearance_m"],
        "median_non_ee_clearance_m": float(np.median(log.clearance_non_ee)),
        "max_tracking_error_m": summary["max_tracking_error_m"],
        "wall_time_s": summary["wall_time_s"],
    }


def best(rows: list[dict]) -> dict | None:
    """The successful row best on both the study's measures: the smallest sum of its ranks in
    mean S and in median non-EE clearance (ties: the higher mean S)."""
    ok = [r for r in rows if r["success"]]
    if not ok:
        return None

    def ranks(key):
        order = sorted(ok, key=lambda r: -r[key])
        return {id(r): order.index(r) for r in ok}

    by_s, by_clearance = ranks("mean_S"), ranks("median_non_ee_clearance_m")
    return min(ok, key=lambda r: (by_s[id(r)] + by_clearance[id(r)], -r["mean_S"]))


def grid_points(grid: dict) -> list[dict]:
    keys = list(grid)
    combos = itertools.product(*(grid[k] for k in keys))
    return [dict(zip(keys, values, strict=True)) for values in combos]


def run_all(jobs_list, pool, label) -> list[dict]:
    futures = {pool.submit(run, job): i for i, job in enumerate(jobs_list)}
    rows: list[dict | None] = [None] * len(jobs_list)
    for future in tqdm(as_completed(futures), total=len(futures), desc=label, unit="run"):
        rows[futures[future]] = future.result()
    return rows


def format_rows(rows: list[dict]) -> str:
    lines = []
    for r in rows:
        params = ", ".join(f"{k}={v}" for k, v in r["params"].items())
        first = "-" if r["first_collision_time_s"] is None else f"{r['first_collision_time_s']:.1f}"
        lines.append(
            f"{r['controller']:<8} {params:<62} {'yes' if r['success'] else 'no':>4} "
            f"{first:>6} {r['mean_S']:>8.0f} {100 * r['min_non_ee_clearance_m']:>7.1f} "
            f"{100 * r['median_non_ee_clearance_m']:>7.1f} {1e3 * r['max_tracking_error_m']:>7.3f}"
        )
    head = (
        f"{'ctrl':<8} {'parameters':<62} {'ok':>4} {'coll.':>6} {'mean S':>8} "
        f"{'min cm':>7} {'med cm':>7} {'err mm':>7}"
    )
    return "\n".join([head, *lines])


def main(argv=None) -> int:
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from avoidman.sweep.threads import process_pool as make_pool
    from avoidman.sweep.threads import single_threaded_children

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--controllers", nargs="+", default=list(GRIDS), choices=list(GRIDS))
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", default="out/tune_baselines")
    args = parser.parse_args(argv)
    started = time.perf_counter()
    q0 = start_shape().tolist()
    results = {}
    with single_threaded_children(), make_pool(args.jobs) as pool:
        for name in args.controllers:
            rows = run_all([(name, p, q0) for p in grid_points(GRIDS[name])], pool, name)
            chosen = best(rows)
            results[name] = {"rows": rows, "chosen": chosen}
            print(format_rows(rows))
            print(f"chosen for {name}: {chosen['params'] if chosen else 'none succeeds'}\n")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "tuning.json").write_text(json.dumps(results, indent=2) + "\n")
    print(f"{time.perf_counter() - started:.0f} s; wrote {out / 'tuning.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
