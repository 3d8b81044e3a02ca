"""Time avoidman.analyze per configuration against a plain Pinocchio + numpy loop.

    python scripts/bench_nullspace.py [--batch 1000] [--repeat 7]

The plain loop is what a user would write without avoidman: for each configuration,
``computeJointJacobians`` + ``getFrameJacobian`` for every link tip, ``numpy.linalg.pinv`` for
the projector, ``numpy.linalg.svd`` of every ¹M_i, ranks with the same tolerance rule. Both give the
same singular values (checked here before timing).
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings
from functools import partial

import numpy as np
import pinocchio as pin

import avoidman as am
from avoidman.nullspace import tolerance_for


def plain_loop(robot, configurations):
    """Per-configuration Pinocchio Jacobians, numpy pinv and svd: (B, n, m) singular values."""
    model = robot.model
    data = model.createData()
    frames = [model.getFrameId(f"avoidman_tip_{i}") for i in range(1, robot.n + 1)]
    rows = robot.task_rows
    out = np.zeros((len(configurations), robot.n, robot.m))
    for b, q in enumerate(configurations):
        pin.computeJointJacobians(model, data, robot.to_pinocchio(q))
        pin.updateFramePlacements(model, data)
        jacobians = np.array(
            [
                pin.getFrameJacobian(model, data, f, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[rows]
                for f in frames
            ]
        )
        ee = jacobians[-1]
        projector = np.eye(robot.n) - np.linalg.pinv(ee) @ ee
        tolerance = tolerance_for(jacobians)
        for i in range(robot.n):
            sigma = np.linalg.svd(jacobians[i] @ projector, compute_uv=False)
            out[b, i] = np.where(sigma > tolerance, sigma, 0.0)
    return out


def median_time(function, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=1000)
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    warnings.simplefilter("ignore", am.SingularityWarning)
    print(f"{'robot':<8} {'workload':<22} {'avoidman':>12} {'plain loop':>12} {'ratio':>7}")
    for name in ("pa10", "planar7"):
        robot = am.load_robot(name, load_geometry=False)
        batch = robot.random_configurations(args.batch, seed=0)
        reference = plain_loop(robot, batch[:50])
        np.testing.assert_allclose(
            am.analyze(robot, batch[:50]).singular_values, reference, atol=1e-9
        )
        one, many = batch[:1], batch
        loop_one = median_time(partial(plain_loop, robot, one), args.repeat * 5)
        loop_batch = median_time(partial(plain_loop, robot, many), max(args.repeat // 2, 1))
        ours_one = median_time(partial(am.analyze, robot, one[0]), args.repeat * 5)
        ours_batch = median_time(partial(am.analyze, robot, many), args.repeat)
        for label, ours, loop, count in (
            ("one configuration", ours_one, loop_one, 1),
            (f"batch of {args.batch}", ours_batch, loop_batch, args.batch),
        ):
            print(
                f"{name:<8} {label:<22} {ours / count * 1e6:>9.1f} µs {loop / count * 1e6:>9.1f} µs "
                f"{loop / ours:>6.1f}x"
            )
    print("times per configuration, medians; the ratio is plain loop / avoidman")


if __name__ == "__main__":
    main()
