"""The arm's points nearest the visible objects, with their distance rows ḋ = nᵀ(J q̇ − v_o)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kinematics.link_point import segment_point_jacobian


@dataclass(frozen=True)
class Contacts:
    r"""Points of the arm's links nearest the objects, and how fast they approach them.

    One entry per link (or per link and object), each the link point :math:`x_i(s^*)` nearest
    the object, its signed distance :math:`D_i`, the unit normal n and the linear Jacobian
    :math:`J_i(s^*)` of the point (docs/theory.md §10), so that

    .. math::

        \dot D_i = n^\top J_i(s^*)\, \dot q = a_i^\top \dot q.

    Attributes:
        link: (k,) link numbers, 1-based.
        fraction: (k,) :math:`s^*`.
        distance: (k,) :math:`D_i` (m).
        point: (k, d) the link points.
        normal: (k, d) unit normals (d = 2 for a planar scene, else 3).
        jacobian: (k, d, n) linear Jacobians of the points.
        object_index: (k,) the object of the visible scene each entry is measured against.
    """

    link: np.ndarray
    fraction: np.ndarray
    distance: np.ndarray
    point: np.ndarray
    normal: np.ndarray
    jacobian: np.ndarray
    object_index: np.ndarray

    @property
    def rows(self) -> np.ndarray:
        """(k, n) the rows :math:`a_i^\\top = n^\\top J_i(s^*)` of :math:`\\dot D = A \\dot q`."""
        return np.einsum("kd,kdn->kn", self.normal, self.jacobian)

    def __len__(self) -> int:
        return int(self.link.size)

    def __repr__(self) -> str:
        if not len(self):
            return "Contacts(none)"
        nearest = int(np.argmin(self.distance))
        return (
            f"Contacts(k={len(self)}, nearest: link {int(self.link[nearest])} at "
            f"{float(self.distance[nearest]):.4g} m)"
        )


def arm_contacts(
    robot,
    scene,
    state,
    per_object: bool = False,
    reach: float = np.inf,
    tool_length: float = 0.0,
) -> Contacts:
    r"""The nearest point of every link to a scene, within ``reach`` (docs/theory.md §10, §11).

    The last ``tool_length`` metres of the chain before the EE point are the tool, left out:
    the EE task decides where it goes, and it rides close to the surface by design (with
    ``tool_length`` 0 only the EE point itself is left out). The tool may span several links
    (the PA10's last link has length 0 and the one before it 7 cm); a link that reaches into
    it is measured up to the tool's start, and its fractions are those of the whole link. Points
    that no joint moves (the base, e.g. the PA10's first link on the S1 axis) are left out too:
    no avoidance can move them. The
    Jacobian rows come from the loop's tip Jacobians when the task rows hold the scene's
    coordinates (the position tasks "xy" of a planar arm, "xyz"), otherwise from
    :meth:`~avoidman.kinematics.Robot.point_jacobian`.

    Args:
        robot: the arm.
        scene: the visible :class:`~avoidman.scene.Scene`.
        state: the loop's state (``q``, ``tips``, ``jacobians``).
        per_object: one entry per link and object (else per link, the nearest object).
        reach: keep only entries with :math:`D_i` < reach.
        tool_length: length (m) of the chain's end left out.

    Returns:
        :class:`Contacts` (possibly empty).
    """
    n = robot.n
    start = np.array(state.tips[:-1])
    end = np.array(state.tips[1:])
    length = np.linalg.norm(end - start, axis=1)
    # the tool: the last tool_length metres of the chain before the EE point, over any links
    after = np.concatenate([np.cumsum(length[::-1])[::-1][1:], [0.0]])  # tip of i to the EE
    cut = np.clip(tool_length - after, 0.0, length)
    with np.errstate(divide="ignore", invalid="ignore"):
        kept = np.where(length > 0.0, 1.0 - cut / length, 1.0)
    end = start + kept[:, None] * (end - start)
    closest = scene.segment_distance(start, end, per_object=per_object)
    count = closest.distance.size // n
    link = np.repeat(np.arange(1, n + 1), count)
    distance = closest.distance.reshape(-1)
    fraction = closest.fraction.reshape(-1) * kept[link - 1]
    dim = 2 if scene.planar else 3
    if tool_length > 0.0:  # the links wholly inside the tool
        tool = (after + length <= tool_length)[link - 1]
    else:  # the EE point itself (the end of a link whose tip is the EE, or a point-like link)
        ends_at_ee = (after == 0.0)[link - 1]
        tool = ends_at_ee & ((fraction >= 1.0 - 1e-9) | (length[link - 1] == 0.0))
    keep = (distance < reach) & ~tool & np.isfinite(distance)
    idx = np.flatnonzero(keep)
    point = closest.point.reshape(-1, closest.point.shape[-1])[idx, :dim]
    normal = closest.normal.reshape(-1, closest.normal.shape[-1])[idx, :dim]
    rows = _scene_rows(robot, dim)
    jacobian = np.empty((idx.size, dim, n))
    for row, k in enumerate(idx):
        if rows is not None:
            tip_rows = state.jacobians[:, rows, :]
            jacobian[row] = segment_point_jacobian(tip_rows, int(link[k]), fraction[k])
        else:
            found = robot.point_jacobian(state.q, int(link[k]), float(fraction[k]))
            jacobian[row] = found.linear[:dim]
    moves = np.abs(jacobian).max(axis=(1, 2), initial=0.0) > 1e-12
    return Contacts(
        link[idx][moves],
        fraction[idx][moves],
        distance[idx][moves],
        point[moves],
        normal[moves],
        jacobian[moves],
        closest.object_index.reshape(-1)[idx][moves],
    )


def _scene_rows(robot, dim: int) -> np.ndarray | None:
    """Where the task rows hold the linear velocity along x, y (and z): their indices, or None."""
    rows = list(robot.task_rows)
    if all(axis in rows for axis in range(dim)):
        return np.array([rows.index(axis) for axis in range(dim)])
    return None


def object_approach(contacts: Contacts, velocities) -> np.ndarray:
    r"""How fast each contact's object moves towards its link point, :math:`n^\top v_o`, (k,).

    With an object moving at twist (v, ω) about its reference point c (``window.velocities``,
    :class:`~avoidman.scene.motion.Twist`), its point nearest the link,
    :math:`x_o = x_i(s^*) - D_i n`, moves at :math:`v_o = v + \omega \times (x_o - c)`, and the
    distance changes at

    .. math::

        \dot D_i = n^\top \big(J_i(s^*)\, \dot q - v_o\big)
            = a_i^\top \dot q - n^\top v_o

    (docs/theory.md §11). Zeros for standing objects, or when ``velocities`` is empty or None.

    Args:
        contacts: the contacts, measured against the objects of the visible scene.
        velocities: one twist per object of that scene, in its order.
    """
    k = len(contacts)
    if not k or not velocities:
        return np.zeros(k)
    dim = contacts.point.shape[1]
    approach = np.zeros(k)
    for row in range(k):
        twist = velocities[int(contacts.object_index[row])]
        if twist.is_zero:
            continue
        nearest = np.zeros(3)
        nearest[:dim] = contacts.point[row] - contacts.distance[row] * contacts.normal[row]
        approach[row] = contacts.normal[row] @ twist.velocity_of(nearest)[:dim]
    return approach
