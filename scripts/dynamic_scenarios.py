"""Every registered controller on the moving-world scenarios, and the published ones under a camera.

    python scripts/dynamic_scenarios.py [--seed 0] [--out DIR] [--only NAME ...]

Runs (docs/theory.md §9), each scenario from one start shape for all controllers (the 1-step GA
run for 300 generations at r_d(0) on what the camera sees at t = 0, seeded):

- the bundled moving worlds ``planar_moving``, ``planar_popup`` and ``pa10_moving`` with their
  own camera (``[camera]`` of their files);
- the published experiments ``planar_steps`` and ``pa10_corner`` twice: as published
  (``fov = "all"``) and with the camera of the moving worlds of the same arm (40 cm / 0.3 m
  around the next 15 s of path), to see whether the published outcomes survive a camera that
  sees part of the world. The runs of the two settings are compared step by step.

Every registered controller (:func:`avoidman.control.controller_names`) runs on the same start
shape and seed. Per run: collided, the first collision (time, object, link), the minimum
clearance (the smallest signed distance of a link sample point to the true world at any step),
the maximum tracking error and the mean S. The tables are printed (Markdown), written to
``DIR/tables.md`` with ``DIR/results.json``, and S over time of each scenario is drawn in
``DIR/S_<scenario>.png`` (default DIR: ``out/dynamic_scenarios/``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from avoidman.cli.simulate import controller_hints
from avoidman.control import controller_names, make_controller
from avoidman.scenario import load_scenario
from avoidman.sim.loop import initial_configuration, simulate
from avoidman.sim.window import PreviewWindow
from avoidman.viz import sim_figures

MOVING = ("planar_moving", "planar_popup", "pa10_moving")
#: The published experiments and the camera of the moving world of the same arm.
PUBLISHED = {"planar_steps": "planar_moving", "pa10_corner": "pa10_moving"}


def min_clearance(scene, log) -> float:
    """The smallest signed distance of a link sample point to the true world over the run (m)."""
    best = np.inf
    for t, tips in zip(log.t, log.tips, strict=True):
        world = scene.at(float(t))
        if world.objects:
            best = min(best, float(np.min(world.point_distances(tips))))
    return best


def run_scenario(scenario, fov, seed: int, label: str, progress: bool) -> dict:
    """Every registered controller on one scenario and camera; returns the rows and logs."""
    hints = controller_hints(scenario)
    timing = {"dt": 1.0 / hints["rate"]} if "rate" in hints else {}
    if "kp" in hints:
        timing["kp"] = hints["kp"]
    seen = PreviewWindow(scenario.path, 0.0, 0.0, scenario.scene, fov=fov).scene
    q0 = initial_configuration(
        scenario.robot, scenario.path.position(0.0), seen, scenario.index_kwargs, seed
    )
    rows, logs = [], {}
    for name in tqdm(controller_names(), desc=label, disable=not progress, leave=False):
        controller = make_controller(name, hints)
        log = simulate(
            scenario.robot,
            scenario.path,
            controller,
            scene=scenario.scene,
            duration=scenario.duration,
            index_kwargs=scenario.index_kwargs,
            seed=seed,
            q0=q0,
            fov=fov,
            progress=False,
            scenario_name=scenario.name,
            **timing,
        )
        summary = log.summary()
        first = log.collisions[0] if log.collisions else None
        rows.append(
            {
                "controller": name,
                "collided": summary["collided"],
                "first_collision_time_s": summary["first_collision_time_s"],
                "first_collision": None
                if first is None
                else {"object": first.object_name, "link": first.link},
                "min_clearance_m": min_clearance(scenario.scene, log),
                "max_tracking_error_m": summary["max_tracking_error_m"],
                "mean_S": summary["mean_S"],
                "visible_objects": [int(v) for v in np.unique(log.visible_objects)],
                "wall_time_s": summary["wall_time_s"],
            }
        )
        logs[name] = log
    return {"rows": rows, "logs": logs}


def table(rows) -> str:
    """The published-style table of one scenario's runs (clearance in cm)."""
    lines = [
        "| controller | collided | first collision | min clearance (cm) | "
        "max tracking error (mm) | mean S |",
        "|---|---|---|---|---|---|",
    ]
    for row in rows:
        first = "—"
        if row["first_collision_time_s"] is not None:
            hit = row["first_collision"]
            first = f"{row['first_collision_time_s']:.1f} s ({hit['object']}, link {hit['link']})"
        lines.append(
            f"| {row['controller']} | {'yes' if row['collided'] else 'no'} | {first} | "
            f"{row['min_clearance_m'] * 100:.1f} | {row['max_tracking_error_m'] * 1e3:.3f} | "
            f"{row['mean_S']:.0f} |"
        )
    return "\n".join(lines)


def same_runs(a: dict, b: dict) -> float:
    """The largest joint difference between two settings' runs of the same controllers (rad)."""
    return max(float(np.max(np.abs(a["logs"][name].q - b["logs"][name].q))) for name in a["logs"])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="out/dynamic_scenarios")
    parser.add_argument("--only", nargs="+", default=None, help="scenario names to run")
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    wanted = args.only or [*MOVING, *PUBLISHED]
    started = time.perf_counter()
    results, text = {}, []
    for name in wanted:
        scenario = load_scenario(name)
        settings = [("own camera", scenario.fov)]
        if name in PUBLISHED:
            camera = load_scenario(PUBLISHED[name]).fov
            settings = [('fov = "all" (published)', None), (f"camera {camera!r}", camera)]
        runs = {}
        for label, fov in settings:
            runs[label] = run_scenario(scenario, fov, args.seed, f"{name}, {label}", not args.quiet)
            heading = f"### {name}, {label}"
            text += [heading, "", table(runs[label]["rows"]), ""]
            figure = out / f"S_{name}{'' if fov is None and name in PUBLISHED else '_camera'}.png"
            sim_figures.plot_s_over_time(runs[label]["logs"], figure)
        if name in PUBLISHED:
            first, second = runs.values()
            gap = same_runs(first, second)
            text += [f"largest joint difference between the two settings: {gap:.3g} rad", ""]
        results[name] = {
            label: {"fov": repr(fov), "rows": runs[label]["rows"]} for (label, fov) in settings
        }
    report = "\n".join(text)
    print(report)
    (out / "tables.md").write_text(report + "\n")
    (out / "results.json").write_text(json.dumps(results, indent=2) + "\n")
    print(
        f"wrote {out / 'tables.md'}, {out / 'results.json'} ({time.perf_counter() - started:.0f} s)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
