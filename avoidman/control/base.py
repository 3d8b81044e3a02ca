"""What every controller is: set up once per run, asked for a command every control period."""

from __future__ import annotations

import abc
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from ..errors import InputError

if TYPE_CHECKING:  # pragma: no cover
    from ..kinematics import Robot
    from ..sim.window import PreviewWindow


@dataclass(frozen=True)
class ControlContext:
    """What a controller is set up with before a run (docs/theory.md §6).

    Attributes:
        robot: the arm.
        scene: the world as known at t = 0. Only off-line controllers (``offline = True``) may
            use it; an on-line controller sees the world through its camera window alone
            (``window.scene``).
        index_kwargs: keyword arguments of the AMSIP index (e.g. ``length_unit``, ``ke``, ``ku``).
        dt: the control period (s).
        seed: RNG seed of every random choice of the controller.
        q0: the initial configuration (GA populations are seeded with its shape).
        path: the whole desired path; given only to off-line controllers, on-line ones see the
            path through their camera window alone.
        kp: K_p (1/s) of the loop's EE tracking law, for controllers that solve the EE task
            themselves.
    """

    robot: Robot
    scene: object = None
    index_kwargs: dict = field(default_factory=dict)
    dt: float = 1.0 / 30.0
    seed: int = 0
    q0: np.ndarray | None = None
    path: object = None
    kp: float = 10.0


@dataclass(frozen=True)
class LoopState:
    """The arm as the loop measured it at the start of a period, computed once per period.

    Attributes:
        q: (n,) joint configuration.
        tips: (n + 1, 3) base point, then the tip of links 1..n (the last one is the EE).
        jacobians: (n, m, n) J_1 .. J_n, the task rows of the tip Jacobians.
        ee_position: (m,) the task rows of the EE position.
        ee_jacobian: (m, n) J_n.
        target: (m,) r_d(t).
        target_velocity: (m,) ṙ_d(t).
        kp: K_p (1/s) of the loop's tracking law.
    """

    q: np.ndarray
    tips: np.ndarray
    jacobians: np.ndarray
    ee_position: np.ndarray
    ee_jacobian: np.ndarray
    target: np.ndarray
    target_velocity: np.ndarray
    kp: float

    @classmethod
    def compute(
        cls, robot: Robot, q, target=None, target_velocity=None, kp: float = 10.0
    ) -> LoopState:
        """The state at ``q`` (for tests and direct calls; the loop builds it from its own pass).

        ``target`` defaults to the EE position and ``target_velocity`` to zero.
        """
        q = robot.check_q(q, "q").astype(float)
        if q.ndim != 1:
            raise InputError(
                f"q must be one configuration of shape ({robot.n},), got {q.shape}", name="q"
            )
        tips, jacobians = robot.kinematics(q)
        return cls.from_kinematics(robot, q, tips, jacobians, target, target_velocity, kp)

    @classmethod
    def from_kinematics(
        cls, robot: Robot, q, tips, jacobians, target=None, target_velocity=None, kp=10.0
    ) -> LoopState:
        """The state from an already computed forward pass (``robot.kinematics(q)``)."""
        ee_position = tips[-1, robot.task_rows]
        target = ee_position.copy() if target is None else np.asarray(target, dtype=float)
        velocity = (
            np.zeros(robot.m) if target_velocity is None else np.asarray(target_velocity, float)
        )
        gain = float(kp) if np.ndim(kp) == 0 else np.asarray(kp, dtype=float)  # K_p: one or m
        return cls(q, tips, jacobians, ee_position, jacobians[-1], target, velocity, gain)

    @property
    def ee_error(self) -> np.ndarray:
        """r_d − r, (m,)."""
        return self.target - self.ee_position

    @property
    def task_velocity(self) -> np.ndarray:
        """ṙ_d + K_p (r_d − r), the EE velocity the loop's tracking law asks for, (m,)."""
        return self.target_velocity + self.kp * self.ee_error

    def __repr__(self) -> str:
        error = float(np.linalg.norm(self.ee_error))
        return f"LoopState(n={self.q.size}, m={self.target.size}, ee_error={error:.3g} m)"


@dataclass
class Command:
    """One period's decision.

    Either a null-space velocity v, which the loop adds to its EE tracking law
    (q̇ = J_n⁺(ṙ_d + K_p(r_d − r)) + L_n v, docs/theory.md §6), or a joint velocity: with
    ``add_task_law`` the loop adds its tracking law to it unprojected
    (q̇ = J_n⁺(ṙ_d + K_p(r_d − r)) + q̇_c), without it the joint velocity is the whole q̇. In
    every case the loop keeps q̇ within the joint position and velocity limits and logs the
    periods where a limit changed it.

    Attributes:
        null_velocity: v, (n,), or ``None`` (the minimum-norm solution, v = 0).
        joint_velocity: q̇_c, (n,), or ``None``; excludes ``null_velocity``.
        add_task_law: whether the loop adds its EE tracking law to ``joint_velocity``.
        future_shapes, future_times, future_fitness: what the controller aims at (drawn as ghosts).
        info: per-period diagnostics of the controller (numbers or short strings).
    """

    null_velocity: np.ndarray | None = None
    future_shapes: list[np.ndarray] = field(default_factory=list)
    future_times: list[float] = field(default_factory=list)
    future_fitness: list[float] = field(default_factory=list)
    joint_velocity: np.ndarray | None = None
    add_task_law: bool = False
    info: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.null_velocity is not None and self.joint_velocity is not None:
            raise InputError("a Command holds a null_velocity or a joint_velocity, not both")

    def __repr__(self) -> str:
        kind = "null" if self.joint_velocity is None else "joint"
        return f"Command({kind} velocity, add_task_law={self.add_task_law}, ghosts={len(self.future_shapes)})"


class Controller(abc.ABC):
    """Base class: ``reset(context)`` once per run, then ``command(t, q, window, state)``.

    Attributes:
        name: a short name for logs, tables and the registry (``avoidman simulate --controller``).
        horizon: how far ahead (s) the controller reads the path through its camera window.
        offline: whether the controller is given the whole path and the world known at t = 0.
        hint_keys: scenario ``[controller]`` keys that set a constructor parameter
            (TOML key → parameter name).
    """

    name: ClassVar[str] = "controller"
    horizon: float = 0.0
    offline: ClassVar[bool] = False
    hint_keys: ClassVar[dict[str, str]] = {}

    def reset(self, context: ControlContext) -> None:
        """Start a run (called once, before the first period)."""
        self.context = context

    @abc.abstractmethod
    def command(
        self,
        t: float,
        q: np.ndarray,
        window: PreviewWindow,
        state: LoopState | None = None,
    ) -> Command:
        """The command of the period that starts at ``t``.

        Args:
            t: the present time (s).
            q: (n,) the present configuration.
            window: what the camera sees of the path and the world at t.
            state: the loop's forward pass at q (tips, Jacobians, the EE task); ``None`` when
                called outside the loop (a controller that needs it computes it with
                :meth:`LoopState.compute`).
        """

    def state_at(self, t: float, q: np.ndarray, window, state: LoopState | None) -> LoopState:
        """``state``, or the state at q with r_d(t), ṙ_d(t) read through the window."""
        if state is not None:
            return state
        return LoopState.compute(
            self.context.robot,
            q,
            window.position(t),
            window.velocity(t),
            self.context.kp,
        )

    def __repr__(self) -> str:
        return f"{type(self).__name__}(horizon={self.horizon:g})"
