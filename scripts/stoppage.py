"""Stoppage of intermediate links near a circular obstacle, planar 7-link arm (docs/theory.md §3, §7).

    python scripts/stoppage.py --case 7.10|7.11 [--out DIR] [--json FILE] [--pivot LAMBDA]
        [--duration S] [--export-html FILE] [--scan START:STOP:STEP]

The thesis's chapter 7 (Figs 7.10, 7.11): a planar 7-link arm with 0.2 m links (task xy)
starts at q0 = (1.57, −0.532, −0.532, −0.532, −0.532, −0.532, −0.532) rad beside a circular
obstacle of radius r = 0.19 m centred at (0.25, 0.10) m (Fig. 7.10) or (0.31, 0.25) m
(Fig. 7.11). While the EE tracks its path, a link whose tip comes within 1.25 r of the centre
is stopped: a zero demanded velocity of that tip, realized as the next prioritised task through
the plural chain (the ``stoppage`` controller, :class:`avoidman.control.stoppage.Stoppage`).
Published: in 7.10 links 1, 2, 3, 4, 5 stop in that order and no avoidance ability remains
(stopping links 1 … n − m in turn leaves no redundancy); in 7.11 link 3 stops first (its tip
is within 1.17 r at the start), then links 4 and 5, and links 1 and 2 keep avoidance ability.

**The EE path is not given in the text; this is a reconstruction.** The EE moves clockwise at
2 cm/s on the circle through its start about a pivot p = λ c on the line from the base to the
obstacle's centre c (λ = 1: the EE circles the obstacle), for ``--duration`` s (default 40 s
for 7.10 and 15 s for 7.11, a few seconds past the last stop of each). A path that goes round the obstacle is what makes the arm wrap onto it, tip after tip,
the situation the stoppage is meant for; straight EE lines do not produce either published
order: moving away from the base stretches the links beyond the last stopped tip (q̇ exceeds
the joint velocity limits before the next tip arrives, and the EE lags), moving towards it
brings link 6 or the links themselves into the obstacle first. On the circles, measured with
this script's loop at 0.025 steps of λ (the README has the table): 7.11 gives 3, 4, 5 for every
λ in 0.70–1.05; 7.10 gives 1, 2, 3, 4, 5 only for λ in 0.80–0.95 — above it link 1's tip never
enters (2, 3, 4, 5 stop, and no redundancy is left all the same: with tip 2 held, links 1-2
are rigid), below it the links beyond tip 4 stretch before tip 5 arrives. The default λ =
0.875 is the middle of that window: it is chosen to reproduce 7.10, and said so; 7.11 does
not depend on it. Times scale with the speed (a kinematic controller); nothing else does.

After the last stop the links the stops leave free (6 and 7) cannot follow the EE path much
further: the controller reports q̇ beyond the joint velocity limits, the loop clips it and the
EE lags; the run goes on and this is reported, not hidden.

Prints the stops (time, link, verdict, rank, redundancy left), every controller event, the
final ranks, the drift of each stopped tip and the EE tracking error up to the last stop, and
``[agrees]`` / ``[DIFFERS]`` lines. Writes to DIR (default ``out/stoppage/<case>/``):
``log.npz`` and ``summary.json`` (the run, like ``avoidman simulate``), ``stoppage.json``
(the stops, events and ranks), ``stages.png`` (at each stop, the arm with the ellipsoids of
every stage: row k is the k-th stop, column α the α-th stage, after the first α − 1 stop
tasks), ``timeline.png`` (tip distances from the centre in units of r with the 1.25 r line,
the redundancy left and the EE error over time). ``--json FILE`` writes
``{"stops": [{"link": i, "time_s": t}, ...], "final_ranks": [...]}`` with the events and
comparison besides. ``--export-html FILE`` records the run as one self-contained HTML replay
(as ``avoidman simulate --export-html``); ``--scan`` prints the stop order for a range of λ
instead of one run.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

import numpy as np
from matplotlib.patches import Circle
from tqdm.auto import tqdm

import avoidman as am
from avoidman.analysis import SingularityWarning
from avoidman.cli.output import check_output_dir, check_output_file
from avoidman.control import make_controller
from avoidman.errors import InputError
from avoidman.scene import PotentialShells, Scene, Sphere
from avoidman.sim import FunctionPath, simulate
from avoidman.viz.plots import draw_planar_arm, link_color, new_figure, save_figure

Q0 = (1.57, -0.532, -0.532, -0.532, -0.532, -0.532, -0.532)
RADIUS = 0.19
FACTOR = 1.25
CASES = {"7.10": (0.25, 0.10), "7.11": (0.31, 0.25)}
PUBLISHED = {"7.10": [1, 2, 3, 4, 5], "7.11": [3, 4, 5]}
#: The reconstruction (see the module docstring): speed along the circle and its pivot λ c.
SPEED = 0.02
PIVOT = 0.875
DURATION = {"7.10": 40.0, "7.11": 15.0}


def circle_path(start, pivot, speed: float, duration: float) -> FunctionPath:
    """The EE path: clockwise at ``speed`` on the circle through ``start`` about ``pivot``.

    .. math::

        r_d(t) = p + \\rho\\,(\\cos\\varphi(t), \\sin\\varphi(t)),\\qquad
        \\varphi(t) = \\varphi_0 - \\frac{v}{\\rho}\\,t
    """
    start, pivot = np.asarray(start, dtype=float), np.asarray(pivot, dtype=float)
    rho = float(np.linalg.norm(start - pivot))
    phi0 = float(np.arctan2(start[1] - pivot[1], start[0] - pivot[0]))
    omega = -speed / rho

    def position(t):
        phi = phi0 + omega * np.asarray(t)
        return pivot + rho * np.stack([np.cos(phi), np.sin(phi)], axis=-1)

    def velocity(t):
        phi = phi0 + omega * np.asarray(t)
        return rho * omega * np.stack([-np.sin(phi), np.cos(phi)], axis=-1)

    return FunctionPath(position, velocity, duration, name=f"circle about {pivot.round(4)}")


def setup(case: str, pivot: float = PIVOT, duration: float | None = None):
    """Robot, q0, scene and EE path of a case."""
    robot = am.load_robot("planar7")
    q0 = np.asarray(Q0)
    center = np.array([*CASES[case], 0.0])
    # one shell of 5 cm only for the log's potential; the controller reads the sphere itself
    scene = Scene(Sphere(center, RADIUS, name="obstacle"), PotentialShells(0.05, [-40000.0, -25.0]))
    start = robot.ee_position(q0)[:2]
    duration = DURATION[case] if duration is None else duration
    path = circle_path(start, pivot * center[:2], SPEED, duration)
    return robot, q0, scene, path


def run(case: str, pivot: float = PIVOT, duration=None, viewer=None, progress=True):
    """Simulate the stoppage controller on a case; returns ``(robot, scene, log, controller)``."""
    robot, q0, scene, path = setup(case, pivot, duration)
    controller = make_controller("stoppage", factor=FACTOR)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SingularityWarning)
        log = simulate(
            robot,
            path,
            controller,
            scene=scene,
            q0=q0,
            viewer=viewer,
            progress=progress,
            scenario_name=f"stoppage_{case}",
        )
    return robot, scene, log, controller


def row_at(log, time: float) -> int:
    return int(np.argmin(np.abs(log.t - time)))


def stop_rows(log, controller) -> list[dict]:
    """Per stop: time, link, its verdict and rank the period it joined, the redundancy left,
    the drift of the stopped tip from there to the end of the run, and the ranks after it."""
    rows = []
    for k, event in enumerate(controller.stops):
        row = row_at(log, event.time)
        entry = controller.history[row]
        position = entry["stopped"].index(event.link)
        drift = np.max(
            np.linalg.norm(log.tips[row:, event.link, :2] - log.tips[row, event.link, :2], axis=-1)
        )
        rows.append(
            {
                "order": k + 1,
                "link": event.link,
                "time_s": event.time,
                "verdict": entry["verdicts"][position],
                "task_rank": entry["task_ranks"][position],
                "redundancy_after": entry["redundancy"],
                "ranks_after": list(entry["ranks"]),
                "tip_drift_m": float(drift),
            }
        )
    return rows


def compare(case: str, controller, rows) -> dict:
    order = [row["link"] for row in rows]
    times = ", ".join(f"{row['time_s']:.1f}" for row in rows) or "-"
    report = controller.report()
    when = report["no_redundancy_left_at_s"]
    exhausted = "-" if when is None else f"{when:.2f}"
    final = report["final_ranks"]
    out = {
        "order": {
            "published": f"links {', '.join(map(str, PUBLISHED[case]))} stop in that order",
            "here": f"links {', '.join(map(str, order)) or 'none'} stop, at {times} s",
            "agrees": order == PUBLISHED[case],
        }
    }
    if case == "7.10":
        out["no_ability_left"] = {
            "published": "no avoidance ability remains after the stops",
            "here": f"redundancy left {report['final_redundancy']}, no redundancy left from "
            f"{exhausted} s; final ranks {final}",
            "agrees": report["final_redundancy"] == 0 and not any(final),
        }
    else:
        out["links_1_2_keep_ability"] = {
            "published": "links 1 and 2 keep avoidance ability",
            "here": f"final ranks {final} (redundancy left {report['final_redundancy']})",
            "agrees": bool(final and final[0] > 0 and final[1] > 0),
        }
    return out


def draw_obstacle(ax, center) -> None:
    ax.add_patch(Circle(center, RADIUS, facecolor="0.8", edgecolor="0.3", lw=1.0, zorder=1))
    ax.add_patch(
        Circle(center, FACTOR * RADIUS, fill=False, edgecolor="0.4", ls="--", lw=0.8, zorder=1)
    )


def figure_stages(robot, log, controller, center, path, scale: float = 0.5) -> None:
    """Row k: the k-th stop; column α: the α-th stage's ellipsoids at that moment."""
    stops = controller.stops
    count = len(stops)
    if count == 0:
        figure = new_figure(4, 4)
        ax = figure.subplots()
        draw_obstacle(ax, center)
        draw_planar_arm(ax, robot, log.q[0])
        ax.set_title("no link stopped")
        save_figure(figure, path)
        return
    figure = new_figure(2.6 * (count + 1), 2.6 * count)
    axes = np.atleast_2d(figure.subplots(count, count + 1, sharex=True, sharey=True))
    for k, event in enumerate(stops):
        row = row_at(log, event.time)
        order = list(controller.history[row]["stopped"])
        order = order[: order.index(event.link) + 1]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SingularityWarning)
            analyses = am.plural(robot, log.q[row], order=order)
        for alpha in range(count + 1):
            ax = axes[k, alpha]
            if alpha >= len(analyses):
                ax.axis("off")
                continue
            stage = analyses[alpha]
            draw_obstacle(ax, center)
            ax.plot(log.target[:, 0], log.target[:, 1], "k:", lw=0.6)
            draw_planar_arm(ax, robot, log.q[row], stage, ellipse_scale=scale, alpha=0.45)
            for link in stage.done:
                ax.plot(*stage.tips[link, :2], "x", color=link_color(link), ms=8, mew=2, zorder=6)
            ranks = "".join(str(int(r)) for r in stage.rank)
            ax.set_title(
                f"stop {k + 1} (link {event.link}, t = {event.time:.1f} s)\n"
                f"stage {alpha + 1}, ranks {ranks}",
                fontsize=7,
            )
            ax.tick_params(labelsize=6)
    figure.suptitle(
        "ellipsoids of every stage at each stop (x: stopped tips; dashed: the 1.25 r zone)",
        fontsize=9,
    )
    save_figure(figure, path)


