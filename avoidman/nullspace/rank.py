"""The one rank rule: singular values below a tolerance tied to the arm's velocity scale are zero."""

from __future__ import annotations

import numpy as np

from .._validation import check_positive
from .svd import singular_values

#: Relative tolerance of every numerical rank avoidman reports (see :func:`rank_tolerance`).
DEFAULT_RTOL = 1e-10

#: A non-zero singular value below this fraction of the scale is flagged as near-singular.
NEAR_SINGULAR_RATIO = 1e-6


def velocity_scale(jacobians: np.ndarray) -> np.ndarray:
    """Reference scale s_ref of a configuration: the largest singular value of J_n.

    Args:
        jacobians: Jacobian stack (..., n, m, n); ``[..., -1, :, :]`` is the EE Jacobian J_n.

    Returns:
        Array (...,): ``σ_max(J_n)`` (metres per radian for position tasks).
    """
    return singular_values(jacobians[..., -1, :, :])[..., 0]


def rank_tolerance(scale: np.ndarray, shape: tuple[int, int], rtol: float = DEFAULT_RTOL):
    """Tolerance below which a singular value counts as zero.

    .. math::

        \\tau = \\mathrm{rtol} \\cdot \\max(m, n) \\cdot s_{\\mathrm{ref}}

    This is numpy's default rule (``S.max() · max(M, N) · eps``) with two changes made for
    products such as ¹M_i = J_i L_n: the reference ``s_ref`` is the largest singular value of the
    end-effector Jacobian of the same configuration (not of the matrix itself, which is pure
    rounding noise when it should vanish, e.g. a PA10 link whose tip lies on the base axis), and
    ``rtol`` defaults to ``1e-10`` instead of machine epsilon, leaving room for the rounding that
    the pseudo-inverse in L_n amplifies near singularities. With a 1 m arm, a singular value
    below about a nanometre per radian is zero.

    Args:
        scale: s_ref per configuration (...,).
        shape: (rows, columns) of the matrices whose rank is taken.
        rtol: relative tolerance (user-settable everywhere a rank is computed).

    Returns:
        Tolerance per configuration, same shape as ``scale``.
    """
    check_rtol(rtol)
    return rtol * max(shape) * np.asarray(scale, dtype=float)


def check_rtol(rtol: float) -> float:
    """``rtol`` as a float after checking that it is finite and positive.

    Raises:
        InputError: it is not.
    """
    return check_positive(rtol, "rtol")


def numerical_rank(singular_values: np.ndarray, tolerance: np.ndarray) -> np.ndarray:
    """Count of singular values strictly above ``tolerance`` (broadcast over the last axis)."""
    return np.sum(singular_values > np.asarray(tolerance)[..., None], axis=-1)
