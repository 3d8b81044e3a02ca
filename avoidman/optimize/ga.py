"""The 1-step GA: a population of free-joint genes that advances one generation per control period."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from .. import engine
from .._validation import (
    as_float_array,
    check_choice,
    check_count,
    check_finite,
    check_nonnegative,
    check_probability,
    check_seed,
)
from ..errors import InputError
from ..kinematics import Robot
from ..nullspace import DEFAULT_RTOL
from .parametrization import Parametrization
from .planar_ik import wrap_angle

#: Named fitness functions (indices of :mod:`avoidman.indices`).
FITNESS_NAMES = ("amsi", "amsip")
CROSSOVERS = ("blend", "uniform", "none")
#: Largest population (and tournament): every period scores every individual, a batch of
#: population × n × m × n Jacobian entries.
MAX_POPULATION = 10_000


@dataclass(frozen=True)
class GAResult:
    """The best individual of one generation, at that generation's target.

    Attributes:
        q: (n,) its configuration (IK joints NaN if no individual was feasible).
        fitness: its fitness (the unfit value if none was feasible).
        genes: (n − m,) its genes.
        generation: generations this population has run, this one included (1 after the first).
        ok: whether it is feasible (IK converged, limits respected, fitness finite).
        target: (m,) the target it was evaluated at.
        branch: the closed-form branch of its IK (+1 / −1), ``None`` for Newton.
        feasible: how many individuals of the population were feasible.
        population_fitness: (P,) the fitness of every individual evaluated in this generation.
    """

    q: np.ndarray
    fitness: float
    genes: np.ndarray
    generation: int
    ok: bool
    target: np.ndarray
    branch: int | None
    feasible: int
    population_fitness: np.ndarray = field(repr=False)

    def __repr__(self) -> str:
        q = np.array2string(self.q, precision=4)
        return (
            f"GAResult(generation={self.generation}, fitness={self.fitness:.6g}, ok={self.ok}, "
            f"feasible={self.feasible}/{self.population_fitness.size}, q={q})"
        )


@dataclass
class _Slot:
    """One population: genes, the configurations they decoded to last (warm starts), its RNG."""

    rng: np.random.Generator
    genes: np.ndarray
    warm: np.ndarray
    generation: int = 0
    last: GAResult | None = None


class OneStepGA:
    """A genetic algorithm that runs one generation per control period (docs/theory.md §5).

    Every :meth:`step` evaluates the whole population at the period's target (one batched decode
    and one batched fitness call), reports its best individual, and breeds the next population:

    1. **Elite**: the ``elite`` fittest individuals pass unchanged. They are re-evaluated at the
       next period's target (with their own configuration as the IK warm start), so at a fixed
       target the best fitness never decreases; at a moving target the elite is what tracks.
    2. **Selection**: tournaments of ``tournament`` individuals drawn with replacement; the fitter
       wins (rank-based, so fitness scale and sign do not matter).
    3. **Crossover** (probability ``crossover_rate``): ``"blend"`` (BLX-α) draws each child gene
       uniformly on the segment between its parents' genes, widened by ``blend`` on both sides,
       with angle differences taken the short way round for unlimited joints; ``"uniform"`` takes
       each gene from either parent; ``"none"`` copies the first parent.
    4. **Mutation**: each gene mutates with probability ``mutation_rate`` by a Gaussian step whose
       standard deviation is drawn log-uniformly in
       [``mutation_scale`` / ``mutation_spread``, ``mutation_scale``]
       (radians; metres for prismatic joints), so the same operator makes both the large jumps
       that explore and the small ones that refine.
    5. **Immigrants**: ``immigrants`` individuals are drawn at random each generation (diversity
       for a moving optimum; there are no restarts).

    Genes of unlimited revolute joints wrap into [-π, π); the others are clipped into their limits.
    A child starts its IK from its first parent's configuration.

    **Unfit individuals** (IK failed — the target is unreachable for those genes — or a
    non-finite fitness) get the fitness ``min(0, f_min) − unfit_margin``, f_min being the lowest
    feasible fitness of the generation. The default margin is 0 for ``"amsi"`` (unfit means E = 0,
    docs/theory.md §4) and 1 otherwise (AMSIP and callables may be negative: unfit ranks below every
    feasible shape).

    **Reproducibility**: population slot k draws from ``numpy.random.default_rng(seed + k)``, so
    the same seed gives the same results, and slot k of :meth:`step_many` behaves as slot 0 of a
    GA seeded with ``seed + k``.

    Args:
        robot: the arm.
        fitness: ``"amsi"``, ``"amsip"`` (needs ``scene``) or a callable ``f(Q (B, n)) -> (B,)``.
        scene: the working scene for ``"amsip"``.
        population: individuals per population (≥ 2).
        elite: individuals kept unchanged (0 ≤ elite < population).
        seed: RNG seed (an int), or ``None`` for fresh entropy.
        parametrization: genes → configurations; default ``Parametrization(robot, max_iterations=8,
            restarts=0)``: a bounded Newton budget per period; an individual whose IK does not
            converge within it is unfit for this generation.
        fitness_kwargs: keyword arguments of the named index, e.g. ``{"length_unit": 0.01}``.
        tournament: tournament size (≥ 1).
        crossover: ``"blend"``, ``"uniform"`` or ``"none"``.
        crossover_rate: probability that a child is a crossover of two parents.
        blend: α of the blend crossover.
        mutation_rate: per-gene mutation probability.
        mutation_scale: largest mutation standard deviation.
        mutation_spread: ratio of the largest to the smallest mutation standard deviation.
        immigrants: random individuals per generation.
        unfit_margin: see above (``None``: the default for the fitness).
        initial_q: (k, n) or (n,) configurations whose genes replace the first k random
            individuals of every new population, with themselves as IK warm starts (e.g. the
            arm's present shape), so that each decodes back to its own configuration at its own
            EE position: Newton starts from its IK joints; the closed form, which needs no start,
            takes its elbow branch (also with a fixed ``branch``, for it and its descendants;
            see :meth:`_warm_on_other_branch`).

    Raises:
        InputError: population < 2, elite ≥ population, elite + immigrants > population, an
            unknown fitness name, ``"amsip"`` without a scene, a parametrization of another robot,
            rates outside [0, 1], an unknown crossover.
    """

    def __init__(
        self,
        robot: Robot,
        fitness: str | Callable[[np.ndarray], np.ndarray] = "amsi",
        scene=None,
        population: int = 32,
        elite: int = 2,
        seed: int | None = 0,
        parametrization: Parametrization | None = None,
        fitness_kwargs: Mapping | None = None,
        *,
        tournament: int = 3,
        crossover: str = "blend",
        crossover_rate: float = 0.9,
        blend: float = 0.3,
        mutation_rate: float = 0.5,
        mutation_scale: float = 2.0,
        mutation_spread: float = 100.0,
        immigrants: int = 2,
        unfit_margin: float | None = None,
        initial_q=None,
    ) -> None:
        if not isinstance(robot, Robot):
            raise InputError(f"robot must be an avoidman Robot, got {type(robot).__name__}")
        self.robot = robot
        self.population = check_count(population, "population", minimum=2, limit=MAX_POPULATION)
        self.elite = check_count(elite, "elite")
        if self.elite >= self.population:
            raise InputError(
                f"elite must be smaller than the population ({self.population}), got {elite!r}"
            )
        self.immigrants = check_count(immigrants, "immigrants")
        if self.elite + self.immigrants > self.population:
            raise InputError(
                f"elite + immigrants ({self.elite} + {self.immigrants}) exceed the population "
                f"({self.population})"
            )
        self.tournament = check_count(tournament, "tournament", minimum=1, limit=MAX_POPULATION)
        self.crossover = check_choice(crossover, CROSSOVERS, "crossover")
        self.crossover_rate = check_probability(crossover_rate, "crossover_rate")
        self.mutation_rate = check_probability(mutation_rate, "mutation_rate")
        self.blend = check_nonnegative(blend, "blend")
        self.mutation_scale = check_nonnegative(mutation_scale, "mutation_scale")
        self.mutation_spread = check_nonnegative(mutation_spread, "mutation_spread")
        if self.mutation_spread < 1.0:
            raise InputError(
                f"mutation_spread must be at least 1, got {mutation_spread!r}",
                name="mutation_spread",
            )
        self.seed = check_seed(seed)

        if parametrization is None:
            parametrization = Parametrization(robot, max_iterations=8, restarts=0)
        elif not isinstance(parametrization, Parametrization):
            raise InputError(
                f"parametrization must be a Parametrization, got {type(parametrization).__name__}"
            )
        elif parametrization.robot is not robot:
            raise InputError("the parametrization was built for another robot object")
        self.parametrization = parametrization
        self.fitness_kwargs = dict(fitness_kwargs or {})
        self.fitness_name, self._fitness = _fitness_function(
            robot, fitness, scene, self.fitness_kwargs, parametrization
        )
        self.scene = scene
        self._named = not callable(fitness)
        if unfit_margin is None:
            unfit_margin = 0.0 if self.fitness_name == "amsi" else 1.0
        self.unfit_margin = check_nonnegative(unfit_margin, "unfit_margin")
        self._initial_q = None
        if initial_q is not None:
            self._initial_q = np.atleast_2d(robot.check_q(initial_q))[: self.population].copy()
        self._slots: list[_Slot] = []

    def __repr__(self) -> str:
        return (
            f"OneStepGA(robot={self.robot.name!r}, fitness={self.fitness_name!r}, "
            f"population={self.population}, elite={self.elite}, seed={self.seed}, "
            f"slots={len(self._slots)}, generation={self.generation})"
        )

    # ----------------------------------------------------------------- state
    @property
    def generation(self) -> int:
        """Generations run by population slot 0 (0 before the first step)."""
        return self._slots[0].generation if self._slots else 0

    @property
    def slots(self) -> int:
        """How many populations exist (one per target slot of :meth:`step_many`)."""
        return len(self._slots)

    def genes(self, slot: int = 0) -> np.ndarray:
        """(P, n − m) genes of the population that the next step of ``slot`` will evaluate."""
        return self._slot(slot).genes.copy()

    def best(self, slot: int = 0) -> GAResult | None:
        """The result of the last step of ``slot`` (``None`` before the first)."""
        return self._slot(slot).last

    def reset(self) -> None:
        """Forget every population (the next step starts from random genes)."""
        self._slots = []

    def _slot(self, slot: int) -> _Slot:
        if not 0 <= slot < len(self._slots):
            raise InputError(f"slot must be between 0 and {len(self._slots) - 1}, got {slot}")
        return self._slots[slot]

    def _new_slot(self, k: int) -> _Slot:
        rng = np.random.default_rng(None if self.seed is None else self.seed + k)
        par = self.parametrization
        genes = par.random_genes(self.population, rng)
        warm = np.full((self.population, self.robot.n), np.nan)
        if self._initial_q is not None:  # their genes, and themselves as the IK warm starts
            count = self._initial_q.shape[0]
            genes[:count] = par.normalize_genes(par.genes_of(self._initial_q))
            warm[:count] = self._initial_q
        return _Slot(rng=rng, genes=genes, warm=warm)

    # ----------------------------------------------------------------- stepping
    def step(self, target) -> GAResult:
        """Run exactly one generation of population slot 0 against ``target``.

        The population evaluated is the one bred by the previous step (the first step evaluates
        the initial random one). Its best individual is returned; since the elite of every
        generation is carried over and re-evaluated, at a fixed target this is the best
        individual found so far.

        Args:
            target: (m,) EE task coordinates for this period.

        Returns:
            The :class:`GAResult` of the best individual evaluated at ``target``.

        Raises:
            InputError: a target of the wrong shape or not finite.
        """
        m = self.robot.m
        target = as_float_array(target, "target")
        if target.shape != (m,):
            raise InputError(
                f"target must have shape ({m},) for task {self.robot.task!r}, got {target.shape}"
            )
        return self._advance(check_finite(target, "target")[None])[0]

    def step_many(self, targets, scenes=None) -> list[GAResult]:
        """One generation of each of p populations, population k against ``targets[k]``.

        The populations are created on first use and kept per slot (multiple preview keeps one per
        future time). All p · P individuals are decoded and evaluated in one batch. Calling with
        fewer targets than slots advances only the first ones.

        Args:
            targets: (p, m) one target per slot.
            scenes: ``None`` (the GA's scene), or p scenes, slot k's AMSIP scored against
                ``scenes[k]`` (e.g. the world a preview controller predicts at its k-th future
                time, docs/theory.md §9). Only for ``fitness="amsip"``.

        Returns:
            p :class:`GAResult`, in slot order.

        Raises:
            ValueError: targets of the wrong shape or not finite; scenes that are not p
                :class:`~avoidman.scene.Scene` or a fitness other than ``"amsip"``.
        """
        m = self.robot.m
        targets = as_float_array(targets, "targets")
        if targets.ndim != 2 or targets.shape[1] != m or targets.shape[0] < 1:
            raise InputError(
                f"targets must have shape (p, {m}) with p ≥ 1 for task {self.robot.task!r}, "
                f"got {targets.shape}"
            )
        return self._advance(check_finite(targets, "targets"), self._check_scenes(scenes, targets))

    def _check_scenes(self, scenes, targets) -> tuple | None:
        """Per-slot scenes, or ``None`` when every slot uses the GA's own scene."""
        if scenes is None:
            return None
        scenes = tuple(scenes)
        if len(scenes) != targets.shape[0]:
            raise InputError(
                f"scenes must hold one scene per target ({targets.shape[0]}), got {len(scenes)}"
            )
        if all(s is self.scene for s in scenes):
            return None
        if self.fitness_name != "amsip" or not self._named:
            raise InputError(
                f"per-target scenes apply to the 'amsip' fitness only, not {self.fitness_name!r}"
            )
        from ..scene import Scene

        for k, scene in enumerate(scenes):
            if not isinstance(scene, Scene):
                raise InputError(f"scenes[{k}] must be a Scene, got {type(scene).__name__}")
        return scenes

    def _advance(self, targets: np.ndarray, scenes: tuple | None = None) -> list[GAResult]:
        count = targets.shape[0]
        while len(self._slots) < count:
            self._slots.append(self._new_slot(len(self._slots)))
        slots = self._slots[:count]
        size = self.population
        if count == 1:
            genes, warm, rows = slots[0].genes, slots[0].warm, targets[0]
        else:
            genes = np.concatenate([s.genes for s in slots])
            warm = np.concatenate([s.warm for s in slots])
            rows = np.repeat(targets, size, axis=0)
        q, ok, fitness, branch = self._evaluate(genes, rows, warm, scenes, size)
        results = []
        for k, slot in enumerate(slots):
            part = slice(k * size, (k + 1) * size)
            f = self._apply_floor(fitness[part], ok[part])
            results.append(self._breed(slot, targets[k], q[part], ok[part], f, branch[part]))
        return results

    def evaluate(
        self,
        genes: np.ndarray,
        targets: np.ndarray,
        warm: np.ndarray | None = None,
        scene=None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Decode and score a batch of genes as one generation does (public for benchmarks).

        Args:
            genes: (B, n − m) genes within their ranges.
            targets: (m,) or (B, m).
            warm: (B, n) IK warm starts (NaN rows start cold).
            scene: the scene of the AMSIP fitness for this batch (default: the GA's).

        Returns:
            ``(q, ok, fitness, branch)``: (B, n), (B,) bool, (B,) with the unfit value applied
            over this batch, (B,) ints (0 for Newton).
        """
        genes = np.atleast_2d(as_float_array(genes, "genes"))
        targets = as_float_array(targets, "targets")
        scenes = None if scene is None else self._check_scenes([scene], np.zeros((1, 1)))
        q, ok, fitness, branch = self._evaluate(genes, targets, warm, scenes, genes.shape[0])
        return q, ok, self._apply_floor(fitness, ok), branch

    def _evaluate(self, genes, targets, warm, scenes=None, size=None):
        """Decode with every branch to try, score the feasible rows; −inf where unfit.

        With ``scenes``, rows ``[k size, (k + 1) size)`` are scored against ``scenes[k]``.
        """
        par = self.parametrization
        batch = genes.shape[0]
        slot = None if scenes is None else np.arange(batch) // size
        best = None
        for b in par.branches:
            q, ok, tips, jacobians = par.decode_kinematics(genes, targets, warm, b)
            f = np.full(batch, -np.inf)
            if ok.any():
                f[ok] = self._call_fitness(
                    q[ok], tips, jacobians, scenes, None if slot is None else slot[ok]
                )
            if best is None:
                best = [q, ok, f, np.full(batch, 0 if b is None else b)]
            else:
                better = f > best[2]
                for k, new in enumerate((q, ok, f)):
                    best[k][better] = new[better]
                best[3][better] = b
        q, ok, f, branch = best
        flip = self._warm_on_other_branch(warm)
        if flip is not None:  # rare: only configurations from outside (initial_q) start there
            b = -par.branches[0]
            rows = targets if targets.ndim == 1 else targets[flip]
            q_flip, ok_flip, tips, jacobians = par.decode_kinematics(genes[flip], rows, None, b)
            f_flip = np.full(q_flip.shape[0], -np.inf)
            if ok_flip.any():
                rows_slot = None if slot is None else slot[flip][ok_flip]
                f_flip[ok_flip] = self._call_fitness(
                    q_flip[ok_flip], tips, jacobians, scenes, rows_slot
                )
            q[flip], ok[flip], f[flip], branch[flip] = q_flip, ok_flip, f_flip, b
        ok &= np.isfinite(f)
        return q, ok, f, branch

    def _warm_on_other_branch(self, warm) -> np.ndarray | None:
        """Rows whose warm start lies on the other elbow branch of a fixed-branch closed form.

        The closed form needs no start, but the branch is what a warm start decides in it: as
        Newton from a warm start stays on that start's IK solution, a row warm-started from a
        configuration on the other branch (an ``initial_q`` there, or a descendant of one) is
        decoded on that branch. Branch +1 puts the last joint in [0, π]; at the fold and at full
        stretch (sin q_n = 0) the branches coincide and the parametrization's branch is kept.
        ``None`` when there are no such rows (always for Newton and for ``branch="best"``).
        """
        par = self.parametrization
        if warm is None or par.method != "closed_form" or len(par.branches) != 1:
            return None
        with np.errstate(invalid="ignore"):
            flip = par.branches[0] * np.sin(warm[:, -1]) < -1e-12  # NaN (cold) rows: False
        return flip if flip.any() else None

    def _apply_floor(self, fitness: np.ndarray, ok: np.ndarray) -> np.ndarray:
        if ok.all():
            return fitness
        feasible = fitness[ok]
        floor = (min(0.0, float(feasible.min())) if feasible.size else 0.0) - self.unfit_margin
        return np.where(ok, fitness, floor)

    def _call_fitness(
        self, q: np.ndarray, tips: np.ndarray, jacobians: np.ndarray, scenes=None, slot=None
    ) -> np.ndarray:
        if scenes is not None and all(s is scenes[0] for s in scenes):
            values = self._fitness(q, tips, jacobians, scenes[0])
        elif scenes is not None:  # the rows of slot k scored against scenes[k]
            values = np.empty(q.shape[0])
            for k, scene in enumerate(scenes):
                rows = np.flatnonzero(slot == k)
                if rows.size:
                    values[rows] = self._fitness(q[rows], tips[rows], jacobians[rows], scene)
        elif self._named:
            values = self._fitness(q, tips, jacobians)
        else:
            values = self._fitness(q)
        values = np.asarray(values, dtype=float)
        if values.shape != (q.shape[0],):
            raise InputError(
                f"the fitness must return one value per configuration, shape ({q.shape[0]},), "
                f"got shape {values.shape}"
            )
        return values

    def _breed(self, slot: _Slot, target, q, ok, fitness, branch) -> GAResult:
        slot.generation += 1
        best = int(np.argmax(fitness))
        result = GAResult(
            q=q[best].copy(),
            fitness=float(fitness[best]),
            genes=slot.genes[best].copy(),
            generation=slot.generation,
            ok=bool(ok[best]),
            target=np.array(target, dtype=float),
            branch=None if self.parametrization.method == "newton" else int(branch[best]),
            feasible=int(ok.sum()),
            population_fitness=fitness.copy(),
        )
        slot.last = result
        slot.genes, slot.warm = self._next_population(slot.rng, slot.genes, q, fitness)
        return result

    def _next_population(self, rng, genes, q, fitness):
        par = self.parametrization
        size, width = genes.shape
        elite = np.argsort(-fitness, kind="stable")[: self.elite]
        count = size - self.elite - self.immigrants
        entrants = rng.integers(0, size, size=(2 * count, self.tournament))
        # one draw for every uniform variate of the generation: crossing, blend/uniform
        # choice, mutation flag, log10 of the mutation scale; then the mutations' normals
        uniform = rng.random((count, 3 * width + 1))
        normal = rng.standard_normal((count, width))
        draws = (elite, entrants, uniform, normal)
        bred = self._compiled_breeding(genes, q, fitness, *draws)
        if bred is None:
            bred = self._numpy_breeding(genes, q, fitness, *draws)
        new, warm = bred
        if self.immigrants:
            newcomers = par.normalize_genes(par.random_genes(self.immigrants, rng))
            new = np.concatenate([new, newcomers])
            warm = np.concatenate([warm, np.full((self.immigrants, q.shape[1]), np.nan)])
        return new, warm

    def _numpy_breeding(self, genes, q, fitness, elite, entrants, uniform, normal):
        """The elite and the children of the next population (normalized) and their warm starts,
        from the generation's random draws (:meth:`_next_population`)."""
        par = self.parametrization
        count, width = normal.shape
        winners = entrants[np.arange(2 * count), np.argmax(fitness[entrants], axis=1)]
        first, second = winners[:count], winners[count:]
        crossing = uniform[:, :1] < self.crossover_rate
        children = genes[first]
        if self.crossover == "blend":
            difference = genes[second] - children
            difference = np.where(par.gene_wraps, wrap_angle(difference), difference)
            u = uniform[:, 1 : width + 1] * (1.0 + 2.0 * self.blend) - self.blend
            children = np.where(crossing, children + u * difference, children)
        elif self.crossover == "uniform":
            take = crossing & (uniform[:, 1 : width + 1] < 0.5)
            children = np.where(take, genes[second], children)
        mutate = uniform[:, width + 1 : 2 * width + 1] < self.mutation_rate
        scale = self.mutation_scale * self.mutation_spread ** (-uniform[:, 2 * width + 1 :])
        children = children + mutate * scale * normal
        new = par.normalize_genes(np.concatenate([genes[elite], children]))
        return new, np.concatenate([q[elite], q[first]])

    def _compiled_breeding(self, genes, q, fitness, elite, entrants, uniform, normal):
        """:meth:`_numpy_breeding` on the compiled engine (the same arithmetic), or ``None`` on
        the numpy engine."""
        if not engine.compiled():
            return None
        settings = (
            self.crossover,
            self.crossover_rate,
            self.blend,
            self.mutation_rate,
            self.mutation_scale,
            self.mutation_spread,
        )
        return engine.breed(
            genes, q, fitness, elite, entrants, uniform, normal, self.parametrization, settings
        )


#: keyword arguments of the array forms of the indices (others go through the robot forms).
_ARRAY_KWARGS = {
    "amsi": frozenset({"weights", "length_unit", "strict", "rtol"}),
    "amsip": frozenset({"ke", "ku", "weights", "length_unit", "strict", "rtol"}),
}


def _fitness_function(robot, fitness, scene, kwargs, parametrization):
    if callable(fitness):
        return getattr(fitness, "__name__", "callable"), fitness
    if not isinstance(fitness, str) or fitness not in FITNESS_NAMES:
        raise InputError(
            f"unknown fitness {fitness!r}; choose one of {', '.join(FITNESS_NAMES)} or pass a "
            "callable f(Q) -> (B,)"
        )
    if fitness == "amsip" and scene is None:
        raise InputError("fitness 'amsip' needs a scene (the working object and its shells)")
    from .. import indices  # lazy: indices does not depend on optimize, nor the reverse at import

    array_form = set(kwargs) <= _ARRAY_KWARGS[fitness]
    q0 = np.zeros((1, robot.n))
    tips0, jacobians0 = parametrization.kinematics(q0)
    if not array_form:  # e.g. a target or target_tolerance: the robot forms take them
        if fitness == "amsi":

            def function(q, tips, jacobians, scene=None):
                return indices.amsi(robot, q, **kwargs)

        else:

            def function(q, tips, jacobians, scene=scene):
                return indices.amsip(robot, q, scene, **kwargs)

        function(q0, tips0, jacobians0)  # bad keywords fail here, not mid-run
        return fitness, function

    # The array layer of the indices (the one the maps use), with the keywords validated once
    # here by the public array form; the Jacobians come from the parametrization (in closed form
    # for planar arms).
    from ..indices.amsi import amsi_unchecked
    from ..indices.amsip import amsip_unchecked
    from ..indices.checks import check_weights

    weights = check_weights(kwargs.get("weights"), robot.n)
    unit = float(kwargs.get("length_unit", 1.0))
    strict = bool(kwargs.get("strict", False))
    rtol = float(kwargs.get("rtol", DEFAULT_RTOL))
    if fitness == "amsi":
        indices.amsi_from_jacobians(jacobians0, **kwargs)  # validates the keywords

        def function(q, tips, jacobians, scene=None):
            return amsi_unchecked(jacobians, weights, unit, strict, rtol)

    else:
        indices.amsip_from_kinematics(tips0, jacobians0, scene, **kwargs)
        ke, ku = float(kwargs.get("ke", 1.0)), float(kwargs.get("ku", 1.0))

        def function(q, tips, jacobians, scene=scene):
            return amsip_unchecked(tips, jacobians, scene, ke, ku, weights, unit, strict, rtol)

    return fitness, function


def local_search(
    parametrization: Parametrization,
    fitness: Callable[[np.ndarray], np.ndarray],
    genes,
    target,
    *,
    branch: int | None = None,
    step: float = 0.05,
    min_step: float = 1e-8,
    max_iterations: int = 1000,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Polish gene vectors by a batched compass search (a local maximum of the fitness).

    From each start, the 2(n − m) points ``g ± h e_k`` are evaluated; the best one is taken if it
    improves the fitness, otherwise the step h is halved, until ``h < min_step``. Used to refine
    a grid optimum (whose resolution is the grid step) or a GA result, for reference values.

    Args:
        parametrization: genes → configurations.
        fitness: ``f(Q (B, n)) -> (B,)``.
        genes: (K, n − m) or (n − m,) starts.
        target: (m,) EE target.
        branch: the closed-form branch to stay on (required for ``branch="best"``
            parametrizations).
        step: initial step h (radians).
        min_step: final step.
        max_iterations: bound on the iterations.

    Returns:
        ``(genes, values, q)``: (K, n − m), (K,) and (K, n) — for one start, without the K axis.
        A start whose own genes are infeasible keeps the value −inf.
    """
    genes = as_float_array(genes, "genes")
    single = genes.ndim == 1
    genes = parametrization.normalize_genes(np.atleast_2d(genes).copy())
    count, width = genes.shape
    directions = np.concatenate([np.eye(width), -np.eye(width)])

    def evaluate(candidates, warm):
        q, ok = parametrization.decode(candidates, target, warm_start=warm, branch=branch)
        values = np.full(candidates.shape[0], -np.inf)
        if ok.any():
            values[ok] = np.asarray(fitness(q[ok]), dtype=float)
        return q, np.where(np.isfinite(values), values, -np.inf)

    q, values = evaluate(genes, None)
    h = np.full(count, float(step))
    for _ in range(int(max_iterations)):
        active = np.flatnonzero((h >= min_step) & np.isfinite(values))
        if active.size == 0:
            break
        trial = genes[active, None, :] + h[active, None, None] * directions
        trial = parametrization.normalize_genes(trial.reshape(-1, width))
        warm = np.repeat(q[active], directions.shape[0], axis=0)
        q_trial, f_trial = evaluate(trial, warm)
        f_trial = f_trial.reshape(active.size, -1)
        pick = np.argmax(f_trial, axis=1)
        gain = f_trial[np.arange(active.size), pick] > values[active]
        rows = active[gain]
        chosen = pick[gain] + np.flatnonzero(gain) * directions.shape[0]
        genes[rows] = trial[chosen]
        values[rows] = f_trial.reshape(-1)[chosen]
        q[rows] = q_trial[chosen]
        h[active[~gain]] *= 0.5
    if single:
        return genes[0], values[0], q[0]
    return genes, values, q
