"""The sustainability of plural avoidance spaces, studied numerically (docs/plural_sustainability.md).

    python scripts/plural_sustainability.py [--orders R] [--configs B] [--seed S] [--out DIR]
        [--json FILE] [--singular F] [--arms planar4 ... planar9 pa10 panda]

The first-stage theorem (docs/theory.md §3) predicts the rank of every first avoidance matrix
¹M_i = J_i L_n under the part-/all-non-singular assumptions; the thesis leaves open what
happens to the plural matrices ᵅM_j = J_j P_α after prioritised tasks on other links (its first
remaining problem). This script samples random configurations and random priority orders and
compares the ranks of every stage with three candidate predictions:

(A) **The first-stage rule applied stage by stage to the projected Jacobians.** For the links
    the theorem covers, it says rank ¹M_i = min(rank J_i, rank L_n): the avoidance space is as
    large as the link's own Jacobian and the redundancy allow. Stage by stage, with J_j P_α in
    the role of J_i and P_{α+1} in the role of L_n: rank ^{α+1}M_j = min(rank ᵅM_j, rank P_{α+1})
    — a task costs the others only the redundancy it uses. Counted: how often the rank falls
    below.
(B) **Segments.** With the tips of the served links held (every task is a tip velocity; the
    stage after tasks on a set S of links is the same for every order of S, since P_α projects
    onto N(J_n) ∩ ⋂_{s∈S} N(J_s)), the arm splits at the held tips into segments, each a
    sub-arm from one held tip (or the base) to the next (or the EE), whose far end is held.
    Prediction: the rank of ᵅM_j equals the first-stage rank of link j inside its segment
    (the sub-arm's own J and L, from the columns and rows of the segment).
(C) **Segment-wise non-singularity** (a candidate sufficient condition, the plural analogue of
    part-non-singular): every segment of more than m links is part-non-singular and every
    shorter one has a full-rank end Jacobian. Prediction: every link's rank lies in the
    first-stage band of its segment (rank 0 in the short ones), and the links that can be
    stopped for every EE velocity are the first k − m of each segment of k > m links.

It also checks that the last stage does not depend on the order of its tasks (the projectors
of two orders of one set agree). Configurations where J_n is near-singular
(σ_min/σ_max < 1e-6) are left out (counted). For each rank that falls below a prediction the
singular value that vanished is reported relative to σ_max(J_n), so exact zeros (≈ 1e-16) can
be told from tolerance effects.

A result, not a proof: the counts hold for the sampled arms, configurations and orders.

Arms: planar 4 … 9 links with lengths drawn once per arm from U(0.2, 1.0) m (seeded), joint
angles uniform in [−π, π); the PA10 and the Panda (example-robot-data) with angles uniform
within their limits; position tasks (xy, xyz). Orders: a random subset of links 1 … n − 1 of
random size in random order.

Writes to DIR (default ``out/plural_sustainability/``) ``rates.png`` (the rates per arm) and
``counterexamples.png`` (the first counterexample of (A) and, where there is one, of (B), drawn
with every stage's ellipsoids for a planar arm), prints the table and the counterexamples;
``--json FILE`` writes both.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

import avoidman as am
from avoidman import nullspace as ns
from avoidman.analysis import SingularityWarning
from avoidman.viz.plots import draw_planar_arm, link_color, new_figure, save_figure

ARMS = ("planar4", "planar5", "planar6", "planar7", "planar8", "planar9", "pa10", "panda")
#: J_n counts as near-singular below this ratio of its singular values.
NEAR_SINGULAR = 1e-6


def load_arm(name: str, seed: int):
    """The arm, and how its configurations are drawn."""
    if name.startswith("planar"):
        n = int(name.removeprefix("planar"))
        rng = np.random.default_rng([seed, n])
        lengths = np.round(rng.uniform(0.2, 1.0, n), 3)
        return am.load_robot("planar", lengths=lengths.tolist(), load_geometry=False)
    return am.load_robot(name, load_geometry=False)


def configurations(robot, count: int, seed: int, singular: float) -> np.ndarray:
    """Uniform configurations; for planar arms a fraction ``singular`` of them with one or two
    of joints 2 … n set to 0 or π (a stretched or folded pair of links: where the assumptions
    fail), so that the conditions are tested where they do not hold as well."""
    rng = np.random.default_rng([seed, robot.n])
    if robot.planar_lengths is None:
        return robot.random_configurations(count, seed)
    q = rng.uniform(-np.pi, np.pi, (count, robot.n))
    for b in np.flatnonzero(rng.random(count) < singular):
        joints = rng.choice(np.arange(1, robot.n), size=int(rng.integers(1, 3)), replace=False)
        q[b, joints] = rng.choice([0.0, np.pi], size=joints.size)
    return q


def random_orders(n: int, count: int, rng) -> list[list[int]]:
    """Random subsets of links 1 … n − 1, of random size, in random order."""
    orders = []
    for _ in range(count):
        size = int(rng.integers(1, n))
        orders.append([int(k) for k in rng.permutation(np.arange(1, n))[:size]])
    return orders


def ranks_of(matrices: np.ndarray, tolerance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Ranks and singular values of a stack (B, n, m, k), one tolerance per configuration (B,)."""
    sigma = np.linalg.svd(matrices, compute_uv=False)
    return ns.numerical_rank(sigma, tolerance[:, None]), sigma


