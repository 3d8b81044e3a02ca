"""Boundary checks shared by the scene modules: arrays of points, times, reference points."""

from __future__ import annotations

import numpy as np

from .._validation import check_number, finite_array
from ..errors import InputError


def as_points(value: object, name: str, dims: tuple[int, ...] = (2, 3)) -> np.ndarray:
    """Convert ``value`` to a float array of points whose last axis has a length in ``dims``.

    Args:
        value: Points of shape ``(..., d)``.
        name: The argument's name, used in error messages.
        dims: The accepted lengths ``d`` of the last axis.

    Returns:
        The points as a float64 array of shape ``(..., d)``.

    Raises:
        InputError: If the shape is wrong or an entry is not real and finite.
    """
    arr = finite_array(value, name)
    if arr.ndim < 1 or arr.shape[-1] not in dims:
        expected = " or ".join(f"(..., {d})" for d in dims)
        raise InputError(f"{name} must have shape {expected}, got {arr.shape}", name=name)
    return arr


def check_time(t: object, name: str = "t") -> float:
    """A finite time in seconds as a float.

    Raises:
        InputError: If ``t`` is not a real number or not finite.
    """
    return check_number(t, name, "seconds")


def reference_point(obj) -> np.ndarray:
    """The reference point of a working object: its bounding box's centre (docs/theory.md §9).

    Returns:
        Shape ``(3,)``; z = 0 for a polygon.
    """
    lo, hi = obj.bounds
    c = (np.asarray(lo) + np.asarray(hi)) / 2.0
    return c if c.size == 3 else np.array([c[0], c[1], 0.0])
