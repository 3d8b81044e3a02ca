"""Randomized study of the preview controllers on N seeded random recess objects.

    python scripts/preview_study.py [--n 100] [--seed 0] [--jobs 2] [--out DIR]

Evidence that the outcome of ``planar_tracking.py`` does not depend on one hand-made object.
Every instance is "of the same kind" as the bundled ``planar_steps`` scenario: the same planar
4-link arm (links of 100 cm, base at the origin), the same speed (7.5 cm/s), the same control
rate (30 Hz), shells, potential values and controller settings (single preview t̃ = 10 s,
multiple preview t̃ = 5 s with weights 0.3/0.65/0.05, default gains), and a path of five straight
segments A-B-C-D-E-F that climbs into, crosses and leaves a rectangular recess in the lower edge of
an overhanging object, 5 cm below its surface (see ``avoidman/scenarios/planar_steps.toml`` for
why the object is on the upper side). Drawn per instance (uniformly, centimetres):

    y0 (height of A-B and E-F)  125 .. 155      x_A (A's abscissa)   -5 .. 30
    |AB|                         55 .. 95       depth |BC| = |DE|    55 .. 95
    width |CD|                   60 .. 95       |EF|                 55 .. 95

(the bundled scenario is y0 = 140, x_A = 10 and 75 cm everywhere). Instance i of seed s draws
from ``numpy.random.default_rng([s, i])``, so an instance does not depend on N.

An instance is *skipped* (and counted) when its path is not trackable from a collision-free
start: the path leaves the arm's reach, or the start shape (the 1-step GA run for 300
generations at A, as ``simulate`` chooses it) collides or has S <= 0, or at some time (sampled
every second) the S map (4-degree grid, both elbow branches) has no shape with S > 0.

Each kept instance runs the four controllers from the same start shape. A run *succeeds* when
no link point ever enters the object and the EE stays within 1 mm of the path. The table gives,
per controller, the success rate with its 95 % Wilson interval, the mean over instances of the
run's mean S with a 95 % t interval (a colliding run's mean is dominated by its -40000 points,
so the mean over the successful runs is shown too), and the paired comparison of multiple
against single preview (instances where exactly one of them succeeds, exact two-sided McNemar p).

The instance checks and the independent (instance, controller) runs are spread over ``--jobs``
worker processes (default ``os.cpu_count()``, at least 1) of a ``ProcessPoolExecutor`` started
with the ``spawn`` method, with BLAS / OpenMP limited to one thread per worker (the variables
``OMP_NUM_THREADS``, ``OPENBLAS_NUM_THREADS``, ``MKL_NUM_THREADS`` are set to 1 while the
workers start, and threadpoolctl, when installed, limits them again in each worker). Every run
is seeded by its instance as before and the results are gathered in instance and controller
order, not in the order the runs finish, so the table and ``study.json`` (apart from the
measured wall times) are the same for every ``--jobs``; ``--jobs 1`` runs in one such worker.
Measured on the 2-core machine: 1.5 to 4 s per 50 s run, 4 runs per instance, so N = 100
takes 12 minutes on 2 processes (727 s wall, 1315 s of runs; ``--n 10``: 73 s);
there is no cheaper faithful setting
(same paths, same rate, full runs, so that mean S covers the whole run). Writes ``study.json``
(every instance's parameters and every run's numbers, and the table) to DIR (default
``out/preview_study/``).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import stats
from tqdm.auto import tqdm

CONTROLLERS = ("none", "single", "multiple", "planning")
UNIT = 0.01  # metres per centimetre: every length below is in cm, the library works in metres
LINKS_CM = (100.0, 100.0, 100.0, 100.0)
SPEED_CM_S = 7.5
CLEARANCE_CM = 5.0
SHELL_CM = 10.0
RANGES_CM = {
    "y0": (125.0, 155.0),
    "x_a": (-5.0, 30.0),
    "ab": (55.0, 95.0),
    "depth": (55.0, 95.0),
    "width": (60.0, 95.0),
    "ef": (55.0, 95.0),
}
#: The bundled scenario's controller table (published preview settings).
HINTS = {
    "rate": 30.0,
    "single_horizon": 10.0,
    "multiple_horizon": 5.0,
    "weights": (0.3, 0.65, 0.05),
    "window": 15.0,
}
SUCCESS_TRACKING_M = 1e-3


@dataclass(frozen=True, eq=False)
class StudyInstance:
    """A random recess scenario, shaped like :class:`avoidman.scenario.Scenario`.

    Attributes:
        index, seed: where it comes from (``default_rng([seed, index])``).
        params: the drawn parameters (cm), see the module docstring.
        points_cm: (6, 2) the path corners A..F. vertices_cm: (8, 2) the object's polygon.
        robot, scene, path, duration: as in a loaded scenario (SI units).
        index_kwargs: the indices' unit (centimetres). controller: the controller hints.
    """

    index: int
    seed: int
    params: dict
    points_cm: np.ndarray
    vertices_cm: np.ndarray
    robot: object
    scene: object
    path: object
    duration: float
    index_kwargs: dict = field(default_factory=lambda: {"length_unit": UNIT})
    controller: dict = field(default_factory=lambda: dict(HINTS))

    @property
    def name(self) -> str:
        return f"recess_{self.seed}_{self.index}"

    def __repr__(self) -> str:
        shown = ", ".join(f"{k}={v:.1f}" for k, v in self.params.items())
        return f"StudyInstance({self.name}: {shown} cm, duration={self.duration:.1f} s)"


def draw_parameters(seed: int, index: int) -> dict:
    """The instance's parameters in cm, from ``default_rng([seed, index])``."""
    rng = np.random.default_rng([seed, index])
    return {key: float(rng.uniform(low, high)) for key, (low, high) in RANGES_CM.items()}


