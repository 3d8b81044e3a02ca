"""Potential shells around a working object: the layer values a(s) of the potential U."""

from __future__ import annotations

import numpy as np

from .._validation import as_float_array, check_nonnegative, check_positive, finite_array, shown
from ..errors import InputError

PUBLISHED_VALUES: tuple[float, ...] = (-40000.0, -3000.0, -25.0, -5.0)
"""The published layer values: v_0 = -40000 inside the object, then -3000, -25, -5 for 3 shells."""


class PotentialShells:
    r"""Layers :math:`u_0, \dots, u_K` around a working object and their potential values.

    With d the signed distance of a point to the object (negative inside) and :math:`\Delta h`
    the shell thickness, the layers are

    .. math::

        u_0 = \{ d \le 0 \}, \qquad
        u_k = \{ (k - 1) \Delta h < d \le k \Delta h \}, \quad k = 1, \dots, K,

    and the value of a point is

    .. math::

        a(d) = \begin{cases} v_k & d \in u_k \\ 0 & d > K \Delta h, \end{cases}
        \qquad v_0 < v_1 < \dots < v_K < 0.

    A point in :math:`u_0` is a collision. The potential of an arm shape is
    :math:`U = \sum_{ij} a(s_{ij})` over the points :math:`s_{ij}` along its links.

    With a margin δ > 0 the first shell is widened by δ and the outer ones are moved out by δ,
    :math:`u_1 = \{0 < d \le \Delta h + \delta\}`,
    :math:`u_k = \{(k - 1)\Delta h + \delta < d \le k \Delta h + \delta\}`: the potential of
    the objects grown by δ, with a point inside the growth in :math:`u_1`, not a collision
    (:meth:`widened`; what the preview controllers score their future shapes with when they
    keep a clearance, docs/theory.md §12).

    Args:
        thickness: Shell thickness :math:`\Delta h` in metres (SI; the caller converts
            units), finite and positive.
        values: The layer values :math:`(v_0, \dots, v_K)`, ``K + 1 >= 1`` finite numbers,
            strictly increasing and all negative. The default is the published
            (-40000, -3000, -25, -5): a collision layer and three shells.
        margin: δ in metres, finite and >= 0 (default 0: the published layers).

    Raises:
        InputError: If the thickness is not a finite positive number, the margin not a finite
            number >= 0, or the values are empty, not finite, not strictly increasing or not all
            negative.
    """

    def __init__(
        self,
        thickness: float,
        values: tuple[float, ...] | list[float] = PUBLISHED_VALUES,
        margin: float = 0.0,
    ) -> None:
        thickness = check_positive(thickness, "thickness", "metres")
        margin = check_nonnegative(margin, "margin", "metres")
        v = finite_array(values, "values")
        if v.ndim != 1 or v.size < 1:
            raise InputError(
                f"values must be a sequence (v_0, ..., v_K) of at least one number, got shape "
                f"{v.shape}"
            )
        steps = np.diff(v)
        if np.any(steps <= 0.0):
            k = int(np.flatnonzero(steps <= 0.0)[0])
            raise InputError(
                f"values must be strictly increasing (v_0 < v_1 < ... < v_K), got v_{k} = "
                f"{v[k]!r} >= v_{k + 1} = {v[k + 1]!r} in {v.tolist()}"
            )
        if v[-1] >= 0.0:
            raise InputError(
                f"values must all be negative, got v_{v.size - 1} = {v[-1]!r} in {v.tolist()}"
            )
        self._thickness = float(thickness)
        self._margin = float(margin)
        self._values = v.copy()
        self._values.setflags(write=False)
        k = v.size - 1
        self._boundaries = np.arange(k + 1) * self._thickness
        self._boundaries[1:] += self._margin
        self._boundaries.setflags(write=False)
        # a(d) = _table[number of boundaries strictly below d]; past the last boundary, 0.
        self._table = np.append(self._values, 0.0)

    @property
    def thickness(self) -> float:
        r"""Shell thickness :math:`\Delta h` in metres."""
        return self._thickness

    @property
    def margin(self) -> float:
        """The margin δ in metres by which the first shell is widened (0: the published layers)."""
        return self._margin

    def widened(self, margin: float) -> PotentialShells:
        """The same layers with the first shell widened by ``margin`` δ (class docstring).

        Raises:
            InputError: If the margin is not a finite number >= 0.
        """
        return PotentialShells(self._thickness, self._values, margin)

    @property
    def values(self) -> np.ndarray:
        r"""Layer values :math:`(v_0, \dots, v_K)`, read-only."""
        return self._values

    @property
    def n_shells(self) -> int:
        """Number K of shells outside the object."""
        return self._values.size - 1

    @property
    def boundaries(self) -> np.ndarray:
        r"""Outer boundaries :math:`(0, \Delta h + \delta, \dots, K \Delta h + \delta)` of the
        layers, read-only."""
        return self._boundaries

    @property
    def outer_radius(self) -> float:
        r"""Reach :math:`K \Delta h + \delta` of the outermost shell beyond the surface (δ only
        with shells: with no shell, 0)."""
        return float(self._boundaries[-1])

    @property
    def collision_value(self) -> float:
        """The value v_0 of the collision layer u_0."""
        return float(self._values[0])

    def value(self, signed_distance: object) -> np.ndarray:
        r"""Layer value :math:`a(d)` of signed distances d (any shape; +inf gives 0).

        Args:
            signed_distance: Array of signed distances in metres, negative inside the object.

        Returns:
            Array of the same shape (a NumPy scalar for a scalar).

        Raises:
            InputError: If a distance is NaN or not a number.
        """
        return self._value(_as_distances(signed_distance))

    def _value(self, d: np.ndarray) -> np.ndarray:
        """a(d) for trusted distances: the table entry at the number of boundaries below d."""
        if self._boundaries.size > 8:
            return self._table[np.searchsorted(self._boundaries, d, side="left")]
        # For a few layers, counting comparisons is faster than a binary search.
        index = (d > self._boundaries[0]).astype(np.intp)
        for b in self._boundaries[1:]:
            index += d > b
        return self._table[index]

    def layer(self, signed_distance: object) -> np.ndarray:
        """Index k of the layer u_k containing each distance, or K + 1 beyond the outer radius.

        Args:
            signed_distance: Array of signed distances in metres.

        Returns:
            Integer array of the same shape.

        Raises:
            InputError: If a distance is NaN or not a number.
        """
        return np.searchsorted(self._boundaries, _as_distances(signed_distance), side="left")

    def __repr__(self) -> str:
        vals = ", ".join(f"{x:g}" for x in self._values)
        margin = f", margin={self._margin:g}" if self._margin else ""
        return (
            f"PotentialShells(thickness={self._thickness:g}, values=({vals}){margin}, "
            f"outer_radius={self.outer_radius:g})"
        )


def _as_distances(value: object) -> np.ndarray:
    """Signed distances as a float array, rejecting NaN (+-inf are allowed)."""
    d = as_float_array(value, "signed_distance", "an array of real numbers")
    if np.any(np.isnan(d)):
        raise InputError(f"signed_distance must not be NaN, got {shown(d)}", name="signed_distance")
    return d
