"""Closest-point obstacle avoidance in the null space (Maciejewski and Klein 1985), a baseline."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from .._validation import check_choice, check_nonnegative, check_positive
from .base import Command, Controller
from .contacts import arm_contacts
from .registry import register_controller


def damped_pinv(matrix: np.ndarray, damping: float) -> np.ndarray:
    r"""Damped least-squares inverse :math:`A^\top (A A^\top + \lambda^2 I)^{-1}` by the SVD.

    .. math::

        A^{+}_{\lambda} = \sum_k \frac{\sigma_k}{\sigma_k^2 + \lambda^2}\, v_k u_k^\top

    (the plain pseudo-inverse for λ = 0, singular values up to rounding dropped).
    """
    u, sigma, vt = np.linalg.svd(matrix, full_matrices=False)
    if damping > 0.0:
        gain = sigma / (sigma * sigma + damping * damping)
    else:
        keep = sigma > max(matrix.shape) * np.finfo(float).eps * (sigma[0] if sigma.size else 0)
        gain = np.where(keep, 1.0 / np.where(keep, sigma, 1.0), 0.0)
    return (vt.T * gain) @ u.T


@register_controller
class ClosestPoint(Controller):
    r"""Closest-point avoidance in the null space of the EE task (docs/theory.md §11).

    Maciejewski and Klein (1985): every period, the critical point :math:`x_c` is the point of
    the arm nearest the objects the camera sees (``window.scene``; exact link distances,
    docs/theory.md §10; the tool at the EE is left to the EE task), at distance d with unit
    normal n and linear Jacobian :math:`J_c`. Inside the influence distance :math:`d_0` it is
    given the escape velocity :math:`\dot x_c = v_{\max}\, \alpha(d)\, n` with
    :math:`\alpha(d) = \operatorname{clip}(1 - d / d_0, 0, 1)`, and the EE task keeps first
    priority:

    .. math::

        \dot q = J_n^+ \dot x + \alpha(d)\, (J_c L_n)^+_{\lambda}
            \big(\dot x_c - J_c J_n^+ \dot x\big), \qquad
        \dot x = \dot r_d + K_p (r_d - r),\quad L_n = I - J_n^+ J_n,

    where :math:`- J_c J_n^+ \dot x` compensates the motion the EE task gives the critical
    point, and :math:`(\cdot)^+_\lambda` is the damped least-squares inverse (its range lies in
    that of :math:`L_n`, so the EE task is untouched). The controller returns the second term as
    its null-space velocity; the loop adds :math:`J_n^+ \dot x` (with joint limits). With
    ``compensation="normal"`` only the normal component is realized (one row,
    :math:`n^\top J_c L_n`, against :math:`v_{\max} \alpha(d) - n^\top J_c J_n^+ \dot x`),
    which uses one degree of redundancy instead of d.

    Defaults tuned on ``planar_steps`` only (``scripts/tune_baselines.py``: d0 = 0.3 m,
    v_max = 0.1 m/s, the normal form; the damping λ and the tool length are not tuned).

    Args:
        influence_distance: :math:`d_0` (m), where avoidance starts.
        max_speed: :math:`v_{\max}` (m/s), the escape speed at contact.
        damping: λ (m/rad) of the damped inverse.
        compensation: ``"full"`` (Maciejewski and Klein's vector form) or ``"normal"``.
        tool_length: the last part (m) of link n before the EE point, the tool, which is not
            avoided (the EE task holds it close to the surface by design; docs/theory.md §11).

    Raises:
        InputError: a gain that is not a finite positive number, or an unknown compensation.
    """

    name = "closest"
    hint_keys: ClassVar[dict[str, str]] = {}

    def __init__(
        self,
        influence_distance: float = 0.3,
        max_speed: float = 0.1,
        damping: float = 0.05,
        compensation: str = "normal",
        tool_length: float = 0.1,
    ) -> None:
        self.influence_distance = check_positive(influence_distance, "influence_distance", "m")
        self.max_speed = check_positive(max_speed, "max_speed", "m/s")
        self.damping = check_positive(damping, "damping", "m/rad")
        self.compensation = check_choice(compensation, ("full", "normal"), "compensation")
        self.tool_length = check_nonnegative(tool_length, "tool_length", "m")

    def __repr__(self) -> str:
        return (
            f"ClosestPoint(influence_distance={self.influence_distance:g}, "
            f"max_speed={self.max_speed:g}, damping={self.damping:g}, "
            f"compensation={self.compensation!r})"
        )

    def command(self, t, q, window, state=None) -> Command:
        scene = window.scene
        if scene is None or not scene.objects:
            return Command(None, info={"critical_link": 0, "activation": 0.0})
        state = self.state_at(t, q, window, state)
        contacts = arm_contacts(
            self.context.robot,
            scene,
            state,
            reach=self.influence_distance,
            tool_length=self.tool_length,
        )
        if not len(contacts):
            return Command(None, info={"critical_link": 0, "activation": 0.0})
        c = int(np.argmin(contacts.distance))
        distance = float(contacts.distance[c])
        activation = float(np.clip(1.0 - distance / self.influence_distance, 0.0, 1.0))
        velocity = self.escape(state, contacts.jacobian[c], contacts.normal[c], activation)
        return Command(
            velocity,
            info={
                "critical_link": int(contacts.link[c]),
                "critical_distance": distance,
                "activation": activation,
            },
        )

    def escape(
        self, state, jacobian: np.ndarray, normal: np.ndarray, activation: float
    ) -> np.ndarray:
        r"""The null-space velocity :math:`\alpha (J_c L_n)^+_\lambda (\dot x_c - J_c J_n^+ \dot x)`.

        Args:
            state: the loop's state (EE Jacobian and task velocity).
            jacobian: :math:`J_c`, (d, n), the critical point's linear Jacobian.
            normal: n, (d,).
            activation: :math:`\alpha(d)`.

        Returns:
            (n,) joint velocity in the null space of :math:`J_n`.
        """
        ee = state.ee_jacobian
        ee_pinv = np.linalg.pinv(ee)
        projector = np.eye(ee.shape[1]) - ee_pinv @ ee
        task_motion = jacobian @ (ee_pinv @ state.task_velocity)
        goal = self.max_speed * activation * normal
        if self.compensation == "normal":
            rows = (normal @ jacobian @ projector)[None]
            wanted = np.array([normal @ goal - normal @ task_motion])
        else:
            rows = jacobian @ projector
            wanted = goal - task_motion
        return activation * (damped_pinv(rows, self.damping) @ wanted)