def segments(held: list[int], n: int) -> list[tuple[int, int]]:
    """The segments (a, b] between held tips: links a + 1 … b, the tip of b held (or the EE)."""
    cuts = [0, *sorted(held), n]
    return [(a, b) for a, b in itertools.pairwise(cuts) if b > a]


def segment_ranks(jacobians: np.ndarray, held: list[int], tolerance: np.ndarray):
    """Prediction (B) and condition (C) for a batch with the tips of ``held`` fixed.

    For a segment (a, b] the sub-arm's Jacobians are the rows of links a+1 … b and the
    columns of joints a+1 … b of the full stack: the velocity joint k gives tip j does not
    depend on the joints before it. The segment's far end (tip b) is held, so its first-stage
    matrices are J_j^{seg} (I − J_b^{seg+} J_b^{seg}).

    Returns:
        ``(ranks (B, n), low (B, n), high (B, n), holds (B,), stoppable (B, n))``: the
        segment first-stage ranks, the bands of (C) (the theorem's bands of a segment of
        k > m links, 0 in shorter ones), whether (C)'s condition holds, and the links (C)
        predicts stoppable when the earlier stops are realized in full (every link of a
        segment between held tips; the first k − m links of the last segment, which carries
        the EE task, as the theorem says of a whole arm).
    """
    batch, n, m = jacobians.shape[0], jacobians.shape[1], jacobians.shape[2]
    ranks = np.zeros((batch, n), dtype=int)
    low = np.zeros((batch, n), dtype=int)
    high = np.zeros((batch, n), dtype=int)
    stoppable = np.zeros((batch, n), dtype=bool)
    holds = np.ones(batch, dtype=bool)
    for a, b in segments(held, n):
        k = b - a
        sub = jacobians[:, a:b, :, a:b]
        end = sub[:, -1]
        _, sigma, vt = np.linalg.svd(end, full_matrices=True)
        keep = sigma > tolerance[:, None]
        rows = vt[:, : sigma.shape[1]] * keep[..., None]
        projector = np.eye(k) - np.swapaxes(rows, -1, -2) @ rows
        ranks[:, a:b], _ = ranks_of(sub @ projector[:, None], tolerance)
        if k > m:
            holds &= ns.part_non_singular(sub)
            bands = ns.predicted_rank_bands(k, m)
            low[:, a:b], high[:, a:b] = bands[:, 0], bands[:, 1]
        else:
            holds &= keep.sum(axis=-1) == k
        # the last segment carries the EE task: as the theorem says of a whole arm, its first
        # k − m links can be stopped; a segment between held tips moves only by its own
        # self-motion, so whatever its tips do can be undone
        stoppable[:, a : b - m if b == n else b] = True
    return ranks, low, high, holds, stoppable