def geometry(params: dict) -> tuple[np.ndarray, np.ndarray]:
    """Path corners A..F and the object's polygon (cm) for drawn parameters.

    The object's lower edge and recess are the path offset by the clearance towards the object
    (as in ``planar_steps``): lips B' = B + (-c, c) and E' = E + (c, c), inner corners C + (-c, c)
    and D + (c, c); the ends and the top lie beyond anything the arm can touch while on the path.
    """
    c = CLEARANCE_CM
    y0, x_a = params["y0"], params["x_a"]
    a = (x_a, y0)
    b = (x_a + params["ab"], y0)
    top = y0 + params["depth"]
    cc = (b[0], top)
    d = (b[0] + params["width"], top)
    e = (d[0], y0)
    f = (e[0] + params["ef"], y0)
    points = np.array([a, b, cc, d, e, f])
    right = max(320.0, f[0] + 85.0)
    roof = top + c + 40.0
    vertices = np.array(
        [
            (-100.0, y0 + c),
            (b[0] - c, y0 + c),
            (b[0] - c, top + c),
            (d[0] + c, top + c),
            (d[0] + c, y0 + c),
            (right, y0 + c),
            (right, roof),
            (-100.0, roof),
        ]
    )
    return points, vertices


_ROBOT = None


def planar_robot():
    """The study's arm (loaded once per process)."""
    global _ROBOT
    if _ROBOT is None:
        import avoidman as am

        _ROBOT = am.load_robot("planar", lengths=[x * UNIT for x in LINKS_CM], load_geometry=False)
    return _ROBOT


def make_instance(seed: int, index: int) -> StudyInstance:
    """Instance ``index`` of the study seeded ``seed`` (reproducible, independent of N)."""
    from avoidman.scene import Polygon, PotentialShells, Scene
    from avoidman.sim.paths import Polyline

    params = draw_parameters(seed, index)
    points, vertices = geometry(params)
    scene = Scene(
        [Polygon(vertices * UNIT, name="overhang")],
        shells=PotentialShells(SHELL_CM * UNIT),
        points_per_link=10,
    )
    path = Polyline(points * UNIT, SPEED_CM_S * UNIT)
    return StudyInstance(
        index, seed, params, points, vertices, planar_robot(), scene, path, float(path.duration)
    )


