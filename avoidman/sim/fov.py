"""The camera's field of view: which working objects it sees at time t (docs/theory.md §9)."""

from __future__ import annotations

import numpy as np

from .._validation import check_nonnegative
from ..errors import InputError
from ..scene.segment_distance import object_segments_within
from .paths import Polyline

#: Evenly spaced samples of a visible path that is not a polyline (its corners are added).
SAMPLES = 16


def _radius(value, name: str) -> float:
    return check_nonnegative(value, name, "metres")


def _embed(points: np.ndarray) -> np.ndarray:
    """Path points as 3-D points (a planar path lies in z = 0)."""
    if points.shape[-1] == 3:
        return points
    return np.concatenate([points, np.zeros((*points.shape[:-1], 1))], axis=-1)


def _object_distance(obj, points: np.ndarray) -> np.ndarray:
    """dist(x, O) = max(d_O(x), 0) for trusted points (k, 3)."""
    return np.maximum(obj.signed_distance(points), 0.0)


def _box_gap(obj, lo: np.ndarray, hi: np.ndarray) -> float:
    """Distance between the object's bounding box and the box [lo, hi] (a lower bound of
    the distance between the object and anything inside [lo, hi])."""
    olo, ohi = obj.bounds
    d = olo.size
    gap = np.maximum(0.0, np.maximum(olo - hi[:d], lo[:d] - ohi))
    return float(np.sqrt(gap @ gap))


class PathFieldOfView:
    r"""A camera moving with the EE: every point within ρ of the visible path (docs/theory.md §9).

    .. math::

        F(t) = \{\, x : \operatorname{dist}(x, \Gamma(t)) \le \rho \,\},\qquad
        \Gamma(t) = r_d([t, t + T])

    An object O is visible at t when :math:`\min_{s \in \Gamma(t)} \operatorname{dist}(s, O)
    \le \rho`. Γ(t) is the polyline through r_d at the window's two ends and at the path's own
    corner times in it (``corner_times``): the visible path itself for a
    :class:`~avoidman.sim.paths.Polyline`, straight between its corners; for any other path also
    at ``SAMPLES`` evenly spaced times of the window. The minimum is the exact distance of its
    chords to the object (the segment distances of docs/theory.md §10).

    Args:
        radius: ρ in metres, >= 0.
        horizon: T in seconds; ``None`` (default): the camera window's horizon.
        memory: keep the standing objects once seen (:class:`~avoidman.sim.memory.SceneMemory`);
            default False: the window holds what is in view now, nothing else.

    Raises:
        InputError: a negative or non-finite radius or horizon.
    """

    def __init__(self, radius: float, horizon: float | None = None, memory: bool = False) -> None:
        self.radius = _radius(radius, "fov_radius")
        self.horizon = None if horizon is None else _radius(horizon, "fov horizon")
        self.memory = bool(memory)

    def __repr__(self) -> str:
        horizon = "window" if self.horizon is None else f"{self.horizon:g} s"
        memory = ", memory" if self.memory else ""
        return f"PathFieldOfView(radius={self.radius:g} m, horizon={horizon}{memory})"

    def path_points(self, path, t: float, horizon: float) -> np.ndarray:
        """The vertices of Γ(t), shape (k, 3) (a planar path in z = 0)."""
        span = horizon if self.horizon is None else self.horizon
        end = min(t + span, float(path.duration)) if span > 0 else t
        if end <= t:
            return _embed(np.atleast_2d(path.position(t)))
        corners = getattr(path, "corner_times", None)
        inside = ()
        if corners is not None:
            corners = np.asarray(corners, dtype=float)
            inside = corners[(corners > t) & (corners < end)]
        if isinstance(path, Polyline):  # straight between its corners: they make Γ(t) exactly
            times = np.concatenate(([t], inside, [end]))
        else:
            times = np.linspace(t, end, SAMPLES)
            if len(inside):
                times = np.union1d(times, inside)
        return _embed(np.atleast_2d(path.position(times)))

    def visible(self, scene, path, t: float, horizon: float) -> np.ndarray:
        """Which objects of ``scene`` (a scene at time t) the camera sees at t.

        Args:
            scene: a :class:`~avoidman.scene.Scene` (the world at t). path: the desired path.
            t: the present time. horizon: the camera window's horizon (s).

        Returns:
            A boolean array, one entry per object of ``scene``.
        """
        points = self.path_points(path, t, horizon)
        lo, hi = points.min(axis=0) - self.radius, points.max(axis=0) + self.radius
        out = np.zeros(len(scene.objects), dtype=bool)
        for k, obj in enumerate(scene.objects):
            if _box_gap(obj, lo, hi) > 0.0:
                continue
            out[k] = _within(obj, points, self.radius)
        return out


def _within(obj, points: np.ndarray, radius: float) -> bool:
    """Whether dist(Γ, O) <= radius for the polyline Γ through ``points`` (class docstring):
    the exact distance of each chord to the object (docs/theory.md §10)."""
    if len(points) < 2:
        return bool(_object_distance(obj, points).min() <= radius)
    return object_segments_within(obj, points[:-1], points[1:], radius)


class SensorRegion:
    r"""A fixed sensor region, the ball B(c, ρ): an object is seen when it meets the ball.

    .. math::

        O \cap B(c, \rho) \ne \emptyset \iff \max(d_O(c), 0) \le \rho

    (docs/theory.md §9). For a planar scene the ball is a disc in z = 0.

    Args:
        center: c, 2 or 3 coordinates (m).
        radius: ρ (m), >= 0.

    Raises:
        InputError: a centre of the wrong shape or not finite, a negative radius.
    """

    def __init__(self, center, radius: float) -> None:
        c = np.asarray(center, dtype=float)
        if c.shape not in ((2,), (3,)) or not np.all(np.isfinite(c)):
            raise InputError(f"must be 2 or 3 finite coordinates, got {center!r}", name="center")
        self.center = _embed(c[None])[0]
        self.center.setflags(write=False)
        self.radius = _radius(radius, "radius")

    def __repr__(self) -> str:
        c = ", ".join(f"{x:.6g}" for x in self.center)
        return f"SensorRegion(center=[{c}], radius={self.radius:g} m)"

    def path_points(self, path, t: float, horizon: float) -> np.ndarray:
        """The region's centre, shape (1, 3) (the region does not follow the path)."""
        return self.center[None]

    def visible(self, scene, path, t: float, horizon: float) -> np.ndarray:
        """Which objects of ``scene`` meet the ball (one boolean per object)."""
        return np.array(
            [
                float(_object_distance(o, self.center[None])[0]) <= self.radius
                for o in scene.objects
            ],
            dtype=bool,
        )


FieldOfView = PathFieldOfView | SensorRegion
"""Any field of view a camera window accepts (``None`` sees everything)."""


def check_fov(fov) -> FieldOfView | None:
    """Validate a window's ``fov`` argument.

    Raises:
        InputError: ``fov`` is neither ``None`` nor a field of view.
    """
    if fov is None or isinstance(fov, (PathFieldOfView, SensorRegion)):
        return fov
    raise InputError(
        "must be None (sees everything), a PathFieldOfView or a SensorRegion, got "
        f"{type(fov).__name__}: {fov!r}",
        name="fov",
    )


__all__ = ["FieldOfView", "PathFieldOfView", "SensorRegion", "check_fov"]
