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
        self._watched: list[tuple] = []
        self._baselines: list[int] = []

    def take(self) -> tuple:
        """A set no live object refers to (a new one if every kept set is in use).

        References only add to a count, so the sum over a set's objects (the set, its
        containers and their arrays) is back to its baseline exactly when every count is.
        """
        for k, watched in enumerate(self._watched):
            if sum(map(sys.getrefcount, watched)) == self._baselines[k]:
                return self._sets[k]
        if len(self._sets) >= self._size:
            return self._make()
        entry = self._make()
        watched = [entry]
        for container in entry:
            watched.append(container)
            watched.extend(container.values() if isinstance(container, dict) else container)
        self._sets.append(entry)
        self._watched.append(tuple(watched))
        del entry, watched, container
        self._baselines.append(sum(map(sys.getrefcount, self._watched[-1])))
        return self._sets[-1]
