"""Sample points s_ij spread evenly along every link of an arm, joints included."""

from __future__ import annotations

import numpy as np

from avoidman._validation import check_count
from avoidman.errors import InputError
from avoidman.scene._validate import as_points

#: Most points per link (a bound on memory: points × links × configurations × 3 floats).
MAX_POINTS_PER_LINK = 1000


def points_along_links(tips: object, per_link: int = 10) -> np.ndarray:
    r"""Points spread evenly along each link segment, both joints included (docs/theory.md §4).

    With :math:`r_0` the base point and :math:`r_i` the tip of link i, link i is the segment
    from :math:`r_{i-1}` to :math:`r_i`, and its points are

    .. math::

        s_{ij} = \Big(1 - \tfrac{j}{N - 1}\Big) r_{i-1} + \tfrac{j}{N - 1} r_i,
        \qquad i = 1, \dots, n, \quad j = 0, \dots, N - 1,

    with N = ``per_link``; :math:`s_{i0} = r_{i-1}` and :math:`s_{i,N-1} = r_i` exactly. An
    inner joint is thus a point of both links that meet there.

    Args:
        tips: Array of shape ``(..., n + 1, 3)`` (or ``(..., n + 1, 2)``), ``n >= 1``: the base
            point, then the tip of links 1..n, as returned by the robot.
        per_link: Number N >= 2 of points per link.

    Returns:
        Array of shape ``(..., n, N, d)``; entry ``[..., i - 1, j]`` is :math:`s_{ij}`.

    Raises:
        InputError: If ``tips`` has the wrong shape or is not finite, or ``per_link`` is not an
            integer >= 2.
    """
    per_link = check_count(per_link, "per_link", minimum=2, limit=MAX_POINTS_PER_LINK)
    r = as_points(tips, "tips")
    if r.ndim < 2 or r.shape[-2] < 2:
        raise InputError(
            f"tips must have shape (..., n + 1, {r.shape[-1]}) with n >= 1 links, got {r.shape}",
            name="tips",
        )
    return _points_along_links(r, per_link)


def _points_along_links(tips: np.ndarray, per_link: int) -> np.ndarray:
    """points_along_links for trusted arguments."""
    t = np.linspace(0.0, 1.0, per_link)[:, None]
    start = tips[..., :-1, None, :]
    end = tips[..., 1:, None, :]
    return (1.0 - t) * start + t * end