def figure_timeline(log, controller, center, path) -> None:
    figure = new_figure(8.0, 7.0)
    top, middle, bottom = figure.subplots(3, 1, sharex=True)
    distance = np.linalg.norm(log.tips[:, 1:-1, :2] - center, axis=-1) / RADIUS
    for link in range(1, distance.shape[1] + 1):
        top.plot(log.t, distance[:, link - 1], color=link_color(link), lw=1.3, label=f"tip {link}")
    top.axhline(FACTOR, color="k", ls="--", lw=0.8)
    top.axhline(1.0, color="0.5", lw=0.8)
    for event in controller.stops:
        top.axvline(event.time, color=link_color(event.link), ls=":", lw=1)
    top.set_ylabel("distance / r")
    top.set_ylim(0.8, 3.0)
    top.legend(fontsize=7, ncols=3)
    top.grid(alpha=0.3)
    redundancy = [h["redundancy"] for h in controller.history]
    middle.step(log.t, redundancy, where="post", color="k")
    middle.set_ylabel("redundancy left")
    middle.grid(alpha=0.3)
    bottom.semilogy(log.t, np.maximum(log.tracking_error, 1e-12), color="tab:red")
    bottom.set_ylabel("EE error [m]")
    bottom.set_xlabel("time [s]")
    bottom.grid(alpha=0.3)
    top.set_title("tips near the obstacle (dotted: stops), redundancy left, EE tracking error")
    save_figure(figure, path)


