"""The PA10 experiment (docs/theory.md §7) on the ``pa10_corner`` scenario.

    python scripts/pa10_tracking.py [--out DIR] [--controllers multiple ...] [--variant bundled]

The PA10 (7 joints, xyz position task) follows the published path, (−0.8, −0.5 + 0.05 t, 0.6) m
up to the corner at t = 20 s, then (−0.8 + 0.05 (t − 20), 0.5, 0.6) m to t = 36 s, beside the
wall of ``avoidman/scenarios/pa10_corner.toml``, with the multiple-preview controller (and any
others asked for), from the start shape ``simulate`` chooses (the 1-step GA, 300 generations).

Variants (``--variant``): ``bundled`` (default), the scenario as bundled: its robot stands
with the base turned by 180° about the vertical axis (``base_yaw_deg = 180`` in the TOML), so the
path lies in front of the arm (S1 from +32° through 0° to −32° at the corner) — what the published
frame must have been. Without the turn (joint S1's zero along +x in the bundled URDF) the path lies
*behind* the arm, S1 reaches its ±177° limit at about 17 s and the EE falls up to 0.25 m behind
the path with every controller; ``unturned`` reproduces that for comparison (the path and the
wall expressed in the unturned base's frame, x, y → −x, −y; figures drawn in the world frame).
``elbow``: the bundled ``pa10_elbow`` scenario, the same path and wall and a post under the
elbow's natural path (``avoidman/scenarios/pa10_elbow.toml``), where the controllers differ.
``--controllers all`` runs every registered controller (``avoidman.control.controller_names()``).

Writes to DIR (default ``out/pa10_tracking/``), per variant and controller
(``<variant>/<controller>/``): ``log.npz``, ``summary.json``, ``singular_values.png`` (σ of
¹M_i over time, one plot per link 3..7, cm/rad), ``ellipsoids.png`` (the arm and the avoidance
ellipsoid of every link with rank ≥ 1 at its tip, t = 0, 4, …, 36 s; a rank-2 ellipsoid is a
flat ellipse, rank 1 a segment) and ``observations.json``; and ``observations.json`` for the
whole run. The observations are compared with the published ones, one ``[agrees]`` /
``[DIFFERS]`` line each: links 1, 2, 6, 7 have no avoidance ability; links 3–5 show peaks
around 15–21 s (tested as a local peak of σ1 within the published 15–21 s, 5 % above both ends: the corner
is the mirror image of the start, y → −y, so the best σ over all shapes is the same at t = 0
and t = 20 s and only the run's passage past its nearly stretched shape can make a peak there)
and grow as the EE comes nearer the base (σ1 against the EE's distance from the shoulder after
20 s, correlation below −0.8).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

import avoidman as am
from avoidman.cli.simulate import controller_hints
from avoidman.control import controller_names, make_controller
from avoidman.scenario import load_scenario
from avoidman.scene import Box, Scene
from avoidman.sim.loop import simulate
from avoidman.sim.paths import Polyline
from avoidman.viz import sim_figures
from avoidman.viz.plots import link_color, new_figure, save_figure

#: Every registered controller (the registry's order), the published four first.
CONTROLLERS = tuple(dict.fromkeys(("none", "single", "multiple", "planning", *controller_names())))
VARIANTS = ("bundled", "unturned", "elbow")
#: The scenario each variant is built from.
SCENARIOS = {"bundled": "pa10_corner", "unturned": "pa10_corner", "elbow": "pa10_elbow"}
HALF_TURN = np.diag([-1.0, -1.0, 1.0])  # rotation by 180° about z (its own inverse)
CM = 0.01


@dataclass(frozen=True, eq=False)
class Variant:
    """A scenario-like run set-up; ``to_world`` maps the arm's frame to the published frame."""

    name: str
    robot: object
    scene: object
    path: object
    duration: float
    index_kwargs: dict
    controller: dict
    to_world: np.ndarray

    @property
    def scenario_name(self) -> str:
        return f"{SCENARIOS[self.name]} ({self.name})"


