"""Time the demo's simulation with the live meshcat view and recording against a headless run.

    python scripts/bench_viewer.py [--duration 10] [--repeat 3] [--which planar]

Runs the simulation of ``avoidman demo`` (its scenario, controller, viewer and ``run_scenario``,
seed 0) for ``--duration`` simulated seconds in three ways, ``--repeat`` times each, interleaved:

- ``none``: no viewer at all (the headless run the others are compared with);
- ``record``: a headless viewer (``live=False``) recording at 30 fps, as ``demo --no-viewer``;
- ``live``: a live viewer (its own meshcat server on 127.0.0.1) recording at 30 fps, as ``demo``.

Reported per way: the median wall time of the simulation, its ratio to ``none``, the median and
90th percentile of one ``Viewer.display`` call, and the time of ``stop_recording`` +
``export_html`` afterwards (not part of the ratio). Running an older viewer for comparison:
``PYTHONPATH=/path/to/old/checkout python scripts/bench_viewer.py``.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from avoidman.cli.demo import DEFAULT_CONTROLLER, DEMOS
from avoidman.cli.simulate import controller_hints, make_controller, run_scenario, scenario_viewer
from avoidman.scenario import load_scenario


def run_once(which: str, mode: str, duration: float, out: Path) -> dict:
    scenario = load_scenario(DEMOS[which])
    controller = make_controller(DEFAULT_CONTROLLER, controller_hints(scenario))
    viewer = None
    calls: list[float] = []
    if mode != "none":
        viewer = scenario_viewer(scenario, live=mode == "live")
        viewer.start_recording(fps=30)
        display = viewer.display

        def timed(*args, **kwargs):
            start = time.perf_counter()
            try:
                return display(*args, **kwargs)
            finally:
                calls.append(time.perf_counter() - start)

        viewer.display = timed
    options = argparse.Namespace(duration=duration, seed=0, quiet=True)
    start = time.perf_counter()
    run_scenario(scenario, controller, options, viewer)  # what ``avoidman demo`` runs
    wall = time.perf_counter() - start
    result = {"wall": wall, "calls": calls, "finish": 0.0, "drawn": 0, "live": False}
    if viewer is not None:
        start = time.perf_counter()
        viewer.stop_recording()
        viewer.export_html(out / f"{mode}.html")
        result["finish"] = time.perf_counter() - start
        result["drawn"] = viewer.frames_drawn
        result["live"] = viewer.live
        viewer.close()
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--which", choices=sorted(DEMOS), default="planar")
    parser.add_argument("--duration", type=float, default=10.0, help="simulated seconds")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--modes", default="none,record,live")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    modes = [m.strip() for m in args.modes.split(",") if m.strip()]
    results: dict[str, list[dict]] = {m: [] for m in modes}
    with tempfile.TemporaryDirectory(prefix="bench-viewer-") as tmp:
        run_once(args.which, "none", 1.0, Path(tmp))  # warm-up: imports, robot loading
        for _ in range(args.repeat):
            for mode in modes:
                results[mode].append(run_once(args.which, mode, args.duration, Path(tmp)))
    import avoidman.viz.meshcat as mv

    print(f"viewer package: {mv.__file__}")
    print(f"{args.which} demo simulation, {args.duration:g} s simulated, {args.repeat} runs each")
    base = statistics.median(r["wall"] for r in results["none"]) if "none" in results else None
    print(
        f"{'mode':<8} {'wall s':>8} {'ratio':>7} {'display med ms':>15} {'p90 ms':>8} "
        f"{'calls':>6} {'drawn':>6} {'finish s':>9}"
    )
    for mode, runs in results.items():
        wall = statistics.median(r["wall"] for r in runs)
        ratio = f"{wall / base:.2f}" if base else "-"
        calls = np.concatenate([np.asarray(r["calls"]) for r in runs]) if runs[0]["calls"] else []
        med = f"{1e3 * np.median(calls):.3f}" if len(calls) else "-"
        p90 = f"{1e3 * np.percentile(calls, 90):.3f}" if len(calls) else "-"
        finish = statistics.median(r["finish"] for r in runs)
        drawn = int(statistics.median(r["drawn"] for r in runs))
        count = len(runs[0]["calls"])
        print(
            f"{mode:<8} {wall:>8.2f} {ratio:>7} {med:>15} {p90:>8} {count:>6} {drawn:>6} "
            f"{finish:>9.2f}"
        )
        walls = ", ".join(f"{r['wall']:.2f}" for r in runs)
        print(f"         runs: {walls}")


if __name__ == "__main__":
    main()