@dataclass
class Tally:
    """Counts of one arm."""

    arm: str
    n: int
    m: int
    pairs: int = 0
    near_singular: int = 0
    cases: int = 0
    below_a: int = 0
    below_a_adjacent: int = 0
    b_equal: int = 0
    b_higher: int = 0
    b_lower: int = 0
    c_cases: int = 0
    c_outside: int = 0
    not_c_cases: int = 0
    not_c_outside: int = 0
    stop_cases: int = 0
    stop_agree: int = 0
    order_gap: float = 0.0
    vanished: list = field(default_factory=list)
    examples: dict = field(default_factory=dict)

    def row(self) -> dict:
        def pct(a, b):
            return 100.0 * a / b if b else float("nan")

        vanished = np.array(self.vanished) if self.vanished else np.zeros(1)
        return {
            "arm": self.arm,
            "n": self.n,
            "m": self.m,
            "pairs": self.pairs,
            "near_singular_left_out": self.near_singular,
            "stage_link_cases": self.cases,
            "below_A_pct": pct(self.below_a, self.cases),
            "below_A_adjacent_pct": pct(self.below_a_adjacent, self.below_a),
            "largest_vanished_sigma_ratio": float(vanished.max()),
            "B_equal_pct": pct(self.b_equal, self.cases),
            "B_higher_pct": pct(self.b_higher, self.cases),
            "B_lower_pct": pct(self.b_lower, self.cases),
            "C_holds_pct": pct(self.c_cases, self.cases),
            "C_outside_band_pct": pct(self.c_outside, self.c_cases),
            "not_C_outside_band_pct": pct(self.not_c_outside, self.not_c_cases),
            "C_stoppable_agree_pct": pct(self.stop_agree, self.stop_cases),
            "order_independence_max_gap": self.order_gap,
        }


def study_arm(
    name: str, orders: int, configs: int, seed: int, progress: bool, singular: float = 0.25
) -> Tally:
    robot = load_arm(name, seed)
    n, m = robot.n, robot.m
    rng = np.random.default_rng([seed, n, m])
    tally = Tally(name, n, m)
    q_all = configurations(robot, orders * configs, seed, singular)
    jac_all = robot.jacobians(q_all)
    for r, order in enumerate(
        tqdm(random_orders(n, orders, rng), desc=name, disable=not progress, leave=False)
    ):
        q = q_all[r * configs : (r + 1) * configs]
        jac = jac_all[r * configs : (r + 1) * configs]
        sigma_ee = np.linalg.svd(jac[:, -1], compute_uv=False)
        good = sigma_ee[:, -1] >= NEAR_SINGULAR * sigma_ee[:, 0]
        tally.near_singular += int((~good).sum())
        q, jac, scale = q[good], jac[good], sigma_ee[good, 0]
        if not len(q):
            continue
        tally.pairs += len(q)
        stages = ns.plural_avoidance_matrices(jac, order)
        tolerance = stages[0].tolerance
        ranks = [ranks_of(stage.matrices, tolerance) for stage in stages]
        redundancy = [ns.projector_rank(stage.projector) for stage in stages]
        stop_at = [ns.stoppable_after(jac, order[:a]) for a in range(len(stages))]
        served_in_full = np.ones(len(q), dtype=bool)
        for alpha in range(1, len(stages)):
            served = order[alpha - 1]
            held = order[:alpha]
            previous, (actual, sigma) = ranks[alpha - 1][0], ranks[alpha]
            predicted_a = np.minimum(previous, redundancy[alpha][:, None])
            b_ranks, low, high, holds, stop_pred = segment_ranks(jac, held, tolerance)
            stop_here = stop_at[alpha]
            served_in_full &= stop_at[alpha - 1][:, served - 1]
            judged = holds & served_in_full
            for j in range(1, n):
                if j in held:
                    continue
                cases = len(q)
                tally.cases += cases
                below = actual[:, j - 1] < predicted_a[:, j - 1]
                tally.below_a += int(below.sum())
                if abs(j - served) == 1:
                    tally.below_a_adjacent += int(below.sum())
                if below.any():
                    # the first singular value that counts as zero, per case
                    idx = np.flatnonzero(below)
                    vanished = sigma[idx, j - 1, actual[idx, j - 1]] / scale[idx]
                    tally.vanished.extend(vanished.tolist())
                    remember(tally, "A", q, order, alpha, j, below, actual, predicted_a, holds)
                tally.b_equal += int((actual[:, j - 1] == b_ranks[:, j - 1]).sum())
                higher = actual[:, j - 1] > b_ranks[:, j - 1]
                lower = actual[:, j - 1] < b_ranks[:, j - 1]
                tally.b_higher += int(higher.sum())
                tally.b_lower += int(lower.sum())
                if higher.any():
                    remember(tally, "B higher", q, order, alpha, j, higher, actual, b_ranks)
                if lower.any():
                    remember(tally, "B lower", q, order, alpha, j, lower, actual, b_ranks)
                tally.c_cases += int(holds.sum())
                outside = holds & (
                    (actual[:, j - 1] < low[:, j - 1]) | (actual[:, j - 1] > high[:, j - 1])
                )
                tally.c_outside += int(outside.sum())
                beyond = (actual[:, j - 1] < low[:, j - 1]) | (actual[:, j - 1] > high[:, j - 1])
                tally.not_c_cases += int((~holds).sum())
                tally.not_c_outside += int((~holds & beyond).sum())
                if outside.any():
                    remember(tally, "C band", q, order, alpha, j, outside, actual, low)
                tally.stop_cases += int(judged.sum())
                agree = judged & (stop_here[:, j - 1] == stop_pred[:, j - 1])
                tally.stop_agree += int(agree.sum())
                if (judged & ~agree).any():
                    remember(
                        tally,
                        "C stop",
                        q,
                        order,
                        alpha,
                        j,
                        judged & ~agree,
                        stop_here.astype(int),
                        stop_pred.astype(int),
                    )
        if len(order) >= 2:
            shuffled = [int(k) for k in rng.permutation(order)]
            other = ns.plural_avoidance_matrices(jac, shuffled)[-1].projector
            tally.order_gap = max(
                tally.order_gap, float(np.max(np.abs(other - stages[-1].projector)))
            )
    return tally


