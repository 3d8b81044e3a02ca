"""The planar tracking experiment (docs/theory.md §7) on the ``planar_steps`` scenario.

    python scripts/planar_tracking.py [--out DIR] [--seed N] [--repeat K]

The planar 4-link arm (links of 100 cm) follows A-B-C-D-E-F (five 75 cm segments, 50 s) along
the lower edge of the overhang with its 75 cm recess (``avoidman/scenarios/planar_steps.toml``)
with each controller — no preview (minimum norm), single preview (t̃ = 10 s), multiple preview
(t̃ = 5 s, weights 0.3/0.65/0.05), the off-line path planning, and every other controller of the
registry (``avoidman.control.controller_names()``: the local baselines, the preview QP, the
oracle, link stoppage) — all from the same start shape (the 1-step GA run for 300 generations at
A, seeded), at the scenario's rate and gains.

Writes to DIR (default ``out/planar_tracking/``):

- ``<controller>/log.npz``, ``<controller>/summary.json``: every run;
- ``S_over_time.png`` (every run in one figure, symmetric-log scale) and
  ``S_over_time_panels.png`` (one panel each, with the tracked S-map peaks behind);
- ``snapshots_<controller>.png``: the arm with its avoidance ellipses at t = 0, 5, …, 50 s;
- ``S_maps.png``: the S map over (q1, q2) (1° grid, the better elbow branch per cell) at
  t = 0, 5, …, 45 s with the four best peaks numbered, and where each controller's arm is;
- ``peaks_over_time.png``: S of the four start peaks followed along time by hill climbing on the
  map (2° grid every 0.5 s) — which of them become infeasible (S < 0), and when;
- ``outcomes.json``: the outcome table, the peak timeline and the comparison with the published
  outcome; the same table is printed.

``--repeat K`` also runs the two preview controllers with the seeds seed+1 … seed+K (GA and
start-shape seeds) and reports how many of those runs collide and when — the check that the
outcome is not one lucky seed.

Published outcome (docs/theory.md §7): four S peaks at the start; one becomes infeasible (S < 0) from
about 15 s; single preview collides near 30 s; multiple preview tracks the whole path without a
collision; path planning stays on the highest peak.

"Stays on the highest peak" is checked on the 2-degree maps every 0.5 s: the arm's S must be
within 10 % of the best S it can reach — the best cell of the S > 0 region of the map
connected to the arm — at least 90 % of the time. "Stays" asks for a continuous motion, and
no shape reaches a peak beyond shapes with S ≤ 0 (too close or colliding); the start peaks
are two mirrored pairs, tied in S, and each twin lies beyond such shapes from the other. The
arm's S against the map's best S anywhere, the first reading, is printed as well.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from avoidman.cli.simulate import controller_hints
from avoidman.control import controller_names, make_controller
from avoidman.optimize.maps import distribution_map
from avoidman.scenario import load_scenario
from avoidman.sim.loop import initial_configuration, simulate
from avoidman.viz import sim_figures
from avoidman.viz.plots import new_figure, plot_map, save_figure

#: Every registered controller (the registry's order), the published four first.
CONTROLLERS = tuple(dict.fromkeys(("none", "single", "multiple", "planning", *controller_names())))
MARKERS = {"none": "s", "single": "^", "multiple": "o", "planning": "D"}
COLORS = {
    "none": "tab:gray",
    "single": "tab:orange",
    "multiple": "tab:blue",
    "planning": "tab:green",
}
for _k, _name in enumerate(n for n in CONTROLLERS if n not in MARKERS):
    MARKERS[_name] = "vP*Xph<>"[_k % 8]
    COLORS[_name] = ("tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")[
        _k % 6
    ]


def run_controllers(scenario, names, seed: int, duration: float, progress: bool = True):
    """Simulate each controller from the same start shape; returns ``{name: log}``."""
    hints = controller_hints(scenario)
    timing = {"dt": 1.0 / hints["rate"]} if "rate" in hints else {}
    if "kp" in hints:
        timing["kp"] = hints["kp"]
    q0 = initial_configuration(
        scenario.robot, scenario.path.position(0.0), scenario.scene, scenario.index_kwargs, seed
    )
    logs = {}
    for name in tqdm(names, desc="controllers", disable=not progress):
        logs[name] = simulate(
            scenario.robot,
            scenario.path,
            make_controller(name, hints),
            scene=scenario.scene,
            duration=duration,
            q0=q0,
            index_kwargs=scenario.index_kwargs,
            seed=seed,
            progress=progress,
            scenario_name=scenario.name,
            **timing,
        )
    return logs


def outcome_row(log) -> dict:
    summary = log.summary()
    first = log.collisions[0] if log.collisions else None
    return {
        "controller": log.controller,
        "collided": summary["collided"],
        "first_collision_time_s": summary["first_collision_time_s"],
        "first_collision_link": summary["first_collision_link"],
        "first_collision_point_cm": None
        if first is None
        else [round(100 * x, 1) for x in first.position[:2]],
        "collision_steps": summary["collision_steps"],
        "min_S": summary["min_S"],
        "mean_S": summary["mean_S"],
        "min_non_ee_clearance_m": summary["min_non_ee_clearance_m"],
        "max_tracking_error_m": summary["max_tracking_error_m"],
        "saturated_steps": summary["saturated_steps"],
        "wall_time_s": summary["wall_time_s"],
    }


def format_table(rows) -> str:
    lines = [
        f"{'controller':<10} {'collided':>8} {'first [s]':>9} {'link':>4} {'at (cm)':>14} "
        f"{'min S':>10} {'mean S':>9} {'clear. [cm]':>11} {'max err [m]':>11} {'sat.':>5} "
        f"{'wall [s]':>8}"
    ]
    for r in rows:
        first = "-" if r["first_collision_time_s"] is None else f"{r['first_collision_time_s']:.2f}"
        link = "-" if r["first_collision_link"] is None else str(r["first_collision_link"])
        point = r["first_collision_point_cm"]
        where = "-" if point is None else f"({point[0]:.0f}, {point[1]:.0f})"
        lines.append(
            f"{r['controller']:<10} {('yes' if r['collided'] else 'no'):>8} {first:>9} {link:>4} "
            f"{where:>14} {r['min_S']:>10.0f} {r['mean_S']:>9.0f} "
            f"{100 * r['min_non_ee_clearance_m']:>11.1f} {r['max_tracking_error_m']:>11.2e} {r['saturated_steps']:>5} "
            f"{r['wall_time_s']:>8.1f}"
        )
    return "\n".join(lines)


def s_map(scenario, t: float, step_deg: float):
    return distribution_map(
        scenario.robot,
        scenario.path.position(t),
        index="amsip",
        scene=scenario.scene,
        step_deg=step_deg,
        branch="best",
        length_unit=scenario.index_unit,
        progress=False,
    )


def _climb(values: np.ndarray, i: int, j: int) -> tuple[int, int]:
    """Steepest ascent on the wrapped grid from (i, j) to a local maximum."""
    n1, n2 = values.shape
    while True:
        best, bi, bj = values[i, j], i, j
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                a, b = (i + di) % n1, (j + dj) % n2
                if values[a, b] > best:
                    best, bi, bj = values[a, b], a, b
        if (bi, bj) == (i, j):
            return i, j
        i, j = bi, bj


def track_peaks(scenario, duration: float, step_deg: float = 2.0, every: float = 0.5):
    """S of the four start peaks followed along time (hill climbing from the last position).

    Returns:
        ``(times, values (T, 4), angles (T, 4, 2) degrees, top (T,) the map's best S,
        grids (T, N, N) the maps, −10¹² where unreachable)``.
    """
    times = np.arange(0.0, duration + 1e-9, every)
    first = s_map(scenario, 0.0, step_deg)
    cells = [peak.index for peak in first.peaks(4)]
    values = np.full((times.size, len(cells)), np.nan)
    angles = np.full((times.size, len(cells), 2), np.nan)
    top = np.zeros(times.size)
    grids = []
    for k, t in enumerate(times):
        dmap = first if k == 0 else s_map(scenario, t, step_deg)
        grid = np.where(dmap.reachable, dmap.values, -1e12)
        grids.append(grid)
        cells = [_climb(grid, i, j) for i, j in cells]
        for p, (i, j) in enumerate(cells):
            values[k, p] = grid[i, j]
            angles[k, p] = (i * step_deg, j * step_deg)
        top[k] = grid.max()
    return times, values, angles, top, np.array(grids)


def feasible_region(grid: np.ndarray, cell: tuple[int, int]) -> np.ndarray:
    """The cells with S > 0 connected to ``cell`` (8-neighbours, on the wrapped grid).

    A continuous motion of the shape with the EE on the target is a curve on the (q1, q2) map,
    and S of the shape is at most the map's value there (its better elbow branch), so a shape
    in this region cannot reach a cell outside it without passing through S ≤ 0 (too close to
    the object, or colliding: docs/theory.md §4). Empty if ``cell`` itself has S ≤ 0.
    """
    feasible = grid > 0.0
    seen = np.zeros_like(feasible)
    seen[cell] = feasible[cell]
    frontier = seen.copy()
    while frontier.any():
        grown = frontier | np.roll(frontier, 1, 0) | np.roll(frontier, -1, 0)
        grown = grown | np.roll(grown, 1, 1) | np.roll(grown, -1, 1)
        frontier = grown & feasible & ~seen
        seen |= frontier
    return seen


def reachable_best(log, times, grids, step_deg: float = 2.0) -> np.ndarray:
    """Over time, the best S the arm can reach: the best cell of the S > 0 region of the map
    connected to the arm's (q1, q2) cell (:func:`feasible_region`; from the peak that steepest
    ascent reaches from the arm's cell where that cell has S ≤ 0). NaN where there is none."""
    best = np.full(times.size, np.nan)
    for k, (t, grid) in enumerate(zip(times, grids, strict=True)):
        row = int(np.argmin(np.abs(log.t - t)))
        cell = np.round(np.rad2deg(log.q[row, :2]) % 360.0 / step_deg).astype(int)
        cell = tuple(int(c) for c in cell % np.array(grid.shape))
        if grid[cell] <= 0.0:
            cell = _climb(grid, *cell)
        region = feasible_region(grid, cell)
        if region.any():
            best[k] = grid[region].max()
    return best


