"""Randomized dynamic study: the recess family with moving obstacles, popping blocks and a camera.

    python scripts/dynamic_study.py [--n 280] [--seed 0] [--workers 2] [--scheduler ADDRESS]
                                    [--controllers a,b,c] [--option fov_memory=1] [--out DIR]
    python scripts/dynamic_study.py --table DIR     # the tables of a sweep stopped part way

The study is the bundled sweep spec ``dynamic_study`` (``avoidman sweep dynamic_study --out
DIR`` runs it as it is) with this script's N (default the spec's 280 draws, of which about 4 in
10 are kept), seed, controllers and family options (``--option NAME=VALUE``: ``fov_memory=1``
gives the camera a memory of the standing objects it has seen). The family is
:mod:`avoidman.studies.dynamic` (its docstring states every distribution and skip rule;
docs/theory.md §9): instance i of seed s is static recess instance i of seed s with its object
cut into five popping blocks, one or two moving obstacles aimed at the static optimum's links,
and a camera that sees 40 cm around the next 15 s of path. Every relevant registered
controller (default: :func:`avoidman.control.controller_names` less ``stoppage``, which stops
links one after another and leaves the path) runs on every kept instance from the same start
shape with the same seed. A run succeeds when no link enters any object of the true world and
the EE stays within 1 mm of the path; it ends at its first collision.

Printed and written to DIR (default ``out/dynamic_study/seed<s>_n<N>_<digest>``): the sweep's
table (:mod:`avoidman.sweep.report`: success with 95 % Wilson intervals, collided, mean S,
median smallest non-EE clearance, mean period; paired McNemar of every controller against
multiple preview and the best baseline) and ``dynamic.md`` / ``dynamic.json``: per controller
the successes, what the first collision hit (a moving obstacle or a block), the run's
smallest clearance (any link, the true world) averaged over the runs and the smallest of all,
the mean S of the successful runs, and how many first hits were on a mover the camera had not
seen by then (a blind hit: no controller that reacts to what it sees could have avoided it,
only one whose shape happened to be elsewhere); paired exact McNemar tests of multiple against single and
planning and of the controller with the most successes against each other; the successes
split by whether the camera saw every obstacle before it met its link. Figures:
``success.png`` (success rates with their Wilson intervals) and ``clearance.png`` (per-run
smallest clearance per controller).

``--table DIR`` prints and writes the tables of a sweep in DIR that was stopped part way (the
sweep fills its table instance by instance): the instances drawn up to the last one whose every
run is done, and of those the kept ones with every run done.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
from preview_study import run_study

from avoidman.control import controller_names
from avoidman.studies import dynamic
from avoidman.sweep import compare
from avoidman.sweep.stats import wilson

#: Registered controllers left out by default, and why.
LEFT_OUT = {"stoppage": "stops links one after another (chapter 7) and leaves the path"}


#: The table's order; other registered controllers follow in registration order.
ORDER = ("none", "single", "multiple", "planning", "oracle", "closest", "qp", "preview_qp")


def default_controllers() -> list[str]:
    names = [name for name in controller_names() if name not in LEFT_OUT]
    return sorted(names, key=lambda n: ORDER.index(n) if n in ORDER else len(ORDER))


def blind_hit(run: dict, params: dict) -> bool:
    """Whether the run's first collision hit a mover the camera had not seen by then."""
    hit = run["first_collision_object"] or ""
    return hit.startswith("mover") and not dynamic.seen_before(
        params[run["index"]], hit, run["first_collision_time_s"]
    )


def moving_rows(runs: list[dict], controllers, params: dict) -> list[dict]:
    """Per controller: successes (Wilson), runs that hit a mover (and of those, a mover the
    camera had not seen by then), the run's smallest clearance (any link, the true world)
    averaged over runs and the smallest of all."""
    rows = []
    for name in controllers:
        mine = [r for r in runs if r["controller"] == name]
        wins = sum(r["success"] for r in mine)
        clearance = [r["min_clearance_m"] for r in mine]
        winners = [r["mean_S"] for r in mine if r["success"]]
        rows.append(
            {
                "controller": name,
                "instances": len(mine),
                "successes": wins,
                "success_ci95": list(wilson(wins, len(mine))),
                "hit_mover": sum(
                    (r["first_collision_object"] or "").startswith("mover") for r in mine
                ),
                "hit_unseen_mover": sum(blind_hit(r, params) for r in mine),
                "hit_block": sum(r["first_collision_object"] in dynamic.BLOCK_NAMES for r in mine),
                "mean_min_clearance_m": float(np.mean(clearance)),
                "min_clearance_m": float(np.min(clearance)),
                "mean_S_successful_runs": float(np.mean(winners)) if winners else None,
            }
        )
    return rows


