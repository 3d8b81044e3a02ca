"""Randomized study of the controllers on N seeded random recess objects.

    python scripts/preview_study.py [--n 100] [--seed 0] [--jobs 2] [--controllers a,b,c]
                                    [--out DIR]

Evidence that the outcome of ``planar_tracking.py`` does not depend on one hand-made object.
The instances are the static recess family of :mod:`avoidman.studies.recess` (its docstring
gives the draws, the skip rules and the seeds): instance i of seed s is drawn from
``numpy.random.default_rng([s, i])``, so an instance does not depend on N.

Each kept instance runs every controller asked for (default: every registered controller but
``stoppage``, which is not a tracking method, and ``oracle``, which is ``planning`` on a static
world) from the same start shape, each through :func:`avoidman.studies.run`. A run *succeeds*
when no link segment ever meets the object and the EE stays within 1 mm of the path. The table
gives, per controller, the success rate with its 95 % Wilson interval, the collisions, the mean
over instances of the run's mean S with a 95 % t interval (a colliding run's mean is dominated
by its -40000 points, so the mean over the successful runs is in ``study.json`` too), the
median over instances of the run's smallest non-EE clearance and the mean control period; then
the paired comparisons of every controller against multiple preview and against the best
baseline (instances where exactly one of the two succeeds, exact two-sided McNemar p).

The instance checks and the independent (instance, controller) runs are spread over ``--jobs``
spawned worker processes with one BLAS thread each (:mod:`avoidman.sweep.threads`); results are
gathered in instance and controller order, so the table and ``study.json`` (apart from the
measured times) are the same for every ``--jobs``. Measured on the 2-core machine: 1.5 to 4 s
per 50 s run; N = 100 × 4 controllers took 12 minutes on 2 processes (727 s wall, 1315 s of
runs; ``--n 10``: 73 s). Writes ``study.json`` (every instance's parameters, every run's
numbers, the table and the comparisons) to DIR (default ``out/preview_study/``).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import as_completed
from pathlib import Path

from tqdm.auto import tqdm

from avoidman.control import controller_names
from avoidman.studies import Instance, make_family, run
from avoidman.studies.recess import RANGES_CM
from avoidman.sweep import compare
from avoidman.sweep.threads import process_pool, single_threaded_children

#: Registered controllers a study leaves out by default (see the module docstring).
NOT_STUDIED = ("stoppage", "oracle")


def default_controllers() -> list[str]:
    return [name for name in controller_names() if name not in NOT_STUDIED]


def controller_list(text: str) -> list[str]:
    names = [name.strip() for name in text.split(",") if name.strip()]
    unknown = [name for name in names if name not in controller_names()]
    if unknown or not names:
        raise argparse.ArgumentTypeError(
            f"unknown controller {unknown[0]!r}; choose among {', '.join(controller_names())}"
            if unknown
            else "no controller given"
        )
    return names


def report_tables(runs: list[dict], controllers) -> tuple[list[dict], list[dict]]:
    """Print the table and the paired comparisons of ``runs``; return them."""
    rows = compare.table(runs, controllers)
    print(compare.format_table(rows))
    pairs = compare.comparisons(runs, rows)
    for pair in pairs:
        print(compare.format_comparison(pair))
    return rows, pairs


def print_table(path: Path) -> int:
    """Re-print the table (and the paired comparisons) of a written ``study.json``."""
    data = json.loads(path.read_text())
    print(f"{len(data['kept'])} of {data['n']} instances kept (seed {data['seed']})")
    report_tables(data["runs"], data["controllers"])
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100, help="instances drawn (default 100)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--jobs",
        type=int,
        default=os.cpu_count() or 1,
        help="worker processes (default: the number of CPUs; at least 1)",
    )
    parser.add_argument(
        "--controllers",
        type=controller_list,
        default=None,
        help="comma-separated registered controllers (default: "
        + ",".join(default_controllers())
        + ")",
    )
    parser.add_argument("--out", default="out/preview_study", help="output directory")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--table", metavar="JSON", help="only re-print the table of a study.json")
    args = parser.parse_args(argv)
    if args.table:
        return print_table(Path(args.table))
    controllers = args.controllers or default_controllers()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    jobs = max(1, args.jobs)
    family = make_family("recess")

    drawn = {}
    finished = {}
    with single_threaded_children(), process_pool(jobs) as pool:
        futures = [pool.submit(family.draw, args.seed, i) for i in range(args.n)]
        for future in tqdm(
            as_completed(futures), total=len(futures), desc="checking", disable=args.quiet
        ):
            result = future.result()
            drawn[result.index] = result
        kept = [i for i in sorted(drawn) if isinstance(drawn[i], Instance)]
        futures = {
            pool.submit(run, drawn[i], name): (i, name) for i in kept for name in controllers
        }
        for future in tqdm(
            as_completed(futures), total=len(futures), desc="runs", unit="run", disable=args.quiet
        ):
            finished[futures[future]] = future.result()
    wall = time.perf_counter() - started
    # in instance and controller order, whatever order the runs finished in
    runs = [
        {"seed": args.seed, "index": i, "controller": name, **finished[i, name]}
        for i in kept
        for name in controllers
    ]
    skipped = {i: drawn[i].reason for i in sorted(drawn) if i not in kept}
    print(
        f"{len(kept)} of {args.n} instances kept (seed {args.seed}); {len(skipped)} skipped "
        "(not trackable from a collision-free start)"
    )
    for i, reason in skipped.items():
        print(f"  skipped {i}: {reason}")
    rows, pairs = report_tables(runs, controllers)
    cpu = sum(r["run_wall_s"] for r in runs)
    print(f"wall time {wall:.0f} s on {jobs} process(es) ({cpu:.0f} s of runs)")

    report = {
        "n": args.n,
        "seed": args.seed,
        "jobs": jobs,
        "controllers": list(controllers),
        "ranges_cm": RANGES_CM,
        "kept": kept,
        "skipped": {str(i): reason for i, reason in skipped.items()},
        "table": rows,
        "comparisons": pairs,
        "wall_time_s": wall,
        "params_cm": {str(i): drawn[i].params for i in sorted(drawn)},
        "runs": runs,
    }
    (out / "study.json").write_text(json.dumps(report, indent=1) + "\n")
    print(f"wrote {out / 'study.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
