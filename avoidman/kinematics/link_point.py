"""The Jacobian of a point along a link segment, from the Jacobians of the link's two ends."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PointJacobian:
    r"""A point on a link segment and its Jacobians (docs/theory.md §10).

    Attributes:
        point: :math:`x_i(s) = r_{i-1} + s (r_i - r_{i-1})`, shape ``(..., 3)``.
        linear: :math:`\partial x_i(s) / \partial q`, the full linear Jacobian, shape
            ``(..., 3, n)``.
        task: the task rows U of the point's spatial Jacobian, shape ``(..., m, n)``: the rows of
            ``linear`` for position rows, the angular velocity of link i for orientation rows.
    """

    point: np.ndarray
    linear: np.ndarray
    task: np.ndarray

    def __repr__(self) -> str:
        return f"PointJacobian(point={np.round(self.point, 6).tolist()}, n={self.linear.shape[-1]})"


def segment_point_jacobian(tip_jacobians: np.ndarray, link: int, s) -> np.ndarray:
    r"""Jacobian rows of the point at fraction s along link i, from the tip Jacobians.

    .. math::

        J_i(s) = (1 - s)\, J_{i-1} + s\, J_i, \qquad J_0 = 0

    exact for the linear rows, since :math:`x_i(s) = (1 - s) r_{i-1} + s r_i` for every q (the
    base point :math:`r_0` does not move). Pure array code, for the Jacobians a control loop
    already has (``LoopState.jacobians``, the task rows of the tips).

    Args:
        tip_jacobians: rows of the tip Jacobians :math:`J_1 .. J_n`, shape ``(..., n, r, n)``.
        link: i, 1-based (trusted).
        s: fraction in [0, 1], a number or an array broadcasting with the leading axes.

    Returns:
        Array of shape ``(..., r, n)``.
    """
    s = np.asarray(s, dtype=float)[..., None, None]
    end = tip_jacobians[..., link - 1, :, :]
    if link == 1:
        return s * end
    return (1.0 - s) * tip_jacobians[..., link - 2, :, :] + s * end
