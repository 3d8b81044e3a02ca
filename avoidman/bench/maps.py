"""The 360 × 360 AMSIP map beside the planar_steps object against numpy and a per-cell loop."""

from __future__ import annotations

import time

import numpy as np

from ..optimize.maps import distribution_map
from ..scenario import load_scenario
from .baselines import loop_map_cells, numpy_map
from .core import NUMPY_ENGINE, Record, Settings, Timing, compiled_engine, interleaved, on_engine

#: The EE point of the published AMSIP map (docs/theory.md §7), metres.
TARGET = np.array([0.85, 2.15])


def run(settings: Settings, log=print) -> list[Record]:
    scenario = load_scenario("planar_steps")
    robot, scene = scenario.robot, scenario.scene
    unit = scenario.index_kwargs["length_unit"]
    step = settings.map_step_deg

    def ours(index="amsip"):
        return distribution_map(
            robot,
            TARGET,
            index,
            scene=scene if index == "amsip" else None,
            branch="+",
            length_unit=unit,
            step_deg=step,
            progress=False,
        )

    dmap = ours()
    cells = int(dmap.values.size)
    side = dmap.values.shape[0]
    # agreement: ¹E exactly (to 1e-8 in cm units); ¹S up to the step function U, whose sample
    # points may fall on either side of a shell boundary by rounding
    np.testing.assert_allclose(
        numpy_map(robot, None, TARGET, unit, step), ours("amsi").values, atol=1e-8
    )
    batched = numpy_map(robot, scene, TARGET, unit, step)
    mismatch = int(np.sum(~np.isclose(batched, dmap.values, atol=1e-8)))
    reachable = np.argwhere(dmap.reachable)
    rng = np.random.default_rng(0)
    sample = reachable[
        rng.choice(len(reachable), min(settings.map_loop_sample, len(reachable)), replace=False)
    ]
    angles = np.stack([dmap.angles[0][sample[:, 0]], dmap.angles[1][sample[:, 1]]], axis=-1)
    looped = loop_map_cells(robot, scene, TARGET, unit, angles[:50])
    loop_mismatch = int(np.sum(~np.isclose(looped, dmap.values[tuple(sample[:50].T)], atol=1e-8)))
    agreement = (
        f"¹E of avoidman and numpy agree to 1e-8 on all {cells} cells; ¹S differs on {mismatch} "
        f"cells (numpy) and {loop_mismatch} of 50 (loop) (a link sample point exactly on a "
        "shell boundary may fall on either side by rounding)"
    )
    log(f"  map: {agreement}")

    functions = {
        "avoidman": (ours, settings.map_repeats, 1),
        "numpy, all cells at once": (
            lambda: numpy_map(robot, scene, TARGET, unit, step),
            max(1, (settings.map_repeats + 1) // 2),
            1,
        ),
    }
    if compiled_engine():
        functions[NUMPY_ENGINE] = (on_engine("numpy", ours), settings.map_repeats, 1)
    samples = interleaved(functions)
    start = time.perf_counter()
    loop_map_cells(robot, scene, TARGET, unit, angles)
    per_cell = (time.perf_counter() - start) / len(angles)
    loop_total = np.array([per_cell * len(reachable)])
    record = Record(
        f"AMSIP map {side} × {side}, planar_steps, EE (85, 215) cm (per map)",
        Timing(samples.pop("avoidman")),
        {
            **{name: Timing(values) for name, values in samples.items()},
            "Python loop over cells": Timing(loop_total),
        },
        notes=[
            f"{len(reachable)} of {cells} cells reachable (branch '+'); the Python loop "
            f"({per_cell * 1e6:.0f} µs per cell) timed on {len(angles)} random reachable cells "
            "and extrapolated; distribution_map(..., 'amsip', branch='+')",
            agreement,
        ],
    )
    if side == 360:
        record.budget_target(0.04, "360 × 360 AMSIP map")
    return [record]
