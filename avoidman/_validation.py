"""Boundary checks shared by the public functions: shapes, finiteness, link numbers."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np


def as_float_array(value, name: str, expected: str = "an array of numbers") -> np.ndarray:
    """Convert ``value`` to a float array, naming ``name`` and what was ``expected`` if impossible."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name} must be {expected}, got {value!r}") from error
    return array


def check_finite(array: np.ndarray, name: str) -> np.ndarray:
    """Raise ``ValueError`` naming the first non-finite entry of ``array`` (and where it is)."""
    if not np.all(np.isfinite(array)):
        bad = tuple(int(b) for b in np.argwhere(~np.isfinite(array))[0])
        where = f" at index {bad}" if bad else ""
        raise ValueError(f"{name} must be finite, got {array[bad]}{where}")
    return array


def check_configuration(q, n: int, name: str = "q") -> np.ndarray:
    """Validate joint configurations: shape ``(n,)`` or ``(..., n)``, finite.

    Returns:
        The configurations as a float array (a copy only when a conversion was needed).

    Raises:
        ValueError: wrong last dimension, a scalar, or a NaN / infinite entry.
    """
    array = as_float_array(q, name)
    if array.ndim == 0 or array.shape[-1] != n:
        raise ValueError(f"{name} must have shape ({n},) or (B, {n}), got shape {array.shape}")
    return check_finite(array, name)


def check_vector(value, size: int, name: str) -> np.ndarray:
    """Validate one vector (or a batch of vectors) whose last dimension is ``size``."""
    array = as_float_array(value, name)
    if array.ndim == 0 or array.shape[-1] != size:
        raise ValueError(f"{name} must have shape ({size},), got shape {array.shape}")
    return check_finite(array, name)


def check_links(links: Iterable[int], n: int, name: str = "link") -> list[int]:
    """Validate 1-based link numbers ``1 <= i <= n``; return them as a list of ints."""
    checked = []
    for link in links:
        if isinstance(link, bool) or not isinstance(link, (int, np.integer)):
            raise ValueError(f"{name} numbers are 1-based integers, got {link!r}")
        if not 1 <= int(link) <= n:
            raise ValueError(f"{name} must be between 1 and {n} (1-based), got {link}")
        checked.append(int(link))
    return checked


def check_positive(value: float, name: str) -> float:
    """Validate a finite, strictly positive scalar."""
    number = float(value)
    if not np.isfinite(number) or number <= 0:
        raise ValueError(f"{name} must be a finite positive number, got {value!r}")
    return number
