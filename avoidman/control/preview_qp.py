"""Preview QP: the multiple preview's future shapes as the reference of a velocity-damper QP."""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar

import numpy as np

from .._validation import check_positive
from .base import Command, ControlContext, Controller
from .law import resolve_task
from .preview import MultiplePreview
from .qp_damper import QPDamper
from .registry import register_controller


@register_controller
class PreviewQP(Controller):
    r"""Anticipation from the preview, safety from the dampers (docs/theory.md §12).

    Every period the 1-step GA of multiple preview (a :class:`MultiplePreview`, by composition)
    offers the future optimal shapes :math:`\tilde q_d(t_k^*)`, giving the preview law's
    null-space velocity and with it the reference joint velocity

    .. math::

        v_{\text{ref}} = K_v \Big(\sum_k k_k \tilde q_d(t_k^*) - q\Big), \qquad
        \dot q_{\text{ref}} = J_n^+ \dot x + L_n v_{\text{ref}},

    the joint velocity of multiple preview (docs/theory.md §6). The joint velocity applied is
    the solution of the QP of :class:`QPDamper` (docs/theory.md §11) with that reference as its
    posture term:

    .. math::

        \min_{\dot q, e, \sigma}\ \tfrac{w_r}{2} \|\dot q - \dot q_{\text{ref}}\|^2
            + \tfrac{\mu}{2}\|\dot q\|^2 + \tfrac{w_e}{2} \|e\|^2 + \tfrac{w_s}{2} \|\sigma\|^2
        \quad\text{s.t.}\quad J_n \dot q + e = \dot x,\quad
        n_i^\top J_i(s_i^*)\, \dot q + \sigma_i \ge -\xi \frac{d_i - d_s}{d_{\text{in}} - d_s},
        \quad \underline{\dot q} \le \dot q \le \overline{\dot q},

    a damper on every link segment within :math:`d_{\text{in}}` of a visible object. With the
    task met, :math:`\dot q = J_n^+\dot x + v` and v is the element of the null space nearest
    :math:`L_n v_{\text{ref}}` among those the dampers and the bounds allow: far from every
    object (and within the bounds) v = :math:`L_n v_{\text{ref}}` (μ = 0), multiple preview
    itself, computed in closed form without the solver (:meth:`QPDamper.solve`). Near an
    object the dampers let the servo towards the future shape approach it at most at speed ξ,
    stopping at :math:`d_s`: the preview servo has no distance check on its way from q to
    :math:`\tilde q`, and this is that check.

    Defaults: multiple preview's weights 0.3/0.65/0.05, K_v = 0.5 and GA (a local tracker);
    :math:`d_{\text{in}}` = 0.3 m and the tool (0.1 m) are the QP baseline's, tuned on
    ``planar_steps``. The safety distance :math:`d_s` = 0.1 m (the baseline's 0.02 m), the
    approach speed ξ = 0.02 m/s (the baseline's 0.1 m/s) and the preview step t̃ = 1 s
    (multiple preview's 5 s; a scenario's ``multiple_horizon`` is not taken) are tuned on
    ``planar_steps`` and the static study's development seed 1 only (24 instances;
    docs/controllers.md). d_s stops a link where the first potential shell begins; ξ sets how
    fast the reference may close a gap, :math:`\dot d \ge -\xi (d - d_s)/(d_{\text{in}} - d_s)`,
    so a gap shrinks at most like :math:`e^{-\xi t/(d_{\text{in}} - d_s)}` (a 10 s time
    constant at 0.02 m/s, 2 s at 0.1 m/s): the future shapes lean links towards the objects,
    and a slow approach keeps them off d_s while the arm passes, at little cost in S (S
    penalises a link point only inside the first shell). With the dampers keeping the links
    clear, a long preview no longer pays in S: on seed 1, t̃ = 5 / 3 / 1 / 0.5 s at
    ξ = 0.02 m/s gave mean S 7323 / 8163 / 8440 / 8435 and median smallest non-EE clearance
    15.2 / 14.1 / 14.3 / 14.3 cm (the QP baseline: 7256, 9.6 cm). The rule, on seed 1 alone:
    the largest mean S among the settings whose per-instance clearance gain over the best
    baseline is significant (Wilcoxon p < 0.01), over the 22 settings of t̃ (0.5–5 s) and ξ
    (0.02–0.1 m/s) of docs/controllers.md: t̃ = 1 s, ξ = 0.02 m/s (S +1185, p = 1e-7; clearance
    +3.5 cm, p = 9e-4). The weights order the three aims: the EE task
    (:math:`w_e = 10^6`) before the dampers (:math:`w_s = 10^3`) before the reference
    (:math:`w_r = 10^{-3}`, μ = 0): a damper's slack then costs :math:`10^6` times a deviation
    from the reference, so a damper yields only where it cannot hold together with the EE task,
    not to the reference's pull (with :math:`w_r = 1` the pull let a link approach an object
    30 % faster than ξ allows in ``tests/test_control_preview_qp.py``'s constructed approach).

    Args:
        horizon, weights, kv, population, elite, shell_margin: multiple preview's settings
            (:class:`MultiplePreview`).
        influence_distance, safety_distance, xi, task_weight, slack_weight, solver,
            tool_length: the QP's settings (:class:`QPDamper`).
        reference_weight: :math:`w_r`, the weight of the preview reference.
        damping: μ of the joint-velocity regularization.
        **ga_options: further keyword arguments of the GA (:class:`MultiplePreview`).

    Raises:
        InputError: a setting out of range (as the two controllers it is built from say).
    """

    name = "preview_qp"
    #: the preview's settings a scenario gives (its weights, K_v, population), not its preview
    #: step: a scenario's ``multiple_horizon`` is multiple preview's, and the preview QP's own
    #: (tuned with the dampers, docs/controllers.md) differs
    hint_keys: ClassVar[dict[str, str]] = {
        key: name for key, name in MultiplePreview.hint_keys.items() if name != "horizon"
    }

    def __init__(
        self,
        horizon: float = 1.0,
        weights: Sequence[float] = (0.3, 0.65, 0.05),
        kv: float | Sequence[float] = 0.5,
        influence_distance: float = 0.3,
        safety_distance: float = 0.1,
        xi: float = 0.02,
        reference_weight: float = 1e-3,
        damping: float = 0.0,
        task_weight: float = 1e6,
        slack_weight: float = 1e3,
        solver: str = "proxqp",
        tool_length: float = 0.1,
        population: int = 32,
        elite: int = 2,
        shell_margin: float = 0.0,
        **ga_options,
    ) -> None:
        reference_weight = check_positive(reference_weight, "reference_weight")
        self.preview = MultiplePreview(
            horizon, weights, kv, population, elite, shell_margin=shell_margin, **ga_options
        )
        self.qp = QPDamper(
            influence_distance=influence_distance,
            safety_distance=safety_distance,
            xi=xi,
            damping=damping,
            posture_weight=reference_weight,
            task_weight=task_weight,
            slack_weight=slack_weight,
            solver=solver,
            tool_length=tool_length,
        )
        self.horizon = self.preview.horizon

    def __repr__(self) -> str:
        preview, qp = self.preview, self.qp
        return (
            f"PreviewQP(horizon={preview.step_ahead:g}, "
            f"weights={np.round(preview.weights, 4).tolist()}, kv={preview.kv}, "
            f"influence_distance={qp.influence_distance:g}, xi={qp.xi:g})"
        )

    def reset(self, context: ControlContext) -> None:
        super().reset(context)
        self.preview.reset(context)
        self.qp.reset(context)

    def command(self, t, q, window, state=None) -> Command:
        state = self.state_at(t, q, window, state)
        preview = self.preview.command(t, q, window, state)
        task, null, _ = resolve_task(state.ee_jacobian, state.task_velocity, preview.null_velocity)
        command = self.qp.solve(state, window.scene, task + null, window.velocities)
        command.future_shapes = preview.future_shapes
        command.future_times = preview.future_times
        command.future_fitness = preview.future_fitness
        command.info["reference_speed"] = float(np.linalg.norm(null))
        return command