def make_variant(name: str) -> Variant:
    scenario = load_scenario(SCENARIOS[name])
    hints = controller_hints(scenario)
    if name in ("bundled", "elbow"):
        return Variant(
            name,
            scenario.robot,
            scenario.scene,
            scenario.path,
            scenario.duration,
            scenario.index_kwargs,
            hints,
            np.eye(3),
        )
    corners = np.array([[-0.8, -0.5, 0.6], [-0.8, 0.5, 0.6], [0.0, 0.5, 0.6]]) @ HALF_TURN.T
    path = Polyline(corners, 0.05)
    objects = [
        Box(HALF_TURN @ box.center, box.size, HALF_TURN @ box.rotation, name=box.name)
        for box in scenario.scene.objects
    ]
    scene = Scene(objects, scenario.scene.shells, scenario.scene.points_per_link)
    return Variant(
        name,
        scenario.robot,
        scene,
        path,
        scenario.duration,
        scenario.index_kwargs,
        hints,
        HALF_TURN,
    )


def run(variant: Variant, controller: str, seed: int, progress: bool):
    hints = variant.controller
    timing = {"dt": 1.0 / hints["rate"]} if "rate" in hints else {}
    if "kp" in hints:
        timing["kp"] = hints["kp"]
    return simulate(
        variant.robot,
        variant.path,
        make_controller(controller, hints),
        scene=variant.scene,
        duration=variant.duration,
        index_kwargs=variant.index_kwargs,
        seed=seed,
        progress=progress,
        scenario_name=variant.scenario_name,
        **timing,
    )


def observations(log, robot) -> dict:
    """The numbers behind the published observations, from a run's log."""
    t, sv = log.t, log.sv
    shoulder = robot.tip_positions(np.zeros(robot.n))[1]
    ee_distance = np.linalg.norm(log.tips[:, -1] - shoulder, axis=1)
    window = (t >= 15.0) & (t <= 21.0)
    out = {"links": {}}
    for link in range(1, robot.n + 1):
        s = sv[:, link - 1, :] / CM
        first = s[:, 0]
        entry = {
            "max_sigma_cm_per_rad": s.max(axis=0).tolist(),
            "none": bool(np.all(s <= 1e-9)),
        }
        if not entry["none"]:
            k = int(np.argmax(first))
            entry.update(
                {
                    "time_of_max_sigma1_s": float(t[k]),
                    "max_sigma1_in_15_21_s": float(first[window].max()),
                    "max_sigma1_outside_15_21_s": float(first[~window].max()),
                    "sigma1_at_0_20_24_36_s": [
                        float(first[int(np.argmin(np.abs(t - x)))]) for x in (0, 20, 24, 36)
                    ],
                    # "peaks around the corner": the corner mirrors the start (y -> -y), so
                    # the geometry gives it nothing special; what a run can show there is a
                    # local peak of σ1 while the arm passes its nearly stretched shape
                    "corner_peak": _local_peak(t, first, 15.0, 21.0),
                    # "grows as the EE comes nearer the base": σ1 against the EE's distance
                    # from the shoulder over the second leg (t >= 20 s, the EE approaches)
                    "corr_sigma1_vs_ee_distance_after_20s": float(
                        np.corrcoef(first[t >= 20.0], ee_distance[t >= 20.0])[0, 1]
                    ),
                }
            )
        out["links"][str(link)] = entry
    out["ee_distance_from_shoulder_m_at_0_20_36_s"] = [
        float(ee_distance[int(np.argmin(np.abs(t - x)))]) for x in (0, 20, 36)
    ]
    return out


def _local_peak(t, values, start, end) -> dict:
    """The largest value within [start, end] s, when, and whether it stands above both ends
    by 5 % (a local peak rather than a slope)."""
    inside = np.flatnonzero((t >= start) & (t <= end))
    k = inside[int(np.argmax(values[inside]))]
    ends = values[inside[0]], values[inside[-1]]
    return {
        "time_s": float(t[k]),
        "value": float(values[k]),
        "at_ends": [float(x) for x in ends],
        "is_peak": bool(values[k] > 1.05 * max(ends)),
    }