def check_instance(instance: StudyInstance, gen_seed: int) -> tuple[bool, str, np.ndarray | None]:
    """Whether the path is trackable from a collision-free start: ``(ok, reason, q0)``."""
    from avoidman.indices import amsip
    from avoidman.optimize.maps import distribution_map
    from avoidman.sim.loop import initial_configuration
    from avoidman.sim.paths import path_reach_violation

    robot, scene, path = instance.robot, instance.scene, instance.path
    violation = path_reach_violation(robot, path, instance.duration)
    if violation is not None:
        return False, f"out of reach: {violation.describe(UNIT, 'cm')}", None
    try:
        q0 = initial_configuration(
            robot, path.position(0.0), scene, instance.index_kwargs, gen_seed
        )
    except ValueError as error:
        return False, f"no start shape: {error}", None
    if scene.in_collision(robot.tip_positions(q0)).any():
        return False, "the start shape collides", None
    if float(amsip(robot, q0[None], scene, **instance.index_kwargs)[0]) <= 0.0:
        return False, "the start shape has S <= 0", None
    for t in np.arange(0.0, instance.duration + 1e-9, 1.0):
        dmap = distribution_map(
            robot,
            path.position(t),
            index="amsip",
            scene=scene,
            step_deg=4.0,
            branch="best",
            length_unit=UNIT,
            progress=False,
        )
        if not np.any(dmap.reachable & (dmap.values > 0.0)):
            return False, f"no shape with S > 0 at t = {t:.0f} s", None
    return True, "ok", q0


#: Thread-count variables of the BLAS / OpenMP libraries numpy, scipy and Pinocchio may load.
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


@contextlib.contextmanager
def single_threaded_children():
    """Set the thread variables to 1 while worker processes start (restored afterwards).

    A spawned worker imports this module, hence numpy, before any initializer runs, and the BLAS
    libraries read these variables when they load: the variables must be in the environment the
    worker inherits.
    """
    saved = {name: os.environ.get(name) for name in THREAD_VARIABLES}
    os.environ.update(dict.fromkeys(THREAD_VARIABLES, "1"))
    try:
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def _init_worker() -> None:
    """Worker initializer: one BLAS / OpenMP thread (also for libraries already loaded)."""
    os.environ.update(dict.fromkeys(THREAD_VARIABLES, "1"))
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # the variables set before the worker started are enough
        return
    threadpool_limits(1)


def make_pool(jobs: int) -> ProcessPoolExecutor:
    """``jobs`` spawned single-threaded workers (use inside :func:`single_threaded_children`)."""
    return ProcessPoolExecutor(
        max(1, jobs), mp_context=multiprocessing.get_context("spawn"), initializer=_init_worker
    )


def _check_job(args):
    seed, index = args
    instance = make_instance(seed, index)
    ok, reason, q0 = check_instance(instance, seed * 100_000 + index)
    return index, ok, reason, None if q0 is None else q0.tolist()


def _run_job(args):
    from avoidman.cli.simulate import make_controller
    from avoidman.sim.loop import simulate

    seed, index, name, q0 = args
    instance = make_instance(seed, index)
    controller = make_controller(name, instance.controller)
    started = time.perf_counter()
    log = simulate(
        instance.robot,
        instance.path,
        controller,
        scene=instance.scene,
        duration=instance.duration,
        dt=1.0 / instance.controller["rate"],
        q0=np.asarray(q0),
        index_kwargs=instance.index_kwargs,
        seed=seed * 100_000 + index,
        progress=False,
        scenario_name=instance.name,
    )
    summary = log.summary()
    summary["run_wall_s"] = time.perf_counter() - started
    summary["success"] = bool(
        not summary["collided"] and summary["max_tracking_error_m"] <= SUCCESS_TRACKING_M
    )
    return index, name, summary


