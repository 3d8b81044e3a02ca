"""Controllers: no preview, single preview and multiple preview on the 1-step GA (docs/theory.md §6)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar

import numpy as np

from .._validation import check_nonnegative, check_positive, finite_array, shown
from ..errors import InputError
from ..kinematics.symmetry import shape_symmetries
from ..optimize.ga import OneStepGA
from .base import Command, ControlContext, Controller
from .law import shape_error
from .registry import register_controller


@register_controller
class NoPreview(Controller):
    """The minimum-norm solution (v = 0), or a local AMSIP gradient ascent in the null space.

    .. math::

        v = k_g\\, \\nabla_q S(q)

    with the gradient by central differences (batched: one AMSIP call on 2n configurations).

    Args:
        gradient_gain: k_g; 0 gives the plain minimum-norm solution.
        step: finite-difference step (rad).
    """

    name = "none"

    def __init__(self, gradient_gain: float = 0.0, step: float = 1e-4) -> None:
        self.gradient_gain = float(gradient_gain)
        self.step = float(step)

    def command(self, t, q, window, state=None) -> Command:
        if self.gradient_gain == 0.0 or window.scene is None:
            return Command(None)
        from ..indices import amsip

        n = q.size
        probes = np.repeat(q[None], 2 * n, axis=0)
        probes[np.arange(n), np.arange(n)] += self.step
        probes[n + np.arange(n), np.arange(n)] -= self.step
        values = amsip(self.context.robot, probes, window.scene, **self.context.index_kwargs)
        gradient = (values[:n] - values[n:]) / (2.0 * self.step)
        return Command(self.gradient_gain * gradient)


@register_controller
class MultiplePreview(Controller):
    """Multiple preview control: p future optimal shapes, weighted (docs/theory.md §6).

    .. math::

        t_k^* = t + k\\,\\tilde t,\\qquad
        v = K_v \\Big(\\sum_{k=1}^{p} k_k\\, \\tilde q_d(t_k^*) - q\\Big),\\qquad \\sum_k k_k = 1

    Every period, a 1-step GA with one population per future time runs one generation at
    r_d(t_k^*) (read through the camera window), its AMSIP scored against the camera's
    prediction of the world at t_k^* (``window.predict``: the objects it sees now, carried on at
    constant velocity, docs/theory.md §9), and offers its best shape q̃_d(t_k^*). A shape
    has several joint vectors with the same link tips (and so the same σ, E, U, S: flips of
    roll-pitch-roll groups, joints that move no tip, 2π turns; see
    :mod:`avoidman.kinematics.symmetry`), and the GA may offer any of them: each q̃_d(t_k^*) is
    taken as its copy nearest q before the weighted sum, which would otherwise average joint
    vectors of different copies into a shape that is none of them. The difference is taken the
    short way round for unlimited joints.

    **GA settings of the controller.** The populations must *track* their optimum from period
    to period (docs/theory.md §5): the law above is a local servo on q̃ − q, with no collision check
    between q and q̃, and the weighted sum is a meaningful shape only when the p shapes lie on
    the same peak of the S map. So the controller runs the GA as a local tracker, whatever the
    GA's own (global-search) defaults: mutation steps of at most ``mutation_scale`` = 0.2 rad
    (σ drawn log-uniformly in [0.002, 0.2] rad) and no random immigrants; every setting can be
    overridden by keyword. The measurements behind both choices are in docs/controllers.md.

    Args:
        horizon: t̃, the spacing of the future times (s); the controller reads p·t̃ ahead.
        weights: k_1 .. k_p (positive; normalised to sum 1). Published: (0.3, 0.65, 0.05).
        kv: K_v (1/s), a scalar or one gain per joint. Default 0.5 (a 2 s time constant
            towards the weighted future shape).
        population, elite: GA settings (32 individuals per future time, 2 elite).
        mutation_scale: the GA's largest mutation standard deviation (rad), default 0.2.
        immigrants: random individuals per generation, default 0.
        shell_margin: δ (m), default 0: the GA scores the future shapes with the potential's
            first shell widened by δ (:meth:`PotentialShells.widened
            <avoidman.scene.PotentialShells.widened>`), so that the shapes it offers keep
            their links at least Δh + δ from every object where they can; the run's S is
            measured with the scene's own shells.
        **ga_options: further keyword arguments of :class:`OneStepGA`.
    """

    name = "multiple"
    hint_keys: ClassVar[dict[str, str]] = {
        "multiple_horizon": "horizon",
        "weights": "weights",
        "kv": "kv",
        "population": "population",
    }

    def __init__(
        self,
        horizon: float = 5.0,
        weights: Sequence[float] = (0.3, 0.65, 0.05),
        kv: float | Sequence[float] = 0.5,
        population: int = 32,
        elite: int = 2,
        mutation_scale: float = 0.2,
        immigrants: int = 0,
        shell_margin: float = 0.0,
        **ga_options,
    ) -> None:
        self.shell_margin = check_nonnegative(shell_margin, "shell_margin", "m")
        weights = finite_array(weights, "weights", shape=(None,))
        if weights.size == 0 or np.any(weights <= 0):
            raise InputError(
                f"weights must be positive numbers, got {weights.tolist()}", name="weights"
            )
        self.step_ahead = check_positive(horizon, "horizon", "seconds")
        self.weights = weights / weights.sum()
        self.horizon = self.step_ahead * weights.size
        gains = finite_array(kv, "kv")
        if gains.ndim > 1 or np.any(gains < 0.0):
            raise InputError(f"must be a number >= 0 or one per joint, got {shown(kv)}", name="kv")
        self.kv = kv
        self.population = population  # checked by the GA at reset (a run's error, not the spec's)
        self.elite = elite
        self.ga_options = {"mutation_scale": mutation_scale, "immigrants": immigrants, **ga_options}

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(horizon={self.step_ahead:g}, "
            f"weights={np.round(self.weights, 4).tolist()}, kv={self.kv})"
        )

    def reset(self, context: ControlContext) -> None:
        super().reset(context)
        fitness = "amsip" if context.scene is not None else "amsi"
        self._scored: dict[int, tuple] = {}
        self.ga = OneStepGA(
            context.robot,
            fitness=fitness,
            scene=self.scored_scene(context.scene),
            population=self.population,
            elite=self.elite,
            seed=context.seed,
            fitness_kwargs=context.index_kwargs,
            initial_q=None if context.q0 is None else context.q0[None],
            **self.ga_options,
        )
        self.symmetries = shape_symmetries(context.robot)
        gains = np.asarray(self.kv, dtype=float)
        if gains.ndim == 1 and gains.size != context.robot.n:
            raise InputError(
                f"needs one gain per joint ({context.robot.n}), got {gains.size}", name="kv"
            )
        self.kv_vector = np.broadcast_to(gains, (context.robot.n,))

    def scored_scene(self, scene):
        """The scene the GA scores a shape against: ``scene`` with its first shell widened by
        ``shell_margin`` (``scene`` itself without a margin; the same object for the same
        scene, so that the compiled engine packs it once)."""
        if scene is None or self.shell_margin == 0.0:
            return scene
        hit = self._scored.get(id(scene))
        if hit is None or hit[0] is not scene:
            if len(self._scored) >= 16:
                self._scored.clear()
            hit = self._scored[id(scene)] = (
                scene,
                scene.with_shells(scene.shells.widened(self.shell_margin)),
            )
        return hit[1]

    def future_times(self, t: float) -> np.ndarray:
        return t + self.step_ahead * np.arange(1, self.weights.size + 1)

    def command(self, t, q, window, state=None) -> Command:
        times = self.future_times(t)
        targets = np.atleast_2d(window.position(times))
        # each future shape scored against the world the camera predicts at its time (§9)
        scenes = None if window.scene is None else [window.predict(t_k) for t_k in times]
        if scenes is None or all(s is self.context.scene for s in scenes):
            results = self.ga.step_many(targets)  # a static world the camera sees whole
        else:
            results = self.ga.step_many(targets, [self.scored_scene(s) for s in scenes])
        offered = np.array([result.q if result.ok else q for result in results])
        shapes = self.symmetries.nearest(offered, q)
        # Σ k_k q̃_k − q = Σ k_k (q̃_k − q) as Σ k_k = 1; each difference the short way round
        velocity = self.kv_vector * (self.weights @ shape_error(self.context.robot, shapes, q))
        return Command(
            velocity,
            future_shapes=list(shapes),
            future_times=list(times),
            future_fitness=[float(r.fitness) for r in results],
        )


@register_controller
class SinglePreview(MultiplePreview):
    """Single preview control: one future optimal shape at t* = t + t̃ (docs/theory.md §6).

    .. math::

        v = K_v (\\tilde q_d(t + \\tilde t) - q)

    Published: t̃ = 10 s. The GA settings and their defaults are those of
    :class:`MultiplePreview` (a local tracker: ``mutation_scale`` 0.2 rad, no immigrants).
    """

    name = "single"
    hint_keys: ClassVar[dict[str, str]] = {
        "single_horizon": "horizon",
        "kv": "kv",
        "population": "population",
    }

    def __init__(self, horizon: float = 10.0, kv: float | Sequence[float] = 0.5, **options):
        super().__init__(horizon=horizon, weights=(1.0,), kv=kv, **options)
