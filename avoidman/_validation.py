"""Boundary checks shared by every package: numbers, counts, probabilities, arrays, shapes.

Each check raises :class:`~avoidman.errors.InputError` (a ``ValueError``) whose message starts
with the argument's name and says what was expected and what was given; a count beyond its
bound raises :class:`~avoidman.errors.ResourceLimitError`. Inner code trusts what passed.
"""

from __future__ import annotations

import difflib
import math
import numbers
import reprlib
from collections.abc import Iterable

import numpy as np

from .errors import InputError, ResourceLimitError

_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxlist, _REPR.maxtuple, _REPR.maxstring, _REPR.maxother = 3, 8, 8, 60, 60

__all__ = [
    "as_float_array",
    "check_choice",
    "check_configuration",
    "check_count",
    "check_extent",
    "check_finite",
    "check_links",
    "check_nonnegative",
    "check_number",
    "check_positive",
    "check_probability",
    "check_seed",
    "check_shape",
    "check_vector",
    "finite_array",
    "shown",
]


def shown(value) -> str:
    """A short ``repr`` of ``value`` for messages (nested or long values are abbreviated)."""
    return _REPR.repr(value)


# ---------------------------------------------------------------------------------- arrays
def as_float_array(value, name: str, expected: str = "an array of numbers") -> np.ndarray:
    """``value`` as a float64 array: real numbers only (not complex, booleans or strings).

    A float64 array is returned as it is (no copy).

    Raises:
        InputError: complex values (the imaginary part would be lost), booleans, strings,
            ragged or too deeply nested sequences, numbers beyond the float range.
    """
    if type(value) is np.ndarray and value.dtype == np.float64:
        return value
    try:
        array = np.asarray(value)
        kind = array.dtype.kind
        if kind == "c":
            raise InputError(f"{name} must be real, got complex values {shown(value)}", name=name)
        if kind in "bUSVMm" or (kind == "O" and not all(map(_is_real, array.flat))):
            raise InputError(f"{name} must be {expected}, got {shown(value)}", name=name)
        return np.asarray(array, dtype=float)
    except InputError:
        raise
    except (TypeError, ValueError, OverflowError, RecursionError):
        raise InputError(f"{name} must be {expected}, got {shown(value)}", name=name) from None


def _is_real(item) -> bool:
    """Whether one element of an object array is a real number (``None`` would become NaN)."""
    return isinstance(item, numbers.Real) and not isinstance(item, (bool, np.bool_))


def check_finite(array: np.ndarray, name: str) -> np.ndarray:
    """Raise naming the first non-finite entry of ``array`` and its index."""
    if not np.all(np.isfinite(array)):
        bad = tuple(int(b) for b in np.argwhere(~np.isfinite(array))[0])
        where = f" at index {bad}" if bad else ""
        raise InputError(f"{name} must be finite, got {array[bad]}{where}", name=name)
    return array


def check_shape(array: np.ndarray, shape: tuple, name: str) -> np.ndarray:
    """Check ``array.shape`` against ``shape``: ints, ``None`` for any size, a leading ``...``.

    ``(..., 3)`` accepts any number of leading axes; ``(None, 2)`` any count of 2-vectors.
    """
    expected = tuple(shape)
    lead = bool(expected) and expected[0] is Ellipsis
    tail = expected[1:] if lead else expected
    got = array.shape
    fits = len(got) >= len(tail) if lead else len(got) == len(tail)
    if fits:
        fits = all(
            e is None or e == g for e, g in zip(tail, got[len(got) - len(tail) :], strict=True)
        )
    if not fits:
        text = ", ".join("..." if e is Ellipsis else "k" if e is None else str(e) for e in expected)
        text = f"({text},)" if len(expected) == 1 else f"({text})"
        raise InputError(f"{name} must have shape {text}, got shape {got}", name=name)
    return array


def finite_array(value, name: str, shape: tuple | None = None) -> np.ndarray:
    """``value`` as a float64 array of finite real numbers, of ``shape`` if given."""
    array = as_float_array(value, name, "an array of real numbers")
    if shape is not None:
        check_shape(array, shape, name)
    return check_finite(array, name)


def check_configuration(q, n: int, name: str = "q") -> np.ndarray:
    """Validate joint configurations: shape ``(n,)`` or ``(..., n)``, real and finite.

    Returns:
        The configurations as a float array (a copy only when a conversion was needed).

    Raises:
        InputError: complex values, wrong last dimension, a scalar, a NaN / infinite entry.
    """
    array = as_float_array(q, name)
    if array.ndim == 0 or array.shape[-1] != n:
        raise InputError(
            f"{name} must have shape ({n},) or (B, {n}), got shape {array.shape}", name=name
        )
    return check_finite(array, name)


def check_vector(value, size: int, name: str) -> np.ndarray:
    """Validate one vector (or a batch of vectors) whose last dimension is ``size``."""
    array = as_float_array(value, name)
    if array.ndim == 0 or array.shape[-1] != size:
        raise InputError(f"{name} must have shape ({size},), got shape {array.shape}", name=name)
    return check_finite(array, name)