def best_against_each(runs: list[dict], rows: list[dict], done: list[dict]) -> list[dict]:
    """Multiple preview against single preview and planning, and the controller with the most
    successes (ties: higher mean S) against every other one, where not already in ``done``."""
    names = [r["controller"] for r in rows]
    best = max(rows, key=lambda r: (r["successes"], r["mean_S"]))["controller"]
    wanted = [("multiple", "single"), ("multiple", "planning")]
    wanted += [(best, name) for name in names if name != best]
    have = {(c["a"], c["b"]) for c in done} | {(c["b"], c["a"]) for c in done}
    out = []
    for a, b in wanted:
        if a in names and b in names and (a, b) not in have:
            have |= {(a, b), (b, a)}
            out.append(compare.paired(runs, a, b))
    return out


def split_by_warning(runs: list[dict], params: dict, controllers) -> dict:
    """Successes per controller on the instances whose obstacles the camera all saw before they
    met their links, and on the others."""
    groups: dict[str, set] = {"all seen before meeting": set(), "some unseen before meeting": set()}
    for i in {r["index"] for r in runs}:
        key = (
            "all seen before meeting" if dynamic.warned(params[i]) else "some unseen before meeting"
        )
        groups[key].add(i)
    return {
        label: {
            "instances": len(kept),
            "successes": {
                name: sum(
                    r["success"] for r in runs if r["controller"] == name and r["index"] in kept
                )
                for name in controllers
            },
        }
        for label, kept in groups.items()
    }


def markdown(moving, pairs, split) -> str:
    lines = [
        "| controller | success (95 % Wilson) | first hit: a mover (unseen by then) / a block | "
        "smallest clearance of a run: mean / min (cm) | mean S of the successes |",
        "|---|---|---|---|---|",
    ]
    for r in moving:
        lo, hi = r["success_ci95"]
        lines.append(
            f"| {r['controller']} | {r['successes']} / {r['instances']} "
            f"({100 * lo:.0f}–{100 * hi:.0f} %) | {r['hit_mover']} ({r['hit_unseen_mover']}) / "
            f"{r['hit_block']} | "
            f"{100 * r['mean_min_clearance_m']:.1f} / {100 * r['min_clearance_m']:.1f} | "
            + ("-" if r["mean_S_successful_runs"] is None else f"{r['mean_S_successful_runs']:.0f}")
            + " |"
        )
    lines += ["", "| paired | a only | b only | both | neither | exact McNemar p |"]
    lines += ["|---|---|---|---|---|---|"]
    for p in pairs:
        lines.append(
            f"| {p['a']} vs {p['b']} | {p['a_only']} | {p['b_only']} | {p['both']} | "
            f"{p['neither']} | {p['mcnemar_p']:.3g} |"
        )
    names = [r["controller"] for r in moving]
    lines += ["", "| instances | n | " + " | ".join(names) + " |"]
    lines += ["|---" * (len(names) + 2) + "|"]
    for label, group in split.items():
        counts = " | ".join(str(group["successes"][name]) for name in names)
        lines.append(f"| {label} | {group['instances']} | {counts} |")
    return "\n".join(lines)


