"""Pacing a simulation to the wall clock, so that a person can watch it at (a multiple of) real time."""

from __future__ import annotations

import time

from ..._validation import check_positive

MAX_LAG = 0.25
"""Seconds of wall clock a paced run may fall behind before it stops trying to catch up."""


class Pacer:
    r"""Holds simulated time :math:`t` to the wall clock :math:`w` at ``speed`` times real time.

    :meth:`wait` sleeps until

    .. math::

        w \ge w_0 + (t - t_0) / \mathrm{speed},

    :math:`(t_0, w_0)` being the first call's. When the simulation is slower than that (a
    heavy step), it does not rush afterwards: falling more than :data:`MAX_LAG` seconds behind
    moves the anchor up, and the time lost is counted in :attr:`lag`.

    Args:
        speed: simulated seconds per wall-clock second (1: real time).

    Raises:
        InputError: a speed that is not a finite positive number.
    """

    def __init__(self, speed: float = 1.0) -> None:
        self.speed = check_positive(speed, "speed")
        self._anchor: tuple[float, float] | None = None
        self.lag = 0.0
        """Wall-clock seconds the run fell behind the pace (and did not make up)."""
        self.slept = 0.0
        """Wall-clock seconds spent waiting."""

    def wait(self, t: float) -> None:
        """Sleep until the wall clock reaches simulated time ``t`` at this speed."""
        now = time.monotonic()
        if self._anchor is None:
            self._anchor = (float(t), now)
            return
        t0, w0 = self._anchor
        due = w0 + (float(t) - t0) / self.speed
        if now > due + MAX_LAG:
            self.lag += now - due
            self._anchor = (float(t), now)
            return
        if due > now:
            time.sleep(due - now)
            self.slept += due - now

    def elapsed(self) -> float:
        """Wall-clock seconds since the first call."""
        return 0.0 if self._anchor is None else time.monotonic() - self._anchor[1]

    def __repr__(self) -> str:
        return f"Pacer(speed={self.speed:g}, lag={self.lag:.3g} s)"
