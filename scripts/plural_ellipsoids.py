"""First and second avoidance ellipsoids of the planar 7-link arm (docs/theory.md §3, §7).

    python scripts/plural_ellipsoids.py [--out DIR] [--json FILE]

The thesis's chapter 7 (Figs 7.8/7.9) draws, for a planar 7-link arm with 0.2 m links (task xy)
at q = (0.698, 1.396, −1.920, 2.094, −1.920, 1.745, −1.745) rad, the first avoidance ellipsoids
of ¹M_i = J_i L_n and the second ones after a first task on link 3,

.. math::

    {}^2M_j = J_j L_n (I - {}^1M_3^+\\, {}^1M_3),

and prints the projector ²M_4 ²M_4⁺ = [[0.586824, 0.492404], [0.492404, 0.413176]]: the
avoidance velocities of link 4's tip still realizable once link 3's task is served.

Those printed values are cos²40°, sin 40° cos 40° and sin²40°: the projector onto the line at
40°, perpendicular to link 4, whose absolute angle is q_1 + … + q_4 = 130°. With link 3's tip
held, the tip of link 4 can only turn about it. The radians of the text are the degrees
(40, 80, −110, 120, −110, 100, −100) rounded to three decimals. So the script computes both
configurations: the exact degrees reproduce the printed matrix to its six decimals; the rounded
radians put link 4 at 129.95° and move the entries by about 1e-3.

Prints the ranks, kinds and semi-axes of both stages, the first stage's ranks beside the bands
the theorem predicts, ²M_4 ²M_4⁺ for both configurations beside the published matrix and beside
the closed form (the projector onto the normal of link 4), and ``[agrees]`` / ``[DIFFERS]`` lines.
Writes to DIR (default ``out/plural_ellipsoids/``) ``fig7_8_7_9.png``: the arm with the first
ellipsoids (left) and the second ones after the task on link 3 (right).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

import avoidman as am
from avoidman.nullspace import range_projector
from avoidman.viz.plots import draw_planar_arm, new_figure, save_figure

#: Fig. 7.8's configuration as printed (rad) and the degrees it rounds.
Q_PRINTED = (0.698, 1.396, -1.920, 2.094, -1.920, 1.745, -1.745)
Q_DEGREES = (40.0, 80.0, -110.0, 120.0, -110.0, 100.0, -100.0)
FIRST_TASK = 3
LINK = 4
PUBLISHED = np.array([[0.586824, 0.492404], [0.492404, 0.413176]])
#: The printed matrix has six decimals.
PRINTED_TOLERANCE = 5e-7


def stages(robot, q):
    """The first analysis and the second after the task on link 3."""
    return am.plural(robot, q, order=[FIRST_TASK])


def realizable_projector(stage, link: int) -> np.ndarray:
    """ᵅM_j ᵅM_j⁺ from the matrix's singular vectors above the rank tolerance (numpy's ``pinv``
    of a rank-1 matrix whose second singular value is rounding noise would invert the noise)."""
    return range_projector(stage.M[link - 1], stage.tolerance)


def normal_projector(q, link: int) -> np.ndarray:
    """Closed form: the projector onto the normal of ``link``, whose angle is q_1 + … + q_link.

    With the tip of the link before it held, a link's tip can only turn about that point, so its
    realizable avoidance velocities lie on the normal of the link.
    """
    angle = float(np.sum(q[:link]))
    normal = np.array([-np.sin(angle), np.cos(angle)])
    return np.outer(normal, normal)


def describe(stage, title: str) -> list[str]:
    lines = [title]
    for i in range(stage.rank.size):
        sigma = stage.singular_values[i, : stage.rank[i]]
        done = " (task done)" if i + 1 in stage.done else ""
        values = " ".join(f"{s:.4f}" for s in sigma) or "-"
        lines.append(
            f"  link {i + 1}: rank {stage.rank[i]}  {stage.kind[i]:<8} semi-axes {values} m/rad"
            f"{done}"
        )
    return lines


def figure(robot, analyses, path: Path, scale: float) -> None:
    fig = new_figure(8.5, 6.4)
    axes = fig.subplots(1, 2, sharex=True, sharey=True)
    titles = (
        "first avoidance ellipsoids ¹M_i (Fig. 7.8)",
        f"second ellipsoids ²M_j after a task on link {FIRST_TASK} (Fig. 7.9)",
    )
    for ax, stage, title in zip(axes, analyses, titles, strict=True):
        draw_planar_arm(ax, robot, stage.q, stage, ellipse_scale=scale, alpha=0.45)
        ranks = " ".join(str(int(r)) for r in stage.rank)
        ax.set_title(f"{title}\nranks {ranks}", fontsize=9)
        ax.set_xlabel("x [m]")
        ax.grid(alpha=0.3)
    tip = analyses[1].tips[FIRST_TASK, :2]
    axes[1].plot(*tip, "x", color="k", ms=10, mew=2, zorder=6)
    axes[0].set_ylabel("y [m]")
    fig.suptitle(
        f"planar 7-link arm, 0.2 m links, q = {list(Q_DEGREES)} deg\nellipses drawn at "
        f"{scale:g} m per m/rad"
    )
    save_figure(fig, path)


def compare(first, second, projectors: dict) -> dict:
    bands = first.predicted_bands
    inside = bool(np.all((first.rank >= bands[:, 0]) & (first.rank <= bands[:, 1])))
    out = {
        "first_stage_in_bands": {
            "published": "the first ranks lie in the bands the theorem predicts",
            "here": f"ranks {first.rank.tolist()}, bands "
            f"{[f'{lo}' if lo == hi else f'{lo}..{hi}' for lo, hi in bands.tolist()]}, "
            f"part-non-singular {bool(first.part_non_singular)}",
            "agrees": inside,
        }
    }
    for name, matrix in projectors.items():
        error = float(np.max(np.abs(matrix - PUBLISHED)))
        out[f"projector_{name}"] = {
            "published": f"²M_4 ²M_4⁺ = {PUBLISHED.tolist()}",
            "here": f"{name}: {np.round(matrix, 6).tolist()}, largest difference {error:.1e}",
            "agrees": error <= PRINTED_TOLERANCE,
        }
    out["link_4_rank_after_link_3"] = {
        "published": "after the task on link 3, link 4 keeps a segment (²M_4 ²M_4⁺ has rank 1)",
        "here": f"rank ²M_4 = {int(second.rank[LINK - 1])}, kind {second.kind[LINK - 1]}",
        "agrees": int(second.rank[LINK - 1]) == 1,
    }
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/plural_ellipsoids", help="output directory")
    parser.add_argument("--json", default=None, help="write ranks, axes and projectors to FILE")
    parser.add_argument("--scale", type=float, default=0.5, help="drawing scale of the ellipses")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    robot = am.load_robot("planar7")
    configurations = {
        "exact degrees": np.deg2rad(Q_DEGREES),
        "printed radians": np.asarray(Q_PRINTED),
    }
    results = {name: stages(robot, q) for name, q in configurations.items()}
    first, second = results["exact degrees"]
    print(f"planar 7-link arm, 0.2 m links, task xy, q = {list(Q_DEGREES)} deg")
    for line in describe(first, "first stage ¹M_i:") + describe(
        second, f"second stage ²M_j after a task on link {FIRST_TASK}:"
    ):
        print(line)
    differing = {
        name: np.flatnonzero(r[0].rank != first.rank).tolist()
        + np.flatnonzero(r[1].rank != second.rank).tolist()
        for name, r in results.items()
    }
    print(
        f"ranks at the printed radians: the same as at the exact degrees: {not differing['printed radians']}"
    )

    projectors = {name: realizable_projector(r[1], LINK) for name, r in results.items()}
    closed = {name: normal_projector(q, LINK) for name, q in configurations.items()}
    print(f"\n²M_4 ²M_4⁺ (published: {PUBLISHED.tolist()})")
    for name, matrix in projectors.items():
        print(
            f"  {name:<16} {np.round(matrix, 6).tolist()}  (closed form, normal of link 4 at "
            f"{np.rad2deg(np.sum(configurations[name][:LINK])) - 90:.3f} deg: "
            f"{np.round(closed[name], 6).tolist()}, difference "
            f"{np.max(np.abs(matrix - closed[name])):.1e})"
        )
    comparison = compare(first, second, projectors)
    figure(robot, results["exact degrees"], out / "fig7_8_7_9.png", args.scale)
    for item in comparison.values():
        print(f"[{'agrees' if item['agrees'] else 'DIFFERS'}] {item['published']}: {item['here']}")
    print(
        "(the printed radians are the degrees rounded to 3 decimals; only the exact degrees can "
        "give the printed six decimals)"
    )
    if args.json:
        report = {
            name: {
                "q": configurations[name].tolist(),
                "first_ranks": r[0].rank.tolist(),
                "second_ranks": r[1].rank.tolist(),
                "first_semi_axes": r[0].singular_values.tolist(),
                "second_semi_axes": r[1].singular_values.tolist(),
                "projector_M4": projectors[name].tolist(),
            }
            for name, r in results.items()
        }
        report["published_projector_M4"] = PUBLISHED.tolist()
        report["comparison"] = comparison
        Path(args.json).write_text(json.dumps(report, indent=1) + "\n")
    print(f"wrote {out}/fig7_8_7_9.png" + (f" and {args.json}" if args.json else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
