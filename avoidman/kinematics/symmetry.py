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
controllers, DESIGN §6) needs that copy: the GA may offer any of them with the same fitness,
and a weighted sum of two copies is a joint vector that is neither.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

#: Joint rotation (rad) and configurations used to test a candidate symmetry.
_PROBE_ANGLE = 0.7
_PROBES = 6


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

    def nearest(self, shape: np.ndarray, q: np.ndarray) -> np.ndarray:
        """The joint vector of ``shape``'s shape nearest ``q`` (Euclidean, in joint space).

        Every combination of flips is tried; each joint then takes the 2π-shift nearest q_k
        within its limits, free joints take q_k itself. Copies that cannot be placed within
        the limits are skipped; ``shape`` itself (with free joints set to q) always qualifies
        when it is within its limits.

        Args:
            shape: (n,) a configuration of the shape.
            q: (n,) the reference configuration (within its limits).

        Returns:
            (n,) the nearest copy.
        """
        shape = np.asarray(shape, dtype=float)
        q = np.asarray(q, dtype=float)
        best, best_distance = shape, np.inf
        for subset in itertools.product((False, True), repeat=len(self.flips)):
            copy = shape.copy()
            for k, use in zip(self.flips, subset, strict=True):
                if use:
                    copy[k] += np.pi
                    copy[k + 1] = -copy[k + 1]
                    copy[k + 2] += np.pi
            copy = self._wrap_towards(copy, q)
            if copy is None:
                continue
            copy[list(self.free)] = q[list(self.free)]
            distance = float(np.linalg.norm(copy - q))
            if distance < best_distance:
                best, best_distance = copy, distance
        return best

    def _wrap_towards(self, copy: np.ndarray, q: np.ndarray) -> np.ndarray | None:
        """Each revolute joint shifted by a multiple of 2π to lie within its limits, nearest q."""
        out = copy.copy()
        for k in np.flatnonzero(self.revolute):
            turns = np.round((q[k] - copy[k]) / (2.0 * np.pi)) + np.array([0.0, -1.0, 1.0])
            values = copy[k] + 2.0 * np.pi * turns
            inside = values[(values >= self.lower[k] - 1e-12) & (values <= self.upper[k] + 1e-12)]
            if inside.size == 0:
                return None
            out[k] = inside[np.argmin(np.abs(inside - q[k]))]
        inside = np.all((out >= self.lower - 1e-12) & (out <= self.upper + 1e-12))
        return out if inside else None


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