def remember(tally, kind, q, order, alpha, link, mask, actual, predicted, generic=None) -> None:
    """Keep the first counterexample of each kind, preferring one where (C)'s condition holds
    (``generic``): a counterexample at a folded or stretched shape says less."""
    if generic is not None and (mask & generic).any():
        mask = mask & generic
        better = not tally.examples.get(kind, {}).get("generic", False)
    else:
        better = kind not in tally.examples
    if not better:
        return
    b = int(np.flatnonzero(mask)[0])
    tally.examples[kind] = {
        "generic": bool(generic is not None and generic[b]),
        "q": q[b].tolist(),
        "order": list(order),
        "stage": alpha + 1,
        "after": list(order[:alpha]),
        "link": link,
        "actual": int(actual[b, link - 1]),
        "predicted": int(predicted[b, link - 1]),
    }


def format_table(rows: list[dict]) -> str:
    head = (
        f"{'arm':<8} {'n':>2} {'m':>2} {'pairs':>6} {'cases':>7} {'A below':>8} {'(adj.)':>7} "
        f"{'σ gone':>7} {'B equal':>8} {'B hi':>6} {'B lo':>6} {'C holds':>8} {'C out':>6} "
        f"{'¬C out':>7} {'C stop':>7} {'order gap':>9}"
    )
    lines = [head]
    for r in rows:
        lines.append(
            f"{r['arm']:<8} {r['n']:>2} {r['m']:>2} {r['pairs']:>6} {r['stage_link_cases']:>7} "
            f"{r['below_A_pct']:>7.1f}% {r['below_A_adjacent_pct']:>6.0f}% "
            f"{r['largest_vanished_sigma_ratio']:>7.0e} {r['B_equal_pct']:>7.1f}% "
            f"{r['B_higher_pct']:>5.1f}% {r['B_lower_pct']:>5.1f}% {r['C_holds_pct']:>7.1f}% "
            f"{r['C_outside_band_pct']:>5.1f}% {r['not_C_outside_band_pct']:>6.1f}% "
            f"{r['C_stoppable_agree_pct']:>6.1f}% "
            f"{r['order_independence_max_gap']:>9.1e}"
        )
    return "\n".join(lines)


