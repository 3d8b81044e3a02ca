"""The off-line path-planning baseline: the best reachable sequence of shapes over the whole path."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from tqdm.auto import tqdm

from .._validation import check_count
from ..errors import InputError
from ..kinematics.symmetry import shape_symmetries
from ..optimize.ga import OneStepGA
from .base import Command, ControlContext, Controller
from .law import shape_error
from .registry import register_controller


@dataclass(frozen=True)
class Plan:
    """A planned sequence of shapes: ``shapes[j]`` at ``times[j]``, with their AMSIP values."""

    times: np.ndarray
    shapes: np.ndarray
    values: np.ndarray
    candidates: list[list[tuple[np.ndarray, float]]]

    def __repr__(self) -> str:
        return f"Plan(samples={self.times.size}, min_S={self.values.min():.6g})"


@register_controller
class PathPlanning(Controller):
    """Off-line global baseline (docs/theory.md §6): it knows the whole path and object in advance.

    At sample times ``t_j`` (every ``sample_period`` seconds) it collects candidate shapes with
    the EE on r_d(t_j) — the peaks of the planar S map, or for other arms the best individuals of
    ``candidates`` GA populations (below) — and chooses one per sample by dynamic programming:

    .. math::

        \\max_{c_0 \\dots c_J} \\sum_j S(c_j)\\quad \\text{s.t.}\\quad
        \\|c_j - c_{j-1}\\|_\\infty \\le \\omega_{\\max} \\Delta t

    (transitions faster than ``max_joint_speed`` are allowed only at a large penalty, so a plan
    always exists). A shape has several joint vectors (:mod:`avoidman.kinematics.symmetry`):
    the chosen plan keeps, at every sample, the copy nearest the shape before (so interpolation
    between samples stays on one copy), and the servo aims at the copy nearest the arm (the
    PA10's W2, which moves no tip, is then not chased). On line it steers the shape towards the plan interpolated a little ahead:
    ``v = K_v (q_plan(t + lead) − q)``. It is the reference, not a real-time method.

    **GA candidates** (arms without a planar map, e.g. the PA10): one :class:`OneStepGA` with
    ``candidates`` populations (slots of :meth:`OneStepGA.step_many`: every generation decodes
    and scores all of them in one batch) runs ``first_generations`` generations at r_d(t_0) and
    then ``generations`` more at every later sample. The populations carry over from sample to
    sample, so each sample starts from the previous sample's shapes (genes, and configurations
    as Newton warm starts) rather than from random ones, and each population follows its peak
    along the path as the 1-step GA does on line (immigrants and large mutations keep looking
    for new peaks). A sample's candidates are the best of every population, plus the
    *continuations* of the ``candidates`` previous candidates with the best dynamic-programming
    totals so far: the same free joints, the IK joints solved at the new target from
    themselves. A continuation stays within reach of its predecessor, so the best chain always
    has a successor without a jump; without them the populations' bests switch between
    equivalent shapes (a wrist flip; any value of the PA10's W2, which moves no link tip and so
    leaves S unchanged) and the plan has to take penalised jumps that the servo then chases at
    full joint speed. The measurements behind this design and its defaults are in
    docs/controllers.md.

    Args:
        sample_period: Δt between planned shapes (s).
        candidates: shapes kept per sample.
        max_joint_speed: ω_max (rad/s) of the continuity limit. Default 0.9 rad/s: just under
            the slowest joint of the bundled robots (the PA10's S1 and S2, 0.995 rad/s; the
            planar arms allow 1.57 rad/s).
        kv: K_v (1/s).
        lead: how far ahead of t the plan is read (s).
        map_step_deg: grid step of the planar maps.
        progress: show a progress bar over the samples.
        first_generations: GA generations at the first sample (GA candidates only).
        generations: GA generations at every later sample (GA candidates only).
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
        first_generations: int = 60,
        generations: int = 10,
    ) -> None:
        self.sample_period = float(sample_period)
        self.candidate_count = int(candidates)
        self.max_joint_speed = float(max_joint_speed)
        self.kv = float(kv)
        self.lead = float(lead)
        self.map_step_deg = float(map_step_deg)
        self.progress = progress
        self.first_generations = check_count(first_generations, "first_generations", minimum=1)
        self.generations = check_count(generations, "generations", minimum=1)
        self.horizon = 0.0

    def reset(self, context: ControlContext) -> None:
        super().reset(context)
        if context.path is None:
            raise InputError("PathPlanning needs the whole path (an off-line planner)")
        self.plan = self.make_plan(context)

    # ------------------------------------------------------------------ planning
    def make_plan(self, context: ControlContext) -> Plan:
        path = context.path
        self.symmetries = shape_symmetries(context.robot)
        times = np.arange(0.0, path.duration + 1e-9, self.sample_period)
        self.sample_times = times
        self.context = context  # the world the transitions are checked in (make_plan is public)
        samples = tqdm(times, desc="planning", disable=not self.progress, leave=False)
        if context.robot.planar_lengths is not None:
            candidates = [
                self._planar_candidates(context, path.position(t), self._world(context, t))
                for t in samples
            ]
            candidates[0] = self._with_start(context, candidates[0])
        else:
            candidates = self._ga_candidates(
                context, ((path.position(t), self._world(context, t)) for t in samples)
            )
        shapes, values = self._dynamic_programming(context.robot, candidates)
        for j in range(1, len(shapes)):  # one copy of each shape: the nearest the one before
            shapes[j] = self.symmetries.nearest(shapes[j], shapes[j - 1])
        return Plan(times, shapes, values, candidates)

    @staticmethod
    def _world(context, t: float):
        """The scene a sample at time t is planned on: ``context.scene.at(t)``. The loop gives a
        planner the world as known at t = 0 (a static scene, the same at every t), and the
        oracle the true time-varying one (docs/theory.md §9)."""
        return None if context.scene is None else context.scene.at(t)

    @staticmethod
    def _with_start(context, found):
        """The first sample's candidates: the arm's start shape alone when it is known (valued
        as the best candidate found, a constant of every plan), else ``found``.

        The plan must start where the arm is: with the other candidates kept beside it, the
        dynamic programme could start elsewhere — on the mirror twin of the start peak, tied at
        the start, or on a better peak when the start is off its peak — and the servo would then
        swing the arm there at t = 0, whatever ``max_joint_speed`` allows.
        """
        if context.q0 is None:
            return found
        return [(np.asarray(context.q0, dtype=float), max((v for _, v in found), default=0.0))]

    def _planar_candidates(self, context, target, scene):
        from ..optimize.maps import distribution_map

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

    def _ga_candidates(self, context, samples):
        """Candidates at every sample: the best of each population, carried along the path, and
        the continuations of the previous sample's most promising candidates (class docstring).
        ``samples`` yields (target, scene at the sample's time)."""
        robot = context.robot
        ga = OneStepGA(
            robot,
            fitness="amsip" if context.scene is not None else "amsi",
            scene=self._world(context, 0.0),
            seed=context.seed * 1000,  # population k draws from seed * 1000 + k
            fitness_kwargs=context.index_kwargs,
        )
        free = ga.parametrization.free_index
        candidates, score = [], None
        for j, (target, world) in enumerate(samples):
            target = np.asarray(target, dtype=float)
            rows = np.repeat(target[None], self.candidate_count, axis=0)
            scenes = None if world is None else [world] * self.candidate_count
            for _ in range(self.first_generations if j == 0 else self.generations):
                results = ga.step_many(rows, scenes)
            found = [(r.q, float(r.fitness)) for r in results if r.ok]
            if j == 0:
                found = self._with_start(context, found)
                score = np.array([value for _, value in found])
            else:
                found += self._continuations(
                    ga, robot, free, candidates[-1], score, found, target, world
                )
                table = self._transitions(robot, candidates[-1], found, score, self.sample_times[j])
                score = np.max(table, axis=1)
            candidates.append(found)
        return candidates

    def _continuations(self, ga, robot, free, previous, score, found, target, world):
        """The ``candidates`` previous candidates with the best totals so far (a beam of the
        dynamic programme), moved to ``target`` with their free joints held and their IK joints
        solved from themselves: each stays within reach of its predecessor, so the best chain
        always has a successor without a jump. Those that repeat a population's best are left
        out."""
        beam = np.argsort(-score, kind="stable")[: self.candidate_count]
        shapes = np.array([previous[k][0] for k in beam])
        q, ok, fitness, _ = ga.evaluate(shapes[:, free], target, shapes, world)
        out = []
        for k in range(beam.size):
            if ok[k] and all(
                np.max(np.abs(shape_error(robot, q[k], other))) > 1e-9 for other, _ in found
            ):
                out.append((q[k], float(fitness[k])))
        return out

    def _transitions(self, robot, previous, current, score, t_end=None):
        """DP table: ``[a, b]`` = best total ending in ``previous[b]`` (``score[b]``), then
        ``current[a]``, less the jump between them (and a large penalty beyond ω_max Δt).

        With ``t_end`` (the time of ``current``) in a moving world, a transition whose linear
        interpolation collides with the world at a control period inside the sample period
        (the times at which the loop measures collisions) is penalised as well: two collision-free samples do not make
        a collision-free motion when an object moves across the gap between them."""
        limit = self.max_joint_speed * self.sample_period
        penalty = 1e12
        table = np.empty((len(current), len(previous)))
        for a, (shape, value) in enumerate(current):
            for b, (prior, _) in enumerate(previous):
                jump = np.max(np.abs(shape_error(robot, shape, prior)))
                table[a, b] = score[b] + value - (penalty if jump > limit else 0.0) - jump
        world = getattr(self.context, "scene", None)
        if t_end is not None and world is not None and world.moving:
            table[self._sweep_collides(robot, previous, current, t_end)] -= penalty
        return table

    def _sweep_collides(self, robot, previous, current, t_end):
        """(len(current), len(previous)) booleans: the interpolated motion from ``previous[b]``
        to ``current[a]`` collides with the true world at an intermediate time."""
        start = np.array([shape for shape, _ in previous])
        end = np.array([shape for shape, _ in current])
        steps = shape_error(robot, end[:, None, :], start[None, :, :])  # (A, B, n)
        hits = np.zeros(steps.shape[:2], dtype=bool)
        checks = max(1, math.ceil(self.sample_period / self.context.dt - 1e-9))
        for k in range(1, checks):
            fraction = k / checks
            t = t_end - (1.0 - fraction) * self.sample_period
            shapes = start[None, :, :] + fraction * steps
            tips = robot.tip_positions(shapes.reshape(-1, robot.n))
            hits |= self.context.scene.at(t).in_collision(tips).reshape(hits.shape)
        return hits

    def _dynamic_programming(self, robot, candidates):
        score = [np.array([value for _, value in candidates[0]])]
        back = []
        for j in range(1, len(candidates)):
            table = self._transitions(
                robot, candidates[j - 1], candidates[j], score[-1], self.sample_times[j]
            )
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

    def command(self, t, q, window, state=None) -> Command:
        goal = self.symmetries.nearest(self.planned_shape(t + self.lead), q)
        velocity = self.kv * shape_error(self.context.robot, goal, q)
        return Command(velocity, future_shapes=[goal], future_times=[t + self.lead])


@register_controller
class OraclePlanning(PathPlanning):
    """The path planner given the true future world: an upper bound no real system has.

    The same planner as :class:`PathPlanning` (the same parameters and defaults), but each
    sample t_j is planned on the true world at t_j, ``scene.at(t_j)``, rather than on the world
    as known at t = 0 (docs/theory.md §9). For a static scene the two are the same controller.
    """

    name = "oracle"
    #: the loop hands this controller the true time-varying scene
    oracle = True
