"""Run the workload families in order and collect their records."""

from __future__ import annotations

import time
from collections.abc import Sequence

from ..errors import InputError
from .core import Record, Settings

#: Workload families, in the order they run: name → module with ``run(settings, log)``.
FAMILIES = ("analysis", "map", "ga", "control")


def _module(family: str):
    from . import analysis, control, ga, maps

    return {"analysis": analysis, "map": maps, "ga": ga, "control": control}[family]


def run_all(settings: Settings, families: Sequence[str] = FAMILIES, log=print) -> list[Record]:
    """Every workload of the chosen families.

    Args:
        settings: sizes and repeats (:meth:`Settings.full`, ``quick`` or ``tiny``).
        families: a subset of :data:`FAMILIES`.
        log: where progress lines go.

    Raises:
        InputError: an unknown family.
        AssertionError: two implementations of a workload disagree.
    """
    unknown = sorted(set(families) - set(FAMILIES))
    if unknown:
        raise InputError(
            f"unknown workload families {unknown}; choose from {list(FAMILIES)}", name="families"
        )
    records: list[Record] = []
    for family in FAMILIES:
        if family in families:
            start = time.perf_counter()
            log(f"[{family}]")
            records.extend(_module(family).run(settings, log=log))
            log(f"  ({time.perf_counter() - start:.1f} s)")
    return records
