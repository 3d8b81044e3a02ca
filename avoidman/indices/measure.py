"""Per-link ellipsoid measures V_i of the first avoidance matrices (docs/theory.md §4)."""

from __future__ import annotations

import numpy as np

from .. import nullspace as ns
from ..kinematics import check_robot
from .checks import check_jacobians, scalar_or_array, unit_factor


def avoidance_singular_values(
    jacobians: np.ndarray, rtol: float = ns.DEFAULT_RTOL, links: slice = slice(None)
) -> tuple[np.ndarray, np.ndarray]:
    """Singular values and ranks of the first avoidance matrices ¹M_i, with the one rank rule.

    .. math::

        {}^1M_i = J_i (I_n - J_n^+ J_n),\\qquad
        \\sigma_{ij} \\leftarrow 0 \\text{ where } \\sigma_{ij} \\le \\tau

    (docs/theory.md §3; τ from :func:`avoidman.nullspace.rank_tolerance`, the rule every rank in
    avoidman uses). Trusted inputs: this is the array layer the indices and maps share.

    Args:
        jacobians: J_1 .. J_n, (..., n, m, n), SI units.
        rtol: relative rank tolerance.
        links: which links to return (0-based slice; the indices skip link n, whose ¹M_n = 0).

    Returns:
        ``(sigma, rank)``: (..., L, m) descending with zeros past the rank, and (..., L) ints.
    """
    stage = ns.first_avoidance_matrices(jacobians, rtol)
    tolerance = stage.tolerance[..., None, None]
    sigma = ns.singular_values(stage.matrices[..., links, :, :])
    sigma = np.where(sigma > tolerance, sigma, 0.0)
    return sigma, ns.numerical_rank(sigma, tolerance[..., 0])


def measures_from_singular_values(
    sigma: np.ndarray, rank: np.ndarray, length_unit: float = 1.0, strict: bool = False
) -> np.ndarray:
    """V_i from singular values in SI units, reported in ``length_unit`` (trusted inputs).

    .. math::

        V_i = c_r \\prod_{j \\le r} \\frac{\\sigma_{ij}}{\\ell}

    with ℓ = ``length_unit`` (so V_i is in ℓ^r); see :func:`link_measures`.
    """
    if length_unit != 1.0:
        sigma = sigma * (1.0 / length_unit)
    return ns.ellipsoid_measure(sigma, rank, strict=strict)


def link_measures_from_jacobians(
    jacobians,
    length_unit: float = 1.0,
    strict: bool = False,
    rtol: float = ns.DEFAULT_RTOL,
) -> np.ndarray:
    """Ellipsoid measures V_1 .. V_n from a precomputed Jacobian stack.

    .. math::

        V_i = c_r\\, \\sigma_{i1} \\cdots \\sigma_{ir},\\qquad r = \\operatorname{rank} {}^1M_i,
        \\qquad c_r = \\frac{\\pi^{r/2}}{\\Gamma(r/2 + 1)}

    (docs/theory.md §4): a complete planar ellipse counts by its area π σ_1 σ_2, a segment by its length
    2σ_1, a 3-D ellipsoid by its volume; V_i = 0 at rank 0. ``strict=True`` gives
    ``V_i = c_m ∏_{j≤m} σ_ij``, zero whenever r < m.

    Args:
        jacobians: J_1 .. J_n, (..., n, m, n), metres per radian for position rows.
        length_unit: metres per reporting unit (0.01 reports in cm: σ / 0.01, V_i / 0.01^r).
        strict: the strict, full-dimensional measure.
        rtol: relative rank tolerance.

    Returns:
        (..., n) V_i, entry i − 1 for link i (V_n = 0).

    Raises:
        ValueError: a malformed or non-finite stack, or a non-positive ``length_unit``.
    """
    jacobians = check_jacobians(jacobians)
    unit_factor(length_unit)
    sigma, rank = avoidance_singular_values(jacobians, rtol)
    return measures_from_singular_values(sigma, rank, length_unit, bool(strict))


def link_measures(
    robot,
    q,
    length_unit: float = 1.0,
    strict: bool = False,
    rtol: float = ns.DEFAULT_RTOL,
) -> np.ndarray:
    """Ellipsoid measures V_i of every link at q (docs/theory.md §4).

    .. math::

        V_i = c_r \\prod_{j=1}^{r} \\sigma_{ij}\\big({}^1M_i\\big),\\qquad
        r = \\operatorname{rank} {}^1M_i

    Equal to :attr:`avoidman.AvoidanceAnalysis.volume` (same rank rule), but without the
    ellipsoid directions, and in ``length_unit``.

    Args:
        robot: a loaded :class:`~avoidman.kinematics.Robot`.
        q: configuration (n,) or batch (B, n).
        length_unit: metres per reporting unit (e.g. 0.01 for centimetres).
        strict: V_i = c_m ∏_{j≤m} σ_ij (zero when rank < m) instead of the rank-aware measure.
        rtol: relative rank tolerance.

    Returns:
        (n,) or (B, n): entry i − 1 is V_i.

    Raises:
        ValueError: q of the wrong shape or with NaN; a non-positive ``length_unit``, or one
            other than 1 for a task with orientation rows.
    """
    robot = check_robot(robot)
    unit_factor(length_unit, robot.task_rows)
    _, jacobians = robot.kinematics(robot.check_q(q))
    sigma, rank = avoidance_singular_values(jacobians, rtol)
    return scalar_or_array(measures_from_singular_values(sigma, rank, length_unit, bool(strict)))