def infeasible_from(times: np.ndarray, values: np.ndarray) -> list[float | None]:
    """Per tracked peak, the first time its S is negative (``None`` if never)."""
    out = []
    for p in range(values.shape[1]):
        negative = np.flatnonzero(values[:, p] < 0.0)
        out.append(float(times[negative[0]]) if negative.size else None)
    return out


def nearest_peak(log, times, angles) -> np.ndarray:
    """Index of the tracked peak nearest (on the (q1, q2) torus) to the arm at each time."""
    out = np.zeros(times.size, dtype=int)
    for k, t in enumerate(times):
        q = log.q[int(np.argmin(np.abs(log.t - t)))]
        arm = np.rad2deg(q[:2]) % 360.0
        delta = np.abs(angles[k] - arm) % 360.0
        delta = np.minimum(delta, 360.0 - delta)
        out[k] = int(np.argmin(np.hypot(delta[:, 0], delta[:, 1])))
    return out


def plot_peaks(times, values, top, path) -> None:
    figure = new_figure(8, 4)
    ax = figure.subplots()
    for p in range(values.shape[1]):
        ax.plot(times, values[:, p], lw=1.5, label=f"start peak {p + 1}")
    ax.plot(times, top, "k:", lw=1, label="best S of the map")
    ax.axhline(0.0, color="0.3", lw=0.8)
    ax.set_yscale("symlog", linthresh=1000.0)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("S at the tracked peak")
    ax.set_title("the four start peaks of the S map followed along the path")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    save_figure(figure, path)


