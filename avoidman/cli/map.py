"""``avoidman map``: a distribution map of ¹E, ¹E′ or ¹S for a planar arm, as a PNG and its peaks."""

from __future__ import annotations

import numpy as np

from .._validation import check_count, finite_array
from ..errors import InputError, UnreachableError
from . import output
from .analyze import robot_from_argument

UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "map",
        help="distribution map of an index over two free joints of a planar arm",
        description="Evaluate AMSI (¹E), the singular-value sum (¹E′) or AMSIP (¹S) on a grid "
        "over two free joints with the EE held on a target; write a PNG and print the peaks.",
    )
    parser.add_argument(
        "robot", help="bundled planar name (planar4, planar7) or 'planar:L1,L2,...' (metres)"
    )
    parser.add_argument(
        "--target", nargs=2, type=float, required=True, metavar=("X", "Y"), help="EE target"
    )
    parser.add_argument("--index", choices=("amsi", "sv_sum", "amsip"), default="amsi")
    parser.add_argument(
        "--scenario", default=None, help="scenario name or TOML path (its scene, for amsip)"
    )
    parser.add_argument(
        "--unit",
        choices=tuple(UNITS),
        default="m",
        help="unit of --target and of the reported values (default m)",
    )
    parser.add_argument("--branch", choices=("+", "-", "best"), default="+")
    parser.add_argument("--step", type=float, default=1.0, help="grid step in degrees")
    parser.add_argument(
        "--joints", nargs=2, type=int, default=(1, 2), metavar=("J1", "J2"), help="grid joints"
    )
    parser.add_argument("--peaks", type=int, default=4, help="how many peaks to print and mark")
    parser.add_argument("--out", required=True, help="output PNG file")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    parser.set_defaults(handler=run)


def _scene(name: str | None):
    if name is None:
        return None
    from ..scenario import load_scenario

    return load_scenario(name).scene.at(0.0)  # a moving world as it is at t = 0


def image_suffixes() -> tuple[str, ...]:
    """The file suffixes matplotlib writes (``.png``, ``.pdf``, ``.svg``, ...)."""
    from matplotlib.backend_bases import FigureCanvasBase

    return tuple(f".{kind}" for kind in FigureCanvasBase.get_supported_filetypes())


def check_target(robot, target) -> None:
    """Refuse a target outside the arm's reach (:func:`avoidman.sim.paths.reach_bounds`: the
    annulus max(0, 2 max l − Σ l) ≤ ‖r‖ ≤ Σ l of a planar arm).

    Raises:
        UnreachableError: the target lies outside it (naming ``--target``).
    """
    from ..sim.paths import reach_bounds

    if robot.planar_lengths is None:
        return  # distribution_map refuses a non-planar robot itself
    reach = reach_bounds(robot)
    distance = float(reach.distance(target))
    if not reach.inner - 1e-12 <= distance <= reach.outer + 1e-12:
        raise UnreachableError(
            f"the EE of {robot.name} reaches {reach.inner:g} m to {reach.outer:g} m from its base; "
            f"the target ({', '.join(f'{x:g}' for x in target)}) m is {distance:g} m away",
            name="--target",
        )


def run(args) -> int:
    from ..optimize.maps import distribution_map
    from ..viz.plots import draw_planar_arm, draw_scene, new_figure, plot_map, save_figure

    out = output.check_output_file(args.out, "--out", image_suffixes())
    check_count(args.peaks, "--peaks")
    unit = UNITS[args.unit]
    target = finite_array(args.target, "--target") * unit
    robot = robot_from_argument(args.robot)
    scene = _scene(args.scenario)
    if args.index == "amsip" and scene is None:
        raise InputError(
            "--index amsip needs --scenario (the working objects and shells)", name="--scenario"
        )
    check_target(robot, target)
    dmap = distribution_map(
        robot,
        target,
        index=args.index,
        scene=scene,
        joints=tuple(args.joints),
        step_deg=args.step,
        branch=args.branch,
        length_unit=unit,
        progress=not args.no_progress,
    )
    if not dmap.reachable.any():
        raise UnreachableError(
            f"no cell of the {args.step:g}-degree grid puts the EE on the target "
            f"{tuple(args.target)} {args.unit}",
            name="--target",
        )
    peaks = dmap.peaks(args.peaks) if args.peaks else []
    figure = new_figure(12.0, 5.0)
    map_axes, arm_axes = figure.subplots(1, 2)
    plot_map(map_axes, dmap, peaks=peaks)
    if scene is not None:
        draw_scene(arm_axes, scene, unit)
    if peaks:
        draw_planar_arm(arm_axes, robot, peaks[0].q, length_unit=unit, target=target)
        arm_axes.set_title(f"peak 1: {peaks[0].value:.6g}")
    arm_axes.set_xlabel(f"x [{args.unit}]")
    arm_axes.set_ylabel(f"y [{args.unit}]")
    save_figure(figure, out)

    print(dmap)
    print(f"reachable cells: {int(dmap.reachable.sum())} of {dmap.values.size}")
    for number, peak in enumerate(peaks, start=1):
        degrees = ", ".join(f"{x:7.1f}" for x in np.rad2deg(peak.q))
        print(f"peak {number}: {args.index} = {peak.value:.6g}   q = [{degrees}] deg")
    print(f"wrote {out}")
    return 0
