"""Time avoidman.analyze per configuration against a plain Pinocchio + numpy loop.

    python scripts/bench_nullspace.py [--batch 1000] [--repeat 7]

A thin wrapper: the plain loop lives in :mod:`avoidman.bench.baselines` (``PinocchioLoop``:
``computeJointJacobians`` + ``getFrameJacobian`` for every link tip, ``numpy.linalg.pinv`` for
the projector, ``numpy.linalg.svd`` of every ¹M_i, the same rank rule, axes and V_i). Both give
the same singular values (checked here before timing). ``python -m avoidman.bench`` runs this
workload and all the others, with Robotics Toolbox as a further baseline.
"""

from __future__ import annotations

import argparse
import statistics
import warnings

import avoidman as am
from avoidman.bench.analysis import check_agreement
from avoidman.bench.baselines import PinocchioLoop
from avoidman.bench.core import time_calls


def median(function, repeat: int, per: int = 1) -> float:
    return statistics.median(time_calls(function, repeat, per))


def bench_robot(name: str, size: int, repeat: int) -> None:
    robot = am.load_robot(name, load_geometry=False)
    batch = robot.random_configurations(size, seed=0)
    loop = PinocchioLoop(robot)
    check_agreement(robot, batch[:50], [loop])
    one, many = loop.prepare(batch[:1]), loop.prepare(batch)
    loop_one = median(lambda: loop.run(one), repeat * 5)
    loop_batch = median(lambda: loop.run(many), max(repeat // 2, 1), size)
    ours_one = median(lambda: am.analyze(robot, batch[0]), repeat * 5)
    ours_batch = median(lambda: am.analyze(robot, batch), repeat, size)
    for label, ours, plain in (
        ("one configuration", ours_one, loop_one),
        (f"batch of {size}", ours_batch, loop_batch),
    ):
        print(
            f"{name:<8} {label:<22} {ours * 1e6:>9.1f} µs {plain * 1e6:>9.1f} µs "
            f"{plain / ours:>6.1f}x"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=1000)
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    warnings.simplefilter("ignore", am.SingularityWarning)
    print(f"{'robot':<8} {'workload':<22} {'avoidman':>12} {'plain loop':>12} {'ratio':>7}")
    for name in ("pa10", "planar7", "panda"):
        bench_robot(name, args.batch, args.repeat)
    print("times per configuration, medians; the ratio is plain loop / avoidman")


if __name__ == "__main__":
    main()
