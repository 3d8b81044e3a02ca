"""The E map against the S map beside the planar_steps working object, EE at (85, 215) cm.

    python scripts/map_amsi_vs_amsip.py [--out DIR] [--step DEG]

docs/theory.md §7, second experiment: the planar 4-link arm (links 100 cm) holds its EE at
C = (85, 215) cm, the top-left corner of the step of the ``planar_steps`` object. The AMSI map ¹E
ignores the object, so its best shape collides with it (or nearly); the AMSIP map
¹S = ¹E + U penalises the shells around the object, so its best shape keeps clear, at a small
cost in ¹E. Both maps run over (q1, q2) in [0°, 360°) at 1° with the better elbow branch per cell.
Writes ``maps.png`` and ``optima.png`` to DIR (default ``out/map_amsi_vs_amsip/``) and prints the
numbers of both optima.

The scene is that of the bundled ``planar_steps`` scenario (``avoidman.load_scenario``); its
TOML documents the reconstruction of the object.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import avoidman as am
from avoidman.indices import amsi, amsip, potential
from avoidman.optimize.maps import distribution_map
from avoidman.scene import Scene
from avoidman.viz.plots import (
    draw_planar_arm,
    draw_scene,
    draw_target,
    new_figure,
    plot_map,
    save_figure,
)

TARGET_CM = (85.0, 215.0)
UNIT = 0.01  # metres per centimetre
PATH_CM = [(10, 140), (85, 140), (85, 215), (160, 215), (160, 140), (235, 140)]


def load_scene() -> tuple[Scene, str]:
    """The working scene of the bundled ``planar_steps`` scenario, and where it came from."""
    return am.load_scenario("planar_steps").scene, "scenario file planar_steps"


def shape_report(robot, scene, name: str, q: np.ndarray) -> tuple[str, dict]:
    tips = robot.tip_positions(q)
    e = float(amsi(robot, q, length_unit=UNIT))
    u = float(potential(robot, q, scene))
    clearance = float(scene.point_distances(tips).min()) / UNIT
    collisions = scene.collisions(tips)
    where = sorted({c.link for c in collisions})
    lines = [
        f"{name}: q = [" + ", ".join(f"{x:.1f}" for x in np.rad2deg(q)) + "] deg",
        f"  E = {e:.6g}   U = {u:.6g}   S = E + U = {e + u:.6g}",
        f"  closest sample point to the object: {clearance:+.2f} cm "
        + (f"(COLLIDES: links {where})" if collisions else "(no collision)"),
    ]
    return "\n".join(lines), {"E": e, "U": u, "S": e + u, "collides": bool(collisions)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/map_amsi_vs_amsip", help="output directory")
    parser.add_argument("--step", type=float, default=1.0, help="grid step, degrees")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    robot = am.load_robot("planar", lengths=[1, 1, 1, 1])
    scene, source = load_scene()
    target = np.array(TARGET_CM) * UNIT
    common = {"step_deg": args.step, "branch": "best", "length_unit": UNIT}
    e_map = distribution_map(robot, target, "amsi", **common)
    s_map = distribution_map(robot, target, "amsip", scene=scene, **common)
    e_peaks, s_peaks = e_map.peaks(4), s_map.peaks(4)

    figure = new_figure(13.0, 5.2)
    for ax, dmap, peaks in zip(
        figure.subplots(1, 2), (e_map, s_map), (e_peaks, s_peaks), strict=True
    ):
        plot_map(ax, dmap, peaks=peaks)
    save_figure(figure, out / "maps.png")

    figure = new_figure(12.0, 6.0)
    for ax, name, peak in zip(
        figure.subplots(1, 2), ("E", "S"), (e_peaks[0], s_peaks[0]), strict=True
    ):
        draw_scene(ax, scene, UNIT)
        draw_planar_arm(ax, robot, peak.q, length_unit=UNIT, ellipse_scale=0.25)
        draw_target(ax, target, UNIT)
        ax.plot(*np.array(PATH_CM).T, "--", color="tab:red", lw=1, zorder=1)
        ax.set_title(f"best {name} shape ({name} = {peak.value:.4g})")
        ax.set_xlabel("x [cm]")
        ax.set_ylabel("y [cm]")
    save_figure(figure, out / "optima.png")

    print(f"planar 4-link arm, links 100 cm, EE at {TARGET_CM} cm; scene: {source}")
    print(f"  E map: {e_map}")
    print(f"  S map: {s_map}")
    infeasible = (s_map.values < 0) & s_map.reachable
    print(
        f"  reachable cells with S < 0 (too close or colliding): {int(infeasible.sum())} of "
        f"{int(s_map.reachable.sum())}"
    )
    text_e, best_e = shape_report(robot, scene, "best E shape", e_peaks[0].q)
    text_s, best_s = shape_report(robot, scene, "best S shape", s_peaks[0].q)
    print()
    print(text_e)
    print(text_s)
    cost = 100.0 * (1.0 - best_s["E"] / best_e["E"])
    print(
        f"\nthe best S shape gives up {cost:.1f} % of E ({best_s['E']:.6g} vs {best_e['E']:.6g})"
        f" and raises U from {best_e['U']:.6g} to {best_s['U']:.6g}"
    )
    e_at = ", ".join(
        f"{p.value:.5g} (S = {amsip(robot, p.q, scene, length_unit=UNIT):.5g})" for p in e_peaks
    )
    s_at = ", ".join(f"{p.value:.5g} (E = {s_map.terms['E'][p.index]:.5g})" for p in s_peaks)
    print(f"E peaks: {e_at}")
    print(f"S peaks: {s_at}")
    print(f"\nwrote {out / 'maps.png'} and {out / 'optima.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
