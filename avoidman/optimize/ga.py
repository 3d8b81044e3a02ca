"""The 1-step GA: a population of free-joint genes that advances one generation per control period."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from .._validation import as_float_array, check_finite
from ..kinematics import Robot
from .parametrization import Parametrization
from .planar_ik import wrap_angle

#: Named fitness functions (indices of :mod:`avoidman.indices`).
FITNESS_NAMES = ("amsi", "amsip")
CROSSOVERS = ("blend", "uniform", "none")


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
    """A genetic algorithm that runs one generation per control period (DESIGN §5).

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
       standard deviation is drawn log-uniformly in [``mutation_scale`` / 100, ``mutation_scale``]
       (radians; metres for prismatic joints), so the same operator makes both the large jumps
       that explore and the small ones that refine.
    5. **Immigrants**: ``immigrants`` individuals are drawn at random each generation (diversity
       for a moving optimum; there are no restarts).

    Genes of unlimited revolute joints wrap into [-π, π); the others are clipped into their limits.
    A child starts its IK from its first parent's configuration.

    **Unfit individuals** (IK failed — the target is unreachable for those genes — or a
    non-finite fitness) get the fitness ``min(0, f_min) − unfit_margin``, f_min being the lowest
    feasible fitness of the generation. The default margin is 0 for ``"amsi"`` (unfit means E = 0,
    DESIGN §4) and 1 otherwise (AMSIP and callables may be negative: unfit ranks below every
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
        parametrization: genes → configurations; default ``Parametrization(robot, restarts=1)``.
        fitness_kwargs: keyword arguments of the named index, e.g. ``{"length_unit": 0.01}``.
        tournament: tournament size (≥ 1).
        crossover: ``"blend"``, ``"uniform"`` or ``"none"``.
        crossover_rate: probability that a child is a crossover of two parents.
        blend: α of the blend crossover.
        mutation_rate: per-gene mutation probability.
        mutation_scale: largest mutation standard deviation.
        immigrants: random individuals per generation.
        unfit_margin: see above (``None``: the default for the fitness).
        initial_q: (k, n) or (n,) configurations whose genes replace the first k random
            individuals of every new population (e.g. the arm's present shape).

    Raises:
        ValueError: population < 2, elite ≥ population, elite + immigrants > population, an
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
        tournament: int = 2,
        crossover: str = "blend",
        crossover_rate: float = 0.9,
        blend: float = 0.3,
        mutation_rate: float = 0.5,
        mutation_scale: float = 0.5,
        immigrants: int = 1,
        unfit_margin: float | None = None,
        initial_q=None,
    ) -> None:
        if not isinstance(robot, Robot):
            raise ValueError(f"robot must be an avoidman Robot, got {type(robot).__name__}")
        self.robot = robot
        self.population = _count(population, "population")
        if self.population < 2:
            raise ValueError(f"population must be at least 2 individuals, got {population!r}")
        self.elite = _count(elite, "elite")
        if self.elite >= self.population:
            raise ValueError(
                f"elite must be smaller than the population ({self.population}), got {elite!r}"
            )
        self.immigrants = _count(immigrants, "immigrants")
        if self.elite + self.immigrants > self.population:
            raise ValueError(
                f"elite + immigrants ({self.elite} + {self.immigrants}) exceed the population "
                f"({self.population})"
            )
        self.tournament = _count(tournament, "tournament")
        if self.tournament < 1:
            raise ValueError(f"tournament must be at least 1, got {tournament!r}")
        if crossover not in CROSSOVERS:
            raise ValueError(f"crossover must be one of {', '.join(CROSSOVERS)}, got {crossover!r}")
        self.crossover = crossover
        self.crossover_rate = _probability(crossover_rate, "crossover_rate")
        self.mutation_rate = _probability(mutation_rate, "mutation_rate")
        self.blend = _non_negative(blend, "blend")
        self.mutation_scale = _non_negative(mutation_scale, "mutation_scale")
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer))):
            raise ValueError(f"seed must be an int or None, got {seed!r}")
        self.seed = None if seed is None else int(seed)

        if parametrization is None:
            parametrization = Parametrization(robot, restarts=1)
        elif not isinstance(parametrization, Parametrization):
            raise ValueError(
                f"parametrization must be a Parametrization, got {type(parametrization).__name__}"
            )
        elif parametrization.robot is not robot:
            raise ValueError("the parametrization was built for another robot object")
        self.parametrization = parametrization
        self.fitness_kwargs = dict(fitness_kwargs or {})
        self.fitness_name, self._fitness = _fitness_function(
            robot, fitness, scene, self.fitness_kwargs
        )
        self.scene = scene
        if unfit_margin is None:
            unfit_margin = 0.0 if self.fitness_name == "amsi" else 1.0
        self.unfit_margin = _non_negative(unfit_margin, "unfit_margin")
        self._initial_genes = None
        if initial_q is not None:
            genes = np.atleast_2d(parametrization.genes_of(initial_q))
            self._initial_genes = parametrization.normalize_genes(genes)[: self.population]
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
            raise ValueError(f"slot must be between 0 and {len(self._slots) - 1}, got {slot}")
        return self._slots[slot]

    def _new_slot(self, k: int) -> _Slot:
        rng = np.random.default_rng(None if self.seed is None else self.seed + k)
        par = self.parametrization
        genes = par.random_genes(self.population, rng)
        if self._initial_genes is not None:
            genes[: self._initial_genes.shape[0]] = self._initial_genes
        warm = np.full((self.population, self.robot.n), np.nan)
        return _Slot(rng=rng, genes=genes, warm=warm)

    # ----------------------------------------------------------------- stepping
    def step(self, target) -> GAResult:
        """Run exactly one generation of population slot 0 against ``target``.

        Args:
            target: (m,) EE task coordinates for this period.

        Returns:
            The :class:`GAResult` of the best individual evaluated at ``target``.

        Raises:
            ValueError: a target of the wrong shape or not finite.
        """
        m = self.robot.m
        target = as_float_array(target, "target")
        if target.shape != (m,):
            raise ValueError(
                f"target must have shape ({m},) for task {self.robot.task!r}, got {target.shape}"
            )
        return self._advance(check_finite(target, "target")[None])[0]

    def step_many(self, targets) -> list[GAResult]:
        """One generation of each of p populations, population k against ``targets[k]``.

        The populations are created on first use and kept per slot (multiple preview keeps one per
        future time). All p · P individuals are decoded and evaluated in one batch. Calling with
        fewer targets than slots advances only the first ones.

        Args:
            targets: (p, m) one target per slot.

        Returns:
            p :class:`GAResult`, in slot order.
        """
        m = self.robot.m
        targets = as_float_array(targets, "targets")
        if targets.ndim != 2 or targets.shape[1] != m or targets.shape[0] < 1:
            raise ValueError(
                f"targets must have shape (p, {m}) with p ≥ 1 for task {self.robot.task!r}, "
                f"got {targets.shape}"
            )
        return self._advance(check_finite(targets, "targets"))

    def _advance(self, targets: np.ndarray) -> list[GAResult]:
        count = targets.shape[0]
        while len(self._slots) < count:
            self._slots.append(self._new_slot(len(self._slots)))
        slots = self._slots[:count]
        size = self.population
        genes = np.concatenate([s.genes for s in slots])
        warm = np.concatenate([s.warm for s in slots])
        rows = np.repeat(targets, size, axis=0)
        q, ok, fitness, branch = self.evaluate(genes, rows, warm)
        results = []
        for k, slot in enumerate(slots):
            part = slice(k * size, (k + 1) * size)
            results.append(
                self._breed(slot, targets[k], q[part], ok[part], fitness[part], branch[part])
            )
        return results

    def evaluate(
        self, genes: np.ndarray, targets: np.ndarray, warm: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Decode and score a batch of genes (the GA's inner evaluation, public for benchmarks).

        Args:
            genes: (B, n − m).
            targets: (m,) or (B, m).
            warm: (B, n) IK warm starts (NaN rows start cold).

        Returns:
            ``(q, ok, fitness, branch)``: (B, n), (B,) bool, (B,) with the unfit value applied,
            (B,) ints (0 for Newton).
        """
        par = self.parametrization
        batch = genes.shape[0]
        best_q = np.full((batch, self.robot.n), np.nan)
        best_ok = np.zeros(batch, dtype=bool)
        best_f = np.full(batch, -np.inf)
        best_branch = np.zeros(batch, dtype=int)
        for b in par.branches:
            q, ok = par.decode(genes, targets, warm_start=warm, branch=b)
            f = np.full(batch, -np.inf)
            if ok.any():
                values = self._call_fitness(q[ok])
                f[ok] = np.where(np.isfinite(values), values, -np.inf)
            better = f > best_f
            best_q[better], best_ok[better], best_f[better] = q[better], ok[better], f[better]
            best_branch[better] = 0 if b is None else b
        best_ok &= np.isfinite(best_f)
        floor = -self.unfit_margin
        if best_ok.any():
            floor = min(0.0, float(best_f[best_ok].min())) - self.unfit_margin
        best_f[~best_ok] = floor
        return best_q, best_ok, best_f, best_branch

    def _call_fitness(self, q: np.ndarray) -> np.ndarray:
        values = np.asarray(self._fitness(q), dtype=float)
        if values.shape != (q.shape[0],):
            raise ValueError(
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
        first = self._tournament(rng, fitness, count)
        second = self._tournament(rng, fitness, count)
        children = genes[first].copy()
        crossing = rng.random(count) < self.crossover_rate
        if self.crossover == "blend":
            difference = genes[second] - genes[first]
            difference = np.where(par.gene_wraps, wrap_angle(difference), difference)
            u = rng.uniform(-self.blend, 1.0 + self.blend, size=(count, width))
            children = np.where(crossing[:, None], children + u * difference, children)
        elif self.crossover == "uniform":
            take = rng.random((count, width)) < 0.5
            children = np.where(crossing[:, None] & take, genes[second], children)
        mutate = rng.random((count, width)) < self.mutation_rate
        scale = self.mutation_scale * 10.0 ** rng.uniform(-2.0, 0.0, size=(count, width))
        children = children + mutate * scale * rng.standard_normal((count, width))
        immigrants = par.random_genes(self.immigrants, rng)
        new_genes = par.normalize_genes(np.concatenate([genes[elite], children, immigrants]))
        nan = np.full((self.immigrants, q.shape[1]), np.nan)
        new_warm = np.concatenate([q[elite], q[first], nan])
        return new_genes, new_warm

    def _tournament(self, rng, fitness: np.ndarray, count: int) -> np.ndarray:
        entrants = rng.integers(0, fitness.size, size=(count, self.tournament))
        winner = np.argmax(fitness[entrants], axis=1)
        return entrants[np.arange(count), winner]


def _fitness_function(robot, fitness, scene, kwargs):
    if callable(fitness):
        return getattr(fitness, "__name__", "callable"), fitness
    if not isinstance(fitness, str) or fitness not in FITNESS_NAMES:
        raise ValueError(
            f"unknown fitness {fitness!r}; choose one of {', '.join(FITNESS_NAMES)} or pass a "
            "callable f(Q) -> (B,)"
        )
    if fitness == "amsip" and scene is None:
        raise ValueError("fitness 'amsip' needs a scene (the working object and its shells)")
    from .. import indices  # noqa: PLC0415 - indices depends on nothing here; keeps import light

    if fitness == "amsi":
        return "amsi", lambda q: indices.amsi(robot, q, **kwargs)
    return "amsip", lambda q: indices.amsip(robot, q, scene, **kwargs)


def _count(value, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    if value < 0:
        raise ValueError(f"{name} must be non-negative, got {value!r}")
    return int(value)


def _probability(value, name: str) -> float:
    number = float(value)
    if not 0.0 <= number <= 1.0:
        raise ValueError(f"{name} must be a probability in [0, 1], got {value!r}")
    return number


def _non_negative(value, name: str) -> float:
    number = float(value)
    if not np.isfinite(number) or number < 0:
        raise ValueError(f"{name} must be a finite non-negative number, got {value!r}")
    return number
