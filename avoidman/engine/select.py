"""Which engine computes the analysis and the GA's indices: compiled (numba) or numpy."""

from __future__ import annotations

import importlib.util
import os
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from functools import cache

from ..errors import InputError

#: Environment variable that picks the engine: ``numpy`` forces the reference engine,
#: ``numba`` requires the compiled one, ``auto`` (or unset) takes numba when it is installed.
ENGINE_VARIABLE = "AVOIDMAN_ENGINE"

ENGINES = ("auto", "numba", "numpy")

_override: list[str] = []

#: Background preparations of the compiled engine still under way (:func:`hold_compiled`).
_held = 0
_held_lock = threading.Lock()


#: The process environment's own dict on POSIX (bytes to bytes), which ``os.environ`` writes
#: through: one lookup in it is several times cheaper than ``os.environ.get``, which a control
#: loop's every ``analyze`` call pays for (a micro-second and more with cold caches).
_environ_bytes = getattr(os.environ, "_data", None) if os.name == "posix" else None
_ENGINE_KEY = os.fsencode(ENGINE_VARIABLE)

#: numba installed, and no :func:`use_engine` block and no :func:`hold_compiled` hold in
#: force, on POSIX: then :func:`compiled` reads only the environment (kept by the two; set
#: below, once :func:`numba_available` is defined).
_plain = False


def _environment_value() -> str | None:
    if type(_environ_bytes) is dict:
        raw = _environ_bytes.get(_ENGINE_KEY)
        return None if raw is None else os.fsdecode(raw)
    return os.environ.get(ENGINE_VARIABLE)  # pragma: no cover (not POSIX)


def _requested() -> str:
    if _override:
        return _override[-1]
    value = _environment_value()
    if value is None:
        return "auto"
    value = value.strip().lower() or "auto"
    if value not in ENGINES:
        raise InputError(
            f"{ENGINE_VARIABLE}={value!r} is not an engine; choose one of {', '.join(ENGINES)}",
            name=ENGINE_VARIABLE,
        )
    return value


@cache
def numba_available() -> bool:
    """Whether numba can be imported (checked once, without importing it)."""
    return importlib.util.find_spec("numba") is not None


def active_engine() -> str:
    """The engine in force: ``"numba"`` or ``"numpy"``.

    ``use_engine`` (innermost first), then ``AVOIDMAN_ENGINE``, decide; ``auto`` takes numba
    when it is installed and no background preparation holds it back (:func:`hold_compiled`).

    Raises:
        InputError: ``AVOIDMAN_ENGINE`` names no engine, or asks for numba where it is not
            installed.
    """
    requested = _requested()
    if requested == "numpy":
        return "numpy"
    if numba_available() and (requested == "numba" or not _held):
        return "numba"
    if requested == "numba":
        raise InputError(
            "the compiled engine needs numba, which is not installed: pip install numba "
            f"(or set {ENGINE_VARIABLE}=numpy for the numpy engine)",
            name=ENGINE_VARIABLE,
        )
    return "numpy"


def compiled() -> bool:
    """Whether the compiled engine is in force (see :func:`active_engine`).

    The common case, no :func:`use_engine` block and no ``AVOIDMAN_ENGINE``, is answered
    without the calls of :func:`active_engine` (every ``analyze`` of a control loop asks)."""
    if _plain and _ENGINE_KEY not in _environ_bytes:
        return True
    return active_engine() == "numba"


def _update_plain() -> None:
    """Note whether numba is installed and no :func:`use_engine` block and no hold are in
    force (on POSIX)."""
    global _plain
    _plain = not _override and not _held and type(_environ_bytes) is dict and numba_available()


_update_plain()


def hold_compiled(held: bool) -> None:
    """Hold ``auto`` on the numpy engine (``True``) while the compiled kernels are prepared in
    the background, or release one such hold (``False``); holds nest.

    ``AVOIDMAN_ENGINE=numba`` and ``use_engine("numba")`` are not held back.
    """
    global _held
    with _held_lock:
        _held = _held + 1 if held else max(_held - 1, 0)
        _update_plain()


@contextmanager
def use_engine(name: str) -> Iterator[str]:
    """Run a block with one engine, whatever ``AVOIDMAN_ENGINE`` says.

    Args:
        name: ``"numba"``, ``"numpy"`` or ``"auto"``.

    Yields:
        The engine in force inside the block.

    Raises:
        InputError: an unknown name, or ``"numba"`` where numba is not installed.
    """
    if name not in ENGINES:
        raise InputError(f"engine must be one of {', '.join(ENGINES)}, got {name!r}", name="engine")
    _override.append(name)
    _update_plain()
    try:
        yield active_engine()
    finally:
        _override.pop()
        _update_plain()
