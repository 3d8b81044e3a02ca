"""The camera window: what a preview controller may see of the desired path and the scene."""

from __future__ import annotations

import numpy as np

from .._validation import check_nonnegative, check_number
from ..errors import InputError, OutsideWindowError
from ..scene.dynamic import moved
from ..scene.motion import rotation_from_vector
from ..scene.scene import Scene
from .fov import check_fov


class PreviewWindow:
    r"""What a camera moving with the EE sees at time t (docs/theory.md §6, §9).

    **The path.** The controller may read r_d(t*) and ṙ_d(t*) only for
    ``t ≤ t* ≤ t + horizon``; anything else raises :class:`OutsideWindowError`.

    **The scene.** ``window.scene`` holds only the objects of the world at t that meet the
    field of view ``fov`` at t, at their time-t poses (``fov=None``: every object present at t),
    and ``window.velocities`` their twists. ``window.predict(t*)`` is the controller's model of
    the future: the visible objects carried on at constant twist,

    .. math::

        O_{pred}(t^*) = \{\, c(t) + v\,\Delta + \exp(\Delta[\omega]_\times)(x - c(t))
            : x \in O(t) \,\},\qquad \Delta = t^* - t .

    The window keeps nothing of the scene but what it sees: no object outside the field of view
    can be reached from it.

    Args:
        path: the desired path (``position(t)``, ``velocity(t)``, ``duration``).
        t: the present time.
        horizon: how far ahead the camera sees, in seconds.
        scene: the world: a :class:`~avoidman.scene.Scene`, a
            :class:`~avoidman.scene.DynamicScene` (anything with ``at(t)`` and
            ``velocity_at(t)``), or ``None``.
        fov: the field of view (:class:`~avoidman.sim.fov.PathFieldOfView`,
            :class:`~avoidman.sim.fov.SensorRegion`) or ``None`` to see everything.
        memory: a :class:`~avoidman.sim.memory.SceneMemory` shared by the run's windows: the
            standing objects seen before stay in ``scene`` after they leave the view.

    Raises:
        InputError: a negative or non-finite horizon, a bad ``fov``.
    """

    #: Slack on the window's edges, for times computed as t + k·t̃ in floating point.
    EDGE = 1e-9

    def __init__(self, path, t: float, horizon: float, scene=None, fov=None, memory=None) -> None:
        self._path = path
        self.t = check_number(t, "t", "seconds")
        self.horizon = check_nonnegative(horizon, "horizon", "seconds")
        self.fov = check_fov(fov)
        self._predictions: dict[float, Scene] = {}
        if scene is None:
            self.scene = None
            self.velocities: tuple = ()
            return
        world = scene.at(self.t)
        twists = scene.velocity_at(self.t)
        if self.fov is not None:
            seen = self.fov.visible(world, path, self.t, self.horizon)
            objects = world.objects
            if memory is not None:  # in view, then the standing objects seen before
                objects, twists = memory.update(objects, twists, seen)
            elif not seen.all():
                objects = tuple(o for o, s in zip(objects, seen, strict=True) if s)
                twists = tuple(w for w, s in zip(twists, seen, strict=True) if s)
            if objects is not world.objects:
                world = Scene.from_trusted(
                    objects, world.shells, world.points_per_link, world.planar
                )
        self.scene = world
        self.velocities = twists
        self._still = all(w.is_zero for w in twists)

    def __repr__(self) -> str:
        seen = "" if self.scene is None else f", visible={len(self.scene.objects)}"
        return f"PreviewWindow(t={self.t:.3f}, horizon={self.horizon:g}{seen})"

    @property
    def duration(self) -> float:
        return float(self._path.duration)

    def _late_or_early(self, times) -> np.ndarray:
        times = np.asarray(times, dtype=float)
        early = times < self.t - self.EDGE
        late = times > self.t + self.horizon + self.EDGE
        return times, early | late

    def _check(self, times) -> np.ndarray:
        times, outside = self._late_or_early(times)
        if np.any(outside):
            bad = float(times[outside].reshape(-1)[0])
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

    def field_of_view(self) -> tuple[np.ndarray, float] | None:
        """The field of view at t for drawing: the vertices (k, 3) of the visible path it
        surrounds (one point for a fixed sensor region) and its radius; ``None`` without one."""
        if self.fov is None:
            return None
        return self.fov.path_points(self._path, self.t, self.horizon), self.fov.radius

    def predict(self, t_star: float) -> Scene | None:
        """The visible objects extrapolated to t* at constant twist (class docstring).

        Args:
            t_star: a time inside the window, t ≤ t* ≤ t + horizon.

        Returns:
            A :class:`~avoidman.scene.Scene` (``window.scene`` itself when nothing visible
            moves), or ``None`` without a scene.

        Raises:
            OutsideWindowError: t* outside the window.
        """
        times, outside = self._late_or_early(t_star)
        if times.ndim != 0:
            raise InputError(f"must be one time, got shape {times.shape}", name="t_star")
        if outside:
            raise OutsideWindowError(
                f"the scene at {float(times):.3f} s is outside the camera window "
                f"[{self.t:.3f}, {self.t + self.horizon:.3f}] s"
            )
        if self.scene is None or self._still:
            return self.scene
        delta = float(times) - self.t
        if delta == 0.0:
            return self.scene
        hit = self._predictions.get(delta)
        if hit is None:
            shapes = tuple(
                moved(
                    o, rotation_from_vector(w.angular * delta), w.point + w.linear * delta, w.point
                )
                for o, w in zip(self.scene.objects, self.velocities, strict=True)
            )
            hit = Scene.from_trusted(
                shapes, self.scene.shells, self.scene.points_per_link, self.scene.planar
            )
            self._predictions[delta] = hit
        return hit
