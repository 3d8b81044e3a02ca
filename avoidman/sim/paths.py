"""Desired end-effector paths r_d(t): polylines at a constant speed and closed-form paths."""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._validation import as_float_array, check_finite, check_positive
from ..errors import InputError, ResourceLimitError, UnreachableError, WrongTypeError

#: Integers up to this magnitude convert to float exactly (larger ones take the checked path).
_EXACT_INT = 2**53

#: The most corners a polyline may have.
MAX_PATH_POINTS = 100_000


#: Up to this many times (a 1-D array), positions are computed one by one when the path has
#: a scalar method of its own: cheaper than the array code for the few future times of a
#: preview controller, and the same numbers. (A path without one, e.g. ``FunctionPath``, keeps
#: the single array call.)
_FEW = 8


def _scalar_time(t: object) -> float | None:
    """t as a float when it is a finite Python / numpy float or a small int, else ``None``.

    The per-period hot path: a control loop asks for r_d(t) with a plain float several times a
    period, and the checks of :func:`_times` (an array conversion, ``isfinite``, ``all``) cost
    more than the evaluation itself. Anything else (arrays, NaN, infinity, strings, ...) returns
    ``None`` and goes through :func:`_times`, which converts it or raises its error.
    """
    kind = type(t)
    if kind is float or kind is np.float64:
        x = float(t)
    elif kind is int and -_EXACT_INT <= t <= _EXACT_INT:
        x = float(t)
    else:
        return None
    return x if x - x == 0.0 else None  # NaN - NaN and inf - inf are NaN


def _times(t: object) -> np.ndarray:
    """Times as a float array of any shape, rejecting non-numbers and NaN / infinity."""
    return check_finite(as_float_array(t, "t", "a time or an array of times in seconds"), "t")


def _fmt(point: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.6g}" for x in point) + ")"


