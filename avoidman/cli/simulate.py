"""``avoidman simulate``: run a controller on a scenario, write the log, summary and figures."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..control.registry import make_controller  # the registry's; re-exported for callers


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "simulate", help="run a controller on a scenario (log, summary and figures)"
    )
    parser.add_argument("scenario", help="bundled scenario name or a .toml file")
    from ..control import controller_names

    parser.add_argument("--controller", choices=controller_names(), default="multiple")
    viewer = parser.add_mutually_exclusive_group()
    viewer.add_argument("--viewer", dest="viewer", action="store_true", help="live meshcat view")
    viewer.add_argument("--no-viewer", dest="viewer", action="store_false", help="(default)")
    parser.set_defaults(viewer=False)
    parser.add_argument("--out", required=True, help="output directory")
    parser.add_argument(
        "--export-html", metavar="FILE", default=None, help="record the run as one HTML replay"
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--duration", type=float, default=None, help="seconds (default: all)")
    parser.add_argument("--stop-on-collision", action="store_true")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(handler=run)


def controller_hints(scenario) -> dict:
    """The scenario's validated ``[controller]`` table (empty when it has none)."""
    return dict(scenario.controller)


def write_figures(scenario, log, out: Path) -> list[Path]:
    """The figures of one run: S over time, singular values, snapshots (planar arms)."""
    from ..viz import sim_figures

    figures = [sim_figures.plot_s_over_time({log.controller: log}, out / "S_over_time.png")]
    robot = scenario.robot
    links = list(range(1, robot.n + 1)) if robot.n <= 7 else list(range(1, 8))
    figures.append(sim_figures.plot_singular_values(log, links, out / "singular_values.png"))
    if robot.planar_lengths is not None:
        times = np.arange(0.0, float(log.t[-1]) + 1e-9, max(float(log.t[-1]) / 10.0, 1e-9))
        figures.append(
            sim_figures.plot_planar_snapshots(
                robot, log, scenario.scene, times, out / "snapshots.png", scenario.length_unit
            )
        )
    return figures


def run_scenario(scenario, controller, args, viewer=None):
    """``simulate`` on a loaded scenario with the command-line options both commands share."""
    from ..sim.loop import simulate

    hints = controller_hints(scenario)
    timing = {"dt": 1.0 / hints["rate"]} if "rate" in hints else {}
    if "kp" in hints:
        timing["kp"] = hints["kp"]
    return simulate(
        scenario.robot,
        scenario.path,
        controller,
        scene=scenario.scene,
        duration=args.duration if args.duration is not None else scenario.duration,
        index_kwargs=scenario.index_kwargs,
        seed=args.seed,
        stop_on_collision=getattr(args, "stop_on_collision", False),
        viewer=viewer,
        progress=not args.quiet,
        scenario_name=scenario.name,
        fov=scenario.fov,
        **timing,
    )


def scenario_viewer(scenario, live: bool):
    """A meshcat viewer with the scene and the whole path; headless (HTML only) when not live."""
    from ..viz.meshcat import Viewer

    scale = 1.0 if scenario.robot.planar_lengths is not None else 3.0
    viewer = Viewer(scenario.robot, live=live, ellipsoid_scale=scale, quiet=not live)
    viewer.show_scene(scenario.scene.at(0.0))
    points = scenario.path.position(np.linspace(0.0, scenario.duration, 400))
    if points.shape[-1] == 2:
        points = np.column_stack([points, np.zeros(len(points))])
    viewer.show_path(points)
    return viewer


def run(args) -> int:
    from ..scenario import load_scenario

    scenario = load_scenario(args.scenario)
    controller = make_controller(args.controller, controller_hints(scenario))
    viewer = None
    if args.viewer or args.export_html:
        viewer = scenario_viewer(scenario, live=args.viewer)
        if args.export_html:
            viewer.start_recording(fps=30)
    log = run_scenario(scenario, controller, args, viewer)
    out = log.save(args.out)
    figures = write_figures(scenario, log, out)
    if viewer is not None:
        if args.export_html:
            viewer.stop_recording()
            print(f"wrote the replay {viewer.export_html(args.export_html)}")
        viewer.close()
    summary = log.summary()
    print(json.dumps(summary, indent=2))
    print(
        f"wrote {out / 'summary.json'}, {out / 'log.npz'} and {', '.join(f.name for f in figures)}"
    )
    return 0
