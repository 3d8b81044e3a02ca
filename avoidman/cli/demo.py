"""``avoidman demo``: the main job — a preview-control run drawn live, with figures and a replay."""

from __future__ import annotations

import json
import time
from pathlib import Path

DEMOS = {
    "planar": ("planar_steps", "multiple"),
    "pa10": ("pa10_corner", "multiple"),
}


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "demo",
        help="the main job: multiple preview control with the live meshcat view",
        description=(
            "Runs the multiple-preview experiment on a bundled scenario while meshcat draws the "
            "robot and its avoidance ellipsoids live (127.0.0.1 only), then writes the summary, "
            "the log, the figures and a self-contained HTML replay."
        ),
    )
    parser.add_argument("which", nargs="?", choices=sorted(DEMOS), default="planar")
    parser.add_argument("--no-viewer", dest="viewer", action="store_false", help="no live view")
    parser.add_argument("--out", default="avoidman-out", help="output directory")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--duration", type=float, default=None, help="seconds (default: all)")
    parser.add_argument(
        "--hold", type=float, default=0.0, help="keep serving the view this many seconds after"
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(handler=run)


def run(args) -> int:
    from ..scenario import load_scenario
    from .simulate import (
        controller_hints,
        make_controller,
        run_scenario,
        scenario_viewer,
        write_figures,
    )

    scenario_name, controller_name = DEMOS[args.which]
    scenario = load_scenario(scenario_name)
    controller = make_controller(controller_name, controller_hints(scenario))
    out = Path(args.out)
    viewer = scenario_viewer(scenario, live=args.viewer)
    viewer.start_recording(fps=30)
    log = run_scenario(scenario, controller, args, viewer)
    viewer.stop_recording()
    log.save(out)
    figures = write_figures(scenario, log, out)
    replay = viewer.export_html(out / "replay.html")
    summary = log.summary()
    print(json.dumps(summary, indent=2))
    verdict = "collided" if summary["collided"] else "tracked the whole path without a collision"
    print(
        f"{scenario.name}, {controller.name} preview: {verdict}; "
        f"min S = {summary['min_S']:.4g}, max tracking error = "
        f"{summary['max_tracking_error_m'] * 1e3:.3g} mm"
    )
    print(f"wrote {out}/summary.json, log.npz, {', '.join(f.name for f in figures)}, {replay.name}")
    if args.viewer and args.hold > 0:
        print(f"serving the view for {args.hold:g} s (Ctrl-C to stop)")
        try:
            time.sleep(args.hold)
        except KeyboardInterrupt:
            pass
    viewer.close()
    return 0
