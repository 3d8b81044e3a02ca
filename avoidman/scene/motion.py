"""Rigid motions of working objects in time: poses, twists and the motion types (docs/theory.md §9)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._validation import as_float_array, check_finite, check_positive, finite_array
from ..errors import InputError

_EYE = np.eye(3)
_EYE.setflags(write=False)
_ZERO = np.zeros(3)
_ZERO.setflags(write=False)


def _fmt(v) -> str:
    return "[" + ", ".join(f"{x:.6g}" for x in np.ravel(v)) + "]"


def _hat(w: np.ndarray) -> np.ndarray:
    """The skew matrix [w]× with [w]× x = w × x."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def rotation_from_vector(w) -> np.ndarray:
    r"""The rotation :math:`\exp([w]_\times)` of the rotation vector w (Rodrigues' formula).

    .. math::

        \exp([w]_\times) = I + \frac{\sin\theta}{\theta}[w]_\times
            + \frac{1 - \cos\theta}{\theta^2}[w]_\times^2,\qquad \theta = \|w\|

    Args:
        w: Rotation vector (axis times angle, radians), shape ``(3,)``.

    Returns:
        The rotation matrix, shape ``(3, 3)``.
    """
    w = np.asarray(w, dtype=float)
    theta = math.sqrt(float(w @ w))
    if theta < 1e-12:
        return _EYE + _hat(w)
    k = _hat(w)
    return _EYE + (math.sin(theta) / theta) * k + ((1.0 - math.cos(theta)) / theta**2) * (k @ k)


def rotation_vector(rotation) -> np.ndarray:
    r"""The rotation vector w with :math:`\exp([w]_\times) = R` and :math:`\|w\| \le \pi` (log map).

    Args:
        rotation: Rotation matrix, shape ``(3, 3)``.

    Returns:
        Shape ``(3,)``; for a half turn, one of the two opposite vectors.
    """
    r = np.asarray(rotation, dtype=float)
    axis = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])  # 2 sin θ u
    cos = (float(np.trace(r)) - 1.0) / 2.0
    sin = float(np.linalg.norm(axis)) / 2.0
    theta = math.atan2(sin, cos)
    if theta < 1e-8:
        return axis / 2.0
    # near a half turn sin θ is small: u from (R + Rᵀ)/2 = cos θ I + (1 − cos θ) u uᵀ
    if theta > 3.0:
        outer = ((r + r.T) / 2.0 - cos * _EYE) / (1.0 - cos)
        k = int(np.argmax(np.diag(outer)))
        unit = outer[:, k] / math.sqrt(max(outer[k, k], 1e-300))
        if axis @ unit < 0.0:
            unit = -unit
        return theta * unit
    return axis * (theta / (2.0 * sin))


def _z_rotation(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True, eq=False)
class Pose:
    r"""A rigid displacement of an object about its reference point c (docs/theory.md §9).

    .. math::

        x \mapsto c + p + R (x - c)

    Attributes:
        rotation: R, shape ``(3, 3)``.
        translation: p, shape ``(3,)``.
    """

    rotation: np.ndarray
    translation: np.ndarray

    @property
    def is_identity(self) -> bool:
        """True when the pose moves nothing."""
        return bool(np.array_equal(self.rotation, _EYE) and not np.any(self.translation))

    def __repr__(self) -> str:
        angle = math.degrees(float(np.linalg.norm(rotation_vector(self.rotation))))
        return f"Pose(translation={_fmt(self.translation)}, angle_deg={angle:.6g})"


IDENTITY = Pose(_EYE, _ZERO)
"""The pose that moves nothing."""


@dataclass(frozen=True, eq=False)
class Twist:
    r"""The velocity of a rigid object at one time (docs/theory.md §9).

    .. math::

        \dot x = v + \omega \times (x - c)

    Attributes:
        linear: v, the velocity of the reference point (m/s), shape ``(3,)``.
        angular: ω, the angular velocity (rad/s), shape ``(3,)``.
        point: c, the reference point at that time (m), shape ``(3,)``.
    """

    linear: np.ndarray
    angular: np.ndarray
    point: np.ndarray

    @property
    def is_zero(self) -> bool:
        """True when the object stands still."""
        return not (np.any(self.linear) or np.any(self.angular))

    def velocity_of(self, points) -> np.ndarray:
        """The velocities of points ``(..., 3)`` of the object."""
        x = np.asarray(points, dtype=float)
        return self.linear + np.cross(self.angular, x - self.point)

    def __repr__(self) -> str:
        return (
            f"Twist(linear={_fmt(self.linear)}, angular={_fmt(self.angular)}, "
            f"point={_fmt(self.point)})"
        )


