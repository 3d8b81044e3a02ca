"""How far the compiled and numpy engines agree near singularities of J_n.

    python scripts/engine_agreement.py [--starts 20]

Three families approach a singular end-effector Jacobian: the planar 4-link arm stretched
(q2 = q3 = q4 = δ), the PA10 with its elbow stretched under the full task (q4 = δ), the PA10
upright (q2 = q4 = q6 = δ, position task). For σ_min/σ_max(J_n) = 1e-2 … 1e-12 (δ by bisection),
from random starts, both engines analyse the same configurations; printed per ratio: the
largest |Δσ| / σ_max(J_n) over all links (batch and one configuration) and in how many
configurations a rank differs.
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np

import avoidman as am
from avoidman import engine

FAMILIES = {
    "planar4 stretched": ("planar4", None, lambda q, d: np.r_[q[0], d, d, d]),
    "pa10 elbow stretched (full)": ("pa10", "full", lambda q, d: np.r_[q[:3], d, q[4:]]),
    "pa10 upright (xyz)": ("pa10", None, lambda q, d: np.r_[q[0], d, q[2], d, q[4], d, q[6]]),
}
RATIOS = (1e-2, 1e-4, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12)


def ratio(jacobians):
    sigma = np.linalg.svd(jacobians[..., -1, :, :], compute_uv=False)
    return sigma[..., -1] / sigma[..., 0], sigma[..., 0]


def solve(robot, family, q0, target):
    low, high = -16.0, 0.0
    for _ in range(80):
        middle = 0.5 * (low + high)
        achieved, _ = ratio(robot.jacobians(family(q0, 10.0**middle))[None])
        low, high = (middle, high) if achieved[0] < target else (low, middle)
    return family(q0, 10.0**high)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--starts", type=int, default=20)
    args = parser.parse_args()
    warnings.simplefilter("ignore", am.SingularityWarning)
    print("| family | σ_min/σ_max | max |Δσ|/σ_max, batch | one configuration | ranks differ |")
    print("|---|---|---|---|---|")
    for name, (robot_name, task, family) in FAMILIES.items():
        robot = am.load_robot(robot_name, task=task, load_geometry=False)
        starts = robot.random_configurations(args.starts, seed=5)
        for target in RATIOS:
            q = np.array([solve(robot, family, q0, target) for q0 in starts])
            with engine.use_engine("numpy"):
                a, a1 = am.analyze(robot, q), am.analyze(robot, q[0])
            with engine.use_engine("numba"):
                b, b1 = am.analyze(robot, q), am.analyze(robot, q[0])
            _, scale = ratio(a.jacobians)
            batch = np.abs(a.singular_values - b.singular_values).max(axis=(-1, -2)) / scale
            single = np.abs(a1.singular_values - b1.singular_values).max() / scale[0]
            differ = int(np.any(a.rank != b.rank, axis=-1).sum())
            print(
                f"| {name} | {target:.0e} | {batch.max():.1e} | {single:.1e} | "
                f"{differ} of {len(q)} |"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
