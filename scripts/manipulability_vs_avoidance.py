"""Classical manipulability against avoidance manipulability, planar 4-link arm (docs/theory.md §7).

    python scripts/manipulability_vs_avoidance.py [--out DIR] [--json FILE] [--step M]

The thesis's chapter 7 compares, on a planar 4-link arm with 0.25 m links and the task xy, the
classical manipulability ellipses of the link tips, ``{J_i q̇ : ‖q̇‖ ≤ 1}`` (docs/theory.md §4),
with the avoidance ellipses of the same tips, ``{¹M_i l : ‖l‖ ≤ 1}`` with ¹M_i = J_i L_n (§3):

- Figs 7.3/7.4: at q = (1.396, −0.524, −0.631, −1.153) rad (EE at (0.6, 0.3) m) both kinds of
  ellipse at every tip. Published: the avoidance ellipses are segments at links 1 and 3 and a
  complete ellipse at link 2.
- Figs 7.5–7.7: link 2's two ellipses with the EE at (0.3, 0), (0.6, 0) and (0.9, 0), and both
  measures of link 2 — the ellipse areas π σ_1 σ_2 of J_2 and of ¹M_2 — as the EE moves along
  the x-axis from 0 to 1.0 m. Published: link 2's manipulability stays high over the whole
  range, its avoidance manipulability falls quickly as the EE moves out.

The text gives the shape at (0.3, 0), q = (1.745, −1.047, −1.393, −1.037) rad, but not how the
arm moves along the axis. This script follows the axis from that shape with the minimum-norm
solution q̇ = J_n⁺ (ṙ_d + K_p (r_d − r)) — the controller ``none`` in the project's control loop,
with no shape motion of its own — outwards to x = 1.0 m and inwards to x = 0, at 0.01 m/s. It is
the natural reading: any other null-space motion would be a choice the text does not make.
At x = 1.0 m the arm is fully stretched, the EE Jacobian is singular and every joint angle is 0,
so J_2 (which depends on q_2 alone: σ_1 σ_2 = l_1 l_2 |sin q_2|) and ¹M_2 both vanish there; the
minimum-norm motion cannot reach x = 1.0 exactly (the loop's joint velocity limits bound it, and
the EE lags by the amount printed). "Stays high" is checked on 0 ≤ x ≤ 0.95 m, where the
stretch does not yet force q_2 to zero.

Writes to DIR (default ``out/manipulability_vs_avoidance/``): ``fig7_3_7_4.png`` (both kinds of
ellipse at Fig. 7.3's shape), ``fig7_5_7_7.png`` (link 2's ellipses at the three EE points),
``sweep.png`` (both measures of link 2 against x). ``--json FILE`` writes
``{"ranks": [...], "sweep": {"x": [...], "manipulability_link2": [...],
"avoidance_link2": [...]}}`` (ranks of ¹M_1 .. ¹M_4 at Fig. 7.3's shape; areas in m²) with the
manipulability ranks, the EE lag and the comparison besides.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

import numpy as np

import avoidman as am
from avoidman.analysis import SingularityWarning
from avoidman.control import NoPreview
from avoidman.indices.manipulability import manipulability_ellipsoids
from avoidman.nullspace import ellipsoid_measure
from avoidman.sim import Polyline, simulate
from avoidman.viz.plots import (
    draw_ellipse,
    draw_planar_arm,
    draw_target,
    link_color,
    new_figure,
    save_figure,
)

LENGTHS = (0.25, 0.25, 0.25, 0.25)
#: Fig. 7.3's shape (rad, as printed) and its EE.
Q_FIG_7_3 = (1.396, -0.524, -0.631, -1.153)
EE_FIG_7_3 = (0.6, 0.3)
#: The published shape at (0.3, 0) where the sweep starts.
Q_SWEEP_START = (1.745, -1.047, -1.393, -1.037)
SWEEP_START_X = 0.3
SWEEP_RANGE = (0.0, 1.0)
FIGURE_X = (0.3, 0.6, 0.9)
#: "Stays high" is judged where the stretch does not force q2 to zero.
HIGH_RANGE = (0.0, 0.95)
SPEED = 0.01  # m/s along the axis
MANIPULABILITY_COLOR = "tab:cyan"


def link_areas(robot, q) -> tuple[np.ndarray, np.ndarray]:
    """Areas of the manipulability and avoidance ellipses of every link, (B, n) each (m²/rad²).

    .. math::

        A_i = \\pi\\, \\sigma_1 \\sigma_2

    of J_i and of ¹M_i: the strict measure of docs/theory.md §4, zero for a segment (so a rank
    drop shows as a zero area rather than as a length in other units).
    """
    manipulability = manipulability_ellipsoids(robot, q)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SingularityWarning)  # the stretched end of the sweep
        avoidance = am.analyze(robot, q)
    manip = ellipsoid_measure(manipulability.singular_values, manipulability.rank, strict=True)
    avoid = ellipsoid_measure(avoidance.singular_values, avoidance.rank, strict=True)
    return manip, avoid


def sweep(robot, step: float, progress: bool = False) -> dict:
    """Link 2's two measures with the EE on the x-axis, minimum-norm motion from the published
    shape at x = 0.3 m outwards to 1.0 m and inwards to 0 (``NoPreview``: v = 0).

    Returns:
        ``{"x": desired x, "ee_x": the EE's x, "lag": ‖r_d − r‖, "q": shapes,
        "manipulability_link2", "avoidance_link2"}`` sorted by x (arrays).
    """
    q0 = np.asarray(Q_SWEEP_START)
    start = robot.ee_position(q0)[:2]
    rows = []
    for end in (SWEEP_RANGE[1], SWEEP_RANGE[0]):
        # the printed shape puts the EE 0.09 mm off (0.3, 0): a first step onto the axis
        path = Polyline([start, (SWEEP_START_X, 0.0), (end, 0.0)], speed=SPEED)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SingularityWarning)
            log = simulate(robot, path, NoPreview(), q0=q0, progress=progress, seed=0)
        count = round(abs(end - SWEEP_START_X) / step)
        wanted = SWEEP_START_X + np.sign(end - SWEEP_START_X) * step * np.arange(count + 1)
        for x in wanted:
            k = int(np.argmin(np.abs(log.target[:, 0] - x)))
            rows.append((x, log.tips[k, -1, 0], log.tracking_error[k], log.q[k]))
    rows.sort(key=lambda row: row[0])
    x, ee_x, lag, q = (np.array(column) for column in zip(*rows, strict=True))
    x, unique = np.unique(np.round(x, 10), return_index=True)
    q = q[unique]
    manip, avoid = link_areas(robot, q)
    return {
        "x": x,
        "ee_x": ee_x[unique],
        "lag": lag[unique],
        "q": q,
        "manipulability_link2": manip[:, 1],
        "avoidance_link2": avoid[:, 1],
    }


def draw_both(ax, robot, q, links, scale: float, title: str) -> None:
    """The arm with the avoidance ellipses (link colours) and the manipulability ellipses (cyan
    outlines) of ``links``."""
    analysis = am.analyze(robot, q)
    manipulability = manipulability_ellipsoids(robot, q)
    draw_planar_arm(ax, robot, q, analysis, ellipses=False)
    for link in links:
        tip = analysis.tips[link, :2]
        draw_ellipse(
            ax, manipulability.ellipsoid(link), tip, scale, MANIPULABILITY_COLOR, 0.12, lw=1.2
        )
        draw_ellipse(ax, analysis.ellipsoid(link), tip, scale, link_color(link), 0.45)
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)


def figure_7_3(robot, path: Path, scale: float) -> None:
    q = np.asarray(Q_FIG_7_3)
    analysis = am.analyze(robot, q)
    manipulability = manipulability_ellipsoids(robot, q)
    figure = new_figure(11.0, 5.0)
    left, right = figure.subplots(1, 2, sharex=True, sharey=True)
    draw_planar_arm(left, robot, q, analysis, ellipses=False, target=EE_FIG_7_3)
    for link in range(1, robot.n + 1):
        tip = analysis.tips[link, :2]
        draw_ellipse(left, manipulability.ellipsoid(link), tip, scale, link_color(link), 0.3)
    left.set_title("manipulability ellipses of J_i (Fig. 7.3)", fontsize=9)
    draw_planar_arm(right, robot, q, analysis, ellipse_scale=scale, target=EE_FIG_7_3, alpha=0.45)
    kinds = ", ".join(f"{i + 1}: {analysis.kind[i]}" for i in range(robot.n - 1))
    right.set_title(f"avoidance ellipses of ¹M_i (Fig. 7.4)\n{kinds}", fontsize=9)
    for ax in (left, right):
        ax.set_xlabel("x [m]")
        ax.grid(alpha=0.3)
    left.set_ylabel("y [m]")
    figure.suptitle(f"planar 4-link arm, 0.25 m links, drawn at {scale:g} m per m/rad")
    save_figure(figure, path)


def figure_7_5(robot, data: dict, path: Path, scale: float) -> None:
    figure = new_figure(13.0, 3.9)
    axes = figure.subplots(1, len(FIGURE_X), sharex=True, sharey=True)
    for ax, x in zip(axes, FIGURE_X, strict=True):
        k = int(np.argmin(np.abs(data["x"] - x)))
        draw_both(
            ax,
            robot,
            data["q"][k],
            [2],
            scale,
            f"EE at ({x:g}, 0): link 2 manipulability {data['manipulability_link2'][k]:.4f},"
            f"\navoidance {data['avoidance_link2'][k]:.4f} m²",
        )
        draw_target(ax, (x, 0.0))
    figure.suptitle(
        "link 2: manipulability (cyan) and avoidance (orange) ellipses, Figs 7.5-7.7 "
        f"(drawn at {scale:g} m per m/rad)"
    )
    save_figure(figure, path)


def figure_sweep(data: dict, path: Path) -> None:
    figure = new_figure(7.5, 4.2)
    ax = figure.subplots()
    ax.plot(
        data["x"],
        data["manipulability_link2"],
        color=MANIPULABILITY_COLOR,
        lw=2,
        label="manipulability of link 2 (area of J_2's ellipse)",
    )
    ax.plot(
        data["x"],
        data["avoidance_link2"],
        color=link_color(2),
        lw=2,
        label="avoidance manipulability of link 2 (area of ¹M_2's ellipse)",
    )
    for x in FIGURE_X:
        ax.axvline(x, color="0.6", lw=0.8, ls=":")
    ax.set_xlabel("EE x [m] (y = 0), minimum-norm motion from the published shape at 0.3 m")
    ax.set_ylabel("ellipse area [m²/rad²]")
    ax.set_xlim(*SWEEP_RANGE)
    ax.set_ylim(bottom=0.0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    save_figure(figure, path)


def compare(robot, data: dict) -> dict:
    """The published statements, one by one, with what this run shows."""
    analysis = am.analyze(robot, np.asarray(Q_FIG_7_3))
    ee = analysis.ee_position[:2]
    out = {}
    out["ee_fig_7_3"] = {
        "published": "the EE of Fig. 7.3's shape is at (0.6, 0.3) m",
        "here": f"({ee[0]:.4f}, {ee[1]:.4f}) m, {1000 * np.linalg.norm(ee - EE_FIG_7_3):.2f} mm "
        "away (the angles are printed to 3 decimals)",
        "agrees": bool(np.linalg.norm(ee - EE_FIG_7_3) < 1e-3),
    }
    kinds = [str(k) for k in analysis.kind[:3]]
    out["kinds_fig_7_4"] = {
        "published": "avoidance ellipses: segments at links 1 and 3, a complete ellipse at link 2",
        "here": f"links 1-3: {', '.join(kinds)} (ranks {analysis.rank[:3].tolist()})",
        "agrees": kinds == ["partial", "complete", "partial"]
        and analysis.rank[[0, 2]].tolist() == [1, 1],
    }
    x, manip, avoid = data["x"], data["manipulability_link2"], data["avoidance_link2"]
    inside = (x >= HIGH_RANGE[0] - 1e-9) & (x <= HIGH_RANGE[1] + 1e-9)
    low = manip[inside].min() / manip.max()
    out["manipulability_stays_high"] = {
        "published": "link 2's manipulability stays high over the whole range",
        "here": f"over {HIGH_RANGE[0]:g}-{HIGH_RANGE[1]:g} m its smallest value is "
        f"{100 * low:.0f} % of its largest ({manip.max():.4f} m²); at x = {x[-1]:g} m "
        f"{manip[-1]:.4f} (the stretch forces q2 to 0 there)",
        "agrees": bool(low >= 0.5),
    }
    at = {v: int(np.argmin(np.abs(x - v))) for v in (SWEEP_START_X, 0.9)}
    drop_avoid = avoid[at[0.9]] / avoid[at[SWEEP_START_X]]
    drop_manip = manip[at[0.9]] / manip[at[SWEEP_START_X]]
    falling = bool(np.all(np.diff(avoid[inside]) < 0))
    out["avoidance_falls_quickly"] = {
        "published": "link 2's avoidance manipulability falls quickly as the EE moves out",
        "here": f"from x = 0.3 to 0.9 m it falls to {100 * drop_avoid:.0f} % (manipulability: "
        f"{100 * drop_manip:.0f} %); it {'falls' if falling else 'does not fall'} "
        f"monotonically over {HIGH_RANGE[0]:g}-{HIGH_RANGE[1]:g} m "
        f"({avoid[0]:.4f} at x = 0, {avoid[inside][-1]:.4f} m² at {x[inside][-1]:g} m)",
        "agrees": bool(falling and drop_avoid <= 0.25 and drop_manip >= 0.5),
    }
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/manipulability_vs_avoidance", help="output directory")
    parser.add_argument("--json", default=None, help="write the ranks and the sweep to FILE")
    parser.add_argument("--step", type=float, default=0.01, help="sweep sampling along x (m)")
    parser.add_argument("--scale", type=float, default=0.3, help="drawing scale of the ellipses")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    args = parser.parse_args(argv)
    if not 0 < args.step <= 0.1:
        parser.error(f"--step must be in (0, 0.1] m, got {args.step}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    robot = am.load_robot("planar", lengths=list(LENGTHS))

    q = np.asarray(Q_FIG_7_3)
    analysis = am.analyze(robot, q)
    manipulability = manipulability_ellipsoids(robot, q)
    print(
        f"planar 4-link arm, links {LENGTHS[0]:g} m, task xy; Fig. 7.3's q = {list(Q_FIG_7_3)} rad"
    )
    print(
        f"{'link':>4}  {'J_i rank':>8}  {'J_i semi-axes [m/rad]':>22}  {'¹M_i rank':>9}  {'kind':<8}  ¹M_i semi-axes [m/rad]"
    )
    for i in range(robot.n):
        ms = manipulability.singular_values[i, : manipulability.rank[i]]
        av = analysis.singular_values[i, : analysis.rank[i]]
        print(
            f"{i + 1:>4}  {manipulability.rank[i]:>8}  {' '.join(f'{s:.4f}' for s in ms):>22}  "
            f"{analysis.rank[i]:>9}  {analysis.kind[i]:<8}  {' '.join(f'{s:.4f}' for s in av) or '-'}"
        )

    data = sweep(robot, args.step, progress=not args.quiet)
    print(
        f"\nlink 2 along the x-axis (minimum-norm motion from q = {list(Q_SWEEP_START)} at x = 0.3 m)"
    )
    print(
        f"{'x [m]':>6}  {'manipulability [m²/rad²]':>19}  {'avoidance [m²/rad²]':>14}  {'EE lag [m]':>10}"
    )
    marks = np.unique(np.round(np.r_[np.arange(0.0, 1.0 + 1e-9, 0.1), FIGURE_X, 0.95, 0.99], 6))
    for x in marks:
        k = int(np.argmin(np.abs(data["x"] - x)))
        print(
            f"{data['x'][k]:>6.2f}  {data['manipulability_link2'][k]:>19.5f}  "
            f"{data['avoidance_link2'][k]:>14.5f}  {data['lag'][k]:>10.1e}"
        )

    figure_7_3(robot, out / "fig7_3_7_4.png", args.scale)
    figure_7_5(robot, data, out / "fig7_5_7_7.png", args.scale)
    figure_sweep(data, out / "sweep.png")

    comparison = compare(robot, data)
    for item in comparison.values():
        print(f"[{'agrees' if item['agrees'] else 'DIFFERS'}] {item['published']}: {item['here']}")
    if args.json:
        report = {
            "ranks": analysis.rank.tolist(),
            "manipulability_ranks": manipulability.rank.tolist(),
            "kinds": [str(k) for k in analysis.kind],
            "sweep": {
                "x": data["x"].tolist(),
                "ee_x": data["ee_x"].tolist(),
                "manipulability_link2": data["manipulability_link2"].tolist(),
                "avoidance_link2": data["avoidance_link2"].tolist(),
                "ee_lag_m": data["lag"].tolist(),
                "q": data["q"].tolist(),
            },
            "comparison": comparison,
        }
        Path(args.json).write_text(json.dumps(report, indent=1) + "\n")
    print(f"wrote {out}/" + (f" and {args.json}" if args.json else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