def plot_s_panels(logs, times, values, path) -> None:
    figure = new_figure(9, 2.1 * len(logs))
    axes = np.atleast_1d(figure.subplots(len(logs), 1, sharex=True))
    for ax, (name, log) in zip(axes, logs.items(), strict=True):
        for p in range(values.shape[1]):
            ax.plot(times, values[:, p], color="0.75", lw=0.8)
        ax.plot(log.t, log.S, color=COLORS.get(name, "k"), lw=1.4, label=name)
        if log.collided.any():
            ax.axvline(log.t[log.collided][0], color="red", ls=":", lw=1)
            ax.plot(log.t[log.collided], log.S[log.collided], "x", color="red", ms=3)
        ax.axhline(0.0, color="0.3", lw=0.8)
        ax.set_yscale("symlog", linthresh=1000.0)
        ax.set_ylabel("S")
        ax.legend(loc="lower left", fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].set_title("S over time (grey: the tracked start peaks; red: collisions)")
    axes[-1].set_xlabel("time [s]")
    save_figure(figure, path)


def plot_maps(scenario, logs, times, step_deg: float, path) -> None:
    rows = 2
    columns = int(np.ceil(len(times) / rows))
    figure = new_figure(3.6 * columns, 3.3 * rows)
    axes = np.atleast_1d(figure.subplots(rows, columns)).ravel()
    for ax, t in zip(axes, times, strict=False):
        dmap = s_map(scenario, t, step_deg)
        plot_map(ax, dmap, peaks=4, colorbar=False, title=f"t = {t:g} s")
        for name, log in logs.items():
            k = int(np.argmin(np.abs(log.t - t)))
            x, y = np.rad2deg(log.q[k, :2]) % 360.0
            ax.plot(x, y, MARKERS.get(name, "x"), ms=6, mfc=COLORS.get(name), mec="white")
        ax.tick_params(labelsize=6)
        ax.xaxis.label.set_size(7)
        ax.yaxis.label.set_size(7)
    for ax in axes[len(times) :]:
        ax.axis("off")
    handles = [
        axes[0].plot([], [], MARKERS[n], mfc=COLORS[n], mec="white", ls="", label=n)[0]
        for n in logs
        if n in MARKERS
    ]
    figure.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=8)
    figure.suptitle("S maps over (q1, q2): black S < 0, grey unreachable; peaks numbered by value")
    save_figure(figure, path)


