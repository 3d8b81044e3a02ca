"""The camera window: what a preview controller may see of the desired path and the scene."""

from __future__ import annotations

import numpy as np

from ..errors import OutsideWindowError


class PreviewWindow:
    """The part of the desired EE path a camera moving with the EE sees at time t (docs/theory.md §6).

    The controller may read r_d(t*) and ṙ_d(t*) only for ``t ≤ t* ≤ t + horizon``; anything else
    raises :class:`OutsideWindowError`. The working object is static, so the scene the camera
    sees is the scene itself (``window.scene``).

    Args:
        path: the desired path (``position(t)``, ``velocity(t)``, ``duration``).
        t: the present time.
        horizon: how far ahead the camera sees, in seconds.
        scene: the working scene (or ``None``).
    """

    #: Slack on the window's edges, for times computed as t + k·t̃ in floating point.
    EDGE = 1e-9

    def __init__(self, path, t: float, horizon: float, scene=None) -> None:
        if horizon < 0 or not np.isfinite(horizon):
            raise ValueError(
                f"horizon must be a finite non-negative number of seconds, got {horizon}"
            )
        self._path = path
        self.t = float(t)
        self.horizon = float(horizon)
        self.scene = scene

    def __repr__(self) -> str:
        return f"PreviewWindow(t={self.t:.3f}, horizon={self.horizon:g})"

    @property
    def duration(self) -> float:
        return float(self._path.duration)

    def _check(self, times) -> np.ndarray:
        times = np.asarray(times, dtype=float)
        early = times < self.t - self.EDGE
        late = times > self.t + self.horizon + self.EDGE
        if np.any(early | late):
            bad = float(times[early | late].reshape(-1)[0])
            raise OutsideWindowError(
                f"r_d({bad:.3f} s) is outside the camera window [{self.t:.3f}, "
                f"{self.t + self.horizon:.3f}] s"
            )
        return times

    def position(self, times) -> np.ndarray:
        """r_d(t*) for t* inside the window."""
        return self._path.position(self._check(times))

    def velocity(self, times) -> np.ndarray:
        """ṙ_d(t*) for t* inside the window."""
        return self._path.velocity(self._check(times))

    def visible_path(self, samples: int = 30) -> np.ndarray:
        """Points of the path inside the window, (samples, m), for drawing."""
        return self.position(np.linspace(self.t, self.t + self.horizon, samples))