def verdicts(obs: dict) -> list[str]:
    """The published observations, one line each: [agrees] or [DIFFERS] with the numbers."""
    links = obs["links"]
    none = [int(k) for k, v in links.items() if v["none"]]
    middle = [links[str(k)] for k in (3, 4, 5) if not links[str(k)]["none"]]
    peaks = [v["corner_peak"] for v in middle]
    correlations = [v["corr_sigma1_vs_ee_distance_after_20s"] for v in middle]
    rows = [
        (none == [1, 2, 6, 7], f"links 1, 2, 6, 7 have no avoidance ability: none = {none}"),
        (
            len(middle) == 3 and all(p["is_peak"] for p in peaks),
            "links 3-5 peak around the corner (local peak of σ1 within 15-21 s): "
            + ", ".join(
                f"{p['value']:.1f} at {p['time_s']:.1f} s (ends {p['at_ends'][0]:.1f}/"
                f"{p['at_ends'][1]:.1f})"
                for p in peaks
            ),
        ),
        (
            len(middle) == 3 and all(c < -0.8 for c in correlations),
            "links 3-5 grow as the EE comes nearer the base: corr(σ1, EE distance) after 20 s "
            + ", ".join(f"{c:+.2f}" for c in correlations),
        ),
    ]
    return [f"[{'agrees' if ok else 'DIFFERS'}] {text}" for ok, text in rows]


def describe(obs: dict) -> list[str]:
    links = obs["links"]
    none = [int(k) for k, v in links.items() if v["none"]]
    lines = [f"links with no avoidance ability (σ = 0 throughout): {none} (published: 1, 2, 6, 7)"]
    for k, v in links.items():
        if v["none"]:
            continue
        a, b = v["max_sigma1_in_15_21_s"], v["max_sigma1_outside_15_21_s"]
        s0, s20, s24, s36 = v["sigma1_at_0_20_24_36_s"]
        lines.append(
            f"  link {k}: max σ1 {max(a, b):.1f} cm/rad at t = {v['time_of_max_sigma1_s']:.1f} s; "
            f"max in 15-21 s {a:.1f}, elsewhere {b:.1f}; σ1 at 0/20/24/36 s = {s0:.1f}/{s20:.1f}/"
            f"{s24:.1f}/{s36:.1f}; corr(σ1, EE distance) after 20 s "
            f"{v['corr_sigma1_vs_ee_distance_after_20s']:+.2f}"
        )
    d = obs["ee_distance_from_shoulder_m_at_0_20_36_s"]
    lines.append(
        f"  EE distance from the shoulder at 0/20/36 s: {d[0]:.3f}/{d[1]:.3f}/{d[2]:.3f} m"
    )
    return lines


# ----------------------------------------------------------------------------- figures


