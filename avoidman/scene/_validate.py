"""Boundary checks shared by the scene modules: arrays of finite coordinates."""

from __future__ import annotations

import math
import numbers

import numpy as np

from .._validation import as_float_array, check_finite
from ..errors import InputError


def as_finite_array(value: object, name: str) -> np.ndarray:
    """Convert ``value`` to a float array and check that every entry is finite.

    Args:
        value: Anything ``numpy.asarray`` turns into a numeric array.
        name: The argument's name, used in error messages.

    Returns:
        The value as a float64 array (not copied when it already is one).

    Raises:
        ValueError: If ``value`` is not numeric or holds NaN or infinity.
    """
    return check_finite(as_float_array(value, name, "an array of real numbers"), name)


def as_points(value: object, name: str, dims: tuple[int, ...] = (2, 3)) -> np.ndarray:
    """Convert ``value`` to a float array of points whose last axis has a length in ``dims``.

    Args:
        value: Points of shape ``(..., d)``.
        name: The argument's name, used in error messages.
        dims: The accepted lengths ``d`` of the last axis.

    Returns:
        The points as a float64 array of shape ``(..., d)``.

    Raises:
        ValueError: If the shape is wrong or an entry is not finite.
    """
    arr = as_finite_array(value, name)
    if arr.ndim < 1 or arr.shape[-1] not in dims:
        expected = " or ".join(f"(..., {d})" for d in dims)
        raise ValueError(f"{name} must have shape {expected}, got {arr.shape}")
    return arr


def check_time(t: object, name: str = "t") -> float:
    """A finite time in seconds as a float.

    Raises:
        InputError: If ``t`` is not a real number or not finite.
    """
    if isinstance(t, bool) or not isinstance(t, numbers.Real) or not math.isfinite(float(t)):
        raise InputError(f"must be a finite number of seconds, got {t!r}", name=name)
    return float(t)


def reference_point(obj) -> np.ndarray:
    """The reference point of a working object: its bounding box's centre (docs/theory.md §9).

    Returns:
        Shape ``(3,)``; z = 0 for a polygon.
    """
    lo, hi = obj.bounds
    c = (np.asarray(lo) + np.asarray(hi)) / 2.0
    return c if c.size == 3 else np.array([c[0], c[1], 0.0])
