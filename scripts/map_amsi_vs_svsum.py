"""The E′ map against the E map of the planar 4-link arm, EE fixed at (100, 100) cm (docs/theory.md §7).

    python scripts/map_amsi_vs_svsum.py [--out DIR] [--step DEG]

Links of 100 cm (``load_robot("planar", lengths=[1, 1, 1, 1])``), values in centimetres
(``length_unit=0.01``). Both maps run over (q1, q2) in [0°, 360°) at 1° with the elbow branch
chosen per cell (``branch="best"``). Writes ``maps.png`` (the two maps with their peaks) and
``optima.png`` (each optimum drawn with its avoidance ellipses) to DIR (default
``out/map_amsi_vs_svsum/``) and prints each optimum's values, q and per-link singular values.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import avoidman as am
from avoidman.indices import amsi, singular_value_sum
from avoidman.optimize.maps import distribution_map
from avoidman.viz.plots import draw_planar_arm, draw_target, new_figure, plot_map, save_figure

TARGET_CM = (100.0, 100.0)
UNIT = 0.01  # metres per centimetre


def describe(robot, name: str, peak) -> str:
    analysis = am.analyze(robot, peak.q)
    e = amsi(robot, peak.q, length_unit=UNIT)
    e_prime = singular_value_sum(robot, peak.q, length_unit=UNIT)
    lines = [
        f"{name} optimum: {peak.value:.6g}   (E = {e:.6g}, E' = {e_prime:.6g})",
        "  q = [" + ", ".join(f"{x:.1f}" for x in np.rad2deg(peak.q)) + "] deg"
        f"   (branch {peak.branch:+d})",
    ]
    for i in range(robot.n - 1):
        sigma = analysis.singular_values[i] / UNIT
        ratio = sigma[1] / sigma[0] if sigma[0] > 0 else 0.0
        unit = "cm^2" if analysis.rank[i] == 2 else "cm"
        lines.append(
            f"  link {i + 1}: {analysis.kind[i]:<8} sigma = [{sigma[0]:7.2f}, {sigma[1]:7.2f}] "
            f"cm/rad  sigma2/sigma1 = {ratio:4.2f}  V = {analysis.volume[i] / UNIT ** analysis.rank[i]:9.1f} {unit}"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/map_amsi_vs_svsum", help="output directory")
    parser.add_argument("--step", type=float, default=1.0, help="grid step, degrees")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    robot = am.load_robot("planar", lengths=[1, 1, 1, 1])
    target = np.array(TARGET_CM) * UNIT
    maps = {
        name: distribution_map(
            robot, target, index=name, step_deg=args.step, branch="best", length_unit=UNIT
        )
        for name in ("sv_sum", "amsi")
    }
    labels = {"sv_sum": "E'", "amsi": "E"}
    optima = {name: dmap.peaks(4) for name, dmap in maps.items()}

    figure = new_figure(13.0, 5.2)
    for ax, (name, dmap) in zip(figure.subplots(1, 2), maps.items(), strict=True):
        plot_map(ax, dmap, peaks=optima[name])
    save_figure(figure, out / "maps.png")

    figure = new_figure(11.0, 5.5)
    for ax, (name, peaks) in zip(figure.subplots(1, 2), optima.items(), strict=True):
        draw_planar_arm(ax, robot, peaks[0].q, length_unit=UNIT, ellipse_scale=0.25)
        draw_target(ax, target, UNIT)
        ax.set_title(f"{labels[name]} optimum ({labels[name]} = {peaks[0].value:.4g})")
        ax.set_xlabel("x [cm]")
        ax.set_ylabel("y [cm]")
    save_figure(figure, out / "optima.png")

    print(f"planar 4-link arm, links 100 cm, EE at {TARGET_CM} cm, grid step {args.step:g} deg")
    for name, dmap in maps.items():
        print(f"  {labels[name]} map: {dmap}")
    for name, peaks in optima.items():
        print()
        print(describe(robot, labels[name], peaks[0]))
        others = ", ".join(f"{p.value:.5g}" for p in peaks[1:])
        print(f"  next peaks of the {labels[name]} map: {others}")
    print(f"\nwrote {out / 'maps.png'} and {out / 'optima.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
