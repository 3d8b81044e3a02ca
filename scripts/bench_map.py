"""Time one full 360 × 360 AMSIP map against a plain batched numpy version and a Python loop.

    python scripts/bench_map.py [--repeat 5] [--loop-sample 1500] [--out DIR]

Workload: the planar 4-link arm (links 100 cm), EE at (85, 215) cm beside the
planar_steps object, one elbow branch, ¹S = ¹E + U with ten points per link, values in cm.

- avoidman: ``distribution_map(..., index="amsip", branch="+")``, median of ``--repeat`` runs.
- batched numpy: what a user would write with numpy alone over all 129 600 cells at once —
  closed-form planar IK and kinematics, ``np.linalg.pinv`` of every J_n, ¹M_i = J_i (I − J_n⁺J_n),
  ``np.linalg.svd`` of every ¹M_i, the same rank rule, V_i, ¹E — plus the same
  ``Scene.potential`` (the potential is not re-implemented, so the ratio isolates the index).
- Python loop: one configuration at a time (planar_ik, ``robot.jacobians``, ``np.linalg.pinv``,
  ``np.linalg.svd``, ``Scene.potential``) over a random sample of ``--loop-sample`` reachable
  cells, extrapolated to the map's reachable cells (stated in the output).

All three give the same values (checked before timing). The two baselines live in
:mod:`avoidman.bench.baselines` (``numpy_map``, ``loop_map_cells``); ``python -m avoidman.bench``
runs this workload with all the others. Writes ``timings.txt`` to DIR (default
``out/bench_map/``).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from pathlib import Path

import numpy as np

import avoidman as am
from avoidman.bench.baselines import loop_map_cells, numpy_map
from avoidman.optimize.maps import distribution_map

UNIT = 0.01
TARGET = np.array([0.85, 2.15])


def load_scene():
    from map_amsi_vs_amsip import load_scene as load

    return load()


def plain_batched(robot, scene, step_deg=1.0, with_potential=True):
    """The index with numpy's pinv and svd over all configurations at once."""
    return numpy_map(robot, scene if with_potential else None, TARGET, UNIT, step_deg)


def plain_loop(robot, scene, cells, dmap):
    """One configuration at a time; returns the values of ``cells``."""
    angles = np.stack([dmap.angles[0][cells[:, 0]], dmap.angles[1][cells[:, 1]]], axis=-1)
    return loop_map_cells(robot, scene, TARGET, UNIT, angles)


def median_time(function, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times), min(times), max(times)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--loop-sample", type=int, default=1500)
    parser.add_argument("--out", default="out/bench_map")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    robot = am.load_robot("planar", lengths=[1, 1, 1, 1])
    scene, source = load_scene()

    def ours():
        return distribution_map(
            robot, TARGET, "amsip", scene=scene, branch="+", length_unit=UNIT, progress=False
        )

    dmap = ours()
    reachable = np.argwhere(dmap.reachable)
    rng = np.random.default_rng(0)
    sample = reachable[rng.choice(len(reachable), min(args.loop_sample, len(reachable)), False)]
    batched = plain_batched(robot, scene)
    looped = plain_loop(robot, scene, sample[:50], dmap)
    agree_batched = float(np.max(np.abs(batched - dmap.values)))
    agree_loop = float(np.max(np.abs(looped - dmap.values[tuple(sample[:50].T)])))

    ours_t = median_time(ours, args.repeat)
    batched_t = median_time(lambda: plain_batched(robot, scene), max(3, args.repeat // 2))

    def ours_e():
        return distribution_map(robot, TARGET, "amsi", branch="+", length_unit=UNIT, progress=False)

    ours_e_t = median_time(ours_e, args.repeat)
    batched_e_t = median_time(
        lambda: plain_batched(robot, scene, with_potential=False), max(3, args.repeat // 2)
    )
    np.testing.assert_allclose(
        plain_batched(robot, scene, with_potential=False), ours_e().values, atol=1e-8
    )
    start = time.perf_counter()
    plain_loop(robot, scene, sample, dmap)
    per_cell = (time.perf_counter() - start) / len(sample)
    loop_total = per_cell * len(reachable)

    lines = [
        "360 x 360 AMSIP map, planar 4-link arm (100 cm links), EE at (85, 215) cm, branch '+',",
        f"potential with {scene.points_per_link} points per link; scene: {source}",
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"numpy {np.__version__}",
        f"reachable cells: {len(reachable)} of {dmap.values.size}",
        f"agreement: batched numpy max |diff| = {agree_batched:.2e}, loop (50 cells) max |diff| "
        f"= {agree_loop:.2e} (U is a step function: a sample point exactly on a shell boundary "
        "may fall on either side by rounding)",
        "",
        f"avoidman distribution_map   median {ours_t[0]:.3f} s  (min {ours_t[1]:.3f}, "
        f"max {ours_t[2]:.3f}, {args.repeat} runs)   target <= 0.2 s: "
        + ("met" if ours_t[0] <= 0.2 else "MISSED"),
        f"batched numpy pinv + svd    median {batched_t[0]:.3f} s   ratio "
        f"{batched_t[0] / ours_t[0]:.1f}x",
        f"per-configuration loop      {loop_total:.1f} s extrapolated from {len(sample)} cells "
        f"({per_cell * 1e6:.0f} us per cell)   ratio {loop_total / ours_t[0]:.0f}x",
        "",
        "the same without the potential (AMSI map, E only):",
        f"avoidman distribution_map   median {ours_e_t[0]:.3f} s",
        f"batched numpy pinv + svd    median {batched_e_t[0]:.3f} s   ratio "
        f"{batched_e_t[0] / ours_e_t[0]:.1f}x",
    ]
    text = "\n".join(lines)
    print(text)
    (out / "timings.txt").write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
