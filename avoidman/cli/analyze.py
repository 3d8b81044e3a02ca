"""``avoidman analyze``: per-link avoidance ranks, ellipsoids and the assumptions at one shape.

With ``--order 3 4`` (or ``--order 3,4``) it prints every stage of the plural analysis too: the
first avoidance matrices, then the matrices after a task on link 3, then after tasks on 3 and 4
(docs/theory.md §3), each with the redundancy left and the links that can still be stopped.
"""

from __future__ import annotations

import json
import warnings

import numpy as np

from .. import nullspace as ns
from .._validation import check_links
from ..analysis import SingularityWarning, analyze, plural
from ..errors import InputError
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
    parser.add_argument(
        "--order",
        nargs="+",
        default=None,
        metavar="LINK",
        help="prioritised tasks on these links (1-based, '3 4' or '3,4'): print every stage",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(handler=run)


def parse_order(values, n: int) -> list[int]:
    """``["3", "4"]`` or ``["3,4"]`` as the link list [3, 4], checked against 1 … n − 1.

    Raises:
        InputError: a value that is not an integer, a link outside 1 … n − 1 (the EE has no
            avoidance task), or a repeated link.
    """
    links = []
    for value in values:
        for part in str(value).split(","):
            part = part.strip()
            if not part:
                continue
            try:
                links.append(int(part))
            except ValueError:
                raise InputError(
                    f"link numbers are 1-based integers, got {part!r}", name="--order"
                ) from None
    if not links:
        raise InputError("give at least one link", name="--order")
    links = check_links(links, n - 1, "--order link")
    if len(set(links)) != len(links):
        raise InputError(f"a link appears twice in {links}", name="--order")
    return links


def robot_from_argument(text: str, task: str | None = None, ee_frame: str | None = None):
    """``planar:1,1,1,1`` loads a planar arm with those lengths; anything else goes to load_robot.

    Raises:
        InputError: planar lengths that are not numbers (load_robot checks the rest).
    """
    if text.startswith("planar:"):
        try:
            lengths = [float(x) for x in text.split(":", 1)[1].split(",")]
        except ValueError:
            raise InputError(
                f"planar lengths must be numbers in metres, got {text!r}", name="ROBOT"
            ) from None
        return load_robot("planar", lengths=lengths, task=task, load_geometry=False)
    return load_robot(text, task=task, ee_frame=ee_frame, load_geometry=False)


def report(robot, q) -> dict:
    """The analysis as plain data (the JSON schema of ``avoidman analyze --json``)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SingularityWarning)
        result = analyze(robot, q)
    bands = result.predicted_bands
    links = link_rows(result)
    for i, link in enumerate(links):
        link["predicted_rank"] = [int(bands[i, 0]), int(bands[i, 1])]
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


def link_rows(analysis) -> list[dict]:
    """Rank, kind, semi-axes, measure and stoppability of every link of one analysis."""
    stoppable = analysis.stoppable
    rows = []
    for i in range(analysis.robot.n):
        rank = int(analysis.rank[i])
        rows.append(
            {
                "link": i + 1,
                "rank": rank,
                "kind": str(analysis.kind[i]),
                "singular_values": [float(x) for x in analysis.singular_values[i, :rank]],
                "volume": float(analysis.volume[i]),
                "stoppable": bool(stoppable[i]),
            }
        )
    return rows


def stages_report(robot, q, order: list[int]) -> list[dict]:
    """Every stage of the plural analysis for ``order`` as plain data (``stages`` in the JSON)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SingularityWarning)  # report() has said it already
        stages = plural(robot, q, order)
    out = []
    for stage in stages:
        links = link_rows(stage)
        for link in links:
            link["done"] = link["link"] in stage.done
        out.append(
            {
                "stage": len(stage.done) + 1,
                "after": list(stage.done),
                "redundancy": int(ns.projector_rank(stage.projector)),
                "links": links,
            }
        )
    return out


def run(args) -> int:
    robot = robot_from_argument(args.robot, args.task, args.ee_frame)
    q = np.deg2rad(args.q) if args.deg else np.asarray(args.q, dtype=float)
    q = robot.check_q(q, "--q")
    order = None if args.order is None else parse_order(args.order, robot.n)
    data = report(robot, q)
    if order is not None:
        data["stages"] = stages_report(robot, q, order)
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
    for stage in data.get("stages", []):
        print_stage(stage)
    return 0


def print_stage(stage: dict) -> None:
    after = ", ".join(map(str, stage["after"]))
    print()
    if not stage["after"]:
        title = "first avoidance matrices"
    else:
        title = (
            f"after {'a task on link' if len(stage['after']) == 1 else 'tasks on links'} {after}"
        )
    print(f"stage {stage['stage']} ({title}): redundancy left {stage['redundancy']}")
    print(
        f"{'link':>4}  {'rank':>4}  {'kind':<8}  {'volume':>11}  {'stoppable':>9}  singular values"
    )
    for link in stage["links"]:
        values = " ".join(f"{s:.4g}" for s in link["singular_values"]) or "-"
        stop = "task done" if link["done"] else ("yes" if link["stoppable"] else "no")
        print(
            f"{link['link']:>4}  {link['rank']:>4}  {link['kind']:<8}  {link['volume']:>11.4g}  "
            f"{stop:>9}  {values}"
        )