def figure_rates(rows: list[dict], path: Path) -> None:
    figure = new_figure(9.0, 4.0)
    ax = figure.subplots()
    x = np.arange(len(rows))
    width = 0.26
    ax.bar(
        x - width,
        [r["below_A_pct"] for r in rows],
        width,
        label="(A) rank below min(rank ᵅM_j, rank P_α+1)",
    )
    ax.bar(
        x,
        [100 - r["B_equal_pct"] for r in rows],
        width,
        label="(B) rank ≠ its segment's first-stage rank",
    )
    ax.bar(
        x + width,
        [r["C_outside_band_pct"] for r in rows],
        width,
        label="(C) outside its segment's band, condition holding",
    )
    ax.set_xticks(x, [r["arm"] for r in rows])
    ax.set_ylabel("% of (configuration, order, stage, link) cases")
    ax.set_title(
        "(C) never holds on the PA10 and the Panda: the tip of link 1 lies on the base axis",
        fontsize=9,
    )
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    save_figure(figure, path)


def figure_counterexample(tallies, path: Path) -> None:
    """The first (A) counterexample of a planar arm at a shape where (C) holds, drawn with every
    stage's ellipsoids."""
    for tally in tallies:
        example = tally.examples.get("A")
        if example is None or not tally.arm.startswith("planar") or not example["generic"]:
            continue
        robot = load_arm(tally.arm, SEED_FOR_FIGURE[0])
        q = np.array(example["q"])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SingularityWarning)
            stages = am.plural(robot, q, order=example["after"])
        figure = new_figure(3.2 * len(stages), 3.4)
        axes = np.atleast_1d(figure.subplots(1, len(stages), sharex=True, sharey=True))
        for ax, stage in zip(axes, stages, strict=True):
            draw_planar_arm(ax, robot, q, stage, ellipse_scale=0.3, alpha=0.45)
            for link in stage.done:
                ax.plot(*stage.tips[link, :2], "x", color=link_color(link), ms=9, mew=2, zorder=6)
            ax.set_title(
                f"stage {len(stage.done) + 1}, ranks {''.join(map(str, stage.rank))}", fontsize=8
            )
        figure.suptitle(
            f"{tally.arm}: after tasks on links {', '.join(map(str, example['after']))}, link "
            f"{example['link']} has rank {example['actual']} < {example['predicted']} predicted "
            "by (A)",
            fontsize=9,
        )
        save_figure(figure, path)
        return


SEED_FOR_FIGURE = [0]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--orders", type=int, default=40, help="random orders per arm")
    parser.add_argument("--configs", type=int, default=250, help="configurations per order")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--singular", type=float, default=0.25, help="fraction of planar shapes with folded joints"
    )
    parser.add_argument("--arms", nargs="+", default=list(ARMS), choices=ARMS)
    parser.add_argument("--out", default="out/plural_sustainability")
    parser.add_argument("--json", default=None, help="write the table and counterexamples")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    args = parser.parse_args(argv)
    if args.orders < 1 or args.configs < 1:
        parser.error("--orders and --configs must be positive")
    SEED_FOR_FIGURE[0] = args.seed
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    tallies = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SingularityWarning)
        for name in tqdm(args.arms, desc="arms", disable=args.quiet):
            tallies.append(
                study_arm(name, args.orders, args.configs, args.seed, not args.quiet, args.singular)
            )
    rows = [t.row() for t in tallies]
    print(
        f"{args.orders} random orders x {args.configs} configurations per arm, seed {args.seed}; "
        "percentages of (configuration, order, stage, link) cases"
    )
    print(format_table(rows))
    for tally in tallies:
        for kind, example in tally.examples.items():
            q = ", ".join(f"{x:.3f}" for x in example["q"])
            print(
                f"  {tally.arm} {kind}: q = ({q}), after {example['after']}: link "
                f"{example['link']} has {example['actual']}, predicted {example['predicted']}"
                + ("" if example["generic"] else " (a shape where (C) fails)")
            )
    figure_rates(rows, out / "rates.png")
    figure_counterexample(tallies, out / "counterexamples.png")
    if args.json:
        report = {
            "settings": vars(args),
            "rows": rows,
            "counterexamples": {t.arm: t.examples for t in tallies},
        }
        Path(args.json).write_text(json.dumps(report, indent=1) + "\n")
    print(f"wrote {out}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
