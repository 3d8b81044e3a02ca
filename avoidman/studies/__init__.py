"""Study families by name: the one table the study scripts and ``avoidman sweep`` read.

A family draws seeded random instances of one kind (:mod:`avoidman.studies.base`); the static
recess family of the randomized study is :mod:`avoidman.studies.recess`. A module defining a
family registers it with :func:`register_family` and is listed in :data:`FAMILY_MODULES`.
"""

from __future__ import annotations

import importlib

from .._validation import check_choice
from .base import SUCCESS_TRACKING_M, Family, Instance, Skip, run

#: Modules that define and register families, imported on the first lookup.
FAMILY_MODULES = ("recess", "scenario", "dynamic")

_REGISTRY: dict[str, type[Family]] = {}
_loaded = False


def register_family(cls: type[Family]) -> type[Family]:
    """Register a family class under ``cls.name`` (usable as a class decorator).

    Raises:
        ValueError: another class is registered under that name.
    """
    known = _REGISTRY.get(cls.name)
    if known is not None and known is not cls:
        raise ValueError(f"family name {cls.name!r} is taken by {known.__qualname__}")
    _REGISTRY[cls.name] = cls
    return cls


def _load() -> None:
    global _loaded
    if not _loaded:
        for module in FAMILY_MODULES:
            importlib.import_module(f"{__name__}.{module}")
        _loaded = True


def family_names() -> tuple[str, ...]:
    """The registered family names, in registration order."""
    _load()
    return tuple(_REGISTRY)


def family_class(name: str) -> type[Family]:
    """The class registered as ``name``.

    Raises:
        InputError: no family has that name (the message lists the names).
    """
    _load()
    return _REGISTRY[check_choice(name, _REGISTRY, "family")]


def make_family(name: str, **options) -> Family:
    """The family ``name`` with ``options`` (its :attr:`Family.OPTIONS`, defaults elsewhere).

    Raises:
        InputError: unknown family, or an option it does not have or a non-number.
    """
    return family_class(name)(**options)


__all__ = [
    "FAMILY_MODULES",
    "SUCCESS_TRACKING_M",
    "Family",
    "Instance",
    "Skip",
    "family_class",
    "family_names",
    "make_family",
    "register_family",
    "run",
]
