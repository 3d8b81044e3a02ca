"""A 1-hour simulated planar run recorded for a replay: peak memory and replay size.

    nice python scripts/bench_recording.py [--hours 1] [--budget 3600] [--controller none]

The demo's planar scenario (``planar_steps``, seed 0) on a path that goes
along the scenario's path and back, again and again, for ``--hours`` of simulated time, so that
the arm moves all along; a headless viewer records it at 30 fps (as ``avoidman demo
--no-viewer``), with the frame budget ``--budget``. The controller is ``--controller``: ``none``
by default, for time (the GA of ``multiple`` takes most of a step; the recording does not depend
on it, except for the ghost arms it adds, 12 nodes on the planar arm). Printed: wall time, the process's peak
resident memory (sampled every 0.2 s), the frames kept and their rate, the replay's size, and
the same for a run of a tenth of the duration, side by side (memory and replay should not grow
ten times).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import threading
import time
import warnings
from pathlib import Path

import numpy as np

from avoidman.cli.simulate import controller_hints, make_controller, scenario_viewer
from avoidman.scenario import load_scenario
from avoidman.sim.loop import simulate
from avoidman.sim.paths import FunctionPath


def rss_mb() -> float:
    """The resident memory of this process (MB), from /proc/self/status."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


class PeakMemory:
    """Samples the resident memory in a thread; ``peak`` in MB."""

    def __init__(self, period: float = 0.2) -> None:
        self.peak = rss_mb()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, args=(period,), daemon=True)

    def _run(self, period: float) -> None:
        while not self._stop.wait(period):
            self.peak = max(self.peak, rss_mb())

    def __enter__(self) -> PeakMemory:
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join()
        self.peak = max(self.peak, rss_mb())


def back_and_forth(path, duration: float) -> FunctionPath:
    """The path, then back along it, again and again for ``duration`` seconds."""
    period = float(path.duration)

    def phase(t):
        t = np.asarray(t, dtype=float) % (2 * period)
        return np.where(t <= period, t, 2 * period - t), np.where(t <= period, 1.0, -1.0)

    def position(t):
        s, _ = phase(t)
        return path.position(s)

    def velocity(t):
        s, sign = phase(t)
        return path.velocity(s) * sign[:, None]

    return FunctionPath(position, velocity, duration, name="back-and-forth")


def run(seconds: float, budget: int, out: Path, controller_name: str) -> dict:
    scenario = load_scenario("planar_steps")
    controller = make_controller(controller_name, controller_hints(scenario))
    path = back_and_forth(scenario.path, seconds)
    viewer = scenario_viewer(scenario, live=False)
    viewer.start_recording(fps=30, budget=budget)
    start = time.perf_counter()
    with PeakMemory() as memory:
        log = simulate(
            scenario.robot,
            path,
            controller,
            scene=scenario.scene,
            duration=seconds,
            index_kwargs=scenario.index_kwargs,
            seed=0,
            viewer=viewer,
            progress=True,
            scenario_name=scenario.name,
        )
        recording = viewer.recording
        kept, fps = recording.last_frame + 1, recording.fps
        replay = viewer.export_html(out / f"replay_{seconds:g}s.html")
    wall = time.perf_counter() - start
    viewer.close()
    return {
        "seconds": seconds,
        "steps": len(log.t),
        "wall": wall,
        "peak_mb": memory.peak,
        "kept": kept,
        "fps": fps,
        "replay_mb": replay.stat().st_size / 1e6,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hours", type=float, default=1.0)
    parser.add_argument("--budget", type=int, default=3600, help="frames kept at most")
    parser.add_argument("--out", type=Path, default=None, help="where the replays go")
    parser.add_argument("--controller", default="none", help="none (default) or multiple")
    parser.add_argument("--single", type=float, default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    if args.single is not None:  # one run in this process: its own peak memory
        print(json.dumps(run(args.single, args.budget, args.out, args.controller)))
        return
    with tempfile.TemporaryDirectory(prefix="bench-recording-") as tmp:
        out = args.out or Path(tmp)
        out.mkdir(parents=True, exist_ok=True)
        rows = []
        for seconds in (3600 * args.hours / 10, 3600 * args.hours):
            command = [sys.executable, __file__, "--single", str(seconds)]
            command += ["--budget", str(args.budget), "--out", str(out)]
            command += ["--controller", args.controller]
            done = subprocess.run(command, stdout=subprocess.PIPE, text=True, check=True)
            rows.append(json.loads(done.stdout.strip().splitlines()[-1]))
    print(
        f"planar_steps back and forth, controller {args.controller}, recorded at 30 fps, "
        f"budget {args.budget}"
    )
    print("each run in a process of its own; peak = resident memory, sampled every 0.2 s")
    print(
        f"{'simulated':>10} {'steps':>7} {'wall s':>8} {'peak MB':>8} {'kept':>6} {'fps':>7} {'replay MB':>10}"
    )
    for r in rows:
        print(
            f"{r['seconds']:>9g}s {r['steps']:>7} {r['wall']:>8.0f} {r['peak_mb']:>8.0f} "
            f"{r['kept']:>6} {r['fps']:>7.3g} {r['replay_mb']:>10.1f}"
        )
    short, long = rows
    print(
        f"ratios long/short: simulated {long['seconds'] / short['seconds']:.0f}x, peak memory "
        f"{long['peak_mb'] / short['peak_mb']:.2f}x, replay {long['replay_mb'] / short['replay_mb']:.2f}x"
    )


if __name__ == "__main__":
    main()
