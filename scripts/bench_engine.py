"""Cost of the compiled engine's dependency: numba's import, cold compilation, warm start.

    python scripts/bench_engine.py

Each entry point of the compiled engine is called once in a fresh process with an empty numba
cache (``NUMBA_CACHE_DIR`` set to a new directory: a fresh machine's first call), then again in a
second process that finds the cache (every later run). Reported per entry point: CPU seconds
(``time.process_time``, which a loaded machine inflates less than wall time) and wall seconds,
in the order a program meets them; later entries reuse what earlier ones compiled (the shared
SVD pieces compile with the first). The machine's load average is printed with them.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile

CHILD = r"""
import json, sys, time
clock = time.process_time
wall = time.perf_counter
out = {}
start, start_wall = clock(), wall()
import numba  # noqa: F401
out["import numba"] = (clock() - start, wall() - start_wall)
import numpy as np
import avoidman as am
from avoidman.engine import calls
robot = am.load_robot("pa10", load_geometry=False)
scenario = am.load_scenario("planar_steps")
q = robot.random_configurations(8, seed=0)
big = robot.random_configurations(1000, seed=0)
tips = scenario.robot.tip_positions(scenario.robot.random_configurations(8, seed=0))
par = am.Parametrization(robot)
steps = [
    ("kinematics", lambda: calls.kinematics(robot, q)),
    ("first analysis", lambda: calls.analyze(robot, q, 1e-10, 1e-6)),
    ("AMSI", lambda: calls.amsi(calls.kinematics(robot, q)[1], np.ones(6), 1.0, False, 1e-10)),
    ("potential U", lambda: calls.potential(scenario.scene, tips)),
    ("Newton IK rows", lambda: par.decode(par.random_genes(8, np.random.default_rng(0)),
                                          robot.task_position(q))),
    ("planar decoding", lambda: am.OneStepGA(scenario.robot, population=4).step(
        scenario.path.position(0.0))),
    ("planar map cells", lambda: am.distribution_map(scenario.robot, scenario.path.position(0.0),
                                                     step_deg=30.0, progress=False)),
    ("threaded analysis", lambda: calls.analyze(robot, big, 1e-10, 1e-6)),
    ("threaded AMSI", lambda: calls.amsi(calls.kinematics(robot, big)[1], np.ones(6), 1.0,
                                         False, 1e-10)),
]
for name, step in steps:
    start, start_wall = clock(), wall()
    step()
    out[name] = (clock() - start, wall() - start_wall)
print(json.dumps(out))
"""


def run(cache: str) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache, AVOIDMAN_ENGINE="numba")
    done = subprocess.run(
        [sys.executable, "-c", CHILD], env=env, capture_output=True, text=True, check=True
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> int:
    with tempfile.TemporaryDirectory(prefix="avoidman-numba-cache-") as cache:
        load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
        cold = run(cache)
        warm = run(cache)
    print(f"load average at the start: {load}; {os.cpu_count()} cores")
    print("| entry point (first call) | cold: CPU s | cold: wall s | warm: CPU s | warm: wall s |")
    print("|---|---|---|---|---|")
    for name in cold:
        (c_cpu, c_wall), (w_cpu, w_wall) = cold[name], warm[name]
        print(f"| {name} | {c_cpu:.2f} | {c_wall:.2f} | {w_cpu:.2f} | {w_wall:.2f} |")
    total = [sum(v[i] for v in side.values()) for side in (cold, warm) for i in (0, 1)]
    print(f"| total | {total[0]:.2f} | {total[1]:.2f} | {total[2]:.2f} | {total[3]:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
