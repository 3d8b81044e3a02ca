"""Where one configuration's analysis spends its time, with the caches cold and warm.

    python scripts/bench_single_cold.py [--robot pa10] [--calls 300]

``python -m avoidman.bench`` times ``analyze(robot, q)`` with every call on its own
configuration, alternating with the numpy engine and the four loops (the Robotics Toolbox ones
run about 1 ms of Python each), so every call finds the caches cold. This script splits such a
call, in one process, into what the bench sees and two parts of it, each timed right after the
same four loops, which follow a whole ``analyze`` call as in the bench ("cold"), and again
right after itself ("warm"):

- ``analyze``: the public call, as the bench times it;
- ``one-configuration call``: the robot's call that ``analyze`` reaches after its checks
  (``avoidman.engine.calls.single_analysis``: buffers, kernel, result);
- ``kernel``: the compiled kernel alone, through numba's entry point, on buffers of its own;
- ``analyze's checks alone``: ``analyze`` with the robot's call swapped for one that does
  nothing (what its checks ahead of the call cost);
- ``kernel, data warm``: the kernel again after its buffers were read into the caches (what of
  its cold cost is data, not code).

Medians of ``--calls`` calls (µs), each on its own configuration. Needs roboticstoolbox-python
(``pip install ".[bench]"``); the compiled engine must be available.
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np

import avoidman as am
from avoidman import analysis
from avoidman.bench.baselines import PinocchioLoop, RTBLoop
from avoidman.bench.core import elapsed
from avoidman.engine import calls
from avoidman.engine.kernels import first


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="pa10")
    parser.add_argument("--calls", type=int, default=300)
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore", am.SingularityWarning)
    robot = am.load_robot(args.robot, load_geometry=False)
    configurations = robot.random_configurations(args.calls, seed=0)
    am.analyze(robot, configurations[0])  # makes the robot's one-configuration call
    run = analysis._single_runs[id(robot)]
    buffers = calls.SingleBuffers(calls.packed_chain(robot))
    own = (buffers.floats, buffers.ints)
    kernel = calls._compiled_entry(first.analyze_one, (configurations[0].copy(), 1e-9, 1e-6, *own))
    loops = [PinocchioLoop(robot), PinocchioLoop(robot, stacked=True)]
    loops += [RTBLoop(robot, "dh"), RTBLoop(robot, "ets")]
    prepared = [loop.prepare(configurations) for loop in loops]
    copies = (np.empty_like(buffers.floats), np.empty_like(buffers.ints))
    parts = {
        "analyze": lambda q: am.analyze(robot, q),
        "one-configuration call": lambda q: run(robot, q, 1e-9, 1e-6),
        "kernel": lambda q: kernel(q, 1e-9, 1e-6, *own),
        "analyze's checks alone": lambda q: am.analyze(robot, q),
    }
    nothing = lambda robot, q, rtol, near: (None, 0)  # noqa: E731
    cold = {name: [] for name in [*parts, "kernel, data warm"]}
    warm = {name: [] for name in parts}

    def evict(k: int) -> None:
        for loop, batch in zip(loops, prepared, strict=True):
            loop.run(batch[k : k + 1])

    # as in the bench, every cold call follows the loops, and before them a whole analyze call
    # (what precedes the loops stays partly in the caches: the same for every part)
    for k in range(args.calls):
        q, before = configurations[k].copy(), configurations[k - 1].copy()
        for name, part in parts.items():
            am.analyze(robot, before)
            evict(k)
            if name == "analyze's checks alone":  # the robot's call swapped for a no-op
                analysis._single_runs[id(robot)] = nothing
            cold[name].append(elapsed(part, q))
            warm[name].append(elapsed(part, q))
            analysis._single_runs[id(robot)] = run
        am.analyze(robot, before)
        evict(k)
        np.copyto(copies[0], buffers.floats)
        np.copyto(copies[1], buffers.ints)
        cold["kernel, data warm"].append(elapsed(parts["kernel"], q))
    print(f"{robot.name}, {args.calls} calls, medians (µs):")
    for name, values in cold.items():
        after = f"   warm {np.median(warm[name]) * 1e6:6.1f}" if name in warm else ""
        print(f"  {name:24s} cold {np.median(values) * 1e6:6.1f}{after}")


if __name__ == "__main__":
    main()