def _ellipsoid_mesh(center, axes, sigma, scale, samples=14):
    u = np.linspace(0.0, 2.0 * np.pi, samples)
    v = np.linspace(0.0, np.pi, samples // 2 + 1)
    sphere = np.stack(
        [
            np.outer(np.cos(u), np.sin(v)),
            np.outer(np.sin(u), np.sin(v)),
            np.outer(np.ones_like(u), np.cos(v)),
        ]
    )
    points = np.einsum("ij,j,jab->iab", axes, sigma * scale, sphere)
    return [points[i] + center[i] for i in range(3)]


def draw_box(ax, box, to_world) -> None:
    signs = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
    corners = box.center + (signs * box.size) @ box.rotation.T
    corners = corners @ to_world.T
    for a in range(8):
        for b in range(a + 1, 8):
            if np.sum(signs[a] != signs[b]) == 1:
                ax.plot(*corners[[a, b]].T, color="0.45", lw=0.8)


def plot_ellipsoids(variant: Variant, log, times, path, scale: float = 2.0) -> None:
    """The arm and every link's avoidance ellipsoid at the given times (3-D, world frame)."""
    robot = variant.robot
    columns = 5
    rows = int(np.ceil(len(times) / columns))
    figure = new_figure(3.4 * columns, 3.4 * rows)
    track = variant.path.position(np.linspace(0.0, variant.duration, 200)) @ variant.to_world.T
    for number, when in enumerate(times):
        ax = figure.add_subplot(rows, columns, number + 1, projection="3d")
        k = int(np.argmin(np.abs(log.t - when)))
        analysis = am.analyze(robot, log.q[k])
        tips = analysis.tips @ variant.to_world.T
        for box in variant.scene.objects:
            draw_box(ax, box, variant.to_world)
        ax.plot(*track.T, "k--", lw=0.7)
        ax.plot(*tips.T, "-o", color="0.2", lw=2.5, ms=3)
        ax.plot(*tips[-1], "o", color="red", ms=4)
        for link in range(1, robot.n + 1):
            rank = int(analysis.rank[link - 1])
            if rank == 0:
                continue
            sigma = analysis.singular_values[link - 1].copy()
            sigma[rank:] = 0.0
            axes = variant.to_world @ analysis.axes[link - 1]
            centre = tips[link]
            color = link_color(link)
            if rank == 1:
                half = axes[:, 0] * sigma[0] * scale
                ax.plot(*np.stack([centre - half, centre + half]).T, color=color, lw=3)
            else:
                x, y, z = _ellipsoid_mesh(centre, axes, sigma, scale)
                ax.plot_surface(x, y, z, color=color, alpha=0.35, linewidth=0)
                ax.plot_wireframe(x, y, z, color=color, lw=0.3, alpha=0.6)
        ax.set_xlim(-1.2, 0.4)
        ax.set_ylim(-0.8, 0.8)
        ax.set_zlim(0.0, 1.4)
        ax.set_box_aspect((1.6, 1.6, 1.4))
        ax.view_init(elev=25, azim=-60)
        ax.set_title(f"t = {log.t[k]:.0f} s, S = {log.S[k]:.0f}", fontsize=8)
        ax.tick_params(labelsize=5)
    figure.suptitle(
        f"PA10 {variant.name}, {log.controller}: avoidance ellipsoids (semi-axis drawn = "
        f"{scale:g} · σ); links 3/4 share the elbow point; colours as in every figure"
    )
    save_figure(figure, path)


def _cm(metres) -> str:
    return "none (no object)" if metres is None else f"{100 * metres:.1f} cm"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/pa10_tracking", help="output directory")
    parser.add_argument(
        "--controllers", nargs="+", choices=(*CONTROLLERS, "all"), default=["multiple"]
    )
    parser.add_argument("--variant", choices=(*VARIANTS, "both"), default="bundled")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--duration", type=float, default=None, help="seconds (default: 36)")
    parser.add_argument("--no-figures", action="store_true")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    args = parser.parse_args(argv)
    out = Path(args.out)
    started = time.perf_counter()
    variants = ("bundled", "unturned") if args.variant == "both" else (args.variant,)
    controllers = CONTROLLERS if "all" in args.controllers else args.controllers
    report = {}
    jobs = [(v, c) for v in variants for c in controllers]
    for variant_name, name in tqdm(jobs, desc="runs", disable=args.quiet):
        variant = make_variant(variant_name)
        if args.duration is not None:
            variant = Variant(**{**variant.__dict__, "duration": float(args.duration)})
        log = run(variant, name, args.seed, not args.quiet)
        where = out / variant_name / name
        log.save(where)
        obs = observations(log, variant.robot)
        summary = log.summary()
        worst = int(np.argmax(log.tracking_error))
        summary["max_tracking_error_time_s"] = float(log.t[worst])
        summary["joint_at_limit_at_worst"] = [
            int(j + 1)
            for j in np.flatnonzero(
                np.isclose(log.q[worst], variant.robot.lower, atol=1e-3)
                | np.isclose(log.q[worst], variant.robot.upper, atol=1e-3)
            )
        ]
        report[f"{variant_name}/{name}"] = {"summary": summary, "observations": obs}
        (where / "observations.json").write_text(json.dumps(obs, indent=1) + "\n")
        if not args.no_figures:
            sim_figures.plot_singular_values(
                log, [3, 4, 5, 6, 7], where / "singular_values.png", length_unit=CM
            )
            times = np.arange(0.0, variant.duration + 1e-9, 4.0)
            plot_ellipsoids(variant, log, times, where / "ellipsoids.png")
        print(
            f"\n{variant_name} / {name}: collided={summary['collided']}, max tracking error "
            f"{summary['max_tracking_error_m']:.3g} m (at t = "
            f"{summary['max_tracking_error_time_s']:.1f} s, joints at a limit there: "
            f"{summary['joint_at_limit_at_worst']}), saturated steps "
            f"{summary['saturated_steps']}, min S {summary['min_S']:.0f}, mean S "
            f"{summary['mean_S']:.0f}, min non-EE clearance "
            f"{_cm(summary['min_non_ee_clearance_m'])}, first collision "
            f"{summary['first_collision_time_s']} s (link {summary['first_collision_link']}), "
            f"wall {summary['wall_time_s']:.1f} s"
        )
        for line in describe(obs) + verdicts(obs):
            print(line)
    wall = time.perf_counter() - started
    report["wall_time_s"] = wall
    out.mkdir(parents=True, exist_ok=True)
    (out / "observations.json").write_text(json.dumps(report, indent=1) + "\n")
    print(f"\nwhole experiment {wall:.0f} s; wrote {out}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
