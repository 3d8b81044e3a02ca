"""QP differential IK with velocity-damper distance constraints (Faverjon and Tournassoud 1987)."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from .._validation import check_nonnegative, check_positive
from ..errors import InputError
from .base import Command, Controller
from .contacts import arm_contacts, object_approach
from .law import resolve_task, shape_error
from .limits import joint_rate_bounds
from .registry import register_controller

#: Stand-in (rad/s) for a joint without a velocity or position bound, for the QP solver.
UNBOUNDED = 1e3


@register_controller
class QPDamper(Controller):
    r"""QP differential IK with velocity dampers on every link segment (docs/theory.md §11).

    Every period it solves, over the joint velocity :math:`\dot q`, a slack e of the EE task and
    one slack :math:`\sigma_i \ge 0` per damper,

    .. math::

        \min_{\dot q, e, \sigma}\ \tfrac{\mu}{2} \|\dot q\|^2
            + \tfrac{w_p}{2} \|\dot q - k_p^{\text{post}} (q_0 - q)\|^2
            + \tfrac{w_e}{2} \|e\|^2 + \tfrac{w_s}{2} \|\sigma\|^2

    .. math::

        \text{s.t.}\quad J_n \dot q + e = \dot x, \qquad
            n_i^\top J_i(s_i^*)\, \dot q + \sigma_i
            \ \ge\ -\xi\, \frac{d_i - d_s}{d_{\text{in}} - d_s} + n_i^\top v_{o,i}
            \quad \text{for every link and visible object with } d_i < d_{\text{in}},
        \qquad \underline{\dot q} \le \dot q \le \overline{\dot q},

    with :math:`\dot x = \dot r_d + K_p (r_d - r)` the EE task, :math:`d_i`, :math:`n_i`,
    :math:`s_i^*` the exact distance, normal and nearest point of link i to the object
    (docs/theory.md §10; the tool at the EE is left to the EE task), so
    :math:`\dot d_i = n_i^\top (J_i(s_i^*) \dot q - v_{o,i})` (Faverjon and Tournassoud 1987;
    Kanoun et al. 2011), :math:`v_{o,i}` the velocity of the object's nearest point as the camera
    sees it (zero for a standing object; :func:`~avoidman.control.contacts.object_approach`), so
    that an object moving towards a link counts in the damper as the link's own approach, and the joint bounds those of the position and velocity limits over one period,
    :math:`\max(-\dot q_{\max}, (q_{\min} - q)/\Delta t) \le \dot q \le
    \min(\dot q_{\max}, (q_{\max} - q)/\Delta t)` (pink's and mink's configuration limits). The
    damper lets a link approach an object at most at speed ξ, slowing linearly to zero at the
    safety distance :math:`d_s` (and pushing it out below). The EE task is an equality whose
    slack costs :math:`w_e \gg w_s`, so that it keeps the first priority as in the other
    controllers (Kanoun et al.'s hierarchy, by weights): the slacks are zero whenever the task,
    the dampers and the limits can all hold, and a damper yields before the task does. Measured
    on ``planar_steps`` with the task as a cost :math:`\tfrac12\|J_n \dot q - \dot x\|^2` instead
    (mink's and pink's form) and hard dampers: the dampers on the link points next to the tool,
    which the EE task carries towards the surface, took it over and the EE lagged 1–26 mm behind
    the path at 17 of 18 grid points of ``scripts/tune_baselines.py``. The posture term
    (weight :math:`w_p`) pulls the arm towards its start shape :math:`q_0` inside the null space
    of the task, pink's and mink's usual low-weight posture task. With the task met,
    :math:`\dot q^* = J_n^+ \dot x + v` with v in the null space of :math:`J_n`; the controller
    returns v, and the loop applies :math:`J_n^+ \dot x(\tau) + L_n(\tau) v` over the period,
    so that the EE follows the path within it as under the other controllers (held over the
    period, :math:`\dot q^*` let the EE drift up to 1.3 mm on ``planar_steps``).

    The posture velocity is the QP's *reference* :math:`\dot q_r`, pluggable
    (:meth:`reference_velocity`, :meth:`solve`): :class:`~avoidman.control.preview_qp.PreviewQP`
    puts the preview law there. A period with no damper switched on whose unconstrained optimum
    lies within the joint bounds takes the closed form (:meth:`solve`) instead of the solver.
    The QP is solved by ProxQP (proxsuite) through qpsolvers. Defaults tuned on
    ``planar_steps`` only (``scripts/tune_baselines.py``: :math:`d_{\text{in}}` = 0.3 m,
    ξ = 0.1 m/s, no posture task; :math:`d_s`, μ, the slack weights and the tool length are not
    tuned).

    Args:
        influence_distance: :math:`d_{\text{in}}` (m), where a damper is switched on.
        safety_distance: :math:`d_s` (m), below :math:`d_{\text{in}}`.
        xi: ξ (m/s), the largest approach speed allowed.
        damping: μ of the joint-velocity regularization (may be 0 with a posture task).
        task_weight: :math:`w_e`, the cost of the EE task's slack.
        posture_weight: :math:`w_p` (0: no posture task).
        posture_gain: :math:`k_p^{\text{post}}` (1/s).
        slack_weight: :math:`w_s`, the cost of a damper's slack.
        solver: a qpsolvers solver name (default ``"proxqp"``).
        tool_length: the last part (m) of link n before the EE point, the tool, which gets no
            damper (the EE task holds it close to the surface by design; docs/theory.md §11).

    Raises:
        InputError: a gain out of range, or ``safety_distance >= influence_distance``.
    """

    name = "qp"
    hint_keys: ClassVar[dict[str, str]] = {}

    def __init__(
        self,
        influence_distance: float = 0.3,
        safety_distance: float = 0.02,
        xi: float = 0.1,
        damping: float = 1e-4,
        posture_weight: float = 0.0,
        posture_gain: float = 0.5,
        task_weight: float = 1e6,
        slack_weight: float = 1e3,
        solver: str = "proxqp",
        tool_length: float = 0.1,
    ) -> None:
        self.influence_distance = check_positive(influence_distance, "influence_distance", "m")
        self.safety_distance = check_nonnegative(safety_distance, "safety_distance", "m")
        if self.safety_distance >= self.influence_distance:
            raise InputError(
                f"must be below influence_distance = {self.influence_distance:g}, got "
                f"{safety_distance!r}",
                name="safety_distance",
            )
        self.xi = check_positive(xi, "xi", "m/s")
        self.damping = check_nonnegative(damping, "damping")
        self.posture_weight = check_nonnegative(posture_weight, "posture_weight")
        if self.damping + self.posture_weight == 0.0:
            raise InputError(
                "damping and posture_weight are both 0: the QP's cost would not be strictly "
                "convex in the joint velocity",
                name="damping",
            )
        self.posture_gain = check_nonnegative(posture_gain, "posture_gain", "1/s")
        self.task_weight = check_positive(task_weight, "task_weight")
        self.slack_weight = check_positive(slack_weight, "slack_weight")
        self.tool_length = check_nonnegative(tool_length, "tool_length", "m")
        import qpsolvers

        if solver not in qpsolvers.available_solvers:
            raise InputError(
                f"QP solver {solver!r} is not installed; installed: "
                f"{', '.join(qpsolvers.available_solvers)}",
                name="solver",
            )
        self.solver = solver
        # ProxQP's default tolerance (1e-5) shows in the dampers; 1e-9 costs a few iterations
        self._options = {"eps_abs": 1e-9, "eps_rel": 0.0} if solver == "proxqp" else {}

    def __repr__(self) -> str:
        return (
            f"QPDamper(influence_distance={self.influence_distance:g}, "
            f"safety_distance={self.safety_distance:g}, xi={self.xi:g}, "
            f"posture_weight={self.posture_weight:g})"
        )

    def damper_bound(self, distance: np.ndarray) -> np.ndarray:
        r"""The smallest allowed :math:`\dot d`: :math:`-\xi (d - d_s)/(d_{\text{in}} - d_s)`."""
        span = self.influence_distance - self.safety_distance
        return -self.xi * (np.asarray(distance) - self.safety_distance) / span

    def reference_velocity(self, t, q, window, state) -> np.ndarray | None:
        r"""The joint velocity the cost pulls :math:`\dot q` towards, with weight :math:`w_p`.

        The posture task :math:`k_p^{\text{post}} (q_0 - q)` (``None`` without one). A
        controller built on this QP plugs in its own reference here (docs/theory.md §12).
        """
        if self.posture_weight == 0.0:
            return None
        return self.posture_gain * shape_error(self.context.robot, self.context.q0, q)

    def command(self, t, q, window, state=None) -> Command:
        state = self.state_at(t, q, window, state)
        reference = self.reference_velocity(t, q, window, state)
        return self.solve(state, window.scene, reference, window.velocities)

    def solve(self, state, scene, reference: np.ndarray | None = None, velocities=None) -> Command:
        r"""The QP of the period (class docstring) with :math:`w_p \|\dot q - \dot q_r\|^2`.

        Args:
            state: the loop's state (q, tips, Jacobians, the EE task).
            scene: the visible scene (``window.scene``; ``None``: no object).
            reference: :math:`\dot q_r`, (n,), or ``None`` (no reference term).
            velocities: the twists of the scene's objects (``window.velocities``), or ``None``
                (every object standing).

        Returns:
            The command: v = :math:`\dot q^* - J_n^+ \dot x` (the null-space part while the
            task holds), ``info`` with the number of dampers, the slacks and whether the QP was
            solved or the closed form (``fast``) applied.

        When no damper is switched on, the QP without its inequalities has the closed form
        :math:`\dot q^* = \bar r + J_n^\top (J_n J_n^\top + \tfrac{c}{w_e} I)^{-1}
        (\dot x - J_n \bar r)` with :math:`c = \mu + w_p`,
        :math:`\bar r = w_p \dot q_r / c` (the stationary point of
        :math:`\tfrac{c}{2}\|\dot q - \bar r\|^2 + \tfrac{w_e}{2}\|\dot x - J_n \dot q\|^2`);
        when it lies within the joint bounds it is the QP's solution, and no solver runs.
        """
        robot = self.context.robot
        q = state.q
        n, m = robot.n, robot.m
        ee = state.ee_jacobian
        low, high = joint_rate_bounds(
            q, robot.lower, robot.upper, robot.velocity_limit, self.context.dt
        )
        low, high = np.maximum(low, -UNBOUNDED), np.minimum(high, UNBOUNDED)
        contacts = None
        if scene is not None and scene.objects:
            contacts = arm_contacts(
                robot,
                scene,
                state,
                per_object=True,
                reach=self.influence_distance,
                tool_length=self.tool_length,
            )
        k = 0 if contacts is None else len(contacts)
        weight = self.posture_weight if reference is not None else 0.0
        target = np.zeros(n) if reference is None else weight * np.asarray(reference, float)
        qdot = None
        if k == 0:
            qdot = self.unconstrained(ee, state.task_velocity, target, self.damping + weight)
            if np.any(qdot < low) or np.any(qdot > high):
                qdot = None
        info = {"dampers": k, "qp_failed": False, "fast": qdot is not None}
        if qdot is None:
            approach = None if contacts is None else object_approach(contacts, velocities)
            x = self._solve_qp(
                ee, state.task_velocity, target, weight, contacts, low, high, approach
            )
            if x is None:  # no solution found: the EE task alone (the loop's law)
                info["qp_failed"] = True
                return Command(None, info=info)
            qdot = x[:n]
            if k:
                info["max_slack"] = float(np.max(x[n + m :]))
        info["task_slack"] = float(np.linalg.norm(state.task_velocity - ee @ qdot))
        if k:
            info["nearest_link"] = int(contacts.link[int(np.argmin(contacts.distance))])
            info["nearest_distance"] = float(np.min(contacts.distance))
        # q̇* = J_n^+ x + v with v in the null space of J_n (the task holds): the loop applies
        # J_n^+ x(τ) + L_n(τ) v over the period, so the EE follows the path within it
        task = resolve_task(ee, state.task_velocity, np.zeros(n))[0]
        return Command(qdot - task, info=info)

    def unconstrained(self, ee, task_velocity, target, curvature) -> np.ndarray:
        r"""The QP's solution without inequalities (:meth:`solve`), :math:`\dot q^*`, (n,).

        ``target`` is :math:`w_p \dot q_r` and ``curvature`` c = μ + w_p.
        """
        centre = target / curvature
        gram = ee @ ee.T + (curvature / self.task_weight) * np.eye(ee.shape[0])
        return centre + ee.T @ np.linalg.solve(gram, task_velocity - ee @ centre)

    def _solve_qp(self, ee, task_velocity, target, weight, contacts, low, high, approach=None):
        """x = [q̇, e, σ] from the solver, or ``None``."""
        from qpsolvers import solve_qp

        n, m = ee.shape[1], ee.shape[0]
        k = 0 if contacts is None else len(contacts)
        weights = np.concatenate(
            [
                np.full(n, self.damping + weight),
                np.full(m, self.task_weight),
                np.full(k, self.slack_weight),
            ]
        )
        c = np.zeros(n + m + k)
        c[:n] = -target
        a = np.hstack([ee, np.eye(m), np.zeros((m, k))])
        lb = np.concatenate([low, np.full(m, -UNBOUNDED), np.zeros(k)])
        ub = np.concatenate([high, np.full(m, UNBOUNDED), np.full(k, UNBOUNDED)])
        g = h = None
        if k:
            g = -np.hstack([contacts.rows, np.zeros((k, m)), np.eye(k)])
            h = -self.damper_bound(contacts.distance)
            if approach is not None:  # the objects' own motion towards the links
                h = h - approach
        options = dict(lb=lb, ub=ub, solver=self.solver, **self._options)
        return solve_qp(np.diag(weights), c, g, h, a, task_velocity, **options)
