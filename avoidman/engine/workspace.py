"""Output arrays of repeated calls, reused once no result refers to them any more.

A control loop that calls ``analyze(robot, q)`` every period drops the previous result as it
binds the new one; allocating its eleven output arrays anew costs more than the kernel's
arithmetic. A :class:`Workspace` keeps a few sets of such arrays and hands out a set again
only when nothing but the workspace refers to any of its arrays (their reference counts are
back to what they were when the set was made): a result, or any view of its arrays, that is
still alive keeps its set out of reuse, so a result never changes under its holder.
"""

from __future__ import annotations

from collections.abc import Callable
from sys import getrefcount


class Workspace:
    """Sets of output arrays from ``make``, reused when free.

    Args:
        make: builds one set and says what shows it in use: ``(entry, watched)``, where
            ``watched`` holds every object a holder of the set can refer to: the arrays it hands
            out and the arrays that own their memory (a view of a view refers to the owner).
        size: most sets kept; beyond, sets are made for one use.
    """

    def __init__(self, make: Callable[[], tuple[object, tuple]], size: int = 4) -> None:
        self._make = make
        self._size = size
        self._kept: list[tuple[tuple, int, object]] = []  # (watched, baseline, set)

    @property
    def sets(self) -> list:
        """The sets kept, in the order they were made."""
        return [entry for _, _, entry in self._kept]

    def take(self):
        """A set no live object refers to (a new one if every kept set is in use).

        References only add to a count, so the sum over a set's watched objects is back to its
        baseline exactly when every count is.
        """
        for watched, baseline, entry in self._kept:
            if sum(map(getrefcount, watched)) == baseline:
                return entry
        entry, watched = self._make()
        if len(self._kept) >= self._size:
            return entry
        watched = (entry, *watched)
        # counted as the check above will count: ``entry`` bound to a local as there, plus
        # the reference of the kept triple, not made yet
        self._kept.append((watched, sum(map(getrefcount, watched)) + 1, entry))
        return entry
