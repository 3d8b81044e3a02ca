"""Configurations of one shape: joint vectors that put every link tip in the same place.

Every index of avoidman (σ of ¹M_i, V_i, AMSI, U, AMSIP) is a function of the link tips and
their Jacobians' spans, so two joint vectors with the same tips are *one* shape. A serial arm
has such copies when

- a revolute joint k moves no tip at all (every tip after it lies on its axis, e.g. the PA10's
  W2 with the EE on its axis): q_k is free;
- three revolute joints k, k+1, k+2 form a roll-pitch-roll group whose axes meet at a point that
  carries the tips between them (the PA10's shoulder S1-S2-S3, elbow S3-E1-E2 and wrist
  E2-W1-W2): ``R_a(q_k) R_b(q_{k+1}) R_a(q_{k+2}) = R_a(q_k + π) R_b(−q_{k+1}) R_a(q_{k+2} + π)``
  for perpendicular axes a, b, so the flip (q_k + π, −q_{k+1}, q_{k+2} + π) keeps every tip;
- a revolute joint turns through more than 2π within its limits: q_k ± 2π.

:func:`shape_symmetries` finds the first two kinds numerically (tips compared over random
configurations, so no assumption about the URDF's frames); :meth:`ShapeSymmetries.nearest`
maps a shape to its copy nearest a given configuration. A servo on ``q̃ − q`` (the preview
controllers, docs/theory.md §6) needs that copy: the GA may offer any of them with the same fitness,
and a weighted sum of two copies is a joint vector that is neither.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import cached_property

import numpy as np

#: Joint rotation (rad) and configurations used to test a candidate symmetry.
_PROBE_ANGLE = 0.7
_PROBES = 6
_TURN = 2.0 * np.pi


@dataclass(frozen=True)
class ShapeSymmetries:
    """The copies of a shape that a robot's joint space holds (module docstring).

    Attributes:
        flips: 0-based first joints k of the roll-pitch-roll flips (q_k + π, −q_{k+1}, q_{k+2} + π).
        free: 0-based joints that move no tip.
        lower, upper: joint limits (±inf where unlimited).
        revolute: (n,) which joints are revolute (only they wrap by 2π).
    """

    flips: tuple[int, ...]
    free: tuple[int, ...]
    lower: np.ndarray
    upper: np.ndarray
    revolute: np.ndarray

    @cached_property
    def _copies(self) -> tuple[np.ndarray, np.ndarray]:
        """Every combination of flips as an affine map ``copy = sign ⊙ shape + offset``.

        Returns ``(sign, offset)``, each (C, n), C = 2^len(flips); the flips are applied in
        order, so overlapping ones compose.
        """
        uses = np.array(list(itertools.product((False, True), repeat=len(self.flips))), bool)
        uses = uses.reshape(-1, len(self.flips))
        n = self.revolute.size
        sign, offset = np.ones((len(uses), n)), np.zeros((len(uses), n))
        for column, k in enumerate(self.flips):
            use = uses[:, column]
            offset[use, k] += np.pi
            sign[use, k + 1] *= -1.0
            offset[use, k + 1] *= -1.0
            offset[use, k + 2] += np.pi
        return sign, offset

    @cached_property
    def _wrapping(self) -> np.ndarray:
        """Revolute joints with limits, which a 2π turn may bring within them or nearer q (an
        unbounded joint's difference is taken the short way round anyway)."""
        return np.flatnonzero(self.revolute & np.isfinite(self.upper - self.lower))

    def nearest(self, shape: np.ndarray, q: np.ndarray) -> np.ndarray:
        """The joint vectors of ``shape``'s shapes nearest ``q`` (Euclidean, in joint space).

        Every combination of flips is tried; each joint that a 2π turn keeps within its
        limits takes the turn nearest q_k, free joints take q_k itself. Copies outside the
        limits are skipped; ``shape`` itself (with free joints set to q) always qualifies when
        it is within its limits (and is returned when no copy is).

        Args:
            shape: (n,) a configuration of the shape, or (p, n) several shapes.
            q: (n,) the reference configuration (within its limits).

        Returns:
            The nearest copies, shaped as ``shape``.
        """
        shape = np.asarray(shape, dtype=float)
        q = np.asarray(q, dtype=float)
        if self._only_copy:
            return shape.copy()  # a shape within its limits is its only copy
        shapes = np.atleast_2d(shape)
        sign, offset = self._copies
        turn, low, high, lower, upper = self._bounds
        copies = sign * shapes[:, None, :] + offset - q  # (p, C, n), relative to q
        copies -= turn * np.round(copies / _TURN)  # the 2π-turn nearest q (wrapped joints)
        copies += q
        copies -= _TURN * (copies > high)  # one turn back inside the limits if needed
        copies += _TURN * (copies < low)
        free = self._free_index
        copies[..., free] = q[free]
        outside = ((copies < lower) | (copies > upper)).any(axis=-1)
        distance = np.square(copies - q).sum(axis=-1)
        distance[outside] = np.inf
        rows = np.arange(len(shapes))
        out = copies[rows, np.argmin(distance, axis=1)]
        none = outside.all(axis=1)
        out[none] = shapes[none]
        return out.reshape(shape.shape)

    @cached_property
    def _bounds(self) -> tuple[np.ndarray, ...]:
        """(2π on wrapped joints else 0, their lower and upper limits else ∓inf, the limits
        with a rounding margin)."""
        wrapped = np.zeros(self.revolute.size, dtype=bool)
        wrapped[self._wrapping] = True
        return (
            np.where(wrapped, _TURN, 0.0),
            np.where(wrapped, self.lower, -np.inf),
            np.where(wrapped, self.upper, np.inf),
            self.lower - 1e-12,
            self.upper + 1e-12,
        )

    @cached_property
    def _free_index(self) -> np.ndarray:
        return np.array(self.free, dtype=np.intp)

    @cached_property
    def _only_copy(self) -> bool:
        """No flips, no free joints and no joint with more than a turn of range."""
        span = (self.upper - self.lower)[self._wrapping]
        return not self.flips and not self.free and not np.any(span > _TURN)


def shape_symmetries(robot, seed: int = 0, atol: float = 1e-9) -> ShapeSymmetries:
    """Find a robot's free joints and roll-pitch-roll flips (module docstring) numerically.

    A candidate counts when it keeps every tip (base point, tips of links 1..n) within
    ``atol`` metres on :data:`_PROBES` random configurations (drawn without limits).

    Args:
        robot: a :class:`~avoidman.kinematics.Robot`.
        seed: seed of the probe configurations.
        atol: tolerance on the tip positions (m).
    """
    n = robot.n
    revolute = np.asarray(robot.chain.revolute, dtype=bool)
    probes = np.random.default_rng(seed).uniform(-np.pi, np.pi, size=(_PROBES, n))
    tips = robot.tip_positions(probes)

    def keeps_tips(moved: np.ndarray) -> bool:
        return bool(np.all(np.abs(robot.tip_positions(moved) - tips) <= atol))

    free = []
    for k in np.flatnonzero(revolute):
        moved = probes.copy()
        moved[:, k] += _PROBE_ANGLE
        if keeps_tips(moved):
            free.append(int(k))
    flips = []
    for k in range(n - 2):
        if not revolute[k : k + 3].all():
            continue
        moved = probes.copy()
        moved[:, k] += np.pi
        moved[:, k + 1] *= -1.0
        moved[:, k + 2] += np.pi
        if keeps_tips(moved):
            flips.append(k)
    return ShapeSymmetries(
        tuple(flips), tuple(free), robot.lower.copy(), robot.upper.copy(), revolute
    )
