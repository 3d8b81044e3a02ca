"""Time the control period of the local baselines beside multiple preview, in one run.

    python scripts/bench_baselines.py [--duration 20] [--out DIR]

For ``planar_steps`` and ``pa10_corner``, each controller (multiple preview, the closest
point, the QP with velocity dampers; default gains) runs ``--duration`` seconds of the
scenario from the same start shape, inside ``simulate``; a period is ``controller.command``
plus the loop's integration of the tracking law (``avoidman.bench.control.timed_run``, as the
benchmark times multiple preview). Also timed, per period, the exact link distances and the
collision test the loop runs for its log (``Scene.link_distances`` and ``Scene.collisions``,
docs/theory.md §10), on the logged shapes. Prints medians, 95th percentiles and the ratios to
multiple preview; writes ``timings.json`` to DIR (default ``out/bench_baselines/``).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from avoidman.bench.control import timed_run
from avoidman.control import make_controller
from avoidman.scenario import load_scenario
from avoidman.sim.loop import initial_configuration

SCENARIOS = ("planar_steps", "pa10_corner")
CONTROLLERS = ("multiple", "closest", "qp")


def loop_checks(scene, tips: np.ndarray) -> np.ndarray:
    """Seconds per logged shape of the loop's exact distance and collision records."""
    out = np.empty(len(tips))
    for k, shape in enumerate(tips):
        start = time.perf_counter()
        scene.link_distances(shape)
        scene.collisions(shape)
        out[k] = time.perf_counter() - start
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--out", default="out/bench_baselines")
    args = parser.parse_args(argv)
    results = {}
    for name in SCENARIOS:
        scenario = load_scenario(name)
        hints = scenario.controller
        q0 = initial_configuration(
            scenario.robot, scenario.path.position(0.0), scenario.scene, scenario.index_kwargs, 0
        )
        rows = {}
        for controller in CONTROLLERS:
            log, wall, periods, parts = timed_run(
                scenario, make_controller(controller, hints), args.duration, q0=q0
            )
            checks = loop_checks(scenario.scene, log.tips)
            rows[controller] = {
                "period_median_ms": 1e3 * float(np.median(periods)),
                "period_p95_ms": 1e3 * float(np.percentile(periods, 95)),
                "command_median_ms": 1e3 * float(np.median(parts["command"])),
                "run_wall_s": wall,
                "loop_checks_median_ms": 1e3 * float(np.median(checks)),
            }
        reference = rows["multiple"]["period_median_ms"]
        print(f"{name} ({args.duration:g} s simulated)")
        for controller, row in rows.items():
            print(
                f"  {controller:<9} period {row['period_median_ms']:6.2f} ms "
                f"(p95 {row['period_p95_ms']:6.2f}; command {row['command_median_ms']:6.2f}) "
                f"= {row['period_median_ms'] / reference:4.2f} x multiple; loop's distance and "
                f"collision records {row['loop_checks_median_ms']:.2f} ms"
            )
        results[name] = rows
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "timings.json").write_text(json.dumps(results, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