class Motion:
    """Base class of the rigid motions: the pose and the twist of an object at time t.

    Subclasses implement ``pose(t)`` and ``twist(t)`` (the velocity of the reference point and
    the angular velocity) for a finite time t in seconds.
    """

    #: the name of the motion type (scenario files: ``[objects.motion] type``)
    kind = "motion"
    #: True for the motion that never moves
    stationary = False

    def pose(self, t: float) -> Pose:  # pragma: no cover - abstract
        raise NotImplementedError

    def twist(self, t: float) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - abstract
        raise NotImplementedError

    def planar_problem(self) -> str | None:
        """Why the motion is not a planar one (turns about z, moves in the plane), or ``None``."""
        return None


class Stationary(Motion):
    """The object stays where it was given."""

    kind = "static"
    stationary = True

    def pose(self, t: float) -> Pose:
        return IDENTITY

    def twist(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        return _ZERO, _ZERO

    def __repr__(self) -> str:
        return "Stationary()"


def _vector(value, name: str, *, planar_scalar: bool = False) -> np.ndarray:
    """A 3-vector from 2 or 3 numbers (or, with ``planar_scalar``, one number about z)."""
    arr = np.array(as_float_array(value, name, "numbers"))  # a private copy, made read-only
    if planar_scalar and arr.ndim == 0:
        arr = np.array([0.0, 0.0, float(arr)])
    if arr.shape == (2,):
        arr = np.array([arr[0], arr[1], 0.0])
    if arr.shape != (3,):
        what = "a number (about z) or 3 numbers" if planar_scalar else "2 or 3 numbers"
        raise InputError(f"must be {what}, got shape {arr.shape}", name=name)
    check_finite(arr, name)
    arr.setflags(write=False)
    return arr


class ConstantVelocity(Motion):
    r"""Constant linear and angular velocity from the pose as given at t = 0 (docs/theory.md §9).

    .. math::

        p(t) = v\,t,\qquad R(t) = \exp(t\,[\omega]_\times)

    Args:
        velocity: v (m/s), 2 or 3 numbers.
        angular_velocity: ω (rad/s) about the reference point: one number (about z) or 3.

    Raises:
        InputError: a velocity of the wrong shape or not finite.
    """

    kind = "constant"

    def __init__(self, velocity, angular_velocity=0.0) -> None:
        self.velocity = _vector(velocity, "velocity")
        self.angular_velocity = _vector(angular_velocity, "angular_velocity", planar_scalar=True)

    def pose(self, t: float) -> Pose:
        return Pose(rotation_from_vector(self.angular_velocity * t), self.velocity * t)

    def twist(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        return self.velocity, self.angular_velocity

    def planar_problem(self) -> str | None:
        if self.velocity[2] != 0.0:
            return f"a planar object moves in the xy plane, got velocity {_fmt(self.velocity)}"
        if self.angular_velocity[0] or self.angular_velocity[1]:
            return (
                "a planar object turns about z only, got angular_velocity "
                f"{_fmt(self.angular_velocity)}"
            )
        return None

    def __repr__(self) -> str:
        return (
            f"ConstantVelocity(velocity={_fmt(self.velocity)}, "
            f"angular_velocity={_fmt(self.angular_velocity)})"
        )


class Waypoints(Motion):
    r"""Poses at given times, linear in between (docs/theory.md §9).

    .. math::

        p(t) = p_j + s\,(p_{j+1} - p_j),\qquad
        R(t) = R_j \exp\big(s \log(R_j^\top R_{j+1})\big),\qquad
        s = \frac{t - \tau_j}{\tau_{j+1} - \tau_j}

    for :math:`\tau_j \le t < \tau_{j+1}`; before :math:`\tau_0` and after :math:`\tau_K` the
    object holds its first and last pose.

    Args:
        times: τ_0 < … < τ_K (s), at least 2, strictly increasing.
        translations: p_k (m), shape ``(K + 1, 2)`` or ``(K + 1, 3)``: the displacement of
            the reference point from where the object was given.
        rotations: ``None`` (no turn), angles about z (rad) of shape ``(K + 1,)``, rotation
            vectors of shape ``(K + 1, 3)`` or rotation matrices of shape ``(K + 1, 3, 3)``.

    Raises:
        InputError: times not strictly increasing or not finite, arrays of the wrong shape, a
            matrix that is not a rotation.
    """

    kind = "waypoints"

    def __init__(self, times, translations, rotations=None) -> None:
        tau = np.array(as_float_array(times, "times", "numbers"))
        if tau.ndim != 1 or tau.size < 2:
            raise InputError(f"must be 2 or more times, got shape {tau.shape}", name="times")
        check_finite(tau, "times")
        steps = np.diff(tau)
        if np.any(steps <= 0.0):
            j = int(np.flatnonzero(steps <= 0.0)[0])
            raise InputError(
                f"must be strictly increasing, got times[{j}] = {tau[j]:g} s and "
                f"times[{j + 1}] = {tau[j + 1]:g} s",
                name="times",
            )
        k = tau.size
        p = np.array(as_float_array(translations, "translations", "numbers"))
        if p.ndim != 2 or p.shape[0] != k or p.shape[1] not in (2, 3):
            raise InputError(
                f"must have shape ({k}, 2) or ({k}, 3), one per time, got {p.shape}",
                name="translations",
            )
        check_finite(p, "translations")
        if p.shape[1] == 2:
            p = np.column_stack([p, np.zeros(k)])
        self.times = tau
        self.translations = p
        self.rotations = self._rotations(rotations, k)
        self._logs = [
            rotation_vector(a.T @ b)
            for a, b in zip(self.rotations, self.rotations[1:], strict=False)
        ]
        self._turns = any(np.any(w) for w in self._logs)
        for arr in (self.times, self.translations, self.rotations):
            arr.setflags(write=False)

    @staticmethod
    def _rotations(rotations, k: int) -> np.ndarray:
        if rotations is None:
            return np.repeat(np.eye(3)[None], k, axis=0)
        r = np.array(finite_array(rotations, "rotations"))  # a private copy, made read-only
        if r.shape == (k,):
            return np.array([_z_rotation(a) for a in r])
        if r.shape == (k, 3):
            return np.array([rotation_from_vector(w) for w in r])
        if r.shape == (k, 3, 3):
            for j, m in enumerate(r):
                problem = _rotation_problem(m)
                if problem:
                    raise InputError(f"rotations[{j}] {problem}", name="rotations")
            return r
        raise InputError(
            f"must be angles about z ({k},), rotation vectors ({k}, 3) or matrices "
            f"({k}, 3, 3), got shape {r.shape}",
            name="rotations",
        )

    def _segment(self, t: float) -> tuple[int, float]:
        """The segment j with τ_j <= t < τ_{j+1} and s in [0, 1); j = -1 / K outside."""
        tau = self.times
        if t < tau[0]:
            return -1, 0.0
        if t >= tau[-1]:
            return tau.size - 1, 0.0
        j = int(np.searchsorted(tau, t, side="right")) - 1
        return j, (t - tau[j]) / (tau[j + 1] - tau[j])

    def pose(self, t: float) -> Pose:
        j, s = self._segment(t)
        if j < 0:
            return Pose(self.rotations[0], self.translations[0])
        if j == self.times.size - 1:
            return Pose(self.rotations[-1], self.translations[-1])
        p = self.translations[j] + s * (self.translations[j + 1] - self.translations[j])
        r = self.rotations[j]
        if self._turns:
            r = r @ rotation_from_vector(s * self._logs[j])
        return Pose(r, p)

    def twist(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        j, _ = self._segment(t)
        if j < 0 or j == self.times.size - 1:
            return _ZERO, _ZERO
        span = self.times[j + 1] - self.times[j]
        v = (self.translations[j + 1] - self.translations[j]) / span
        # R(t) = R_j exp(s w): Ṙ Rᵀ = R(t) [w / span]× R(t)ᵀ = [R(t) w / span]×
        w = self.pose(t).rotation @ self._logs[j] / span if self._turns else _ZERO
        return v, w

    def planar_problem(self) -> str | None:
        if np.any(self.translations[:, 2]):
            return "a planar object moves in the xy plane: its translations must have z = 0"
        if np.any(np.abs(self.rotations[:, 2, :2]) > 1e-12) or np.any(
            np.abs(self.rotations[:, :2, 2]) > 1e-12
        ):
            return "a planar object turns about z only: its rotations must be about z"
        return None

    def __repr__(self) -> str:
        return (
            f"Waypoints(times={_fmt(self.times)}, translations={self.translations.shape[0]} "
            f"poses, turns={self._turns})"
        )


def _rotation_problem(r: np.ndarray) -> str | None:
    err = float(np.max(np.abs(r.T @ r - _EYE)))
    det = float(np.linalg.det(r))
    if err > 1e-6 or det <= 0.0:
        return (
            f"is not a rotation matrix (R^T R - I up to {err:.3g}, det R = {det:.6g}; "
            "expected R^T R = I, det R = +1)"
        )
    return None


class FunctionMotion(Motion):
    r"""A motion given by a Python callable t ↦ pose (docs/theory.md §9).

    The callable returns, for a time t in seconds, a :class:`Pose`, a pair
    ``(rotation, translation)`` (rotation: a 3 × 3 or 2 × 2 matrix or an angle about z in
    radians; translation: 2 or 3 numbers, metres), or a 4 × 4 homogeneous matrix. The twist is
    taken by central differences of step h:

    .. math::

        v \approx \frac{p(t + h) - p(t - h)}{2h},\qquad
        [\omega]_\times \approx \frac{R(t + h) - R(t - h)}{2h} R(t)^\top

    (ω is the axial part of that matrix).

    Args:
        function: the callable.
        step: h in seconds, > 0 (default 1e-4 s).

    Raises:
        InputError: ``function`` is not callable or ``step`` is not positive; when called, a
            returned pose that is malformed (the message gives the time and what was wrong).
    """

    kind = "function"

    def __init__(self, function: Callable[[float], object], step: float = 1e-4) -> None:
        if not callable(function):
            raise InputError(
                f"must be callable t -> pose, got {type(function).__name__}", name="function"
            )
        self.function = function
        self.step = check_positive(step, "step", "seconds")

    def _call(self, t: float) -> Pose:
        try:
            value = self.function(t)
        except Exception as exc:
            raise InputError(
                f"the motion function failed at t = {t:.6g} s: {type(exc).__name__}: {exc}",
                name="motion",
            ) from exc
        try:
            return _as_pose(value)
        except _Malformed as exc:
            raise InputError(
                f"the motion function returned a malformed pose at t = {t:.6g} s: {exc}",
                name="motion",
            ) from None

    def pose(self, t: float) -> Pose:
        return self._call(t)

    def twist(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        h = self.step
        before, now, after = self._call(t - h), self._call(t), self._call(t + h)
        v = (after.translation - before.translation) / (2.0 * h)
        k = (after.rotation - before.rotation) @ now.rotation.T / (2.0 * h)
        w = 0.5 * np.array([k[2, 1] - k[1, 2], k[0, 2] - k[2, 0], k[1, 0] - k[0, 1]])
        return v, w

    def __repr__(self) -> str:
        name = getattr(self.function, "__name__", type(self.function).__name__)
        return f"FunctionMotion({name}, step={self.step:g})"


class _Malformed(Exception):
    """What is wrong with a value a motion function returned."""


def _as_pose(value) -> Pose:
    """A :class:`Pose` from what a motion function may return (see :class:`FunctionMotion`)."""
    if isinstance(value, Pose):
        rotation, translation = value.rotation, value.translation
    elif isinstance(value, tuple) and len(value) == 2:
        rotation, translation = value
    else:
        try:
            matrix = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            matrix = None
        if matrix is None or matrix.shape != (4, 4):
            shape = getattr(matrix, "shape", None)
            raise _Malformed(
                "expected a Pose, a pair (rotation, translation) or a 4 x 4 matrix, got "
                f"{type(value).__name__}" + (f" of shape {shape}" if shape is not None else "")
            )
        if not np.all(np.isfinite(matrix)):
            raise _Malformed("the matrix has non-finite entries")
        if np.max(np.abs(matrix[3] - [0.0, 0.0, 0.0, 1.0])) > 1e-9:
            raise _Malformed(
                f"the last row of a homogeneous matrix must be [0, 0, 0, 1], got {_fmt(matrix[3])}"
            )
        rotation, translation = matrix[:3, :3], matrix[:3, 3]
    try:
        r = np.asarray(rotation, dtype=float)
        p = np.asarray(translation, dtype=float)
    except (TypeError, ValueError):
        raise _Malformed(
            f"rotation and translation must be numbers, got {rotation!r} and {translation!r}"
        ) from None
    if r.ndim == 0:
        r = _z_rotation(float(r)) if math.isfinite(float(r)) else r
    elif r.shape == (2, 2):
        full = np.eye(3)
        full[:2, :2] = r
        r = full
    if r.shape != (3, 3):
        raise _Malformed(f"the rotation must be 3 x 3, 2 x 2 or an angle, got shape {r.shape}")
    if p.shape == (2,):
        p = np.array([p[0], p[1], 0.0])
    if p.shape != (3,):
        raise _Malformed(f"the translation must have 2 or 3 numbers, got shape {p.shape}")
    if not (np.all(np.isfinite(r)) and np.all(np.isfinite(p))):
        raise _Malformed("the pose has non-finite entries")
    problem = _rotation_problem(r)
    if problem:
        raise _Malformed(f"the rotation {problem}")
    return Pose(r, p)


__all__ = [
    "IDENTITY",
    "ConstantVelocity",
    "FunctionMotion",
    "Motion",
    "Pose",
    "Stationary",
    "Twist",
    "Waypoints",
    "rotation_from_vector",
    "rotation_vector",
]
