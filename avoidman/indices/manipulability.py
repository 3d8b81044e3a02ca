"""Classical manipulability w_i = √det(J_i J_iᵀ) of every link tip and its ellipsoid (docs/theory.md §4)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import nullspace as ns
from .._validation import check_links
from ..kinematics import check_robot
from .checks import check_jacobians, scalar_or_array, unit_factor


def manipulability_from_jacobians(jacobians, length_unit: float = 1.0) -> np.ndarray:
    """w_1 .. w_n from a precomputed Jacobian stack; see :func:`manipulability`."""
    jacobians = check_jacobians(jacobians)
    factor = unit_factor(length_unit)
    sigma = ns.singular_values(jacobians)
    if factor != 1.0:
        sigma = sigma * factor
    return np.prod(sigma, axis=-1)


def manipulability(robot, q, length_unit: float = 1.0):
    """Yoshikawa's manipulability of the tip of every link, for comparison with ¹M_i.

    .. math::

        w_i = \\sqrt{\\det\\left(J_i J_i^\\top\\right)} = \\prod_{j=1}^{m} \\sigma_j(J_i)

    (docs/theory.md §4; computed from the singular values, so a rank-deficient J_i gives w_i = 0 to
    rounding). In ``length_unit``, w_i scales by (1/ℓ)^m.

    Args:
        robot: a loaded :class:`~avoidman.kinematics.Robot`.
        q: configuration (n,) or batch (B, n).
        length_unit: metres per reporting unit (position tasks only).

    Returns:
        (n,) or (B, n): entry i − 1 is w_i.

    Raises:
        ValueError: q of the wrong shape or with NaN, or a bad ``length_unit``.
    """
    robot = check_robot(robot)
    factor = unit_factor(length_unit, robot.task_rows)
    _, jacobians = robot.kinematics(robot.check_q(q))
    sigma = ns.singular_values(jacobians)
    if factor != 1.0:
        sigma = sigma * factor
    return scalar_or_array(np.prod(sigma, axis=-1))


@dataclass(frozen=True)
class LinkEllipsoids:
    """Ellipsoids of every link of a configuration (or a batch): semi-axes, directions, kind.

    Shapes for one configuration; a batch adds leading axes.

    Attributes:
        singular_values: (n, m) descending, zeros past the rank, in the reporting unit.
        axes: (n, m, m) proper rotations whose columns are the axis directions.
        rank: (n,) ints, with the one rank rule of :mod:`avoidman.nullspace.rank`.
        kind: (n,) ``"complete"`` | ``"partial"`` | ``"none"``.
    """

    singular_values: np.ndarray
    axes: np.ndarray
    rank: np.ndarray
    kind: np.ndarray

    def ellipsoid(self, link: int, index: tuple[int, ...] = ()) -> ns.Ellipsoid:
        """The :class:`~avoidman.nullspace.Ellipsoid` of ``link`` (1-based), centred at 0."""
        (link,) = check_links([link], self.rank.shape[-1])
        rank = int(self.rank[(*index, link - 1)])
        return ns.Ellipsoid(
            radii=self.singular_values[(*index, link - 1)][:rank].copy(),
            rotation=self.axes[(*index, link - 1)].copy(),
            center=np.zeros(self.axes.shape[-1]),
            kind=str(self.kind[(*index, link - 1)]),
        )

    def __repr__(self) -> str:
        batch = self.rank.shape[:-1]
        what = f"batch={batch}" if batch else f"rank={self.rank.tolist()}"
        return f"LinkEllipsoids({what}, m={self.axes.shape[-1]})"


def manipulability_ellipsoids(
    robot, q, length_unit: float = 1.0, rtol: float = ns.DEFAULT_RTOL
) -> LinkEllipsoids:
    """The classical manipulability ellipsoids ``{J_i q̇ : ‖q̇‖ ≤ 1}`` of every link tip.

    .. math::

        \\{\\, v : v^\\top (J_i J_i^\\top)^+ v \\le 1,\\ v \\in R(J_i) \\,\\}

    with semi-axes σ_j(J_i) along the left singular vectors (compare the avoidance ellipsoids of
    ¹M_i = J_i L_n, docs/theory.md §3).

    Args:
        robot: a loaded :class:`~avoidman.kinematics.Robot`.
        q: configuration (n,) or batch (B, n).
        length_unit: metres per reporting unit (position tasks only).
        rtol: relative rank tolerance.

    Returns:
        A :class:`LinkEllipsoids`.
    """
    robot = check_robot(robot)
    factor = unit_factor(length_unit, robot.task_rows)
    _, jacobians = robot.kinematics(robot.check_q(q))
    tolerance = ns.tolerance_for(jacobians, rtol)[..., None]
    sigma, axes = ns.left_singular_vectors(jacobians)
    sigma = np.where(sigma > tolerance[..., None], sigma, 0.0)
    rank = ns.numerical_rank(sigma, tolerance)
    return LinkEllipsoids(sigma * factor, axes, rank, ns.ellipsoid_kind(rank, robot.m))