def check_links(links: Iterable[int], n: int, name: str = "link") -> list[int]:
    """Validate 1-based link numbers ``1 <= i <= n``; return them as a list of ints."""
    checked = []
    for link in links:
        if isinstance(link, (bool, np.bool_)) or not isinstance(link, (int, np.integer)):
            raise InputError(f"{name} numbers are 1-based integers, got {shown(link)}", name=name)
        if not 1 <= int(link) <= n:
            raise InputError(f"{name} must be between 1 and {n} (1-based), got {link}", name=name)
        checked.append(int(link))
    return checked


#: The largest coordinate or size of an object, in metres (beyond it squared distances
#: overflow).
MAX_EXTENT = 1e6


def check_extent(array: np.ndarray, name: str) -> np.ndarray:
    """Refuse coordinates or sizes beyond ±:data:`MAX_EXTENT` metres.

    Raises:
        InputError: an entry beyond the bound (naming ``name`` and the entry).
    """
    values = np.asarray(array)
    big = np.abs(values) > MAX_EXTENT
    if np.any(big):
        index = tuple(int(i) for i in np.argwhere(big)[0])
        where = f" at index {index}" if index else ""
        raise InputError(
            f"must lie within ±{MAX_EXTENT:g} m, got {values[index]:g}{where}", name=name
        )
    return array


# ---------------------------------------------------------------------------------- scalars
def _of(unit: str) -> str:
    return f" of {unit}" if unit else ""


def _real(value, name: str, what: str) -> float:
    """``value`` as a float, or the error saying ``name`` must be ``what``."""
    if isinstance(value, (complex, np.complexfloating)):
        raise InputError(f"{name} must be real, got complex {value!r}", name=name)
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise InputError(f"{name} must be {what}, got {shown(value)}", name=name)
    try:
        return float(value)
    except (OverflowError, ValueError):
        raise InputError(f"{name} must be {what}, got {shown(value)}", name=name) from None


def check_number(value, name: str, unit: str = "") -> float:
    """A finite real number (``unit`` only names it in the message)."""
    what = f"a finite number{_of(unit)}"
    number = _real(value, name, what)
    if not math.isfinite(number):
        raise InputError(f"{name} must be {what}, got {value!r}", name=name)
    return number


def check_positive(value, name: str, unit: str = "") -> float:
    """A finite, strictly positive real number."""
    what = f"a finite positive number{_of(unit)}"
    number = _real(value, name, what)
    if not math.isfinite(number) or number <= 0:
        raise InputError(f"{name} must be {what}, got {value!r}", name=name)
    return number


def check_nonnegative(value, name: str, unit: str = "") -> float:
    """A finite real number ≥ 0."""
    what = f"a finite non-negative number{_of(unit)}"
    number = _real(value, name, what)
    if not math.isfinite(number) or number < 0:
        raise InputError(f"{name} must be {what}, got {value!r}", name=name)
    return number


def check_probability(value, name: str) -> float:
    """A probability: a real number in [0, 1]."""
    what = "a probability in [0, 1]"
    number = _real(value, name, what)
    if not 0.0 <= number <= 1.0:  # NaN fails both comparisons
        raise InputError(f"{name} must be {what}, got {value!r}", name=name)
    return number


def check_count(value, name: str, *, minimum: int = 0, limit: int | None = None) -> int:
    """An integer count ``minimum <= value`` (and ``<= limit``, the resource bound).

    Raises:
        InputError: not an integer (booleans and floats are refused), or below ``minimum``.
        ResourceLimitError: above ``limit``.
    """
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    what = f"an integer >= {minimum}"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise InputError(f"{name} must be {what}, got {shown(value)}", name=name)
    if value < minimum:
        raise InputError(f"{name} must be {what}, got {value!r}", name=name)
    if limit is not None and value > limit:
        raise ResourceLimitError(name, int(value), limit)
    return int(value)


def check_seed(value, name: str = "seed", *, optional: bool = True) -> int | None:
    """An RNG seed: a non-negative integer (``None`` for fresh entropy, when ``optional``)."""
    if value is None and optional:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        allowed = "a non-negative integer" + (" or None" if optional else "")
        raise InputError(f"{name} must be {allowed}, got {shown(value)}", name=name)
    if value < 0:
        raise InputError(f"{name} must be a non-negative integer, got {value!r}", name=name)
    return int(value)


def check_choice(value, choices: Iterable, name: str):
    """``value`` if it is one of ``choices``, else the error listing them (and the nearest)."""
    options = list(choices)
    try:
        if value in options:
            return value
    except TypeError:  # an unhashable or incomparable value
        pass
    close = difflib.get_close_matches(str(value), [str(o) for o in options], n=1, cutoff=0.6)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    listed = ", ".join(repr(o) for o in options)
    raise InputError(f"{name} must be one of {listed}, got {shown(value)}{hint}", name=name)
