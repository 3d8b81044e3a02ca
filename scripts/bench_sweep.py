"""The sweep engine's cost: the static study on Dask against the former process pool, and the
per-task overhead on a spec of short runs.

    python scripts/bench_sweep.py [--n 4] [--workers 2] [--short-tasks 200] [--out DIR]

1. *Study.* The first N instances of the static study (seed 0, the four published controllers
   none / single / multiple / planning), run (a) by the former pool of
   ``scripts/preview_study.py`` (``--workers`` spawned single-threaded processes of a
   ``ProcessPoolExecutor``: every draw, then every run, each a call of the same task functions
   as the sweep's) and (b) by ``avoidman sweep`` on a default ``LocalCluster`` (its start
   included), one after the other in this session. Both must give the same table (checked); the
   figure is the ratio of their wall times.
2. *Overhead.* A spec of ``--short-tasks`` runs of three control periods (0.1 s) on two
   instances, on a LocalCluster already started and on the pool: per-task overhead =
   (workers × wall − Σ time inside the tasks) / tasks, i.e. what scheduling, serialization and
   the table cost each task beyond its own work.

Prints both, with the machine's load (the 2-core machine is shared: compare the two engines
within one run of this script, not across runs), and writes ``bench_sweep.json`` to DIR
(default ``out/bench_sweep``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import tempfile
import time
from pathlib import Path

from avoidman.sweep import tasks
from avoidman.sweep.runner import MEASURED, connect, run_sweep
from avoidman.sweep.spec import ControllerSetting, load_spec
from avoidman.sweep.threads import process_pool, single_threaded_children

PUBLISHED = ("none", "single", "multiple", "planning")


def pool_sweep(spec, workers: int) -> tuple[list[dict], float, float]:
    """The spec's draws, then its runs, on the former pool: (run rows, wall, Σ in-task time)."""
    started = time.perf_counter()
    with single_threaded_children(), process_pool(workers) as pool:
        draws = list(pool.map(tasks.draw, tasks.draw_tasks(spec)))
        todo = [
            run
            for row, task in zip(draws, tasks.draw_tasks(spec), strict=True)
            if row["kept"]
            for run in tasks.run_tasks(spec, task, json.loads(row["q0"]))
        ]
        runs = list(pool.map(tasks.run, todo))
    wall = time.perf_counter() - started
    return runs, wall, sum(r["wall_s"] for r in draws) + sum(r["wall_s"] for r in runs)


def dask_sweep(spec, out: Path, workers: int, client=None) -> tuple[list[dict], float, float]:
    """The spec on a LocalCluster (started here unless ``client``): (rows, wall, Σ in-task)."""
    started = time.perf_counter()
    result = run_sweep(spec, out, workers=workers, client=client, progress=False)
    wall = time.perf_counter() - started
    inside = sum(r["wall_s"] for r in result.instances) + sum(r["wall_s"] for r in result.runs)
    return result.runs, wall, inside


def same_table(a: list[dict], b: list[dict]) -> bool:
    keys = (
        "index",
        "controller",
        "params",
        "success",
        "collided",
        "mean_S",
        "max_tracking_error_m",
    )
    return [tuple(r[k] for k in keys) for r in a] == [tuple(r[k] for k in keys) for r in b]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=4, help="study instances (default 4)")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--short-tasks", type=int, default=200)
    parser.add_argument("--out", default="out/bench_sweep")
    parser.add_argument("--skip-study", action="store_true", help="only the overhead")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    report = {"workers": args.workers, "load_before": os.getloadavg()}
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs, {args.workers} workers")

    with tempfile.TemporaryDirectory() as scratch:
        scratch = Path(scratch)
        if not args.skip_study:
            study = dataclasses.replace(
                load_spec("static_study"),
                indices=tuple(range(args.n)),
                settings=tuple(ControllerSetting(name) for name in PUBLISHED),
            )
            pool_rows, pool_wall, pool_inside = pool_sweep(study, args.workers)
            dask_rows, dask_wall, dask_inside = dask_sweep(study, scratch / "study", args.workers)
            agree = same_table(pool_rows, dask_rows)
            print(
                f"static study, N = {args.n} x {len(PUBLISHED)} controllers: pool "
                f"{pool_wall:.1f} s ({pool_inside:.1f} s in tasks), LocalCluster "
                f"{dask_wall:.1f} s ({dask_inside:.1f} s in tasks, cluster start included): "
                f"ratio {dask_wall / pool_wall:.3f}; same table: {agree}"
            )
            report["study"] = {
                "n": args.n,
                "pool_wall_s": pool_wall,
                "pool_in_tasks_s": pool_inside,
                "dask_wall_s": dask_wall,
                "dask_in_tasks_s": dask_inside,
                "ratio": dask_wall / pool_wall,
                "same_table": agree,
            }

        steps = [1e-4 * (1 + k) for k in range(max(1, args.short_tasks // 2))]
        short = dataclasses.replace(
            load_spec("static_study"),
            family_settings=({"start_generations": 20, "map_step_deg": 30.0},),
            indices=(0, 1),
            settings=tuple(ControllerSetting("none", {"step": s}) for s in steps),
            duration=0.1,
        )
        count = len(tasks.draw_tasks(short)) * (1 + len(short.settings))
        started = time.perf_counter()
        with connect(workers=args.workers) as client:
            cluster_start = time.perf_counter() - started
            _, d_wall, d_inside = dask_sweep(short, scratch / "short", args.workers, client)
        _, p_wall, p_inside = pool_sweep(short, args.workers)
        per_dask = (args.workers * d_wall - d_inside) / count
        per_pool = (args.workers * p_wall - p_inside) / count
        print(
            f"short runs, {count} tasks (2 draws, {count - 2} runs of 0.1 s): LocalCluster "
            f"{d_wall:.1f} s wall, {d_inside:.1f} s in tasks, overhead {1e3 * per_dask:.1f} ms "
            f"per task (cluster start {cluster_start:.1f} s, not included); pool {p_wall:.1f} s, "
            f"{p_inside:.1f} s in tasks, overhead {1e3 * per_pool:.1f} ms per task"
        )
        report["overhead"] = {
            "tasks": count,
            "dask_wall_s": d_wall,
            "dask_in_tasks_s": d_inside,
            "dask_overhead_per_task_s": per_dask,
            "cluster_start_s": cluster_start,
            "pool_wall_s": p_wall,
            "pool_in_tasks_s": p_inside,
            "pool_overhead_per_task_s": per_pool,
        }
    report["load_after"] = os.getloadavg()
    report["measured_columns"] = list(MEASURED)
    (out / "bench_sweep.json").write_text(json.dumps(report, indent=1) + "\n")
    print(f"load average {os.getloadavg()[0]:.1f}; wrote {out / 'bench_sweep.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
