"""A serial chain read off a Pinocchio model, with forward kinematics batched in numpy."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import RobotLoadError

#: Pinocchio joint models avoidman accepts, by kind; "unbounded" ones store (cos θ, sin θ).
_REVOLUTE = {
    "JointModelRX": (1.0, 0.0, 0.0),
    "JointModelRY": (0.0, 1.0, 0.0),
    "JointModelRZ": (0.0, 0.0, 1.0),
    "JointModelRevoluteUnaligned": None,
    "JointModelRUBX": (1.0, 0.0, 0.0),
    "JointModelRUBY": (0.0, 1.0, 0.0),
    "JointModelRUBZ": (0.0, 0.0, 1.0),
    "JointModelRevoluteUnboundedUnaligned": None,
}
_PRISMATIC = {
    "JointModelPX": (1.0, 0.0, 0.0),
    "JointModelPY": (0.0, 1.0, 0.0),
    "JointModelPZ": (0.0, 0.0, 1.0),
    "JointModelPrismaticUnaligned": None,
}
SUPPORTED_JOINTS = tuple(_REVOLUTE) + tuple(_PRISMATIC)


def joint_axis(joint_model) -> tuple[str, np.ndarray]:
    """Kind (``"revolute"`` or ``"prismatic"``) and unit axis, in the joint frame, of a 1-DoF joint.

    Raises:
        RobotLoadError: the joint is not a 1-DoF revolute or prismatic joint.
    """
    name = joint_model.shortname()
    for kind, table in (("revolute", _REVOLUTE), ("prismatic", _PRISMATIC)):
        if name in table:
            axis = table[name]
            if axis is None:
                axis = np.asarray(joint_model.extract().axis, dtype=float)
            axis = np.asarray(axis, dtype=float)
            return kind, axis / np.linalg.norm(axis)
    raise RobotLoadError(
        f"joint type {name} is not supported: avoidman handles fixed-base serial chains of "
        "1-DoF revolute or prismatic joints (no floating base, spherical or planar joints)"
    )


@dataclass(frozen=True)
class SerialChain:
    """Geometry of a serial chain: joint placements, axes and the points whose Jacobians matter.

    Joint k (0-based here) sits at ``placement_rotation[k], placement_translation[k]`` in the
    frame of joint k - 1 (the world for k = 0) and moves about / along ``axis[k]`` (joint frame).
    Tip i is the point ``tip_offset[i]`` fixed in the frame of joint ``tip_parent[i]``.
    """

    placement_rotation: np.ndarray  # (n, 3, 3)
    placement_translation: np.ndarray  # (n, 3)
    axis: np.ndarray  # (n, 3)
    revolute: np.ndarray  # (n,) bool
    unbounded: np.ndarray  # (n,) bool: Pinocchio stores (cos, sin)
    tip_parent: np.ndarray  # (n_tips,) 0-based joint index
    tip_offset: np.ndarray  # (n_tips, 3)

    @property
    def n(self) -> int:
        return int(self.axis.shape[0])

    @classmethod
    def from_model(cls, model: pin.Model, tips: list[tuple[int, np.ndarray]]) -> SerialChain:
        """Read a chain whose joints 1..n (Pinocchio numbering) form a serial chain from the base.

        Args:
            model: a Pinocchio model whose joint k has parent k - 1.
            tips: per tip, its Pinocchio parent joint id (1..n) and its offset in that joint frame.
        """
        n = model.njoints - 1
        rotations, translations, axes, revolute, unbounded = [], [], [], [], []
        for k in range(1, n + 1):
            if model.parents[k] != k - 1:
                raise RobotLoadError(
                    f"joint {model.names[k]!r} does not continue a serial chain from the base"
                )
            kind, axis = joint_axis(model.joints[k])
            placement = model.jointPlacements[k]
            rotations.append(np.array(placement.rotation))
            translations.append(np.array(placement.translation))
            axes.append(axis)
            revolute.append(kind == "revolute")
            unbounded.append(model.joints[k].nq == 2)
        return cls(
            placement_rotation=np.array(rotations),
            placement_translation=np.array(translations),
            axis=np.array(axes),
            revolute=np.array(revolute),
            unbounded=np.array(unbounded),
            tip_parent=np.array([parent - 1 for parent, _ in tips], dtype=int),
            tip_offset=np.array([np.asarray(offset, dtype=float) for _, offset in tips]),
        )

    def forward(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Forward kinematics of the chain, batched over the leading axes of ``q``.

        .. math::

            {}^0T_k = {}^0T_{k-1}\\, P_k \\, \\exp(\\hat a_k q_k)

        Args:
            q: joint values, shape (..., n), already validated.

        Returns:
            ``(tips, origins, axes, base)``: tip positions (..., n_tips, 3), joint origins
            (..., n, 3), joint axes in the world (..., n, 3) and the base point (3,), the origin of
            the first joint.
        """
        batch = q.shape[:-1]
        rotation = np.broadcast_to(np.eye(3), (*batch, 3, 3))
        position = np.zeros((*batch, 3))
        frames_rotation, frames_position, origins, axes = [], [], [], []
        for k in range(self.n):
            position = position + rotation @ self.placement_translation[k]
            if not np.array_equal(self.placement_rotation[k], np.eye(3)):
                rotation = rotation @ self.placement_rotation[k]
            world_axis = rotation @ self.axis[k]
            origins.append(position)
            axes.append(world_axis)
            if self.revolute[k]:
                rotation = _rotate_about_axis(rotation, self.axis[k], q[..., k])
            else:
                position = position + world_axis * q[..., k, None]
            frames_rotation.append(rotation)
            frames_position.append(position)
        frame_rotation = np.stack(frames_rotation, axis=-3)
        frame_position = np.stack(frames_position, axis=-2)
        parent_rotation = frame_rotation[..., self.tip_parent, :, :]
        tips = frame_position[..., self.tip_parent, :] + np.einsum(
            "...ij,...j->...i", parent_rotation, self.tip_offset
        )
        base = self.placement_translation[0].copy()
        return tips, np.stack(origins, axis=-2), np.stack(axes, axis=-2), base

    def spatial_jacobians(
        self, tips: np.ndarray, origins: np.ndarray, axes: np.ndarray, rows: np.ndarray
    ) -> np.ndarray:
        """Selected rows of the world-aligned Jacobian of every tip.

        .. math::

            J_i[:, k] = \\begin{cases}
                [a_k \\times (x_i - o_k);\\ a_k] & k \\le p(i),\\ \\text{revolute} \\\\
                [a_k;\\ 0] & k \\le p(i),\\ \\text{prismatic} \\\\
                0 & k > p(i)
            \\end{cases}

        where ``p(i)`` is the joint that carries tip i.

        Returns:
            Array (..., n_tips, len(rows), n).
        """
        moves = np.arange(self.n)[None, :] <= self.tip_parent[:, None]  # (tips, n)
        revolute = self.revolute & np.ones_like(moves)
        z = axes[..., None, :, :]  # (..., 1, n, 3)
        lever = tips[..., :, None, :] - origins[..., None, :, :]  # (..., tips, n, 3)
        rows_out = []
        for row in rows:
            if row < 3:  # linear velocity: a_k × (x_i − o_k), or a_k for prismatic joints
                b, c = (row + 1) % 3, (row + 2) % 3
                value = z[..., b] * lever[..., c] - z[..., c] * lever[..., b]
                if not np.all(self.revolute):
                    value = np.where(revolute, value, z[..., row])
            else:  # angular velocity: a_k for revolute joints, 0 for prismatic ones
                value = np.where(revolute, np.broadcast_to(z[..., row - 3], lever.shape[:-1]), 0.0)
            rows_out.append(np.where(moves, value, 0.0))
        return np.stack(rows_out, axis=-2)


def _rotate_about_axis(rotation: np.ndarray, axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """``rotation @ Rot(axis, angle)``, batched; column operations when the axis is ±x, ±y, ±z."""
    aligned = np.flatnonzero(np.abs(axis) == 1.0)
    if aligned.size != 1:
        return rotation @ _axis_rotation(axis, angle)
    a = int(aligned[0])
    b, c = (a + 1) % 3, (a + 2) % 3
    cos = np.cos(angle)[..., None]
    sin = (np.sin(angle) * axis[a])[..., None]
    out = np.array(rotation, copy=True)
    col_b, col_c = rotation[..., :, b], rotation[..., :, c]
    out[..., :, b] = cos * col_b + sin * col_c
    out[..., :, c] = cos * col_c - sin * col_b
    return out


def _axis_rotation(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotation matrices about a fixed unit ``axis`` by ``angle`` (batched), by Rodrigues."""
    cos, sin = np.cos(angle)[..., None, None], np.sin(angle)[..., None, None]
    skew = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + sin * skew + (1.0 - cos) * (skew @ skew)
