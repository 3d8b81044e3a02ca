"""Output arrays of repeated calls, reused once no result refers to them any more.

A control loop that calls ``analyze(robot, q)`` every period drops the previous result as it
binds the new one; allocating its eleven output arrays anew costs more than the kernel's
arithmetic. A :class:`Workspace` keeps a few sets of such arrays and hands out a set again
only when nothing but the workspace refers to any of its arrays (their reference counts are
back to what they were when the set was made): a result, or any view of its arrays, that is
still alive keeps its set out of reuse, so a result never changes under its holder.
"""

from __future__ import annotations

import sys
from collections.abc import Callable


class Workspace:
    """Sets of output arrays from ``make``, reused when free.

    Args:
        make: builds one set: a tuple of containers (dicts, lists or tuples) of arrays.
        size: most sets kept; beyond, sets are made for one use.
    """

    def __init__(self, make: Callable[[], tuple], size: int = 4) -> None:
        self._make = make
        self._size = size
        self._sets: list[tuple] = []
        self._baselines: list[list[int]] = []

    def _counts(self, k: int) -> list[int]:
        """Reference counts of set ``k``, its containers and their arrays (always taken from
        here, so that the workspace's own references count the same every time)."""
        entry = self._sets[k]
        counts = [sys.getrefcount(entry)]
        for container in entry:
            counts.append(sys.getrefcount(container))
            items = container.values() if isinstance(container, dict) else container
            counts.extend(sys.getrefcount(item) for item in items)
        return counts

    def take(self) -> tuple:
        """A set no live object refers to (a new one if every kept set is in use)."""
        for k in range(len(self._sets)):
            if self._counts(k) == self._baselines[k]:
                return self._sets[k]
        if len(self._sets) >= self._size:
            return self._make()
        self._sets.append(self._make())
        self._baselines.append(self._counts(len(self._sets) - 1))
        return self._sets[-1]