def figures(moving, runs, out: Path) -> list[Path]:
    """success.png (rates with Wilson intervals) and clearance.png (per-run smallest clearance)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [r["controller"] for r in moving]
    x = np.arange(len(names))
    rate = np.array([r["successes"] / r["instances"] for r in moving])
    ci = np.array([r["success_ci95"] for r in moving])
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.bar(x, 100 * rate, color="tab:blue")
    ax.errorbar(x, 100 * rate, yerr=100 * np.abs(ci.T - rate), fmt="none", ecolor="k", capsize=4)
    ax.set_xticks(x, names)
    ax.set_ylabel("success (%), 95 % Wilson")
    ax.set_ylim(0, 100)
    ax.set_title(f"dynamic study: {moving[0]['instances']} instances")
    fig.tight_layout()
    paths = [out / "success.png"]
    fig.savefig(paths[0], dpi=120)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 3.5))
    data = [[100 * r["min_clearance_m"] for r in runs if r["controller"] == name] for name in names]
    ax.boxplot(data, showfliers=True)
    rng = np.random.default_rng(0)  # jitter of the dots only
    for k, values in enumerate(data, start=1):
        ax.plot(k + rng.uniform(-0.15, 0.15, len(values)), values, ".", alpha=0.4, color="tab:blue")
    ax.axhline(0.0, color="r", lw=0.8)
    ax.set_xticks(np.arange(1, len(names) + 1), names)
    ax.set_ylabel("smallest clearance of the run (cm)")
    fig.tight_layout()
    paths.append(out / "clearance.png")
    fig.savefig(paths[1], dpi=120)
    plt.close(fig)
    return paths


def tables(out: Path, instances: list[dict], runs: list[dict], controllers) -> int:
    """Print and write the dynamic study's own tables and figures (module docstring)."""
    runs = [r for r in runs if not r.get("error")]
    params = {r["index"]: json.loads(r["params"]) for r in instances if r["params"]}
    reasons = dynamic.count_skips(r["reason"] for r in instances if r["reason"])
    print("skips:", ", ".join(f"{kind}: {count}" for kind, count in reasons.items()) or "none")
    summary = {"skip_reasons": reasons}
    if runs:
        rows = compare.table(runs, controllers)
        moving = moving_rows(runs, controllers, params)
        pairs = best_against_each(runs, rows, [])
        split = split_by_warning(runs, params, controllers)
        text = markdown(moving, pairs, split)
        print(text)
        (out / "dynamic.md").write_text(text + "\n")
        paths = figures(moving, runs, out)
        summary.update({"moving": moving, "comparisons": pairs, "split_by_warning": split})
        print("figures:", ", ".join(str(p) for p in paths))
    spent = sum(r["run_wall_s"] for r in runs)
    drawn = sum(r["wall_s"] for r in instances)
    print(f"{len(runs)} runs ({spent:.0f} s of runs), {len(instances)} draws ({drawn:.0f} s)")
    (out / "dynamic.json").write_text(json.dumps(_finite(summary), indent=1) + "\n")
    print(f"wrote {out / 'dynamic.md'}, {out / 'dynamic.json'}")
    return 0


def partial_tables(out: Path) -> int:
    """The tables of a sweep DIR stopped part way: the instances whose every run is done."""
    from avoidman.sweep.store import read_rows

    spec = json.loads((out / "sweep.json").read_text())["spec"]
    controllers = [s["name"] for s in spec["settings"]]
    instances = read_rows(out, "instances", "draw_id")
    runs = [r for r in read_rows(out, "runs", "task_id") if not r.get("error")]
    done = {i for i in {r["index"] for r in runs}}
    done = {
        i for i in done if {r["controller"] for r in runs if r["index"] == i} >= set(controllers)
    }
    last = max(done, default=-1)
    # instance by instance: the drawn instances up to the last complete one, all of them done
    drawn = [r for r in instances if r["index"] <= last]
    missing = [r["index"] for r in drawn if r["kept"] and r["index"] not in done]
    print(
        f"partial sweep: instances 0..{last} drawn ({len(drawn)}), "
        f"{sum(r['kept'] for r in drawn)} kept, all runs done for {len(done & set(range(last + 1)))}"
        + (f"; incomplete: {missing}" if missing else "")
    )
    overall = dynamic.count_skips(r["reason"] for r in instances if r["reason"])
    print(
        f"all {len(instances)} drawn: {sum(r['kept'] for r in instances)} kept; skips: "
        + ", ".join(f"{kind}: {count}" for kind, count in overall.items())
    )
    kept_runs = [r for r in runs if r["index"] in done and r["index"] <= last]
    table = compare.table(kept_runs, controllers)
    print(compare.format_table(table))
    for pair in compare.comparisons(kept_runs, table):
        print(compare.format_comparison(pair))
    return tables(out, drawn, kept_runs, controllers)


def main(argv=None) -> int:
    first = argparse.ArgumentParser(add_help=False)
    first.add_argument("--table", metavar="DIR")
    known, rest = first.parse_known_args(argv)
    if known.table:
        return partial_tables(Path(known.table))
    description = __doc__.splitlines()[0]
    result, controllers = run_study(
        rest, description, "dynamic_study", default_controllers(), "dynamic_study"
    )
    return tables(result.out, result.instances, result.runs, controllers)


def _finite(value):
    """``value`` with every non-finite float (an unseen obstacle, no t_off) as None (JSON null)."""
    if isinstance(value, dict):
        return {str(k): _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


if __name__ == "__main__":
    sys.exit(main())
