"""The issue's target workloads on both engines in CPU time, one thread, side by side.

    python scripts/bench_cpu.py [--quick]

On a shared machine under load, wall-clock medians measure the scheduler as much as the code;
CPU time (``time.process_time``) of one thread is what the code costs. Here numba runs one
thread and BLAS one thread (threadpoolctl), every workload is timed call by call in alternation
between the compiled engine, the numpy engine and the plain loops of ``avoidman.bench``, and the
medians and ratios are printed with the machine's load. The threaded drivers are timed by
``python -m avoidman.bench`` (wall clock).
"""

from __future__ import annotations

import argparse
import os
import time
import warnings

import numba
import numpy as np
from threadpoolctl import threadpool_limits

import avoidman as am
from avoidman.bench import control as bench_control
from avoidman.bench.baselines import PinocchioLoop, RTBLoop
from avoidman.bench.maps import TARGET
from avoidman.cli.simulate import controller_hints, make_controller
from avoidman.engine import use_engine

clock = time.process_time


def cpu(function, *args) -> float:
    start = clock()
    function(*args)
    return clock() - start


def alternate(functions: dict, repeats: int) -> dict:
    samples = {name: [] for name in functions}
    for _ in range(repeats):
        for name, (function, per) in functions.items():
            samples[name].append(cpu(function) / per)
    return {name: float(np.median(values)) for name, values in samples.items()}


def on(engine: str, function):
    def run():
        with use_engine(engine):
            return function()

    return run


def fmt(seconds: float) -> str:
    for scale, unit in ((1.0, "s"), (1e-3, "ms"), (1e-6, "µs")):
        if seconds >= scale:
            return f"{seconds / scale:.3g} {unit}"
    return f"{seconds * 1e9:.3g} ns"


def _repeat(function, count: int):
    def run():
        for _ in range(count):
            result = function()
        return result

    return run


def analysis(rows, quick: bool):
    for name in ("pa10", "panda"):
        rows.extend(_analysis(name, quick))


def _analysis(name: str, quick: bool) -> list:
    robot = am.load_robot(name, load_geometry=False)
    batch = robot.random_configurations(10_000, seed=0)
    loop, rtb = PinocchioLoop(robot), RTBLoop(robot, "dh")
    one = loop.prepare(batch[:1])
    single = {
        "numba": (lambda: am.analyze(robot, batch[0]), 1),
        "numpy engine": (on("numpy", lambda: am.analyze(robot, batch[0])), 1),
        "Pinocchio loop": (lambda: loop.run(one), 1),
    }
    for function, _ in single.values():
        function()
    out = [(f"analysis {name}, one configuration", alternate(single, 100 if quick else 1000))]
    # the same in blocks of calls back to back, each dropping the previous result: a control
    # loop's pattern (caches warm; the calls above alternate with the others, caches cold)
    back_to_back = {
        label: (_repeat(function, count), count)
        for (label, (function, _)), count in zip(single.items(), (200, 20, 200), strict=True)
    }
    out.append(
        (
            f"analysis {name}, one configuration, calls back to back",
            alternate(back_to_back, 20 if quick else 100),
        )
    )
    sample = 200 if quick else 2000
    prepared, rtb_prepared = loop.prepare(batch[:sample]), rtb.prepare(batch[:200])
    batched = {
        "numba": (lambda: am.analyze(robot, batch), len(batch)),
        "numpy engine": (on("numpy", lambda: am.analyze(robot, batch)), len(batch)),
        "Pinocchio loop": (lambda: loop.run(prepared), sample),
        "RTB DHRobot.jacob0 loop": (lambda: rtb.run(rtb_prepared), 200),
    }
    for function, _ in batched.values():
        function()
    medians = alternate(batched, 2 if quick else 5)
    out.append((f"analysis {name}, batch of 10 000, per configuration", medians))
    return out


def map_and_ga(rows, quick: bool):
    scenario = am.load_scenario("planar_steps")
    unit = scenario.index_kwargs["length_unit"]

    def amsip_map():
        return am.distribution_map(
            scenario.robot,
            TARGET,
            "amsip",
            scene=scenario.scene,
            branch="+",
            length_unit=unit,
            progress=False,
        )

    functions = {"numba": (amsip_map, 1), "numpy engine": (on("numpy", amsip_map), 1)}
    for function, _ in functions.values():
        function()
    rows.append(("AMSIP map 360 × 360, planar_steps", alternate(functions, 2 if quick else 5)))
    for label, name in (("planar", "planar_steps"), ("PA10", "pa10_corner")):
        scenario = am.load_scenario(name)
        target = scenario.path.position(0.0)
        gas = {}
        for engine in ("numba", "numpy"):
            with use_engine(engine):
                ga = am.OneStepGA(
                    scenario.robot,
                    "amsip",
                    scene=scenario.scene,
                    population=32,
                    seed=0,
                    fitness_kwargs=scenario.index_kwargs,
                )
                for _ in range(30):
                    ga.step(target)
            gas[engine] = ga
        functions = {
            "numba": (on("numba", lambda g=gas["numba"], t=target: g.step(t)), 1),
            "numpy engine": (on("numpy", lambda g=gas["numpy"], t=target: g.step(t)), 1),
        }
        rows.append(
            (f"GA generation {label}, population 32", alternate(functions, 100 if quick else 500))
        )


def periods(rows, quick: bool):
    bench_control.time = type("CpuClock", (), {"perf_counter": staticmethod(clock)})
    for label, name in (("planar", "planar_steps"), ("PA10", "pa10_corner")):
        scenario = am.load_scenario(name)
        duration = 5.0 if quick else min(scenario.duration, 20.0)
        medians = {}
        for engine in ("numba", "numpy"):
            with use_engine(engine):
                controller = make_controller("multiple", controller_hints(scenario))
                _, _, period, _ = bench_control.timed_run(scenario, controller, duration)
            medians["numba" if engine == "numba" else "numpy engine"] = float(np.median(period))
        rows.append((f"multiple-preview period {label} (first {duration:g} s)", medians))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    warnings.simplefilter("ignore", am.SingularityWarning)
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    numba.set_num_threads(1)
    rows: list = []
    with threadpool_limits(1):
        analysis(rows, args.quick)
        map_and_ga(rows, args.quick)
        periods(rows, args.quick)
    print(f"CPU time, one thread; load average at the start {load}, {os.cpu_count()} cores\n")
    print("| workload | numba | numpy engine | baselines (ratio = baseline / numba) |")
    print("|---|---|---|---|")
    for name, medians in rows:
        ours = medians["numba"]
        others = "; ".join(
            f"{k} {fmt(v)} ({v / ours:.1f}×)" for k, v in medians.items() if k != "numba"
        )
        print(f"| {name} | {fmt(ours)} | {fmt(medians['numpy engine'])} | {others} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
