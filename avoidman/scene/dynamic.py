"""A time-varying scene: working objects that move as rigid bodies, appear and vanish."""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Iterable

import numpy as np

from ..errors import InputError
from ._validate import check_time, reference_point
from .motion import Motion, Pose, Stationary, Twist
from .polygon import Polygon
from .scene import Scene, SceneSettings, WorkingObject, _checked_shells
from .shapes import Box, Mesh, Sphere
from .shells import PotentialShells

_OBJECT_TYPES = (Polygon, Box, Sphere, Mesh)
_STILL = Stationary()

# Scenes at recent times are kept: the loop, the camera window and a viewer ask for the same t.
_CACHE = 8


class MovingObject:
    r"""A working object with a rigid motion and a presence interval (docs/theory.md §9).

    .. math::

        O(t) = \{\, c + p(t) + R(t)(x - c) : x \in O \,\},\qquad t_{on} \le t < t_{off}

    with c the object's reference point (the centre of its bounding box as given) and
    (R(t), p(t)) the pose of its motion.

    Args:
        shape: the object as given (``Polygon``, ``Box``, ``Sphere``, ``Mesh``).
        motion: a :class:`~avoidman.scene.motion.Motion`; ``None`` for a stationary object.
        t_on: the time it appears (s); ``None``: present from the start of time.
        t_off: the time it vanishes (s); ``None``: never.

    Raises:
        InputError: ``shape`` is not a working object, ``motion`` is not a Motion, a time is not
            a number, ``t_on >= t_off``, or a polygon given a motion that leaves the plane.
    """

    def __init__(
        self,
        shape: WorkingObject,
        motion: Motion | None = None,
        t_on: float | None = None,
        t_off: float | None = None,
    ) -> None:
        if not isinstance(shape, _OBJECT_TYPES):
            raise InputError(
                f"must be a Polygon, Box, Sphere or Mesh, got {type(shape).__name__}", name="shape"
            )
        if motion is None:
            motion = _STILL
        if not isinstance(motion, Motion):
            raise InputError(
                "must be a Motion (ConstantVelocity, Waypoints, FunctionMotion), got "
                f"{type(motion).__name__}",
                name="motion",
            )
        self.t_on = -math.inf if t_on is None else check_time(t_on, "t_on")
        self.t_off = math.inf if t_off is None else check_time(t_off, "t_off")
        if self.t_on >= self.t_off:
            raise InputError(
                f"object {shape.name!r} must appear before it vanishes, got t_on = {self.t_on:g} s "
                f">= t_off = {self.t_off:g} s",
                name="t_on",
            )
        self.planar = isinstance(shape, Polygon)
        if self.planar:
            problem = motion.planar_problem()
            if problem:
                raise InputError(f"object {shape.name!r}: {problem}", name="motion")
        self.shape = shape
        self.motion = motion
        self.reference = reference_point(shape)
        self.reference.setflags(write=False)

    @property
    def name(self) -> str:
        """The object's name."""
        return self.shape.name

    @property
    def moving(self) -> bool:
        """True when the object moves, appears or vanishes."""
        return not self.motion.stationary or math.isfinite(self.t_on) or math.isfinite(self.t_off)

    def present(self, t: float) -> bool:
        """Whether the object exists at time t (``t_on <= t < t_off``)."""
        return self.t_on <= t < self.t_off

    def pose(self, t: float) -> Pose:
        """Its pose (R(t), p(t)) at t, checked to be planar for a polygon."""
        pose = self.motion.pose(t)
        if self.planar and self.motion.kind == "function":
            r, p = pose.rotation, pose.translation
            if np.max(np.abs(r[2] - (0.0, 0.0, 1.0))) > 1e-9 or p[2] != 0.0:
                raise InputError(
                    f"the motion function of planar object {self.name!r} returned at "
                    f"t = {t:.6g} s a pose that leaves the xy plane (it may only turn about z and "
                    "move in the plane)",
                    name="motion",
                )
        return pose

    def shape_at(self, t: float) -> WorkingObject | None:
        """The object at its time-t pose, or ``None`` when it is absent at t."""
        if not self.present(t):
            return None
        if self.motion.stationary:
            return self.shape
        pose = self.pose(t)
        return moved(self.shape, pose.rotation, self.reference + pose.translation, self.reference)

    def twist_at(self, t: float) -> Twist:
        """Its twist at t: the velocity of its reference point c(t), its angular velocity."""
        if self.motion.stationary:
            return Twist(np.zeros(3), np.zeros(3), self.reference)
        v, w = self.motion.twist(t)
        point = self.reference + self.pose(t).translation
        return Twist(np.array(v, dtype=float), np.array(w, dtype=float), point)

    def __repr__(self) -> str:
        times = ""
        if math.isfinite(self.t_on):
            times += f", t_on={self.t_on:g}"
        if math.isfinite(self.t_off):
            times += f", t_off={self.t_off:g}"
        return f"MovingObject({self.shape!r}, motion={self.motion!r}{times})"


def moved(shape: WorkingObject, rotation: np.ndarray, position: np.ndarray, about: np.ndarray):
    r"""The shape turned by R about the point ``about`` and carried so that it lands on ``position``.

    .. math::

        x \mapsto \text{position} + R\,(x - \text{about})

    Args:
        shape: a working object. rotation: R (3, 3), about z for a polygon.
        position, about: (3,) points.

    Returns:
        A new object of the same type and name (the given one when nothing moves).
    """
    offset = position - rotation @ about
    if not np.any(offset) and np.array_equal(rotation, np.eye(3)):
        return shape
    return shape._moved(rotation, offset)


