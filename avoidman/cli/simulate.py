"""``avoidman simulate``: run a controller on a scenario, write the log, summary and figures."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .._validation import check_positive, check_seed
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
    from . import _live

    _live.add_pace_options(parser)
    _live.add_hold_options(parser, "the run (with --viewer)")
    _live.add_port_options(parser)
    add_run_options(parser)
    parser.add_argument("--stop-on-collision", action="store_true")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(handler=run)


def add_run_options(parser) -> None:
    """``--seed`` and ``--duration`` (both commands that run a scenario)."""
    parser.add_argument(
        "--seed", type=int, default=None, help="RNG seed (default: the scenario's, else 0)"
    )
    parser.add_argument("--duration", type=float, default=None, help="seconds (default: all)")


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


def check_run_arguments(args) -> None:
    """``--duration`` a finite positive number and ``--seed`` a non-negative integer, if given.

    Raises:
        InputError: either is out of range (naming the option).
    """
    if args.duration is not None:
        check_positive(args.duration, "--duration", "seconds")
    if args.seed is not None:
        check_seed(args.seed, "--seed", optional=False)


def run_options(scenario, args) -> dict:
    """The loop's options from the scenario's hints and the command line, checked before any
    work starts: ``duration``, ``seed``, ``dt`` and ``kp`` (those the scenario sets).

    ``--seed`` wins over the scenario's ``[controller] seed`` (default 0); ``--duration`` over
    its duration.

    Raises:
        InputError: a ``--duration`` that is not a finite positive number, a negative
            ``--seed``.
        ResourceLimitError: more control periods than the loop's bound (rate × duration).
    """
    from ..sim.checks import simulation_steps
    from ..sim.loop import DEFAULT_RATE_HZ

    check_run_arguments(args)
    hints = controller_hints(scenario)
    options = {"duration": scenario.duration, "seed": hints.get("seed", 0)}
    if args.duration is not None:
        options["duration"] = float(args.duration)
    if args.seed is not None:
        options["seed"] = int(args.seed)
    if "rate" in hints:
        options["dt"] = 1.0 / hints["rate"]
    if "kp" in hints:
        options["kp"] = hints["kp"]
    name = "--duration" if args.duration is not None else "duration"
    simulation_steps(options["duration"], options.get("dt", 1.0 / DEFAULT_RATE_HZ), name)
    return options


def run_scenario(scenario, controller, args, viewer=None, stop=None, options=None):
    """``simulate`` on a loaded scenario with the command-line options both commands share
    (``options``: :func:`run_options`, computed here when not given)."""
    from ..sim.loop import simulate

    return simulate(
        scenario.robot,
        scenario.path,
        controller,
        scene=scenario.scene,
        index_kwargs=scenario.index_kwargs,
        stop_on_collision=getattr(args, "stop_on_collision", False),
        viewer=viewer,
        progress=not args.quiet,
        scenario_name=scenario.name,
        fov=scenario.fov,
        stop=stop,
        **(run_options(scenario, args) if options is None else options),
    )


def scenario_viewer(
    scenario, live: bool, port: int | None = None, open_browser: bool = False, quiet: bool = False
):
    """A meshcat viewer with the scene and the whole path; headless (HTML only) when not live;
    ``quiet``: it does not print its URL (the caller did)."""
    from ..viz.meshcat import Viewer

    viewer = Viewer(
        scenario.robot, live=live, quiet=quiet or not live, port=port, open_browser=open_browser
    )
    viewer.show_world(scenario.scene, 0.0)  # moving objects posed again every frame
    points = scenario.path.position(np.linspace(0.0, scenario.duration, 400))
    if points.shape[-1] == 2:
        points = np.column_stack([points, np.zeros(len(points))])
    viewer.show_path(points)
    return viewer


def run(args) -> int:
    from ..scenario import load_scenario
    from . import _live, output

    _live.check_live_options(args)
    output.check_output_dir(args.out, "--out")
    if args.export_html:
        output.check_output_file(args.export_html, "--export-html")
    scenario = load_scenario(args.scenario)
    options = run_options(scenario, args)
    controller = make_controller(args.controller, controller_hints(scenario))
    viewer = None
    if args.viewer or args.export_html:
        viewer = scenario_viewer(scenario, args.viewer, args.port, args.open)
        if viewer.live and not args.fast:
            viewer.pace(args.speed)
        viewer.start_recording(fps=30)
    try:
        with _live.stop_on_interrupt() as stop:
            log = run_scenario(scenario, controller, args, viewer, stop, options)
        out = log.save(args.out)
        figures = write_figures(scenario, log, out)
        if viewer is not None:
            viewer.stop_recording(play_live=True)
            if args.export_html:
                print(f"wrote the replay {viewer.export_html(args.export_html)}")
        summary = log.summary()
        print(json.dumps(summary, indent=2))
        if stop.is_set():
            print(f"interrupted at t = {float(log.t[-1]):.3g} s; what was recorded is written")
        print(
            f"wrote {out / 'summary.json'}, {out / 'log.npz'} and "
            f"{', '.join(f.name for f in figures)}"
        )
        return 0 if viewer is None else _live.hold(viewer, args, "the recorded run", "simulate")
    finally:
        if viewer is not None:
            viewer.close()
