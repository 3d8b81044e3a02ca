"""Damped Newton (Levenberg–Marquardt) inverse kinematics of the IK joints, batched in numpy."""

from __future__ import annotations

import numpy as np

from .. import engine
from .._validation import check_count, check_positive
from ..errors import InputError
from ..kinematics import Robot
from .planar_ik import wrap_angle

#: Bounds on the work of one solve: iterations per start, and random starts.
MAX_ITERATIONS = 10_000
MAX_STARTS = 10_000

_NEXT = np.array([1, 2, 0])
#: iterations over which a row must cut its squared error by 10 % or be given up.
_STALL = 4
_AFTER = np.array([2, 0, 1])


class NewtonIK:
    """Solve ``r(q_F, q_K) = r_d`` for the IK joints q_K with the free joints q_F held, batched.

    Levenberg–Marquardt with the error-dependent damping of Sugihara (2011) and a per-row
    adaptive factor μ:

    .. math::

        \\Delta q_K = (J_K^\\top J_K + \\mu\\,(\\tfrac12\\|e\\|^2 + \\bar w)\\, I)^{-1} J_K^\\top e,
        \\qquad e = r_d - r(q)

    where J_K holds the task rows of the EE Jacobian's IK-joint columns. A step is kept only if it
    lowers ‖e‖ (μ shrinks), otherwise it is refused (μ grows); steps are capped at ``max_step``
    radians (or metres), limited joints are clipped into their limits after every step and
    unlimited revolute joints wrapped into [-π, π). A row has converged when ‖e‖ ≤ ``tolerance``.

    The chain is read off the Pinocchio model (:attr:`Robot.chain`). Because the free joints are
    fixed during the solve, the chain is first reduced, once per call, to m constant rigid
    segments between the IK joints; an iteration then composes only m joint motions, which is
    what makes a batched Newton solve of a GA population cheap.

    Starts: the given warm start of a row (if finite), else the best (lowest initial error) of
    ``starts`` seeded random starts; a row that fails is retried from the next-best seeded
    starts, at most ``restarts`` times. A row stops early once it has converged, or when it has
    stalled (its squared error fell by less than 10 % over the last four iterations). Bounded
    work, no exceptions.

    Args:
        robot: the arm (position task: rows of the EE's linear velocity only).
        ik_index: 0-based IK joints (m of them), each moving the EE.
        tolerance: EE position tolerance (metres).
        max_iterations: iterations per start.
        starts: seeded random starts ranked for cold rows (≥ 1).
        restarts: extra starts for rows that fail (at most ``starts``).
        seed: seed of the random starts.
        max_step: cap of ‖Δq_K‖ per iteration.
        bias: w̄ of the damping, in units of the arm's reach squared.

    Raises:
        InputError: the task has orientation rows, or an IK joint does not move the EE.
    """

    def __init__(
        self,
        robot: Robot,
        ik_index: np.ndarray,
        *,
        tolerance: float = 1e-10,
        max_iterations: int = 30,
        starts: int = 8,
        restarts: int = 7,
        seed: int = 0,
        max_step: float = 0.5,
        bias: float = 1e-6,
    ) -> None:
        if np.any(robot.task_rows > 2):
            raise InputError(
                f"Newton IK solves position tasks ('xy', 'xyz'); task {robot.task!r} has "
                "orientation rows"
            )
        chain = robot.chain
        self.robot = robot
        self.ik_index = np.asarray(ik_index, dtype=int)
        self.m = robot.m
        self.rows = robot.task_rows
        self.tolerance = check_positive(tolerance, "tolerance")
        self.max_iterations = check_count(
            max_iterations, "max_iterations", minimum=1, limit=MAX_ITERATIONS
        )
        starts = check_count(starts, "starts", minimum=1, limit=MAX_STARTS)
        self.restarts = min(check_count(restarts, "restarts"), starts)
        self.max_step = check_positive(max_step, "max_step")
        self._ee_parent = int(chain.tip_parent[-1])
        self._ee_offset = chain.tip_offset[-1]
        if np.any(self.ik_index > self._ee_parent):
            raise InputError(
                f"IK joints {(self.ik_index + 1).tolist()} include joints after the EE's parent "
                f"joint {self._ee_parent + 1}; they do not move the EE"
            )
        self._is_ik = np.zeros(robot.n, dtype=bool)
        self._is_ik[self.ik_index] = True
        self._revolute = chain.revolute
        self._axis = chain.axis
        self._skew = np.array([_skew(a) for a in chain.axis])
        self._skew2 = self._skew @ self._skew
        self.lower = robot.lower[self.ik_index]
        self.upper = robot.upper[self.ik_index]
        self._wraps = chain.revolute[self.ik_index] & ~np.isfinite(self.lower)
        # the same, contiguous and typed, for the compiled iterations
        self.ik_axes = np.ascontiguousarray(chain.axis[self.ik_index], dtype=float)
        self.ik_revolute = np.ascontiguousarray(chain.revolute[self.ik_index], dtype=np.bool_)
        self.rows_int = np.ascontiguousarray(self.rows, dtype=np.int64)
        self.wraps = np.ascontiguousarray(self._wraps, dtype=np.bool_)
        self.is_ik = np.ascontiguousarray(self._is_ik, dtype=np.bool_)
        self.ee_parent = self._ee_parent
        self.ee_offset = np.ascontiguousarray(self._ee_offset, dtype=float)
        reach = np.sum(np.linalg.norm(chain.placement_translation, axis=-1)) + np.linalg.norm(
            self._ee_offset
        )
        self.bias = float(bias) * max(reach, 1e-9) ** 2
        rng = np.random.default_rng(seed)
        low = np.where(np.isfinite(self.lower), self.lower, -np.pi)
        high = np.where(np.isfinite(self.upper), self.upper, np.pi)
        self.starts = rng.uniform(low, high, size=(int(starts), self.m))
        #: iterations of the last :meth:`solve` (summed over starts) and rows that needed restarts.
        self.last_iterations = 0
        self.last_restarted = 0

    def __repr__(self) -> str:
        return (
            f"NewtonIK(robot={self.robot.name!r}, ik_joints={(self.ik_index + 1).tolist()}, "
            f"tolerance={self.tolerance:g}, max_iterations={self.max_iterations}, "
            f"restarts={self.restarts})"
        )

    # ----------------------------------------------------------------- public
    def solve(
        self,
        genes: np.ndarray,
        free_index: np.ndarray,
        target: np.ndarray,
        start: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """IK-joint values for a batch of free-joint values and one (or one per row) target.

        Args:
            genes: (B, n − m) free-joint values (validated by the caller).
            free_index: 0-based free joints, in gene order.
            target: (m,) or (B, m).
            start: (B, m) IK-joint starts, NaN rows (or ``None``) start cold.

        Returns:
            ``(q_ik, ok)``: (B, m) the last iterate of every row and (B,) converged flags.
        """
        batch = genes.shape[0]
        target = np.broadcast_to(target, (batch, self.m))
        segments = self._segments(genes, free_index)
        cold = np.ones(batch, dtype=bool) if start is None else ~np.all(np.isfinite(start), -1)
        ranking = None
        q0 = np.empty((batch, self.m))
        if start is not None:
            q0[~cold] = np.clip(start[~cold], self.lower, self.upper)
        if cold.any():
            ranking = self._rank_starts(segments, target, np.flatnonzero(cold))
            q0[cold] = self.starts[ranking[cold, 0]]
        self.last_iterations = 0
        q, ok = self._iterate(segments, target, q0)
        failed = np.flatnonzero(~ok)
        self.last_restarted = failed.size
        for attempt in range(self.restarts):
            if failed.size == 0:
                break
            if ranking is None:
                ranking = np.zeros((batch, self.starts.shape[0]), dtype=int)
            unranked = failed[~cold[failed] & (attempt == 0)]
            if unranked.size:
                ranking[unranked] = self._rank_starts(segments, target, unranked)[unranked]
            # cold rows used ranking[:, 0] already; warm rows start the ranking at 0.
            column = np.where(cold[failed], attempt + 1, attempt)
            column = np.minimum(column, self.starts.shape[0] - 1)
            starts = self.starts[ranking[failed, column]]
            sub = [(r[failed], t[failed]) for r, t in segments[0]], segments[1][failed]
            q_sub, ok_sub = self._iterate(sub, target[failed], starts)
            q[failed], ok[failed] = q_sub, ok_sub
            failed = failed[~ok_sub]
        q = np.where(self._wraps, wrap_angle(q), q)
        return q, ok

    def task_position(self, genes, free_index, q_ik) -> np.ndarray:
        """EE task coordinates (B, m) for free-joint values and IK-joint values (for checks)."""
        segments = self._segments(genes, free_index)
        return self._evaluate(segments, q_ik)[0]

    # ----------------------------------------------------------------- internals
    def _segments(self, genes: np.ndarray, free_index: np.ndarray):
        """Constant rigid transforms between the IK joints and the EE point, given the genes:
        ``(pieces, point)``, and on the compiled engine also the kernels' packed form."""
        batch = genes.shape[0]
        if engine.compiled():
            packed = engine.dispatch.kernels().newton_segments(self, genes, free_index)
            rotations, positions, point = packed
            pieces = [
                (rotations[:, j].reshape(batch, 3, 3), positions[:, j]) for j in range(self.m)
            ]
            return pieces, point, packed
        q = np.zeros((batch, self.robot.n))
        q[:, free_index] = genes
        chain = self.robot.chain
        rotation = np.broadcast_to(np.eye(3), (batch, 3, 3))
        position = np.zeros((batch, 3))
        pieces = []
        for k in range(self._ee_parent + 1):
            position = position + rotation @ chain.placement_translation[k]
            rotation = rotation @ chain.placement_rotation[k]
            if self._is_ik[k]:
                pieces.append((rotation, position))
                rotation = np.broadcast_to(np.eye(3), (batch, 3, 3))
                position = np.zeros((batch, 3))
            elif self._revolute[k]:
                angle = q[:, k, None, None]
                rotation = (
                    rotation
                    + np.sin(angle) * (rotation @ self._skew[k])
                    + (1.0 - np.cos(angle)) * (rotation @ self._skew2[k])
                )
            else:
                position = position + (rotation @ self._axis[k]) * q[:, k, None]
        point = position + rotation @ self._ee_offset
        return pieces, point

    def _evaluate(self, segments, q_ik: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pieces, point = segments[:2]
        rotation, position = pieces[0]
        batch = q_ik.shape[0]
        axes = np.empty((batch, self.m, 3))
        origins = np.empty((batch, self.m, 3))
        for j, k in enumerate(self.ik_index):
            axis = rotation @ self._axis[k]
            axes[:, j] = axis
            origins[:, j] = position
            if self._revolute[k]:
                angle = q_ik[:, j, None, None]
                rotation = (
                    rotation
                    + np.sin(angle) * (rotation @ self._skew[k])
                    + (1.0 - np.cos(angle)) * (rotation @ self._skew2[k])
                )
            else:
                position = position + axis * q_ik[:, j, None]
            if j + 1 < self.m:
                next_rotation, next_position = pieces[j + 1]
                position = position + (rotation @ next_position[..., None])[..., 0]
                rotation = rotation @ next_rotation
        ee = position + (rotation @ point[..., None])[..., 0]
        lever = ee[:, None, :] - origins
        linear = (
            axes[..., _NEXT] * lever[..., _AFTER] - axes[..., _AFTER] * lever[..., _NEXT]
        )  # a × (x − o), (B, m, 3)
        linear = np.where(self._revolute[self.ik_index, None], linear, axes)
        return ee[:, self.rows], np.swapaxes(linear[..., self.rows], -1, -2)

    def _rank_starts(self, segments, target, rows: np.ndarray) -> np.ndarray:
        """Per row, the seeded starts ordered by their initial error (only ``rows`` filled)."""
        count = self.starts.shape[0]
        ranking = np.zeros((target.shape[0], count), dtype=int)
        if len(segments) == 3:  # packed: the compiled engine
            error = engine.dispatch.kernels().newton_start_errors(segments[2], target, rows, self)
            ranking[rows] = np.argsort(error, axis=-1, kind="stable")
            return ranking
        pieces, point = segments
        tiled = (
            [(np.repeat(r[rows], count, 0), np.repeat(t[rows], count, 0)) for r, t in pieces],
            np.repeat(point[rows], count, 0),
        )
        ee, _ = self._evaluate(tiled, np.tile(self.starts, (rows.size, 1)))
        error = np.sum((ee - np.repeat(target[rows], count, 0)) ** 2, axis=-1)
        ranking[rows] = np.argsort(error.reshape(rows.size, count), axis=-1, kind="stable")
        return ranking

    def _iterate(self, segments, target, q):
        """LM iterations from ``q``; rows stop when converged or stalled (< 10 % error
        reduction over ``_STALL`` iterations). Compiled per row on the compiled engine."""
        if engine.compiled():
            pieces, point = segments[:2]
            packed = segments[2] if len(segments) == 3 else None
            q, e2, iterations = engine.dispatch.kernels().newton_iterate(
                pieces, point, target, q, self, packed
            )
            self.last_iterations += int(iterations.max(initial=0))
            return q, e2 <= self.tolerance**2
        q = q.copy()
        ee, jacobian = self._evaluate(segments, q)
        error = target - ee
        e2 = np.einsum("bi,bi->b", error, error)
        mu = np.ones(q.shape[0])
        tol2 = self.tolerance**2
        eye = np.eye(self.m)
        live = e2 > tol2
        checkpoint = e2.copy()
        for iteration in range(1, self.max_iterations + 1):
            if not live.any():
                break
            self.last_iterations += 1
            jt = np.swapaxes(jacobian, -1, -2)
            damping = mu * (0.5 * e2 + self.bias)
            system = jt @ jacobian + damping[:, None, None] * eye
            step = np.linalg.solve(system, jt @ error[..., None])[..., 0]
            norm = np.sqrt(np.einsum("bi,bi->b", step, step))
            step *= np.minimum(1.0, self.max_step / np.maximum(norm, 1e-300))[:, None]
            candidate = q + step
            if self._wraps.any():
                candidate = np.where(self._wraps, wrap_angle(candidate), candidate)
            candidate = np.clip(candidate, self.lower, self.upper)
            ee_c, jacobian_c = self._evaluate(segments, candidate)
            error_c = target - ee_c
            e2_c = np.einsum("bi,bi->b", error_c, error_c)
            accept = live & (e2_c < e2)
            q[accept] = candidate[accept]
            jacobian[accept] = jacobian_c[accept]
            error[accept] = error_c[accept]
            e2[accept] = e2_c[accept]
            mu = np.where(accept, np.maximum(mu * 0.3, 1e-3), np.minimum(mu * 10.0, 1e8))
            live &= e2 > tol2
            if iteration % _STALL == 0:
                live &= e2 < 0.9 * checkpoint
                checkpoint = e2.copy()
        return q, e2 <= tol2


def _skew(axis: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
