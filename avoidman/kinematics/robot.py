"""The Robot: a serial arm on Pinocchio with its tip points, task selector and batched kinematics."""

from __future__ import annotations

import numbers

import numpy as np
import pinocchio as pin

from .._validation import check_configuration, check_count, check_links, check_seed
from ..errors import InputError, WrongTypeError
from .chain import SerialChain
from .link_point import PointJacobian, segment_point_jacobian
from .tasks import task_rows

#: Most configurations :meth:`Robot.random_configurations` draws in one call.
MAX_RANDOM_CONFIGURATIONS = 10_000_000


class Robot:
    """A fixed-base serial arm, its link tips and its end-effector task (docs/theory.md §2).

    Link i is the body moved by joint i; its tip is where link i + 1 starts (by default the
    origin of joint i + 1) and the tip of link n is the end-effector point. The Jacobian of the tip
    of link i, restricted to the task rows U, is J_i (m × n); its columns j > i are zero.

    Build one with :func:`avoidman.load_robot`; the constructor takes an already reduced model.

    Attributes:
        name: what the robot was loaded as.
        model: the Pinocchio model of the chain (other joints locked), with one extra
            ``OP_FRAME`` per tip, named ``avoidman_tip_<i>``.
        n, m, task: joint count, task dimension and task name.
        joint_names, tip_frames, ee_frame: names in chain order.
        lower, upper, velocity_limit: joint limits (radians or metres; ±inf where unlimited).
    """

    def __init__(
        self,
        model: pin.Model,
        *,
        name: str,
        task: str,
        ee_frame: str,
        tips: list[tuple[int, np.ndarray]],
        tip_frames: list[str],
        source: str,
        visual_model: pin.GeometryModel | None = None,
        collision_model: pin.GeometryModel | None = None,
    ) -> None:
        self.name = name
        self.source = source
        self.task = task
        self.task_rows = task_rows(task)
        self.m = int(self.task_rows.size)
        self.chain = SerialChain.from_model(model, tips)
        self.n = self.chain.n
        self.model = model
        self.ee_frame = ee_frame
        self.tip_frames = list(tip_frames)
        self.joint_names = [model.names[k] for k in range(1, self.n + 1)]
        self.visual_model = visual_model
        self.collision_model = collision_model
        for i, (parent, offset) in enumerate(tips, start=1):
            placement = pin.SE3(np.eye(3), np.asarray(offset, dtype=float))
            model.addFrame(
                pin.Frame(f"avoidman_tip_{i}", parent, placement, pin.FrameType.OP_FRAME)
            )
        self._pin_q_index = np.array([model.joints[k].idx_q for k in range(1, self.n + 1)])
        self._pin_v_index = np.array([model.joints[k].idx_v for k in range(1, self.n + 1)])
        self._tip_frame_ids = [model.getFrameId(f"avoidman_tip_{i}") for i in range(1, self.n + 1)]
        self._data = model.createData()
        self.lower, self.upper = self._position_limits()
        self.velocity_limit = np.array(
            [model.velocityLimit[model.joints[k].idx_v] for k in range(1, self.n + 1)], dtype=float
        )

    def _position_limits(self) -> tuple[np.ndarray, np.ndarray]:
        lower = np.full(self.n, -np.inf)
        upper = np.full(self.n, np.inf)
        for k in range(self.n):
            if self.chain.unbounded[k]:
                continue
            index = self._pin_q_index[k]
            low, high = self.model.lowerPositionLimit[index], self.model.upperPositionLimit[index]
            if np.isfinite(low) and np.isfinite(high) and low < high:
                lower[k], upper[k] = low, high
        return lower, upper

    @property
    def redundancy(self) -> int:
        """n − m, the dimension of the EE task's null space (when J_n has full rank)."""
        return self.n - self.m

    def require_redundant(self) -> None:
        """Raise :class:`~avoidman.errors.InputError` unless the arm is redundant (m < n)."""
        if self.m >= self.n:
            raise InputError(
                f"{self.name}: the task {self.task!r} has m = {self.m} rows but the chain has "
                f"only n = {self.n} joints; avoidance needs a redundant arm (m < n)"
            )

    def __repr__(self) -> str:
        return (
            f"Robot(name={self.name!r}, n={self.n}, m={self.m}, task={self.task!r}, "
            f"ee_frame={self.ee_frame!r})"
        )

    # ----------------------------------------------------------------- kinematics
    def check_q(self, q, name: str = "q") -> np.ndarray:
        """Validate configurations of shape (n,) or (..., n); see :func:`check_configuration`."""
        return check_configuration(q, self.n, name)

    def kinematics(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Tip positions and task Jacobians in one forward pass.

        Returns:
            ``(tips, J)``: tips (..., n + 1, 3) as :meth:`tip_positions`, J (..., n, m, n) as
            :meth:`jacobians`.
        """
        q = self.check_q(q)
        if q.ndim == 1:
            return self._pinocchio_kinematics(q)
        tips, origins, axes, base = self.chain.forward(q)
        jacobians = self.chain.spatial_jacobians(tips, origins, axes, self.task_rows)
        base_point = np.broadcast_to(base, (*q.shape[:-1], 1, 3))
        return np.concatenate([base_point, tips], axis=-2), jacobians

    def _pinocchio_kinematics(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One configuration through Pinocchio (faster than numpy for a single q).

        ``computeJointJacobians`` then ``getFrameJacobian(LOCAL_WORLD_ALIGNED)`` of every tip
        frame; the batched numpy path computes the same matrices (tests check both).
        """
        model, data = self.model, self._data
        pin.computeJointJacobians(model, data, self._to_pinocchio(q))
        pin.updateFramePlacements(model, data)
        tips = np.empty((self.n + 1, 3))
        tips[0] = self.chain.placement_translation[0]
        jacobians = np.empty((self.n, self.m, self.n))
        world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        for i, frame in enumerate(self._tip_frame_ids):
            tips[i + 1] = data.oMf[frame].translation
            full = pin.getFrameJacobian(model, data, frame, world)
            jacobians[i] = full[self.task_rows][:, self._pin_v_index]
        return tips, jacobians

    def ee_kinematics(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Task coordinates of the EE point and J_n for one configuration (the control law's need).

        Returns:
            ``(position, J_n)``: the EE position (3,) and its task Jacobian (m, n).
        """
        q = self.check_q(q)
        if q.ndim != 1:
            tips, jacobians = self.kinematics(q)
            return tips[..., -1, :], jacobians[..., -1, :, :]
        model, data = self.model, self._data
        frame = self._tip_frame_ids[-1]
        pin.computeJointJacobians(model, data, self._to_pinocchio(q))
        pin.updateFramePlacement(model, data, frame)
        full = pin.getFrameJacobian(model, data, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return data.oMf[frame].translation.copy(), full[self.task_rows][:, self._pin_v_index]

    def tip_positions(self, q) -> np.ndarray:
        """World positions of the base point, then the tip of links 1..n (the last is the EE).

        Args:
            q: configuration (n,) or batch (B, n).

        Returns:
            Array (n + 1, 3), or (B, n + 1, 3) for a batch.
        """
        q = self.check_q(q)
        if q.ndim == 1:
            pin.framesForwardKinematics(self.model, self._data, self._to_pinocchio(q))
            frames = self._data.oMf
            return np.vstack(
                [self.chain.placement_translation[0]]
                + [frames[f].translation for f in self._tip_frame_ids]
            )
        tips, _, _, base = self.chain.forward(q)
        base_point = np.broadcast_to(base, (*q.shape[:-1], 1, 3))
        return np.concatenate([base_point, tips], axis=-2)

    def jacobians(self, q) -> np.ndarray:
        """Task Jacobians J_1 .. J_n of the link tips: ``J_i = U · J(tip of link i)``.

        Args:
            q: configuration (n,) or batch (B, n).

        Returns:
            Array (n, m, n), or (B, n, m, n) for a batch; ``J[..., i - 1, :, :]`` is J_i.
        """
        return self.kinematics(q)[1]

    def point_jacobian(self, q, link: int, s: float) -> PointJacobian:
        r"""A point at fraction s along link i and its Jacobians (docs/theory.md §10).

        .. math::

            x_i(s) = r_{i-1} + s (r_i - r_{i-1}), \qquad
            \frac{\partial x_i(s)}{\partial q} = (1 - s) J^v_{i-1} + s J^v_i, \quad J^v_0 = 0

        with :math:`J^v_i` the full (3 × n) linear Jacobian of the tip of link i; the task rows
        take the linear rows from there and the orientation rows from the angular velocity of
        link i.

        Args:
            q: configuration (n,) or batch (B, n).
            link: i, 1-based, 1 <= i <= n.
            s: fraction along the link, in [0, 1] (0: the joint where it starts, 1: its tip).

        Returns:
            :class:`~avoidman.kinematics.link_point.PointJacobian` (``point`` (..., 3),
            ``linear`` (..., 3, n), ``task`` (..., m, n)).

        Raises:
            InputError: bad q, a link out of range or a fraction outside [0, 1].
        """
        q = self.check_q(q)
        (link,) = check_links([link], self.n)
        if isinstance(s, bool) or not isinstance(s, numbers.Real) or not 0.0 <= float(s) <= 1.0:
            raise InputError(f"s must be a number in [0, 1], got {s!r}", name="s")
        tips, origins, axes, base = self.chain.forward(q)
        full = self.chain.spatial_jacobians(tips, origins, axes, np.arange(6))
        linear = segment_point_jacobian(full[..., :3, :], link, s)
        start = base if link == 1 else tips[..., link - 2, :]
        point = (1.0 - s) * start + s * tips[..., link - 1, :]
        spatial = np.concatenate([linear, full[..., link - 1, 3:, :]], axis=-2)
        return PointJacobian(point, linear, spatial[..., self.task_rows, :])

    def ee_position(self, q) -> np.ndarray:
        """World position of the end-effector point, (3,) or (B, 3)."""
        return self.tip_positions(q)[..., -1, :]

    def task_position(self, q) -> np.ndarray:
        """The EE's task coordinates r (m,) for position tasks (the EE position rows).

        Raises:
            InputError: the task has orientation rows, which have no position coordinates.
        """
        if np.any(self.task_rows > 2):
            raise InputError(f"task {self.task!r} has orientation rows; use ee_position()")
        return self.ee_position(q)[..., self.task_rows]

    # ----------------------------------------------------------------- conversions
    def to_pinocchio(self, q) -> np.ndarray:
        """Pinocchio configuration vector(s) of the chain model (cos/sin for continuous joints)."""
        q = self.check_q(q)
        return self._to_pinocchio(q)

    def _to_pinocchio(self, q: np.ndarray) -> np.ndarray:
        out = np.empty((*q.shape[:-1], self.model.nq))
        bounded, unbounded = ~self.chain.unbounded, self.chain.unbounded
        out[..., self._pin_q_index[bounded]] = q[..., bounded]
        if unbounded.any():
            angles = q[..., unbounded]
            out[..., self._pin_q_index[unbounded]] = np.cos(angles)
            out[..., self._pin_q_index[unbounded] + 1] = np.sin(angles)
        return out

    def from_pinocchio(self, q_pin) -> np.ndarray:
        """Inverse of :meth:`to_pinocchio`."""
        q_pin = np.asarray(q_pin, dtype=float)
        out = np.zeros((*q_pin.shape[:-1], self.n))
        for k in range(self.n):
            index = self._pin_q_index[k]
            if self.chain.unbounded[k]:
                out[..., k] = np.arctan2(q_pin[..., index + 1], q_pin[..., index])
            else:
                out[..., k] = q_pin[..., index]
        return out

    # ----------------------------------------------------------------- helpers
    def random_configurations(self, count: int, seed: int = 0) -> np.ndarray:
        """Configurations drawn uniformly within the joint limits ([-π, π) where unlimited).

        Args:
            count: how many.
            seed: RNG seed (runs are reproducible).

        Returns:
            Array (count, n).
        """
        count = check_count(count, "count", limit=MAX_RANDOM_CONFIGURATIONS)
        rng = np.random.default_rng(check_seed(seed, optional=False))
        lower = np.where(np.isfinite(self.lower), self.lower, -np.pi)
        upper = np.where(np.isfinite(self.upper), self.upper, np.pi)
        return rng.uniform(lower, upper, size=(count, self.n))

    def clip_to_limits(self, q: np.ndarray) -> np.ndarray:
        """``q`` clipped into [lower, upper] joint by joint."""
        return np.clip(q, self.lower, self.upper)

    @property
    def planar_lengths(self) -> np.ndarray | None:
        """Link lengths if the arm is planar in the xy-plane with links along their joints' x.

        Planar here means: every joint revolute about the world +z axis, all tips at one height,
        and at q = 0 every link lies along +x (as the bundled planar generator builds them), so
        that closed-form planar kinematics ``x = Σ l_k cos(q_1 + … + q_k)`` applies.
        """
        tips, _, axes, base = self.chain.forward(np.zeros(self.n))
        points = np.vstack([base, tips])
        if not np.all(self.chain.revolute) or not np.allclose(axes, [0.0, 0.0, 1.0], atol=1e-12):
            return None
        steps = np.diff(points, axis=0)
        if not np.allclose(steps[:, 1:], 0.0, atol=1e-12) or np.any(steps[:, 0] <= 0):
            return None
        return steps[:, 0].copy()


def check_robot(robot, name: str = "robot") -> Robot:
    """``robot`` if it is a :class:`Robot`, else the error saying how to get one.

    Raises:
        WrongTypeError: anything else (a robot's name, a Pinocchio model, ...).
    """
    if not isinstance(robot, Robot):
        raise WrongTypeError(
            f"{name} must be an avoidman Robot (see avoidman.load_robot), got "
            f"{type(robot).__name__}",
            name=name,
        )
    return robot
