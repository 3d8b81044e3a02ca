"""``avoidman view``: one shape of a robot with its avoidance ellipsoids in the meshcat viewer."""

from __future__ import annotations

import numpy as np

from .._validation import check_finite
from ..errors import InputError
from . import _live, output


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "view",
        help="show one shape and its avoidance ellipsoids in the browser (meshcat)",
        description=(
            "Start a meshcat server on 127.0.0.1, print its URL and show ROBOT at --q with the "
            "avoidance ellipsoid at every link tip (green: complete, magenta: partial). From "
            "another machine, open it through an SSH tunnel: ssh -L 7000:127.0.0.1:7000 HOST."
        ),
    )
    parser.add_argument(
        "robot", metavar="ROBOT", help="bundled name, example-robot-data name or URDF path"
    )
    parser.add_argument(
        "--q",
        required=True,
        nargs="+",
        metavar="Q",
        help="joint values, n numbers (spaces or commas), radians unless --deg",
    )
    parser.add_argument("--deg", action="store_true", help="--q is in degrees")
    parser.add_argument(
        "--no-ellipsoids", action="store_true", help="do not draw the avoidance ellipsoids"
    )
    parser.add_argument(
        "--manipulability",
        action="store_true",
        help="also draw the manipulability ellipsoids of J_i",
    )
    parser.add_argument(
        "--order",
        nargs="+",
        default=None,
        metavar="LINK",
        help="draw the stage after prioritised tasks on these links ('3 4' or '3,4')",
    )
    parser.add_argument(
        "--scale",
        type=float,
        default=None,
        help="drawn length per unit singular value (default: the robot's, a fifth of its reach)",
    )
    parser.add_argument(
        "--export-html", metavar="FILE", help="also write a self-contained HTML file"
    )
    _live.add_hold_options(parser, "drawing")
    _live.add_port_options(parser)
    parser.set_defaults(handler=run)


def parse_q(values: list[str], n: int, degrees: bool) -> np.ndarray:
    """Joint values from the command line ("0.1 0.2" or "0.1,0.2"), in radians.

    Raises:
        InputError: not finite real numbers, or not n of them (naming ``--q``).
    """
    parts = [p for v in values for p in v.replace(",", " ").split()]
    try:
        q = np.array([float(p) for p in parts])
    except ValueError:
        raise InputError(f"must be numbers, got {' '.join(values)!r}", name="--q") from None
    if q.shape != (n,):
        raise InputError(f"needs {n} joint values for this robot, got {q.size}", name="--q")
    check_finite(q, "--q")
    return np.radians(q) if degrees else q


def stage_to_show(robot, q: np.ndarray, order) -> object:
    """The analysis whose ellipsoids ``view`` draws: the first one, or with ``--order`` the
    stage after the tasks on those links (docs/theory.md §3; a served link has none)."""
    if order is None:
        return None  # the viewer analyses q itself
    from ..analysis import plural
    from .analyze import parse_order

    return plural(robot, q, parse_order(order, robot.n))[-1]


def run(args) -> int:
    from ..kinematics import load_robot
    from ..viz.meshcat import Viewer

    _live.check_live_options(args)
    if args.export_html:
        output.check_output_file(args.export_html, "--export-html")
    robot = load_robot(args.robot)
    q = parse_q(args.q, robot.n, args.deg)
    analysis = stage_to_show(robot, q, args.order)
    viewer = Viewer(
        robot,
        port=args.port,
        open_browser=args.open,
        ellipsoid_scale=args.scale,
        show_ellipsoids=not args.no_ellipsoids,
        show_manipulability=args.manipulability,
    )
    try:
        viewer.display(q, analysis, force=True)
        if args.export_html:
            print(f"wrote {viewer.export_html(args.export_html)}")
        if not viewer.live:
            return 0 if args.export_html else 1
        return _live.hold(viewer, args, "the view", "view")
    finally:
        viewer.close()
