"""``avoidman demo``: the main job — a preview-control run drawn live, with figures and a replay."""

from __future__ import annotations

import json

from . import _live

#: The bundled scenario of each demo.
DEMOS = {"planar": "planar_steps", "pa10": "pa10_corner"}

#: The controller the demo runs unless ``--controller`` names another.
DEFAULT_CONTROLLER = "multiple"


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "demo",
        help="the main job: multiple preview control with the live meshcat view",
        description=(
            "Runs the multiple-preview experiment on a bundled scenario while meshcat draws the "
            "robot and its avoidance ellipsoids live (127.0.0.1 only) at real time, writes the "
            "summary, the log, the figures and a self-contained HTML replay, then keeps serving "
            "the recorded run (meshcat's Animations controls replay it) until Ctrl-C. Ctrl-C "
            "during the run stops it and still writes what was recorded."
        ),
    )
    from ..control import controller_names

    parser.add_argument("which", nargs="?", choices=sorted(DEMOS), default="planar")
    parser.add_argument(
        "--controller",
        choices=controller_names(),
        default=DEFAULT_CONTROLLER,
        help=f"the registered controller to run (default {DEFAULT_CONTROLLER})",
    )
    parser.add_argument("--no-viewer", dest="viewer", action="store_false", help="no live view")
    parser.add_argument("--out", default="avoidman-out", help="output directory")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--duration", type=float, default=None, help="seconds (default: all)")
    _live.add_pace_options(parser)
    _live.add_hold_options(parser, "the run")
    _live.add_port_options(parser)
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(handler=run)


def run(args) -> int:
    from ..engine.warmup import Warmup
    from .simulate import check_run_arguments

    _live.check_live_options(args)
    check_run_arguments(args)
    out = _live.check_output_dir(args.out, "--out")
    url = None
    if args.viewer:  # the URL first: the server starts while the rest loads
        from ..viz.meshcat import server

        server.prestart(args.port)
    # numba compiles the run's kernels in a child process; numpy computes meanwhile
    with Warmup(DEMOS[args.which], args.controller) as warmup:
        if args.viewer and (url := server.prestarted_url(args.port)) is not None:
            print(f"meshcat: {url}", flush=True)  # the scene follows in a moment
        return _run(args, out, warmup, quiet_viewer=url is not None)


def _run(args, out, warmup, quiet_viewer: bool) -> int:
    from ..scenario import load_scenario
    from .simulate import (
        controller_hints,
        make_controller,
        run_options,
        run_scenario,
        scenario_viewer,
        write_figures,
    )

    scenario = load_scenario(DEMOS[args.which])
    options = run_options(scenario, args)  # checked before the viewer starts
    controller = make_controller(args.controller, controller_hints(scenario))
    viewer = scenario_viewer(
        scenario, live=args.viewer, port=args.port, open_browser=args.open, quiet=quiet_viewer
    )
    try:
        if viewer.live and not args.fast:
            viewer.pace(args.speed)
        viewer.start_recording(fps=30)
        pace = (
            "as fast as possible"
            if args.fast or not viewer.live
            else f"at {args.speed:g}× real time"
        )
        print(
            f"running {scenario.name} with {controller.name}, {pace} (Ctrl-C stops it)", flush=True
        )
        with _live.stop_on_interrupt() as stop:
            log = run_scenario(scenario, controller, args, viewer, stop, options)
        viewer.stop_recording(play_live=True)
        log.save(out)
        figures = write_figures(scenario, log, out)
        replay = viewer.export_html(out / "replay.html")
        summary = log.summary()
        print(json.dumps(summary, indent=2))
        if stop.is_set():
            print(f"interrupted at t = {float(log.t[-1]):.3g} s; what was recorded is written")
        verdict = "collided" if summary["collided"] else "tracked the path without a collision"
        print(
            f"{scenario.name}, {controller.name}: {verdict}; "
            f"min S = {summary['min_S']:.4g}, max tracking error = "
            f"{summary['max_tracking_error_m'] * 1e3:.3g} mm"
        )
        print(
            f"wrote {out}/summary.json, log.npz, {', '.join(f.name for f in figures)}, {replay.name}"
        )
        print(warmup.report())
        return _live.hold(viewer, args, "the recorded run", "demo")
    finally:
        viewer.close()