def recording_viewer(robot, scene, path_obj, duration: float):
    """A headless meshcat viewer recording the run: the replay ``avoidman simulate
    --export-html`` writes for a scenario."""
    from avoidman.viz.meshcat import Viewer

    viewer = Viewer(robot, live=False, quiet=True)
    viewer.show_scene(scene)
    points = path_obj.position(np.linspace(0.0, duration, 400))
    viewer.show_path(np.column_stack([points, np.zeros(len(points))]))
    viewer.start_recording(fps=30)
    return viewer


def scan(case: str, spec: str, duration: float, progress: bool = True) -> int:
    """Print the stop order for each pivot λ of ``START:STOP:STEP`` (the sensitivity table)."""
    try:
        start, stop, step = (float(x) for x in spec.split(":"))
    except ValueError:
        print(f"--scan wants START:STOP:STEP, got {spec!r}", file=sys.stderr)
        return 2
    if not (0.0 <= start <= stop <= 2.0 and step > 0.0):
        print(f"--scan wants 0 <= START <= STOP <= 2 and STEP > 0, got {spec!r}", file=sys.stderr)
        return 2
    pivots = np.round(np.arange(start, stop + step / 2, step), 6)
    print(f"Fig. {case}: stop order for the EE circling λ c (published: {PUBLISHED[case]})")
    for pivot in tqdm(pivots, desc="pivots", disable=not progress, leave=False):
        _, _, _, controller = run(case, float(pivot), duration, progress=False)
        order = [e.link for e in controller.stops]
        times = " ".join(f"{e.time:.1f}" for e in controller.stops)
        mark = "published order" if order == PUBLISHED[case] else ""
        tqdm.write(f"  λ = {pivot:5.3f}: {order} at {times} s  {mark}")
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", choices=sorted(CASES), required=True)
    parser.add_argument("--out", default=None, help="output directory (default out/stoppage/CASE)")
    parser.add_argument("--json", default=None, help="write the stops and final ranks to FILE")
    parser.add_argument("--pivot", type=float, default=PIVOT, help="λ of the circle's pivot λ c")
    parser.add_argument("--duration", type=float, default=None, help="seconds (7.10: 40, 7.11: 15)")
    parser.add_argument("--export-html", default=None, metavar="FILE", help="HTML replay")
    parser.add_argument(
        "--scan",
        default=None,
        metavar="START:STOP:STEP",
        help="instead of one run: the stop order for each pivot λ of the range (inclusive)",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    if not np.isfinite(args.pivot) or not 0.0 <= args.pivot <= 2.0:
        parser.error(f"--pivot must be in [0, 2], got {args.pivot}")
    if args.duration is None:
        args.duration = DURATION[args.case]
    if not np.isfinite(args.duration) or args.duration <= 0:
        parser.error(f"--duration must be a positive number of seconds, got {args.duration}")
    if args.scan:
        return scan(args.case, args.scan, args.duration, progress=not args.quiet)
    try:  # every output path checked before the run
        out = check_output_dir(args.out or f"out/stoppage/{args.case}", "--out")
        for option, file in (("--json", args.json), ("--export-html", args.export_html)):
            if file:
                check_output_file(file, option)
    except InputError as error:
        parser.error(str(error))
    center = np.array(CASES[args.case])
    viewer = None
    if args.export_html:
        robot, _, scene, path_obj = setup(args.case, args.pivot, args.duration)
        viewer = recording_viewer(robot, scene, path_obj, args.duration)
    robot, _, log, controller = run(
        args.case, args.pivot, args.duration, viewer, progress=not args.quiet
    )
    log.save(out)
    rows = stop_rows(log, controller)
    report = controller.report()
    print(
        f"Fig. {args.case}: planar 7-link arm, obstacle r = {RADIUS} m at ({center[0]:g}, {center[1]:g}) m, "
        f"EE clockwise about {args.pivot:g} c at {100 * SPEED:g} cm/s for {args.duration:g} s"
    )
    print(
        f"{'stop':>4} {'link':>4} {'t [s]':>6} {'verdict':>8} {'rank':>4} {'redundancy':>10} {'tip drift [m]':>13}  ranks after"
    )
    for row in rows:
        print(
            f"{row['order']:>4} {row['link']:>4} {row['time_s']:>6.2f} {row['verdict']:>8} "
            f"{row['task_rank']:>4} {row['redundancy_after']:>10} {row['tip_drift_m']:>13.1e}  "
            f"{row['ranks_after']}"
        )
    for event in controller.events:
        if event.kind != "stop":
            print(f"  t = {event.time:6.2f} s  {event.kind}: {event.detail}")
    last = rows[-1]["time_s"] if rows else 0.0
    upto = log.t <= last + 1e-9
    summary = log.summary()
    print(
        f"EE error up to the last stop {np.max(log.tracking_error[upto]):.1e} m, over the whole "
        f"run {summary['max_tracking_error_m']:.3g} m; saturated periods {summary['saturated_steps']}"
        f"{f' (first at {log.t[log.saturated][0]:.2f} s)' if log.saturated.any() else ''}; "
        f"collided {summary['collided']}"
    )
    print(f"final ranks {report['final_ranks']}, redundancy left {report['final_redundancy']}")
    comparison = compare(args.case, controller, rows)
    for item in comparison.values():
        print(f"[{'agrees' if item['agrees'] else 'DIFFERS'}] {item['published']}: {item['here']}")
    figure_stages(robot, log, controller, center, out / "stages.png")
    figure_timeline(log, controller, center, out / "timeline.png")
    data = {
        "stops": report["stops"],
        "final_ranks": report["final_ranks"],
        "case": args.case,
        "pivot": args.pivot,
        "speed_m_s": SPEED,
        "duration_s": args.duration,
        "stop_details": rows,
        "events": report["events"],
        "no_redundancy_left_at_s": report["no_redundancy_left_at_s"],
        "final_redundancy": report["final_redundancy"],
        "max_tracking_error_up_to_last_stop_m": float(np.max(log.tracking_error[upto])),
        "comparison": comparison,
    }
    (out / "stoppage.json").write_text(json.dumps(data, indent=1) + "\n")
    if args.json:
        Path(args.json).write_text(json.dumps(data, indent=1) + "\n")
    if viewer is not None:
        viewer.stop_recording()
        print(f"wrote the replay {viewer.export_html(args.export_html)}")
        viewer.close()
    print(f"wrote {out}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
