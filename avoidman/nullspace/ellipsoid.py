"""Avoidance manipulability ellipsoids: semi-axes, directions, kind and measure (docs/theory.md §3, §4)."""

from __future__ import annotations

from dataclasses import dataclass
from math import gamma, pi

import numpy as np

from .jacobi import jacobi_size
from .rank import numerical_rank
from .svd import left_singular_vectors

KINDS = ("none", "partial", "complete")


@dataclass(frozen=True)
class Ellipsoid:
    """One ellipsoid ``{c + U diag(r) s : ‖s‖ ≤ 1}`` in task space (pycapacity's convention).

    Attributes:
        radii: the non-zero semi-axes σ_1 ≥ … ≥ σ_r.
        rotation: (m, m) proper rotation; its first r columns are the axis directions.
        center: (m,) centre (the tip velocity J_i J_n⁺ ṙ_nd that the avoidance adds to; zero
            for the ellipsoid of avoidance velocities).
        kind: ``"complete"`` (r = m), ``"partial"`` (0 < r < m) or ``"none"`` (r = 0).
    """

    radii: np.ndarray
    rotation: np.ndarray
    center: np.ndarray
    kind: str

    @property
    def rank(self) -> int:
        return int(self.radii.size)

    @property
    def axes(self) -> np.ndarray:
        """Semi-axis vectors as columns, (m, r)."""
        return self.rotation[:, : self.rank] * self.radii

    def __repr__(self) -> str:
        radii = np.array2string(self.radii, precision=4)
        return f"Ellipsoid(kind={self.kind!r}, radii={radii}, center={self.center.tolist()})"


def unit_ball_volume(dimension: int) -> float:
    """c_r = π^{r/2} / Γ(r/2 + 1): 1 for r = 0, 2 for r = 1, π for r = 2, 4π/3 for r = 3."""
    return pi ** (dimension / 2) / gamma(dimension / 2 + 1)


def ellipsoid_kind(rank: np.ndarray, m: int) -> np.ndarray:
    """``"complete"`` where rank = m, ``"partial"`` where 0 < rank < m, ``"none"`` at rank 0."""
    code = np.where(rank >= m, 2, np.where(rank > 0, 1, 0))
    return np.asarray(KINDS, dtype=object)[code]


def avoidance_ellipsoids(matrices: np.ndarray, tolerance: np.ndarray):
    """Semi-axes, directions, rank and kind of the ellipsoids of a stack of avoidance matrices.

    The avoidance velocities reachable with ‖l‖ ≤ 1 fill

    .. math::

        \\{\\Delta : \\Delta^\\top ({}^1M_i^+)^\\top {}^1M_i^+ \\Delta \\le 1,\\ \\Delta \\in R({}^1M_i)\\}

    whose semi-axes are the non-zero singular values of ¹M_i along its left singular vectors.

    Args:
        matrices: (..., m, n).
        tolerance: rank tolerance broadcastable to the leading shape.

    Returns:
        ``(singular_values, axes, rank, kind)``: (..., m) descending with zeros past the rank,
        (..., m, m) proper rotations, (...,) ints, (...,) strings.
    """
    tolerance = np.broadcast_to(np.asarray(tolerance)[..., None], (*matrices.shape[:-2], 1))
    if jacobi_size(matrices):
        # σ_max ≤ ‖M‖_F: a matrix whose Frobenius norm is within the tolerance has rank 0 for
        # certain (e.g. links whose tips lie on the base axes); decompose only the others
        m = matrices.shape[-2]
        frobenius = np.sqrt(np.einsum("...ij,...ij->...", matrices, matrices))
        live = frobenius > tolerance[..., 0]
        sigma = np.zeros((*matrices.shape[:-2], m))
        axes = np.broadcast_to(np.eye(m), (*matrices.shape[:-2], m, m)).copy()
        sigma[live], axes[live] = left_singular_vectors(matrices[live])
    else:
        sigma, axes = left_singular_vectors(matrices)
    sigma = np.where(sigma > tolerance, sigma, 0.0)
    rank = numerical_rank(sigma, tolerance[..., 0])
    return sigma, axes, rank, ellipsoid_kind(rank, matrices.shape[-2])


def ellipsoid_measure(
    singular_values: np.ndarray, rank: np.ndarray, strict: bool = False
) -> np.ndarray:
    """Measure V_i of each ellipsoid (docs/theory.md §4).

    .. math::

        V_i = c_r \\prod_{j=1}^{r} \\sigma_{ij},\\qquad r = \\operatorname{rank} {}^1M_i

    so an ellipse counts by its area, a segment by its length 2σ, a 3-D ellipsoid by its volume;
    V_i = 0 at rank 0. With ``strict=True``: ``V_i = c_m ∏_{j≤m} σ_ij`` (zero whenever r < m).

    Args:
        singular_values: (..., m), zeros past the rank.
        rank: (...,) ints.
        strict: the strict (full-dimensional) measure.
    """
    m = singular_values.shape[-1]
    if strict:
        return unit_ball_volume(m) * np.prod(singular_values, axis=-1)
    coefficients = np.array([unit_ball_volume(r) for r in range(m + 1)])
    coefficients[0] = 0.0
    ones = np.where(np.arange(m) < rank[..., None], singular_values, 1.0)
    return coefficients[rank] * np.prod(ones, axis=-1)
