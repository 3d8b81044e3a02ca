"""Redundancy parametrization: the free joints are genes, the IK joints put the EE on the target."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .. import engine
from .._validation import as_float_array, check_finite, check_links, check_positive
from ..errors import InputError
from ..kinematics import Robot
from ..nullspace import rank_tolerance, singular_values, velocity_scale
from .newton_ik import NewtonIK
from .planar_ik import planar_jacobians_from_tips, wrap_angle

#: Branch choices: +1 / -1 pick the sign of the last joint of a closed-form planar pair;
#: ``"best"`` lets the caller (the GA) try both and keep the fitter one.
BRANCHES = (1, -1, "best")


class Parametrization:
    """Genes → configurations: the n − m free joints are set, the m IK joints are solved.

    .. math::

        q = \\Phi(g, r_d):\\quad q_F = g,\\quad q_K \\ \\text{such that}\\ r(q) = r_d

    (docs/theory.md §5). Two solvers, chosen at construction:

    - ``"closed_form"``: planar arms (every joint about world z, links along x at q = 0) with the
      task ``"xy"`` and the last two joints as IK joints — the closed-form two-link IK of
      :func:`~avoidman.optimize.planar_ik.planar_ik`, with the elbow branch as a parameter.
    - ``"newton"``: any other arm with a position task — damped Newton (Levenberg–Marquardt) on the
      IK joints, batched, warm-started (see :class:`~avoidman.optimize.newton_ik.NewtonIK`).

    Default IK joints: the last two for closed-form planar arms; otherwise joints taken greedily
    from the base, each kept if it raises the generic rank of the IK sub-Jacobian (checked at a few
    seeded random configurations) — for the PA10 position task this gives S1, S2, E1 (the shoulder
    roll S3 adds nothing to S1, S2 because the three shoulder axes meet in one point).

    A solution is ``ok`` when the EE is within ``tolerance`` of the target and every joint is within
    its limits. Where not ok, the IK joints of ``q`` are NaN (never an exception).

    The parametrization remembers the last solution of every row (``last_q``): a later
    :meth:`decode` of the same batch size without ``warm_start`` starts Newton from it ("per slot").
    Call :meth:`reset` to forget it. The closed form needs no start.

    Args:
        robot: the arm.
        free_joints: 1-based joint numbers of the genes (n − m of them), in gene order. Default:
            the complement of ``ik_joints``.
        ik_joints: 1-based joint numbers solved by IK (m of them). Default: see above.
        branch: ``+1`` (last joint ≥ 0), ``-1`` or ``"best"`` (closed form only; ``"best"`` makes
            :attr:`branches` ``(1, -1)`` and :meth:`decode` then needs an explicit ``branch``).
        method: ``"closed_form"``, ``"newton"`` or ``None`` (closed form where it applies).
        tolerance: EE position tolerance of a solution, metres.
        max_iterations: Newton iterations per start.
        starts: seeded random Newton starts; a row without a warm start begins from the one
            with the lowest initial error.
        restarts: further Newton starts (the next-best seeded ones) for rows that fail.
        rank_samples: random configurations at which the IK sub-Jacobian rank is checked.
        seed: seed of those samples and of the restart starts.

    Raises:
        InputError: joint numbers out of range, overlapping, of the wrong count; an IK
            sub-Jacobian that is rank-deficient at most sampled configurations (e.g. PA10 S1, S2,
            S3); a closed form asked for where it does not apply; Newton on a task with
            orientation rows; an unknown branch.
    """

    def __init__(
        self,
        robot: Robot,
        free_joints: Sequence[int] | None = None,
        ik_joints: Sequence[int] | None = None,
        branch: int | str = 1,
        *,
        method: str | None = None,
        tolerance: float = 1e-10,
        max_iterations: int = 30,
        starts: int = 8,
        restarts: int = 7,
        rank_samples: int = 16,
        seed: int = 0,
    ) -> None:
        if not isinstance(robot, Robot):
            raise InputError(f"robot must be an avoidman Robot, got {type(robot).__name__}")
        if branch not in BRANCHES or isinstance(branch, bool):
            raise InputError(f"branch must be +1, -1 or 'best', got {branch!r}")
        if method not in (None, "closed_form", "newton"):
            raise InputError(f"method must be 'closed_form', 'newton' or None, got {method!r}")
        self.robot = robot
        n = robot.n
        self.tolerance = check_positive(tolerance, "tolerance")
        lengths = robot.planar_lengths
        closed_form_possible = lengths is not None and robot.task == "xy"

        free, ik = _joint_sets(robot, free_joints, ik_joints)
        if ik is None and free is not None:
            ik = tuple(j for j in range(1, n + 1) if j not in free)
        elif ik is None:
            ik = (
                (n - 1, n) if closed_form_possible else _greedy_ik_joints(robot, rank_samples, seed)
            )
        if free is None:
            free = tuple(j for j in range(1, n + 1) if j not in ik)
        self.free_joints: tuple[int, ...] = tuple(free)
        self.ik_joints: tuple[int, ...] = tuple(ik)
        self.free_index = np.array(self.free_joints, dtype=int) - 1
        self.ik_index = np.array(self.ik_joints, dtype=int) - 1

        pair_is_last = self.ik_joints == (n - 1, n)
        if method is None:
            method = "closed_form" if closed_form_possible and pair_is_last else "newton"
        if method == "closed_form" and not (closed_form_possible and pair_is_last):
            raise InputError(
                "the closed form needs a planar arm with task 'xy' and IK joints "
                f"({n - 1}, {n}); got task {robot.task!r}, IK joints {self.ik_joints}, "
                f"planar={lengths is not None}"
            )
        self.method = method
        if method == "newton" and branch == "best":
            raise InputError("branch='best' applies to the closed form only; Newton has no branch")
        self.branch = branch
        self._lengths = lengths
        self._base = robot.chain.placement_translation[0].copy()
        self._planar_closed_form = method == "closed_form"

        self.gene_lower = robot.lower[self.free_index].copy()
        self.gene_upper = robot.upper[self.free_index].copy()
        #: genes that wrap around (unlimited revolute joints); the others are clipped.
        self.gene_wraps = robot.chain.revolute[self.free_index] & ~np.isfinite(self.gene_lower)
        self._draw_lower = np.where(np.isfinite(self.gene_lower), self.gene_lower, -np.pi)
        self._draw_upper = np.where(np.isfinite(self.gene_upper), self.gene_upper, np.pi)
        self._limited = bool(np.any(np.isfinite(robot.lower) | np.isfinite(robot.upper)))

        if method == "newton":
            self._check_rank(rank_samples, seed)
            self.solver: NewtonIK | None = NewtonIK(
                robot,
                self.ik_index,
                tolerance=self.tolerance,
                max_iterations=max_iterations,
                starts=starts,
                restarts=restarts,
                seed=seed,
            )
        else:
            self.solver = None
        self.last_q: np.ndarray | None = None
        self.last_ok: np.ndarray | None = None

    # ----------------------------------------------------------------- properties
    @property
    def n_genes(self) -> int:
        """Gene count, n − m."""
        return len(self.free_joints)

    @property
    def branches(self) -> tuple:
        """Branches a caller should try: ``(b,)`` for a fixed branch, ``(1, -1)`` for ``"best"``,
        ``(None,)`` for Newton (no branch)."""
        if self.method == "newton":
            return (None,)
        return (1, -1) if self.branch == "best" else (self.branch,)

    def __repr__(self) -> str:
        return (
            f"Parametrization(robot={self.robot.name!r}, free_joints={self.free_joints}, "
            f"ik_joints={self.ik_joints}, method={self.method!r}, branch={self.branch!r})"
        )

    def reset(self) -> None:
        """Forget the remembered solutions (the next Newton decode starts cold)."""
        self.last_q = None
        self.last_ok = None

    # ----------------------------------------------------------------- genes
    def random_genes(self, count: int, rng: np.random.Generator) -> np.ndarray:
        """Genes drawn uniformly within the free joints' limits ([-π, π) where unlimited)."""
        return rng.uniform(self._draw_lower, self._draw_upper, size=(int(count), self.n_genes))

    def normalize_genes(self, genes: np.ndarray) -> np.ndarray:
        """Genes wrapped into [-π, π) for unlimited revolute joints, clipped into limits otherwise."""
        outside = self.gene_wraps & ((genes < -np.pi) | (genes >= np.pi))
        wrapped = np.where(outside, wrap_angle(genes), genes)  # in-range genes stay bit-exact
        return np.clip(wrapped, self.gene_lower, self.gene_upper)

    def genes_of(self, q) -> np.ndarray:
        """The genes of configurations q (..., n): their free-joint values."""
        q = self.robot.check_q(q)
        return q[..., self.free_index].copy()

    # ----------------------------------------------------------------- kinematics
    def kinematics(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tips and task Jacobians of decoded (finite) configurations, as
        :meth:`Robot.kinematics`; in closed form for closed-form planar arms.

        .. math::

            p_k = \\sum_{j \\le k} l_j e^{\\mathrm i \\theta_j},\\qquad
            J_i[:, k] = \\hat z \\times (p_i - p_{k-1}) = (-(y_i - y_{k-1}),\\ x_i - x_{k-1}),
            \\quad k \\le i

        Args:
            q: (B, n) finite configurations (trusted: the GA's inner loop).

        Returns:
            ``(tips, J)``: (B, n + 1, 3) and (B, n, m, n).
        """
        if not self._planar_closed_form:
            return engine.kinematics(self.robot, q)
        steps = self._lengths * np.exp(1j * np.cumsum(q, axis=-1))
        return self._planar_kinematics(np.cumsum(steps, axis=-1))

    def _planar_kinematics(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tips and Jacobians from the link tips p_1..p_n as complex numbers (B, n), base at 0."""
        batch, n = points.shape
        chain = np.zeros((batch, n + 1, 2))
        chain[:, 1:, 0], chain[:, 1:, 1] = points.real, points.imag
        jacobians = planar_jacobians_from_tips(chain)
        tips = np.empty((batch, n + 1, 3))
        tips[..., :2] = chain + self._base[:2]
        tips[..., 2] = self._base[2]
        return tips, jacobians

    def _planar_solve(self, genes: np.ndarray, target: np.ndarray, branch: int):
        """Closed-form decode: q (B, n), ok (B,), link tips p_1..p_n (B, n) complex.

        The two-link IK of :func:`~avoidman.optimize.planar_ik.two_link_ik` in complex form: with
        ``d = target − start``, ``cos q_b = (|d|² − l_a² − l_b²) / (2 l_a l_b)`` and
        ``w = l_a + l_b e^{i q_b}`` (so ``|w| = |d|``), the elbow is ``start + l_a d w̄ / |d|²``.
        """
        if engine.compiled():
            q, ok, tips, jacobians = engine.dispatch.kernels().planar_decode(
                genes, target, self._lengths, self._base, branch
            )
            return q, ok, (tips, jacobians)
        lengths = self._lengths
        l_a, l_b = lengths[-2], lengths[-1]
        batch, free = genes.shape
        theta = np.cumsum(genes, axis=-1)
        points = np.empty((batch, free + 2), dtype=complex)
        np.cumsum(lengths[:-2] * np.exp(1j * theta), axis=-1, out=points[:, :free])
        start, phi = points[:, free - 1], theta[:, -1]
        local = target - self._base[:2]
        goal = local[..., 0] + 1j * local[..., 1]
        d = goal - start
        distance2 = d.real * d.real + d.imag * d.imag
        cos_b = (distance2 - l_a * l_a - l_b * l_b) / (2.0 * l_a * l_b)
        ok = np.abs(cos_b) <= 1.0
        cos_b = np.clip(cos_b, -1.0, 1.0)
        sin_b = branch * np.sqrt(1.0 - cos_b * cos_b)
        w_conj = (l_a + l_b * cos_b) - 1j * (l_b * sin_b)
        with np.errstate(divide="ignore", invalid="ignore"):
            direction = np.where(
                distance2 > 0, d * w_conj / distance2, 1.0
            )  # two_link_ik: atan2(0, 0) = 0
        points[:, free] = start + l_a * direction
        points[:, free + 1] = goal
        q = np.empty((batch, free + 2))
        q[:, :free] = genes
        q[:, free] = wrap_angle(np.arctan2(direction.imag, direction.real) - phi)
        q[:, free + 1] = wrap_angle(np.arctan2(sin_b, cos_b))
        return q, ok, points

    # ----------------------------------------------------------------- decoding
    def decode(
        self, genes, target, warm_start=None, branch: int | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Configurations with these free-joint values and the EE on ``target``.

        Args:
            genes: (B, n − m) or (n − m,) free-joint values, in the order of ``free_joints``.
            target: (m,) task coordinates of the EE (``robot.task_position``), or (B, m) — one
                per row.
            warm_start: (B, n) or (n,) configurations whose IK-joint values start Newton (rows
                with NaN start cold). Default: the remembered solution of each row when the batch
                size matches, else a cold start. Ignored by the closed form.
            branch: override of the closed-form branch (``+1`` / ``-1``); required when the
                parametrization was built with ``branch="best"``.

        Returns:
            ``(q, ok)``: (B, n) configurations (IK joints NaN where not ok) and (B,) bool; for
            one gene vector (n,) and a scalar bool.

        Raises:
            InputError: genes of the wrong width or not finite, a target of the wrong dimension or
                not finite, a warm start of the wrong shape, ``branch="best"`` without an explicit
                branch.
        """
        genes = as_float_array(genes, "genes")
        single = genes.ndim == 1
        if genes.ndim not in (1, 2) or genes.shape[-1] != self.n_genes:
            raise InputError(
                f"genes must have shape ({self.n_genes},) or (B, {self.n_genes}) for free joints "
                f"{self.free_joints}, got shape {genes.shape}"
            )
        check_finite(genes, "genes")
        genes = np.atleast_2d(genes)
        batch = genes.shape[0]
        target = self._check_target(target, batch)
        if warm_start is not None:
            warm_start = as_float_array(warm_start, "warm_start")
            n = self.robot.n
            if warm_start.shape == (n,):
                warm_start = np.broadcast_to(warm_start, (batch, n))
            if warm_start.shape != (batch, n):
                raise InputError(
                    f"warm_start must have shape ({n},) or ({batch}, {n}), got {warm_start.shape}"
                )
        q, ok = self.decode_trusted(genes, target, warm_start, branch)
        if single:
            return q[0], bool(ok[0])
        return q, ok

    def decode_trusted(
        self, genes: np.ndarray, target: np.ndarray, warm_start=None, branch=None
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`decode` without the boundary checks, for validated (B, ·) arrays."""
        q, ok, _ = self._solve(genes, target, warm_start, branch)
        return q, ok

    def decode_kinematics(
        self, genes: np.ndarray, target: np.ndarray, warm_start=None, branch=None
    ):
        """:meth:`decode_trusted` plus the tips and Jacobians of the feasible rows (the GA).

        Returns:
            ``(q, ok, tips, J)``: (B, n), (B,), (k, n + 1, 3), (k, n, m, n) for the k ok rows.
        """
        q, ok, points = self._solve(genes, target, warm_start, branch)
        if points is None:
            tips, jacobians = engine.kinematics(self.robot, q[ok])
        elif isinstance(points, tuple):  # the compiled decoding gave them for every row
            tips, jacobians = points[0][ok], points[1][ok]
        else:
            tips, jacobians = self._planar_kinematics(points[ok])
        return q, ok, tips, jacobians

    def _check_target(self, target, batch: int) -> np.ndarray:
        m = self.robot.m
        target = as_float_array(target, "target")
        if not (target.shape == (m,) or target.shape == (batch, m)):
            raise InputError(
                f"target must have shape ({m},) (task {self.robot.task!r}) or ({batch}, {m}), "
                f"got shape {target.shape}"
            )
        return check_finite(target, "target")

    def _solve(self, genes, target, warm_start, branch):
        points = None
        if self.method == "closed_form":
            if branch is None:
                if self.branch == "best":
                    raise InputError(
                        "this parametrization has branch='best': pass branch=+1 or -1 to decode "
                        "(OneStepGA tries both and keeps the fitter)"
                    )
                branch = self.branch
            if branch not in (1, -1):
                raise InputError(f"branch must be +1 or -1, got {branch!r}")
            q, ok, points = self._planar_solve(genes, target, branch)
            if self._limited:
                q, ok = self._enforce_limits(q, ok)
        else:
            q = np.empty((genes.shape[0], self.robot.n))
            q[:, self.free_index] = genes
            start = self._warm_start(warm_start, genes.shape[0])
            q_ik, ok = self.solver.solve(genes, self.free_index, target, start)
            q[:, self.ik_index] = q_ik
            if self._limited:
                ok &= self._within_limits(q)
        if not ok.all():
            if points is None:
                q[np.ix_(~ok, self.ik_index)] = np.nan
            else:
                q[~ok, -2:] = np.nan
        if self.method == "newton":
            self.last_q, self.last_ok = q.copy(), ok.copy()
        return q, ok, points

    def _warm_start(self, warm_start, batch: int) -> np.ndarray | None:
        if warm_start is None:
            if self.last_q is not None and self.last_q.shape[0] == batch:
                return self.last_q[:, self.ik_index]
            return None
        return warm_start[:, self.ik_index]

    def _within_limits(self, q: np.ndarray) -> np.ndarray:
        lower, upper = self.robot.lower, self.robot.upper
        with np.errstate(invalid="ignore"):
            return np.all((q >= lower) & (q <= upper), axis=-1)

    def _enforce_limits(self, q: np.ndarray, ok: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Closed-form angles moved by ±2π into the limits where that helps; ok only if inside."""
        lower, upper = self.robot.lower[-2:], self.robot.upper[-2:]
        if np.any(np.isfinite(lower) | np.isfinite(upper)):
            pair = q[:, -2:].copy()
            for shift in (2.0 * np.pi, -2.0 * np.pi):
                moved = pair + shift
                outside = (pair < lower) | (pair > upper)
                pair = np.where(outside & (moved >= lower) & (moved <= upper), moved, pair)
            q[:, -2:] = pair
        return q, ok & self._within_limits(q)

    # ----------------------------------------------------------------- checks
    def _check_rank(self, samples: int, seed: int) -> None:
        rank, total = _sub_jacobian_rank(self.robot, self.ik_index, samples, seed)
        deficient = np.count_nonzero(rank < self.robot.m)
        if deficient * 2 >= total:
            names = [self.robot.joint_names[k] for k in self.ik_index]
            raise InputError(
                f"IK joints {self.ik_joints} ({', '.join(names)}) cannot solve the "
                f"{self.robot.task!r} task: their sub-Jacobian has rank {int(np.median(rank))} < "
                f"m = {self.robot.m} at {deficient} of {total} random configurations; choose "
                "joints whose axes move the EE independently (default: leave ik_joints=None)"
            )


def _joint_sets(robot: Robot, free_joints, ik_joints):
    n, m = robot.n, robot.m
    free = ik = None
    if free_joints is not None:
        free = tuple(check_links(list(free_joints), n, "free joint"))
        if len(free) != n - m or len(set(free)) != len(free):
            raise InputError(
                f"free_joints must be {n - m} distinct joint numbers (n − m), got {list(free)}"
            )
    if ik_joints is not None:
        ik = tuple(check_links(list(ik_joints), n, "IK joint"))
        if len(ik) != m or len(set(ik)) != len(ik):
            raise InputError(f"ik_joints must be {m} distinct joint numbers (m), got {list(ik)}")
        ik = tuple(sorted(ik))
    if free is not None and ik is not None and set(free) & set(ik):
        raise InputError(f"free_joints {list(free)} and ik_joints {list(ik)} overlap")
    return free, ik


def _sub_jacobian_rank(robot: Robot, columns: np.ndarray, samples: int, seed: int):
    q = robot.random_configurations(max(int(samples), 1), seed=seed)
    _, jacobians = robot.kinematics(q)
    ee = jacobians[:, -1]
    sub = ee[:, :, columns]
    tolerance = rank_tolerance(velocity_scale(jacobians), (robot.m, robot.n))
    sigma = singular_values(sub)
    return np.sum(sigma > tolerance[:, None], axis=-1), q.shape[0]


def _greedy_ik_joints(robot: Robot, samples: int, seed: int) -> tuple[int, ...]:
    chosen: list[int] = []
    for k in range(robot.n):
        trial = np.array([*chosen, k])
        rank, _ = _sub_jacobian_rank(robot, trial, samples, seed)
        if np.median(rank) > len(chosen):
            chosen.append(k)
        if len(chosen) == robot.m:
            return tuple(j + 1 for j in chosen)
    raise InputError(
        f"{robot.name}: no {robot.m} joints make the {robot.task!r} IK sub-Jacobian full rank"
    )