def wilson(successes: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """95 % Wilson score interval of a binomial proportion."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    denominator = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denominator
    half = z * math.sqrt(p * (1.0 - p) / n + z * z / (4 * n * n)) / denominator
    return (max(0.0, centre - half), min(1.0, centre + half))


def mean_interval(values) -> tuple[float, float, float]:
    """Mean and its 95 % t interval."""
    values = np.asarray(values, dtype=float)
    mean = float(values.mean())
    if values.size < 2:
        return mean, mean, mean
    half = float(stats.t.ppf(0.975, values.size - 1) * values.std(ddof=1) / math.sqrt(values.size))
    return mean, mean - half, mean + half


def mcnemar(only_a: int, only_b: int) -> float:
    """Exact two-sided McNemar p-value of the discordant pairs."""
    n = only_a + only_b
    if n == 0:
        return 1.0
    return float(min(1.0, 2.0 * stats.binom.cdf(min(only_a, only_b), n, 0.5)))


def table(results: dict, controllers) -> list[dict]:
    rows = []
    for name in controllers:
        runs = [results[i][name] for i in sorted(results) if name in results[i]]
        n = len(runs)
        wins = sum(r["success"] for r in runs)
        low, high = wilson(wins, n)
        mean, m_low, m_high = mean_interval([r["mean_S"] for r in runs]) if n else (0, 0, 0)
        collided = sum(r["collided"] for r in runs)
        free_low, free_high = wilson(n - collided, n)
        rows.append(
            {
                "controller": name,
                "instances": n,
                "successes": wins,
                "success_rate": wins / n if n else 0.0,
                "success_ci95": [low, high],
                "collided": collided,
                "collision_free_rate": (n - collided) / n if n else 0.0,
                "collision_free_ci95": [free_low, free_high],
                "max_tracking_error_m_collision_free_runs": float(
                    max(r["max_tracking_error_m"] for r in runs if not r["collided"])
                )
                if n > collided
                else None,
                "off_path": sum((not r["collided"]) and not r["success"] for r in runs),
                "mean_S": mean,
                "mean_S_ci95": [m_low, m_high],
                "mean_S_successful_runs": float(
                    np.mean([r["mean_S"] for r in runs if r["success"]])
                )
                if wins
                else None,
                "median_first_collision_s": float(
                    np.median([r["first_collision_time_s"] for r in runs if r["collided"]])
                )
                if collided
                else None,
            }
        )
    return rows


def format_rows(rows: list[dict]) -> str:
    lines = [
        f"{'controller':<10} {'n':>4} {'success':>8} {'95% CI (Wilson)':>17} {'no collision':>13} "
        f"{'95% CI (Wilson)':>17} {'off path':>9} {'mean S':>9} {'95% CI (t)':>19} "
        f"{'mean S, successes':>18}"
    ]
    for r in rows:
        lo, hi = r["success_ci95"]
        f_lo, f_hi = r["collision_free_ci95"]
        m_lo, m_hi = r["mean_S_ci95"]
        lines.append(
            f"{r['controller']:<10} {r['instances']:>4} {100 * r['success_rate']:>7.1f}% "
            f"{f'[{100 * lo:.1f}, {100 * hi:.1f}] %':>17} "
            f"{100 * r['collision_free_rate']:>12.1f}% "
            f"{f'[{100 * f_lo:.1f}, {100 * f_hi:.1f}] %':>17} {r['off_path']:>9} "
            f"{r['mean_S']:>9.0f} {f'[{m_lo:.0f}, {m_hi:.0f}]':>19} "
            + (
                f"{r['mean_S_successful_runs']:>18.0f}"
                if r["mean_S_successful_runs"] is not None
                else f"{'-':>18}"
            )
        )
    return "\n".join(lines)


def paired_counts(results: dict, kept) -> dict:
    """Multiple against single preview, instance by instance (successes)."""
    ok = {name: {i: results[i][name]["success"] for i in kept} for name in ("single", "multiple")}
    only_multiple = sum(ok["multiple"][i] and not ok["single"][i] for i in kept)
    only_single = sum(ok["single"][i] and not ok["multiple"][i] for i in kept)
    return {
        "multiple_only": only_multiple,
        "single_only": only_single,
        "both": sum(ok["single"][i] and ok["multiple"][i] for i in kept),
        "neither": sum(not ok["single"][i] and not ok["multiple"][i] for i in kept),
        "mcnemar_p": mcnemar(only_multiple, only_single),
    }


def print_paired(paired: dict) -> None:
    print(
        f"paired, multiple vs single: multiple only {paired['multiple_only']}, single only "
        f"{paired['single_only']}, both {paired['both']}, neither {paired['neither']}; exact "
        f"McNemar p = {paired['mcnemar_p']:.3g}"
    )


def print_table(path: Path) -> int:
    """Re-print the table (and the paired comparisons) of a written ``study.json``."""
    data = json.loads(path.read_text())
    kept = data["kept"]
    results = {i: data["instances"][str(i)]["runs"] for i in kept}
    print(f"{len(kept)} of {data['n']} instances kept (seed {data['seed']})")
    print(format_rows(table(results, data["controllers"])))
    if {"single", "multiple"} <= set(data["controllers"]):
        print_paired(paired_counts(results, kept))
        free = {
            i: {n: {**r, "success": not r["collided"]} for n, r in results[i].items()} for i in kept
        }
        print("collisions only:", end=" ")
        print_paired(paired_counts(free, kept))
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
    parser.add_argument("--controllers", nargs="+", choices=CONTROLLERS, default=CONTROLLERS)
    parser.add_argument("--out", default="out/preview_study", help="output directory")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--table", metavar="JSON", help="only re-print the table of a study.json")
    args = parser.parse_args(argv)
    if args.table:
        return print_table(Path(args.table))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    jobs = max(1, args.jobs)

    checks = {}
    finished = {}
    with single_threaded_children(), make_pool(jobs) as pool:
        futures = [pool.submit(_check_job, (args.seed, i)) for i in range(args.n)]
        for future in tqdm(
            as_completed(futures), total=len(futures), desc="checking", disable=args.quiet
        ):
            index, ok, reason, q0 = future.result()
            checks[index] = (ok, reason, q0)
        kept = sorted(i for i, (ok, _, _) in checks.items() if ok)
        skipped = {i: checks[i][1] for i in sorted(checks) if not checks[i][0]}
        runs = [(args.seed, i, name, checks[i][2]) for i in kept for name in args.controllers]
        futures = [pool.submit(_run_job, job) for job in runs]
        for future in tqdm(
            as_completed(futures), total=len(futures), desc="runs", unit="run", disable=args.quiet
        ):
            index, name, summary = future.result()
            finished[index, name] = summary
    wall = time.perf_counter() - started
    # in instance and controller order, whatever order the runs finished in
    results = {i: {name: finished[i, name] for name in args.controllers} for i in kept}

    rows = table(results, args.controllers)
    print(
        f"{len(kept)} of {args.n} instances kept (seed {args.seed}); {len(skipped)} skipped "
        "(not trackable from a collision-free start)"
    )
    for i, reason in skipped.items():
        print(f"  skipped {i}: {reason}")
    print(format_rows(rows))
    paired = None
    if "single" in args.controllers and "multiple" in args.controllers and kept:
        paired = paired_counts(results, kept)
        print_paired(paired)
    cpu = sum(r["run_wall_s"] for i in kept for r in results[i].values())
    print(f"wall time {wall:.0f} s on {jobs} process(es) ({cpu:.0f} s of runs)")

    report = {
        "n": args.n,
        "seed": args.seed,
        "jobs": jobs,
        "controllers": list(args.controllers),
        "ranges_cm": RANGES_CM,
        "success_tracking_m": SUCCESS_TRACKING_M,
        "kept": kept,
        "skipped": {str(i): reason for i, reason in skipped.items()},
        "table": rows,
        "paired_multiple_vs_single": paired,
        "wall_time_s": wall,
        "instances": {
            str(i): {
                "params_cm": draw_parameters(args.seed, i),
                "points_cm": geometry(draw_parameters(args.seed, i))[0].tolist(),
                "runs": results.get(i, {}),
            }
            for i in range(args.n)
        },
    }
    (out / "study.json").write_text(json.dumps(report, indent=1) + "\n")
    print(f"wrote {out / 'study.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