def compare(rows, peak_info) -> dict:
    """The published outcome, item by item, with what this run shows."""
    by = {r["controller"]: r for r in rows}
    out = {}
    negative = [t for t in peak_info["infeasible_from_s"] if t is not None]
    out["four_peaks_at_start"] = {
        "published": "four S peaks at the start",
        "here": f"start peaks S = {[round(v) for v in peak_info['start_values']]}",
        "agrees": len(peak_info["start_values"]) == 4 and min(peak_info["start_values"]) > 0,
    }
    out["one_peak_infeasible_from_15s"] = {
        "published": "one peak becomes infeasible (S < 0) from about 15 s",
        "here": f"{len(negative)} of 4 tracked peaks reach S < 0, first at "
        f"{[t for t in peak_info['infeasible_from_s']]} s",
        "agrees": len(negative) >= 1 and any(10.0 <= t <= 20.0 for t in negative),
    }
    if "single" in by:
        r = by["single"]
        out["single_collides_near_30s"] = {
            "published": "single preview collides near 30 s",
            "here": f"collided={r['collided']} at {r['first_collision_time_s']} s, link "
            f"{r['first_collision_link']}",
            "agrees": bool(r["collided"] and abs(r["first_collision_time_s"] - 30.0) <= 3.0),
        }
    if "multiple" in by:
        r = by["multiple"]
        out["multiple_no_collision"] = {
            "published": "multiple preview tracks the whole path without a collision",
            "here": f"collided={r['collided']}, max tracking error "
            f"{r['max_tracking_error_m']:.2e} m",
            "agrees": bool(not r["collided"] and r["max_tracking_error_m"] <= 1e-3),
        }
    if "planning" in by and "planning_on_highest_peak_fraction" in peak_info:
        fraction = peak_info["planning_on_highest_peak_fraction"]
        off = peak_info["planning_off_highest_peak_s"]
        out["planning_on_highest_peak"] = {
            "published": "path planning stays on the highest peak",
            "here": f"collided={by['planning']['collided']}; the arm's S is within 10 % of the "
            f"best S it can reach (S > 0 all the way) {100 * fraction:.0f} % of the time"
            + (f" (not at {', '.join(f'{t:g}' for t in off)} s)" if off else "")
            + f", of the map's best S anywhere "
            f"{100 * peak_info['planning_on_best_peak_fraction']:.0f} % (median ratio "
            f"{peak_info['planning_S_over_best_median']:.2f}); start peaks it "
            f"passes near: {peak_info['planning_peaks']}",
            "agrees": bool(not by["planning"]["collided"] and fraction >= 0.9),
        }
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/planar_tracking", help="output directory")
    parser.add_argument("--seed", type=int, default=0, help="GA and start-shape seed")
    parser.add_argument("--controllers", nargs="+", choices=CONTROLLERS, default=CONTROLLERS)
    parser.add_argument("--duration", type=float, default=None, help="seconds (default: 50)")
    parser.add_argument("--map-step", type=float, default=1.0, help="grid of the S maps (deg)")
    parser.add_argument("--no-peaks", action="store_true", help="skip the peak timeline")
    parser.add_argument("--repeat", type=int, default=0, help="extra seeds for the previews")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    scenario = load_scenario("planar_steps")
    duration = scenario.duration if args.duration is None else float(args.duration)

    logs = run_controllers(scenario, args.controllers, args.seed, duration, not args.quiet)
    for name, log in logs.items():
        log.save(out / name)
    rows = [outcome_row(log) for log in logs.values()]
    print(f"planar_steps, {duration:g} s, seed {args.seed}")
    print(format_table(rows))

    sim_figures.plot_s_over_time(logs, out / "S_over_time.png")
    snapshot_times = np.arange(0.0, duration + 1e-9, 5.0)
    for name, log in logs.items():
        sim_figures.plot_planar_snapshots(
            scenario.robot,
            log,
            scenario.scene,
            snapshot_times,
            out / f"snapshots_{name}.png",
            scenario.length_unit,
        )
    map_times = np.arange(0.0, min(duration, 45.0) + 1e-9, 5.0)
    plot_maps(scenario, logs, map_times, args.map_step, out / "S_maps.png")

    peak_info: dict = {}
    if not args.no_peaks:
        times, values, angles, top, grids = track_peaks(scenario, duration)
        plot_peaks(times, values, top, out / "peaks_over_time.png")
        plot_s_panels(logs, times, values, out / "S_over_time_panels.png")
        peak_info = {
            "times_s": times.tolist(),
            "start_values": values[0].tolist(),
            "start_angles_deg": angles[0].tolist(),
            "infeasible_from_s": infeasible_from(times, values),
            "min_value": np.nanmin(values, axis=0).tolist(),
            "highest_tracked_peak": (np.argmax(values, axis=1) + 1).tolist(),
        }
        if "planning" in logs:
            log = logs["planning"]
            near = nearest_peak(log, times, angles)
            arm = np.array([log.S[int(np.argmin(np.abs(log.t - t)))] for t in times])
            peak_info["planning_peaks"] = sorted({int(p) + 1 for p in near})
            # "stays on the highest peak": the arm's S within 10 % of the best S it can reach
            # without passing through S <= 0 (its mirror twin, tied at the start, lies beyond
            # such shapes); against the map's best S anywhere, the first reading, as well
            best = reachable_best(log, times, grids)
            with np.errstate(invalid="ignore"):
                hit = arm >= 0.9 * best
            peak_info["planning_reachable_best"] = best.tolist()
            peak_info["planning_on_highest_peak_fraction"] = float(np.mean(hit))
            peak_info["planning_off_highest_peak_s"] = times[~hit].tolist()
            peak_info["planning_on_best_peak_fraction"] = float(np.mean(arm >= 0.9 * top))
            peak_info["planning_S_over_best_median"] = float(np.median(arm / top))
        print(
            "start peaks: S = "
            + ", ".join(f"{v:.0f}" for v in values[0])
            + "; first S < 0 at "
            + ", ".join(
                "never" if t is None else f"{t:g} s" for t in peak_info["infeasible_from_s"]
            )
        )
    else:
        empty = np.zeros((1, 0))
        plot_s_panels(logs, np.zeros(1), empty, out / "S_over_time_panels.png")

    repeats = []
    for extra in range(1, args.repeat + 1):
        names = [n for n in ("single", "multiple") if n in args.controllers]
        again = run_controllers(scenario, names, args.seed + extra, duration, not args.quiet)
        repeats.extend({"seed": args.seed + extra, **outcome_row(log)} for log in again.values())
    if repeats:
        for name in sorted({r["controller"] for r in repeats}):
            mine = [r for r in repeats if r["controller"] == name]
            hits = [r["first_collision_time_s"] for r in mine if r["collided"]]
            print(
                f"{name}: {len(hits)} of {len(mine)} extra seeds collide"
                + (
                    f" (first collisions at {', '.join(f'{t:.1f}' for t in hits)} s)"
                    if hits
                    else ""
                )
            )

    comparison = compare(rows, peak_info) if peak_info else {}
    for item in comparison.values():
        print(f"[{'agrees' if item['agrees'] else 'DIFFERS'}] {item['published']}: {item['here']}")
    wall = time.perf_counter() - started
    report = {
        "scenario": scenario.name,
        "duration_s": duration,
        "seed": args.seed,
        "outcomes": rows,
        "peaks": peak_info,
        "comparison": comparison,
        "repeats": repeats,
        "wall_time_s": wall,
    }
    (out / "outcomes.json").write_text(json.dumps(report, indent=1) + "\n")
    print(f"whole experiment {wall:.0f} s; wrote {out}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
