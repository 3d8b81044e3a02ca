"""The off-line path-planning baseline: the best reachable sequence of shapes over the whole path."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from tqdm.auto import tqdm

from ..optimize.ga import OneStepGA
from .law import shape_error
from .preview import Command, ControlContext, Controller


@dataclass(frozen=True)
class Plan:
    """A planned sequence of shapes: ``shapes[j]`` at ``times[j]``, with their AMSIP values."""

    times: np.ndarray
    shapes: np.ndarray
    values: np.ndarray
    candidates: list[list[tuple[np.ndarray, float]]]

    def __repr__(self) -> str:
        return f"Plan(samples={self.times.size}, min_S={self.values.min():.6g})"


class PathPlanning(Controller):
    """Off-line global baseline (DESIGN §6): it knows the whole path and object in advance.

    At sample times ``t_j`` (every ``sample_period`` seconds) it collects candidate shapes with
    the EE on r_d(t_j) — the peaks of the planar S map, or for other arms the best individuals of
    several GA populations run to convergence — and chooses one per sample by dynamic
    programming:

    .. math::

        \\max_{c_0 \\dots c_J} \\sum_j S(c_j)\\quad \\text{s.t.}\\quad
        \\|c_j - c_{j-1}\\|_\\infty \\le \\omega_{\\max} \\Delta t

    (transitions faster than ``max_joint_speed`` are allowed only at a large penalty, so a plan
    always exists). On line it steers the shape towards the plan interpolated a little ahead:
    ``v = K_v (q_plan(t + lead) − q)``. It is the reference, not a real-time method.

    Args:
        sample_period: Δt between planned shapes (s).
        candidates: shapes kept per sample.
        max_joint_speed: ω_max (rad/s) of the continuity limit. Default 0.9 rad/s: just under
            the slowest joint of the bundled robots (the PA10's S1 and S2, 0.995 rad/s; the
            planar arms allow 1.57 rad/s). Measured in ``scripts/preview_study.py`` (100 random
            recess objects): with 0.5 rad/s the plan had to take penalised jumps between
            distant peaks, which the on-line servo then crossed straight through the object, in
            28 of 100 instances; with 0.9 rad/s 5 of 100 still collide.
        kv: K_v (1/s).
        lead: how far ahead of t the plan is read (s).
        map_step_deg: grid step of the planar maps.
    """

    name = "planning"
    offline = True

    def __init__(
        self,
        sample_period: float = 0.5,
        candidates: int = 6,
        max_joint_speed: float = 0.9,
        kv: float = 1.0,
        lead: float = 1.0,
        map_step_deg: float = 3.0,
        progress: bool = False,
    ) -> None:
        self.sample_period = float(sample_period)
        self.candidate_count = int(candidates)
        self.max_joint_speed = float(max_joint_speed)
        self.kv = float(kv)
        self.lead = float(lead)
        self.map_step_deg = float(map_step_deg)
        self.progress = progress
        self.horizon = 0.0

    def reset(self, context: ControlContext) -> None:
        super().reset(context)
        if context.path is None:
            raise ValueError("PathPlanning needs the whole path (an off-line planner)")
        self.plan = self.make_plan(context)

    # ------------------------------------------------------------------ planning
    def make_plan(self, context: ControlContext) -> Plan:
        path = context.path
        times = np.arange(0.0, path.duration + 1e-9, self.sample_period)
        gather = (
            self._planar_candidates
            if context.robot.planar_lengths is not None
            else self._ga_candidates
        )
        candidates = [
            gather(context, path.position(t))
            for t in tqdm(times, desc="planning", disable=not self.progress, leave=False)
        ]
        if context.q0 is not None:
            candidates[0] = [
                (context.q0, candidates[0][0][1] if candidates[0] else 0.0)
            ] + candidates[0]
        shapes, values = self._dynamic_programming(context.robot, candidates)
        return Plan(times, shapes, values, candidates)

    def _planar_candidates(self, context, target):
        from ..optimize.maps import distribution_map

        scene = context.scene
        kwargs = dict(context.index_kwargs)
        length_unit = kwargs.pop("length_unit", 1.0)
        dmap = distribution_map(
            context.robot,
            target,
            index="amsip" if scene is not None else "amsi",
            scene=scene,
            step_deg=self.map_step_deg,
            branch="best",
            length_unit=length_unit,
            progress=False,
            **kwargs,
        )
        return [(peak.q, float(peak.value)) for peak in dmap.peaks(self.candidate_count)]

    def _ga_candidates(self, context, target):
        found = []
        for seed in range(self.candidate_count):
            ga = OneStepGA(
                context.robot,
                fitness="amsip" if context.scene is not None else "amsi",
                scene=context.scene,
                seed=context.seed * 1000 + seed,
                fitness_kwargs=context.index_kwargs,
                initial_q=None if not found else np.array([found[-1][0]]),
            )
            for _ in range(60):
                best = ga.step(target)
            if best.ok:
                found.append((best.q, float(best.fitness)))
        return found

    def _dynamic_programming(self, robot, candidates):
        limit = self.max_joint_speed * self.sample_period
        penalty = 1e12
        score = [np.array([value for _, value in candidates[0]])]
        back = []
        for j in range(1, len(candidates)):
            previous, current = candidates[j - 1], candidates[j]
            table = np.empty((len(current), len(previous)))
            for a, (shape, value) in enumerate(current):
                for b, (prior, _) in enumerate(previous):
                    jump = np.max(np.abs(shape_error(robot, shape, prior)))
                    table[a, b] = score[-1][b] + value - (penalty if jump > limit else 0.0) - jump
            back.append(np.argmax(table, axis=1))
            score.append(np.max(table, axis=1))
        choice = [int(np.argmax(score[-1]))]
        for pointers in reversed(back):
            choice.append(int(pointers[choice[-1]]))
        choice.reverse()
        shapes = np.array([candidates[j][c][0] for j, c in enumerate(choice)])
        values = np.array([candidates[j][c][1] for j, c in enumerate(choice)])
        return shapes, values

    # ------------------------------------------------------------------ on line
    def planned_shape(self, t: float) -> np.ndarray:
        """The plan at time t, interpolated between samples (the short way round)."""
        times, shapes = self.plan.times, self.plan.shapes
        t = float(np.clip(t, times[0], times[-1]))
        j = min(int(t // self.sample_period), times.size - 2) if times.size > 1 else 0
        if times.size == 1:
            return shapes[0]
        fraction = (t - times[j]) / (times[j + 1] - times[j])
        return shapes[j] + fraction * shape_error(self.context.robot, shapes[j + 1], shapes[j])

    def command(self, t, q, window) -> Command:
        goal = self.planned_shape(t + self.lead)
        velocity = self.kv * shape_error(self.context.robot, goal, q)
        return Command(velocity, future_shapes=[goal], future_times=[t + self.lead])