class DynamicScene(SceneSettings):
    r"""Working objects that move, appear and vanish; ``at(t)`` is the world at t (docs/theory.md §9).

    .. math::

        W(t) = \{\, O_k(t) : t_{on,k} \le t < t_{off,k} \,\}

    ``at(t)`` is an ordinary :class:`~avoidman.scene.Scene` of the present objects at their
    time-t poses (shells, potential, collisions and distances work on it as on any scene);
    ``velocity_at(t)`` gives their twists in the same order.

    Args:
        objects: working objects (stationary, always present) and :class:`MovingObject`, at
            least one; names must be distinct.
        shells: the potential shells; ``None`` gives ``PotentialShells(DEFAULT_THICKNESS)``.
        points_per_link: sample points per link, joints included, >= 2.

    Raises:
        InputError: no object, an entry that is not a working or moving object, repeated names,
            or planar and 3-D objects mixed.
        ValueError: bad shells or ``points_per_link`` (as :class:`~avoidman.scene.Scene`).
    """

    def __init__(
        self,
        objects: Iterable[WorkingObject | MovingObject],
        shells: PotentialShells | None = None,
        points_per_link: int = 10,
    ) -> None:
        entries = []
        for i, obj in enumerate(objects):
            if isinstance(obj, MovingObject):
                entries.append(obj)
            elif isinstance(obj, _OBJECT_TYPES):
                entries.append(MovingObject(obj))
            else:
                raise InputError(
                    f"objects[{i}] must be a working object or a MovingObject, got "
                    f"{type(obj).__name__}",
                    name="objects",
                )
        if not entries:
            raise InputError("must hold at least one object, got none", name="objects")
        names = [e.name for e in entries]
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:
            raise InputError(f"object names must be distinct, got {repeated} twice", name="objects")
        planar = {e.planar for e in entries}
        if len(planar) > 1:
            raise InputError(
                "a scene is either planar (polygons) or 3-D (boxes, spheres, meshes), got both",
                name="objects",
            )
        # validates the shells and the points per link as a static scene does
        template = Scene([e.shape for e in entries], shells, points_per_link)
        self._entries = tuple(entries)
        self._shells = template.shells
        self._points_per_link = template.points_per_link
        self._planar = template.planar
        self._cache: OrderedDict[float, tuple[Scene, tuple[Twist, ...] | None]] = OrderedDict()
        self._last: Scene | None = None  # the latest world made: reused while its objects stay

    def with_shells(self, shells: PotentialShells) -> DynamicScene:
        """The same objects and motions with other potential shells (as
        :meth:`Scene.with_shells <avoidman.scene.Scene.with_shells>`).

        Raises:
            WrongTypeError: ``shells`` is not a PotentialShells.
        """
        return DynamicScene(self._entries, _checked_shells(shells), self._points_per_link)

    @property
    def objects(self) -> tuple[MovingObject, ...]:
        """The objects with their motions and presence intervals."""
        return self._entries

    @property
    def moving(self) -> bool:
        """True when some object moves, appears or vanishes."""
        return any(e.moving for e in self._entries)

    def at(self, t: float) -> Scene:
        """The true world at time t: the present objects at their time-t poses.

        Args:
            t: Time in seconds, finite.

        Returns:
            A :class:`~avoidman.scene.Scene` (no objects when none is present).

        Raises:
            InputError: ``t`` is not finite; a motion function returned a malformed pose.
        """
        return self._state(check_time(t))[0]

    def velocity_at(self, t: float) -> tuple[Twist, ...]:
        """The twists of the objects present at t, in the order of ``at(t).objects``.

        Args:
            t: Time in seconds, finite.

        Returns:
            One :class:`~avoidman.scene.motion.Twist` per present object.

        Raises:
            InputError: ``t`` is not finite; a motion function returned a malformed pose.
        """
        t = check_time(t)
        scene, twists = self._state(t)
        if twists is None:
            twists = tuple(e.twist_at(t) for e in self._entries if e.present(t))
            self._cache[t] = (scene, twists)
        return twists

    def _state(self, t: float) -> tuple[Scene, tuple[Twist, ...] | None]:
        hit = self._cache.get(t)
        if hit is not None:
            return hit
        shapes = tuple(s for s in (e.shape_at(t) for e in self._entries) if s is not None)
        last = self._last
        if last is None or not _same_objects(last.objects, shapes):
            # (while nothing present moves, every time gets the same Scene, and with it the
            # work keyed on the scene: the compiled engine's packing, for one)
            last = self._last = Scene.from_trusted(
                shapes, self._shells, self._points_per_link, self._planar
            )
        state = (last, None)
        self._cache[t] = state
        if len(self._cache) > _CACHE:
            self._cache.popitem(last=False)
        return state

    def __repr__(self) -> str:
        objs = ", ".join(repr(e) for e in self._entries)
        return (
            f"DynamicScene(objects=[{objs}], shells={self._shells!r}, "
            f"points_per_link={self._points_per_link}, moving={self.moving})"
        )


def _same_objects(a: tuple, b: tuple) -> bool:
    """Whether two tuples hold the same objects (by identity), in the same order."""
    return len(a) == len(b) and all(x is y for x, y in zip(a, b, strict=True))


__all__ = ["DynamicScene", "MovingObject", "moved"]