class Path:
    r"""A desired end-effector path :math:`r_d(t) \in \mathbb{R}^m` on :math:`0 \le t \le T`.

    Every path is defined for all real t by clamping: before the start it rests at
    :math:`r_d(0)`, after the end at :math:`r_d(T)`,

    .. math::

        r_d(t) = r(\min(\max(t, 0), T)), \qquad
        \dot r_d(t) = \begin{cases} \dot r(t) & 0 \le t < T \\ 0 & \text{otherwise,} \end{cases}

    so a preview controller that looks past the end sees the EE resting at the end point. The
    velocity is right-continuous: at a corner of a polyline it is the velocity of the segment
    that starts there. Positions are in metres, times in seconds.

    Subclasses set ``dimension`` and ``duration`` and implement ``_position`` and
    ``_velocity`` for trusted times already clamped into [0, T] (arrays (p,) → (p, m)). They
    may add ``_position_at`` and ``_velocity_at``: the same for one trusted float (→ (m,), a
    new array), the fast path for a plain float t, which skips the array checks; they must
    give the same numbers as the array methods. The defaults call the array methods, and a
    subclass that overrides ``_position`` (``_velocity``) without its ``_position_at``
    (``_velocity_at``) gets the default back, so an inherited scalar method never disagrees
    with an overridden array method.

    Attributes:
        dimension: m, the number of task coordinates (2 for a planar position task, 3 in space).
        duration: T in seconds.
    """

    dimension: int
    duration: float
    _few_one_by_one = False  # set per subclass below

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        for array_method, scalar_method in (
            ("_position", "_position_at"),
            ("_velocity", "_velocity_at"),
        ):
            if array_method in cls.__dict__ and scalar_method not in cls.__dict__:
                setattr(cls, scalar_method, getattr(Path, scalar_method))
        # a few times one by one pay only with a scalar method of the class's own
        cls._few_one_by_one = cls._position_at is not Path._position_at

    def position(self, t: object) -> np.ndarray:
        r"""Desired EE position :math:`r_d(t)`, vectorized over t.

        Args:
            t: A time in seconds or an array of times of any shape (...).

        Returns:
            Array of shape (..., m) in metres.

        Raises:
            InputError: If t is not a number or is NaN or infinite.
        """
        x = _scalar_time(t)
        if x is not None:
            return self._position_at(min(max(x, 0.0), self.duration))
        times = _times(t)
        if times.ndim == 1 and times.size <= _FEW and self._few_one_by_one:  # a preview's few
            end = self.duration
            return np.array([self._position_at(min(max(x, 0.0), end)) for x in times.tolist()])
        flat = np.minimum(np.maximum(times.reshape(-1), 0.0), self.duration)
        return self._position(flat).reshape(*times.shape, self.dimension)

    def velocity(self, t: object) -> np.ndarray:
        r"""Desired EE velocity :math:`\dot r_d(t)`, vectorized over t (zero outside [0, T)).

        Args:
            t: A time in seconds or an array of times of any shape (...).

        Returns:
            Array of shape (..., m) in metres per second.

        Raises:
            InputError: If t is not a number or is NaN or infinite.
        """
        x = _scalar_time(t)
        if x is not None:
            if 0.0 <= x < self.duration:
                return self._velocity_at(x)
            return np.zeros(self.dimension)
        times = _times(t)
        flat = times.reshape(-1)
        moving = (flat >= 0.0) & (flat < self.duration)
        if moving.all():  # np.array: a new array even if a subclass returns a cached one
            out = np.array(self._velocity(flat), dtype=float)
        else:
            out = np.zeros((flat.size, self.dimension))
            if moving.any():
                out[moving] = self._velocity(flat[moving])
        return out.reshape(*times.shape, self.dimension)

    @property
    def start(self) -> np.ndarray:
        """:math:`r_d(0)`, shape (m,)."""
        return self.position(0.0)

    @property
    def end(self) -> np.ndarray:
        """:math:`r_d(T)`, shape (m,)."""
        return self.position(self.duration)

    def _position(self, t: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def _velocity(self, t: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def _position_at(self, t: float) -> np.ndarray:
        return self._position(np.array([t]))[0]

    def _velocity_at(self, t: float) -> np.ndarray:
        return self._velocity(np.array([t]))[0]


class Polyline(Path):
    r"""Straight segments through the points :math:`p_0, \dots, p_{k-1}` at a constant speed v.

    With segment lengths :math:`\ell_j = \|p_{j+1} - p_j\|`, arc length :math:`s = v t` and
    :math:`s_j = \sum_{i<j} \ell_i`, for :math:`s_j \le s < s_{j+1}`

    .. math::

        r_d(t) = p_j + \frac{s - s_j}{\ell_j} (p_{j+1} - p_j), \qquad
        \dot r_d(t) = v \frac{p_{j+1} - p_j}{\ell_j},

    on :math:`0 \le t \le T = s_{k-1} / v`. The corners are exact: the path runs through
    every :math:`p_j` (at arc length :math:`s_j` the position is :math:`p_j` bit for bit, and at
    ``corner_times[j]`` to rounding), with no smoothing. Beyond the end the path clamps to
    :math:`p_{k-1}` with velocity zero, before the start to :math:`p_0` (see :class:`Path`).

    Args:
        points: Array of shape (k, m), k >= 2, m >= 1, finite, in metres, with no zero-length
            segment (no two consecutive points equal).
        speed: v > 0 in metres per second.

    Raises:
        InputError: If the points have the wrong shape, are not finite, or repeat a point, or
            the speed is not a finite positive number.
    """

    def __init__(self, points: object, speed: float) -> None:
        p = np.array(as_float_array(points, "points", "an array (k, m) of numbers in metres"))
        if p.ndim != 2 or p.shape[0] < 2 or p.shape[1] < 1:
            raise InputError(
                f"points must have shape (k, m) with k >= 2 points, got {p.shape}", name="points"
            )
        if p.shape[0] > MAX_PATH_POINTS:
            raise ResourceLimitError("path points", p.shape[0], MAX_PATH_POINTS)
        check_finite(p, "points")
        steps = np.diff(p, axis=0)
        lengths = np.sqrt(np.einsum("ij,ij->i", steps, steps))
        if np.any(lengths == 0.0):
            j = int(np.flatnonzero(lengths == 0.0)[0])
            raise InputError(
                f"points {j} and {j + 1} coincide at {_fmt(p[j])}: a polyline has no zero-length "
                "segment"
            )
        self._speed = check_positive(speed, "speed", "metres per second")
        p.setflags(write=False)
        self._points = p
        self._lengths = lengths
        self._lengths.setflags(write=False)
        self._arc = np.concatenate([[0.0], np.cumsum(lengths)])
        self._arc.setflags(write=False)
        self._directions = steps / lengths[:, None]
        self._steps = steps  # p_{j+1} - p_j
        self._velocities = self._speed * self._directions
        self.dimension = int(p.shape[1])
        self.duration = float(self._arc[-1] / self._speed)
        self._interior = self._arc[1:-1]  # the corners s_1 .. s_{k-2}, for the segment search
        # for the scalar fast path: plain floats and one row array per segment
        self._interior_list = self._interior.tolist()
        self._arc_list = self._arc.tolist()
        self._length_list = lengths.tolist()
        self._start_rows = list(p[:-1])
        self._step_rows = list(steps)
        self._velocity_rows = list(self._velocities)

    @property
    def points(self) -> np.ndarray:
        """The corner points :math:`p_j`, read-only, shape (k, m), metres."""
        return self._points

    @property
    def speed(self) -> float:
        """v in metres per second."""
        return self._speed

    @property
    def segment_lengths(self) -> np.ndarray:
        r""":math:`\ell_j` in metres, shape (k - 1,)."""
        return self._lengths

    @property
    def length(self) -> float:
        """Total length in metres."""
        return float(self._arc[-1])

    @property
    def corner_times(self) -> np.ndarray:
        """:math:`t_j = s_j / v`, the times at which the path is at each point, shape (k,)."""
        times = self._arc / self._speed
        times[-1] = self.duration
        return times

    def _segment(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Segment j with s_j <= s < s_{j+1} (the last one from its start on) and s = v t."""
        s = t * self._speed
        return np.searchsorted(self._interior, s, side="right"), s

    def _position(self, t: np.ndarray) -> np.ndarray:
        j, s = self._segment(t)
        frac = (s - self._arc[j]) / self._lengths[j]
        out = self._points[j] + frac[:, None] * self._steps[j]
        end = t >= self.duration
        if end.any():
            out[end] = self._points[-1]
        return out

    def _velocity(self, t: np.ndarray) -> np.ndarray:
        j, _ = self._segment(t)
        return self._velocities[j]

    def _position_at(self, t: float) -> np.ndarray:
        # the arithmetic of _position, one float at a time: the same numbers bit for bit
        if t >= self.duration:
            return self._points[-1].copy()
        s = t * self._speed
        j = bisect_right(self._interior_list, s)
        frac = (s - self._arc_list[j]) / self._length_list[j]
        return self._start_rows[j] + frac * self._step_rows[j]

    def _velocity_at(self, t: float) -> np.ndarray:
        return self._velocity_rows[bisect_right(self._interior_list, t * self._speed)].copy()

    def __repr__(self) -> str:
        pts = ", ".join(_fmt(p) for p in self._points)
        return (
            f"Polyline(points=[{pts}], speed={self._speed:.6g}, length={self.length:.6g}, "
            f"duration={self.duration:.6g})"
        )


class PA10Path(Polyline):
    r"""The published PA10 end-effector path (docs/theory.md §7), 36 s at 0.05 m/s.

    .. math::

        r_d(t) = \begin{cases}
            (-0.8,\ -0.5 + 0.05 t,\ 0.6) & 0 \le t \le 20 \\
            (-0.8 + 0.05 (t - 20),\ 0.5,\ 0.6) & 20 < t \le 36
        \end{cases} \ \text{m},

    the polyline (-0.8, -0.5, 0.6) → (-0.8, 0.5, 0.6) → (0, 0.5, 0.6) m with the corner at
    t = 20 s. Evaluated by this closed form (it is a :class:`Polyline`, whose corner points,
    lengths and corner times it shares); clamped outside [0, 36] s like every path.
    """

    SPEED = 0.05
    CORNER_TIME = 20.0

    def __init__(self) -> None:
        super().__init__([[-0.8, -0.5, 0.6], [-0.8, 0.5, 0.6], [0.0, 0.5, 0.6]], self.SPEED)
        self.duration = 36.0

    @property
    def corner_times(self) -> np.ndarray:
        """(0, 20, 36) s."""
        return np.array([0.0, self.CORNER_TIME, self.duration])

    def _position(self, t: np.ndarray) -> np.ndarray:
        first = t <= self.CORNER_TIME
        out = np.empty((t.size, 3))
        out[:, 0] = np.where(first, -0.8, -0.8 + self.SPEED * (t - self.CORNER_TIME))
        out[:, 1] = np.where(first, -0.5 + self.SPEED * t, 0.5)
        out[:, 2] = 0.6
        return out

    def _velocity(self, t: np.ndarray) -> np.ndarray:
        first = t < self.CORNER_TIME
        out = np.zeros((t.size, 3))
        out[:, 0] = np.where(first, 0.0, self.SPEED)
        out[:, 1] = np.where(first, self.SPEED, 0.0)
        return out

    def _position_at(self, t: float) -> np.ndarray:
        if t <= self.CORNER_TIME:
            return np.array([-0.8, -0.5 + self.SPEED * t, 0.6])
        return np.array([-0.8 + self.SPEED * (t - self.CORNER_TIME), 0.5, 0.6])

    def _velocity_at(self, t: float) -> np.ndarray:
        if t < self.CORNER_TIME:
            return np.array([0.0, self.SPEED, 0.0])
        return np.array([self.SPEED, 0.0, 0.0])

    def __repr__(self) -> str:
        return (
            "PA10Path((-0.8, -0.5 + 0.05 t, 0.6) m for t <= 20 s, "
            "then (-0.8 + 0.05 (t - 20), 0.5, 0.6) m, duration=36)"
        )


class FunctionPath(Path):
    r"""A path given by Python functions :math:`r(t)` and :math:`\dot r(t)` on [0, T].

    Args:
        position_fn: Maps an array of times of shape (p,), already clamped into [0, T], to
            positions (p, m) in metres. It must be vectorized.
        velocity_fn: The same for velocities (p, m) in metres per second; ``None`` uses central
            differences of ``position_fn`` with a step of 1e-6 T (one-sided at the ends).
        duration: T > 0 in seconds.
        name: A label for ``repr``.

    Raises:
        InputError: If the duration is not a finite positive number, or ``position_fn`` does not
            return finite positions of shape (p, m) for the probe times 0 and T.
        WrongTypeError: If a function is not callable.
    """

    def __init__(
        self,
        position_fn: Callable[[np.ndarray], np.ndarray],
        velocity_fn: Callable[[np.ndarray], np.ndarray] | None,
        duration: float,
        name: str = "function",
    ) -> None:
        if not callable(position_fn):
            raise WrongTypeError(f"position_fn must be callable, got {position_fn!r}")
        if velocity_fn is not None and not callable(velocity_fn):
            raise WrongTypeError(f"velocity_fn must be callable or None, got {velocity_fn!r}")
        self.duration = check_positive(duration, "duration", "seconds")
        self._position_fn = position_fn
        self._velocity_fn = velocity_fn
        self._name = str(name)
        probe = np.asarray(position_fn(np.array([0.0, self.duration])), dtype=float)
        if probe.ndim != 2 or probe.shape[0] != 2 or probe.shape[1] < 1:
            raise InputError(
                "position_fn must map times of shape (p,) to positions of shape (p, m); for the "
                f"times [0, {self.duration:g}] it returned shape {probe.shape}"
            )
        if not np.all(np.isfinite(probe)):
            raise InputError(f"position_fn returned non-finite positions {probe.tolist()}")
        self.dimension = int(probe.shape[1])

    def _call(self, fn, t: np.ndarray, what: str) -> np.ndarray:
        out = np.asarray(fn(t), dtype=float)
        if out.shape != (t.size, self.dimension):
            raise InputError(
                f"{what} must return shape ({t.size}, {self.dimension}) for {t.size} times, "
                f"got {out.shape}"
            )
        return out

    def _position(self, t: np.ndarray) -> np.ndarray:
        return self._call(self._position_fn, t, "position_fn")

    def _velocity(self, t: np.ndarray) -> np.ndarray:
        if self._velocity_fn is not None:
            return self._call(self._velocity_fn, t, "velocity_fn")
        h = 1e-6 * self.duration
        lo = np.clip(t - h, 0.0, self.duration)
        hi = np.clip(t + h, 0.0, self.duration)
        delta = self._position(hi) - self._position(lo)
        return delta / (hi - lo)[:, None]

    def __repr__(self) -> str:
        return (
            f"FunctionPath(name={self._name!r}, dimension={self.dimension}, "
            f"duration={self.duration:.6g})"
        )


@dataclass(frozen=True)
class PathSamples:
    """A path sampled at a fixed step: ``t`` (N,), ``position`` (N, m), ``velocity`` (N, m)."""

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray

    def __len__(self) -> int:
        return int(self.t.size)

    def __repr__(self) -> str:
        return (
            f"PathSamples(N={self.t.size}, t=[{self.t[0]:.6g} .. {self.t[-1]:.6g}], "
            f"dimension={self.position.shape[-1]})"
        )


def sample(path: Path, dt: float) -> PathSamples:
    """Sample a path at t = 0, dt, 2 dt, … up to and including its end T.

    When T is not a whole number of steps (within 1e-9 of a step), the last sample is at T
    itself, closer than dt to the one before.

    Args:
        path: Any :class:`Path`.
        dt: Step in seconds, > 0.

    Returns:
        :class:`PathSamples` with N = ceil(T / dt) + 1 samples.

    Raises:
        WrongTypeError: If ``path`` is not a :class:`Path`.
        InputError: If dt is not a finite positive number.
    """
    if not isinstance(path, Path):
        raise WrongTypeError(
            f"path must be an avoidman path (Polyline, PA10Path, ...), got {path!r}"
        )
    step = check_positive(dt, "dt", "seconds")
    ratio = path.duration / step
    count = (
        round(ratio) if abs(ratio - round(ratio)) <= 1e-9 * max(1.0, ratio) else math.ceil(ratio)
    )
    t = np.arange(count + 1) * step
    t[-1] = path.duration
    return PathSamples(t=t, position=path.position(t), velocity=path.velocity(t))


# ----------------------------------------------------------------------------- workspace reach


@dataclass(frozen=True)
class Reach:
    r"""A necessary condition for reachability: an annulus (a shell in 3-D) around a fixed point.

    Every reachable EE position r satisfies :math:`r_{in} \le \|r - c\| \le r_{out}`, with c
    the last point of the chain that no joint can move (the base of a planar arm; the shoulder
    of the PA10, where the axes of S1, S2 and S3 meet) and, over the chain of joint origins
    :math:`o_f = c, o_{f+1}, \dots, o_n` and the EE,

    .. math::

        r_{out} = \sum_k \ell_k, \qquad r_{in} = \max\big(0,\ 2 \max_k \ell_k - r_{out}\big),

    where :math:`\ell_k` are the (constant, for revolute joints) distances between consecutive
    points: the triangle inequality. Joint limits are not taken into account, so a point inside
    the bounds may still be unreachable; a point outside them never is.

    Attributes:
        center: c, shape (3,), world frame, metres.
        inner: :math:`r_{in}` in metres (0 when unknown).
        outer: :math:`r_{out}` in metres (inf for an unlimited prismatic joint).
        rows: the task rows the distance is measured in (0, 1 for a planar "xy" task).
        check_inner: whether the inner bound applies in these rows (not for a spatial arm
            projected on a plane).
    """

    center: np.ndarray
    inner: float
    outer: float
    rows: tuple[int, ...]
    check_inner: bool

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Distance of task-space points (..., m) from the centre, in the task rows."""
        return np.linalg.norm(np.asarray(points) - self.center[list(self.rows)], axis=-1)

    def __repr__(self) -> str:
        return (
            f"Reach(center={_fmt(self.center)}, inner={self.inner:.6g}, outer={self.outer:.6g}, "
            f"rows={self.rows})"
        )


def reach_bounds(robot, samples: int = 16, seed: int = 0) -> Reach:
    """The :class:`Reach` of a robot's EE position task.

    Args:
        robot: An :class:`avoidman.Robot` with a position task (rows among x, y, z).
        samples: Random configurations used to find which joint origins never move.
        seed: Their seed.

    Returns:
        The bounds.

    Raises:
        InputError: If the task has orientation rows.
    """
    rows = tuple(int(r) for r in robot.task_rows)
    if any(r > 2 for r in rows):
        raise InputError(f"task {robot.task!r} has orientation rows; a path gives positions only")
    chain = robot.chain
    q = np.vstack([np.zeros(robot.n), robot.random_configurations(samples, seed)])
    _, origins, _, _ = chain.forward(q)
    fixed = np.all(np.ptp(origins, axis=0) <= 1e-9, axis=-1)  # (n,)
    first = 0
    while first + 1 < robot.n and fixed[first + 1]:
        first += 1
    stroke = np.where(
        chain.revolute, 0.0, np.maximum(np.abs(robot.lower), np.abs(robot.upper))
    )  # prismatic joints add their largest travel (inf when unlimited)
    lengths = [
        float(np.linalg.norm(chain.placement_translation[k + 1])) + stroke[k]
        for k in range(first, robot.n - 1)
    ]
    lengths.append(float(np.linalg.norm(chain.tip_offset[-1])) + stroke[-1])
    outer = float(np.sum(lengths))
    revolute = bool(np.all(chain.revolute[first:]))
    inner = max(0.0, 2.0 * max(lengths) - outer) if revolute and math.isfinite(outer) else 0.0
    planar = robot.planar_lengths is not None
    return Reach(
        center=np.array(origins[0, first]),
        inner=inner,
        outer=outer,
        rows=rows,
        check_inner=len(rows) == 3 or planar,
    )


@dataclass(frozen=True)
class ReachViolation:
    """The first sampled path point outside the robot's :class:`Reach`.

    Attributes:
        t: Time in seconds.
        point: The path point r_d(t), metres.
        distance: Its distance from the reach centre, metres.
        reach: The bounds it violates.
    """

    t: float
    point: np.ndarray
    distance: float
    reach: Reach

    def describe(self, unit: float = 1.0, unit_name: str = "m") -> str:
        """A sentence naming the time and point, lengths in ``unit`` metres called ``unit_name``."""
        scale = 1.0 / unit
        side = (
            f"beyond the reach {self.reach.outer * scale:.6g} {unit_name}"
            if self.distance > self.reach.outer
            else f"inside the unreachable inner radius {self.reach.inner * scale:.6g} {unit_name}"
        )
        return (
            f"the path leaves the workspace at t = {self.t:.6g} s: the point "
            f"{_fmt(self.point * scale)} {unit_name} is {self.distance * scale:.6g} {unit_name} "
            f"from the arm's fixed point {_fmt(self.reach.center * scale)} {unit_name}, {side}"
        )

    def __repr__(self) -> str:
        return f"ReachViolation(t={self.t:.6g}, point={_fmt(self.point)}, distance={self.distance:.6g})"


def path_times(path: Path, duration: float | None = None, dt: float | None = None) -> np.ndarray:
    """Times to check a path at: a fixed step over [0, duration] plus every polyline corner.

    Args:
        path: The path.
        duration: End of the check (default: the path's duration).
        dt: Step (default: the smaller of 0.05 s and duration / 1000).

    Returns:
        Sorted unique times, shape (p,).
    """
    end = path.duration if duration is None else check_positive(duration, "duration", "seconds")
    step = min(0.05, end / 1000.0) if dt is None else check_positive(dt, "dt", "seconds")
    times = np.append(np.arange(0.0, end, step), end)
    if isinstance(path, Polyline):
        corners = path.corner_times
        times = np.concatenate([times, corners[corners <= end]])
    return np.unique(times)


def path_reach_violation(
    robot, path: Path, duration: float | None = None, dt: float | None = None
) -> ReachViolation | None:
    """The first time the sampled path leaves the robot's :class:`Reach`, or None.

    Args:
        robot: An :class:`avoidman.Robot` with a position task of the path's dimension.
        path: The path.
        duration, dt: As :func:`path_times`.

    Returns:
        The first violation, or None when every sampled point is within the bounds.

    Raises:
        InputError: If the path's dimension is not the robot's task dimension, or the task has
            orientation rows.
    """
    if path.dimension != robot.m:
        raise InputError(
            f"the path has {path.dimension} coordinates but the robot's task {robot.task!r} has "
            f"m = {robot.m}"
        )
    reach = reach_bounds(robot)
    slack = 1e-9 * max(1.0, reach.outer if math.isfinite(reach.outer) else 1.0)

    def outside(t: np.ndarray) -> np.ndarray:
        distance = reach.distance(path.position(t))
        bad = distance > reach.outer + slack
        if reach.check_inner:
            bad |= distance < reach.inner - slack
        return bad

    t = first_time(outside, path_times(path, duration, dt))
    if t is None:
        return None
    point = path.position(t)
    return ReachViolation(t=t, point=point, distance=float(reach.distance(point)), reach=reach)


def first_time(
    predicate: Callable[[np.ndarray], np.ndarray], times: np.ndarray, tolerance: float = 1e-9
) -> float | None:
    """The first time at which ``predicate`` holds, refined between samples by bisection.

    Args:
        predicate: Maps times (p,) to booleans (p,).
        times: Sorted sample times.
        tolerance: Width in seconds to which the crossing after the last sample where the
            predicate fails is narrowed (the result is the late end, where it holds).

    Returns:
        The time, or None when the predicate holds at no sample.
    """
    hits = np.flatnonzero(predicate(times))
    if not hits.size:
        return None
    i = int(hits[0])
    if i == 0:
        return float(times[0])
    good, bad = float(times[i - 1]), float(times[i])
    while bad - good > tolerance:
        middle = 0.5 * (good + bad)
        if predicate(np.array([middle]))[0]:
            bad = middle
        else:
            good = middle
    return bad


def check_path_reach(
    robot, path: Path, duration: float | None = None, dt: float | None = None
) -> None:
    """Raise :class:`~avoidman.errors.UnreachableError` naming where the path leaves the workspace.

    See :func:`path_reach_violation` (a necessary condition: joint limits are not considered).
    """
    violation = path_reach_violation(robot, path, duration, dt)
    if violation is not None:
        raise UnreachableError(violation.describe())
