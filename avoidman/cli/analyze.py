"""``avoidman analyze``: per-link avoidance ranks, ellipsoids and the assumptions at one shape."""

from __future__ import annotations

import json
import warnings

import numpy as np

from ..analysis import SingularityWarning, analyze
from ..kinematics import load_robot


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "analyze", help="avoidance analysis of every link at one configuration"
    )
    parser.add_argument(
        "robot", help="bundled name, 'planar:L1,L2,...', example-robot-data name or URDF"
    )
    parser.add_argument("--q", nargs="+", type=float, required=True, help="joint values")
    parser.add_argument("--deg", action="store_true", help="joint values in degrees")
    parser.add_argument("--task", default=None, help="xy | xyz | xy+rz | full")
    parser.add_argument("--ee-frame", default=None, help="end-effector frame")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(handler=run)


def robot_from_argument(text: str, task: str | None = None, ee_frame: str | None = None):
    """``planar:1,1,1,1`` loads a planar arm with those lengths; anything else goes to load_robot."""
    if text.startswith("planar:"):
        try:
            lengths = [float(x) for x in text.split(":", 1)[1].split(",")]
        except ValueError as error:
            raise ValueError(f"planar lengths must be numbers, got {text!r}") from error
        return load_robot("planar", lengths=lengths, task=task, load_geometry=False)
    return load_robot(text, task=task, ee_frame=ee_frame, load_geometry=False)


def report(robot, q) -> dict:
    """The analysis as plain data (the JSON schema of ``avoidman analyze --json``)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SingularityWarning)
        result = analyze(robot, q)
    bands = result.predicted_bands
    links = []
    for i in range(robot.n):
        rank = int(result.rank[i])
        links.append(
            {
                "link": i + 1,
                "rank": rank,
                "predicted_rank": [int(bands[i, 0]), int(bands[i, 1])],
                "kind": str(result.kind[i]),
                "singular_values": [float(s) for s in result.singular_values[i, :rank]],
                "volume": float(result.volume[i]),
                "stoppable": bool(result.stoppable[i]),
            }
        )
    return {
        "robot": robot.name,
        "task": robot.task,
        "n": robot.n,
        "m": robot.m,
        "q": [float(x) for x in q],
        "links": links,
        "part_non_singular": bool(result.part_non_singular),
        "all_non_singular": bool(result.all_non_singular),
        "ee_position": [float(x) for x in result.ee_position],
        "ee_rank": int(result.ee_rank),
        "rank_tolerance": float(result.tolerance),
        "warnings": [str(w.message) for w in caught],
    }


def run(args) -> int:
    robot = robot_from_argument(args.robot, args.task, args.ee_frame)
    q = np.deg2rad(args.q) if args.deg else np.asarray(args.q, dtype=float)
    data = report(robot, robot.check_q(q, "--q"))
    if args.json:
        print(json.dumps(data, indent=2))
        return 0
    print(f"{robot.name}: n = {robot.n} joints, task {robot.task} (m = {robot.m})")
    print(
        f"{'link':>4}  {'rank':>4}  {'predicted':>9}  {'kind':<8}  {'volume':>11}  singular values"
    )
    for link in data["links"]:
        low, high = link["predicted_rank"]
        band = f"{low}" if low == high else f"{low}..{high}"
        values = " ".join(f"{s:.4g}" for s in link["singular_values"]) or "-"
        print(
            f"{link['link']:>4}  {link['rank']:>4}  {band:>9}  {link['kind']:<8}  "
            f"{link['volume']:>11.4g}  {values}"
        )
    verdict = {True: "holds", False: "does not hold"}
    print(f"part-non-singular assumption: {verdict[data['part_non_singular']]}")
    print(f"all-non-singular assumption:  {verdict[data['all_non_singular']]}")
    print("(the predicted ranks are guaranteed only where an assumption holds)")
    x, y, z = data["ee_position"]
    print(f"end-effector position: ({x:.4f}, {y:.4f}, {z:.4f}) m")
    for message in data["warnings"]:
        print(f"warning: {message}")
    return 0
