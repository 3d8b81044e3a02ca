"""Tests of the 1-step GA: reproducibility, elitism, convergence on the published planar problem."""

from __future__ import annotations

import numpy as np
import pytest

from avoidman import indices
from avoidman.errors import ResourceLimitError
from avoidman.optimize.ga import GAResult, OneStepGA, local_search
from avoidman.optimize.maps import distribution_map
from avoidman.optimize.parametrization import Parametrization
from avoidman.scene import Polygon, Scene

TARGET = np.array([1.0, 1.0])  # (100, 100) cm
CM = {"length_unit": 0.01}


@pytest.fixture(scope="module")
def grid_optimum(planar4):
    """The optimum of E at (100, 100) cm: the 1° map (both branches), its best peaks polished by
    a local compass search (so the reference is not lowered by the grid resolution)."""
    grid = distribution_map(
        planar4, TARGET, "amsi", branch="best", length_unit=0.01, progress=False
    )
    par = Parametrization(planar4, branch="best")

    def fitness(q):
        return indices.amsi(planar4, q, **CM)

    best = -np.inf
    for peak in grid.peaks(4):
        _, value, _ = local_search(
            par, fitness, peak.q[:2], TARGET, branch=peak.branch, step=np.deg2rad(1.0)
        )
        best = max(best, float(value))
    assert best >= grid.values.max()
    return best


# ---------------------------------------------------------------------- behaviour
def test_step_returns_the_best_individual_at_the_target(planar4):
    ga = OneStepGA(planar4, fitness="amsi", fitness_kwargs=CM, seed=0)
    result = ga.step(TARGET)
    assert isinstance(result, GAResult)
    assert result.generation == 1 and ga.generation == 1
    assert result.ok
    assert result.fitness == pytest.approx(float(indices.amsi(planar4, result.q, **CM)))
    assert result.fitness == result.population_fitness.max()
    np.testing.assert_allclose(planar4.task_position(result.q), TARGET, atol=1e-9)
    np.testing.assert_array_equal(result.q[:2], result.genes)
    assert "GAResult(generation=1" in repr(result)


def test_same_seed_same_result(planar4, pa10):
    for robot, target, kwargs in ((planar4, TARGET, CM), (pa10, [-0.6, -0.3, 0.6], {})):
        runs = []
        for _ in range(2):
            ga = OneStepGA(robot, fitness="amsi", fitness_kwargs=kwargs, seed=7)
            runs.append([ga.step(target) for _ in range(15)])
        for a, b in zip(*runs, strict=True):
            assert a.fitness == b.fitness
            np.testing.assert_array_equal(a.genes, b.genes)
            np.testing.assert_array_equal(a.q, b.q)
        other = OneStepGA(robot, fitness="amsi", fitness_kwargs=kwargs, seed=8)
        assert not np.array_equal(other.step(target).genes, runs[0][0].genes)


@pytest.mark.parametrize("robot_name", ["planar4", "pa10"])
def test_elite_is_never_lost_at_a_fixed_target(robot_name, planar4, pa10):
    robot, target, kwargs = {
        "planar4": (planar4, TARGET, CM),
        "pa10": (pa10, np.array([-0.6, -0.3, 0.6]), {}),
    }[robot_name]
    ga = OneStepGA(robot, fitness="amsi", fitness_kwargs=kwargs, seed=3)
    best = [ga.step(target).fitness for _ in range(60)]
    assert np.all(np.diff(best) >= 0.0)
    assert best[-1] > best[0]


def test_elite_survives_into_the_next_population(planar4):
    ga = OneStepGA(planar4, fitness="amsi", fitness_kwargs=CM, seed=1, elite=3)
    result = ga.step(TARGET)
    order = np.argsort(-result.population_fitness, kind="stable")
    evaluated = ga.genes()  # the population the next step evaluates: elite first
    np.testing.assert_array_equal(evaluated[0], result.genes)
    assert len({tuple(g) for g in evaluated[:3]}) == 3
    assert order[0] == int(np.argmax(result.population_fitness))


def test_genes_wrap_for_unlimited_joints_and_clip_for_limited_ones(planar4, pa10):
    ga = OneStepGA(planar4, fitness="amsi", fitness_kwargs=CM, seed=2, mutation_scale=3.0)
    for _ in range(20):
        ga.step(TARGET)
        genes = ga.genes()
        assert np.all((genes >= -np.pi) & (genes < np.pi))
    ga = OneStepGA(pa10, fitness=lambda q: q[:, 2], seed=2, mutation_scale=3.0)
    par = ga.parametrization
    for _ in range(10):
        ga.step([-0.6, -0.3, 0.6])
        genes = ga.genes()
        assert np.all((genes >= par.gene_lower) & (genes <= par.gene_upper))


def test_reaches_99_percent_of_the_grid_optimum_within_100_generations(planar4, grid_optimum):
    """100 seeds at once: slot k of step_many is the GA seeded with k (one batched evaluation
    of the 100 populations per generation)."""
    seeds = 100
    ga = OneStepGA(planar4, fitness="amsi", fitness_kwargs=CM, seed=0)
    reached = np.zeros(seeds, dtype=bool)
    for _ in range(100):
        results = ga.step_many(np.tile(TARGET, (seeds, 1)))
        reached |= np.array([r.fitness for r in results]) >= 0.99 * grid_optimum
    assert reached.sum() >= 95, f"only {reached.sum()} of {seeds} seeds reached 99 %"


def test_step_many_slot_k_is_the_ga_seeded_with_seed_plus_k(planar4):
    targets = np.array([[1.0, 1.0], [1.2, 0.8], [0.5, 1.5]])
    many = OneStepGA(planar4, fitness="amsi", fitness_kwargs=CM, seed=10)
    history = [many.step_many(targets) for _ in range(5)]
    assert many.slots == 3
    for k in range(3):
        alone = OneStepGA(planar4, fitness="amsi", fitness_kwargs=CM, seed=10 + k)
        for generation in range(5):
            result = alone.step(targets[k])
            np.testing.assert_allclose(history[generation][k].genes, result.genes, atol=1e-12)
            assert history[generation][k].fitness == pytest.approx(result.fitness, rel=1e-12)
            np.testing.assert_allclose(
                planar4.task_position(history[generation][k].q), targets[k], atol=1e-9
            )


def test_population_follows_a_moving_target_without_restart(planar4, grid_optimum):
    ga = OneStepGA(planar4, fitness="amsi", fitness_kwargs=CM, seed=0)
    for _ in range(60):
        ga.step(TARGET)
    for t in np.linspace(0.0, 1.0, 31):  # 3 cm in 30 periods
        moved = TARGET + np.array([0.03 * t, 0.0])
        result = ga.step(moved)
        assert result.ok
        np.testing.assert_allclose(planar4.task_position(result.q), moved, atol=1e-9)
    assert result.fitness > 0.95 * grid_optimum  # the optimum moves little over 3 cm


def test_pa10_results_are_on_target_and_within_limits(pa10):
    ga = OneStepGA(pa10, fitness="amsi", seed=0)
    path = np.array([-0.8, -0.5, 0.6]) + np.outer(np.linspace(0.0, 0.1, 40), [0.0, 1.0, 0.0])
    for target in path:
        result = ga.step(target)
        assert result.ok and result.branch is None
        np.testing.assert_allclose(pa10.task_position(result.q), target, atol=1e-6)
        assert np.all((result.q >= pa10.lower) & (result.q <= pa10.upper))
    assert result.fitness == pytest.approx(float(indices.amsi(pa10, result.q)))


def test_unreachable_individuals_are_unfit(planar4):
    ga = OneStepGA(planar4, fitness="amsi", fitness_kwargs=CM, seed=0)
    result = ga.step([5.0, 0.0])  # out of reach of the 4 m arm
    assert not result.ok and result.feasible == 0
    assert result.fitness == 0.0 and np.all(result.population_fitness == 0.0)
    assert np.all(np.isnan(result.q[2:]))


def test_unfit_individuals_rank_below_negative_fitness(planar4):
    calls = []

    def fitness(q):
        calls.append(q.shape)
        return -100.0 - q[:, 0] ** 2

    ga = OneStepGA(planar4, fitness=fitness, seed=0)
    result = ga.step([3.0, 1.5])  # reachable for some genes only
    values = result.population_fitness
    feasible = values > -101.0 - np.pi**2
    assert 0 < result.feasible < 32
    assert result.ok and result.fitness < 0
    floor = values[~feasible]
    assert np.all(floor == values[feasible].min() - 1.0)  # min feasible minus the margin
    assert calls[-1] == (result.feasible, 4)  # only feasible configurations, in one batch


def test_callable_fitness_is_used_batched(pa10):
    shapes = []

    def fitness(q):
        shapes.append(q.shape)
        return np.cos(q[:, 2])

    ga = OneStepGA(pa10, fitness=fitness, seed=0, population=16)
    result = ga.step([-0.6, -0.3, 0.6])
    assert len(shapes) == 1  # the whole population in one call
    assert shapes[-1][1] == 7 and shapes[-1][0] == result.feasible
    if result.ok:
        np.testing.assert_allclose(pa10.task_position(result.q), [-0.6, -0.3, 0.6], atol=1e-6)


def test_named_fitness_takes_its_keyword_arguments(planar4):
    ga_cm = OneStepGA(planar4, fitness="amsi", fitness_kwargs=CM, seed=0)
    ga_m = OneStepGA(planar4, fitness="amsi", seed=0)
    cm, m = ga_cm.step(TARGET), ga_m.step(TARGET)
    assert cm.fitness == pytest.approx(float(indices.amsi(planar4, cm.q, length_unit=0.01)))
    assert m.fitness == pytest.approx(float(indices.amsi(planar4, m.q)))
    assert cm.fitness > 1000 * m.fitness
    weighted = OneStepGA(planar4, fitness="amsi", fitness_kwargs={"weights": [0, 1, 0]}, seed=0)
    w = weighted.step(TARGET)
    assert w.fitness == pytest.approx(float(indices.amsi(planar4, w.q, weights=[0, 1, 0])))


def test_step_many_with_a_scene_per_slot_is_each_slot_on_its_own_scene(planar4):
    near = Scene(Polygon([[0.8, 1.1], [1.4, 1.1], [1.4, 1.6], [0.8, 1.6]]))
    other = Scene(Polygon([[0.0, 0.6], [0.4, 0.6], [0.4, 1.0], [0.0, 1.0]]))
    targets = np.array([[1.0, 1.0], [1.2, 0.8], [0.9, 0.9]])
    scenes = [near, other, near]
    many = OneStepGA(planar4, fitness="amsip", scene=other, fitness_kwargs=CM, seed=3)
    history = [many.step_many(targets, scenes) for _ in range(6)]
    for k in range(3):
        alone = OneStepGA(planar4, fitness="amsip", scene=scenes[k], fitness_kwargs=CM, seed=3 + k)
        for generation in range(6):
            result = alone.step(targets[k])
            got = history[generation][k]
            np.testing.assert_allclose(got.population_fitness, result.population_fitness)
            np.testing.assert_allclose(got.genes, result.genes, atol=1e-12)
        expected = indices.amsip(planar4, history[-1][k].q, scenes[k], **CM)
        assert history[-1][k].fitness == pytest.approx(float(expected))
    with pytest.raises(ValueError, match="one scene per target"):
        many.step_many(targets, [near])
    with pytest.raises(ValueError, match="must be a Scene"):
        many.step_many(targets, [near, "wall", near])
    amsi = OneStepGA(planar4, fitness="amsi", fitness_kwargs=CM)
    with pytest.raises(ValueError, match="'amsip' fitness only"):
        amsi.step_many(targets, scenes)


def test_amsip_fitness_with_a_scene(planar4):
    scene = Scene(Polygon([[1.5, 1.6], [2.5, 1.6], [2.5, 2.6], [1.5, 2.6]]))
    ga = OneStepGA(planar4, fitness="amsip", scene=scene, fitness_kwargs=CM, seed=0)
    for _ in range(10):
        result = ga.step([0.85, 2.15])
    expected = indices.amsip(planar4, result.q, scene, **CM)
    assert result.fitness == pytest.approx(float(expected))


def test_best_branch_tries_both_elbows(planar4):
    par = Parametrization(planar4, branch="best")
    ga = OneStepGA(planar4, fitness="amsi", fitness_kwargs=CM, seed=0, parametrization=par)
    branches = set()
    for _ in range(30):
        result = ga.step(TARGET)
        branches.add(result.branch)
        assert np.sign(result.q[3]) in (result.branch, 0)
    assert branches <= {1, -1}


def test_reset_forgets_the_population(planar4):
    ga = OneStepGA(planar4, fitness="amsi", fitness_kwargs=CM, seed=4)
    first = ga.step(TARGET)
    ga.step(TARGET)
    ga.reset()
    assert ga.generation == 0
    again = ga.step(TARGET)
    np.testing.assert_array_equal(first.genes, again.genes)


def test_initial_configuration_seeds_the_population(planar4, grid_optimum):
    q0 = np.array([0.708, 1.836, 0.0, 0.0])  # genes of the optimum, IK joints irrelevant
    ga = OneStepGA(planar4, fitness="amsi", fitness_kwargs=CM, seed=0, initial_q=q0)
    result = ga.step(TARGET)
    assert result.fitness >= 0.999 * grid_optimum
    np.testing.assert_array_equal(result.genes, q0[:2])  # in range: kept bit-exact


def test_an_initial_configuration_on_the_other_elbow_branch_decodes_to_itself(planar4):
    q0 = np.array([0.3, 0.8, 0.9, -1.2])  # elbow branch -1; the GA's default branch is +1
    target = planar4.task_position(q0)
    seeded = float(indices.amsi(planar4, q0, **CM))
    ga = OneStepGA(planar4, fitness="amsi", fitness_kwargs=CM, seed=1, initial_q=q0)
    assert ga.parametrization.branches == (1,)
    first = ga.step(target)
    assert first.population_fitness[0] == pytest.approx(seeded, rel=1e-12)  # was 4851 ≠ 6365
    assert first.fitness >= seeded
    q, ok, fitness, branch = ga.evaluate(q0[None, :2], target, q0[None])
    np.testing.assert_allclose(q[0], q0, atol=1e-12)
    assert ok[0] and branch[0] == -1 and fitness[0] == pytest.approx(seeded, rel=1e-12)
    for _ in range(5):  # the elite keeps it (or better) at a fixed target
        assert ga.step(target).fitness >= seeded
    cold = ga.evaluate(q0[None, :2], target, np.full((1, 4), np.nan))
    assert cold[3][0] == 1  # a row without a warm start stays on the GA's branch


def test_an_initial_configuration_is_the_newton_warm_start_of_its_row(pa10):
    q0 = pa10.random_configurations(1, seed=1)[0]  # cold Newton finds another IK solution here
    target = pa10.task_position(q0)
    ga = OneStepGA(pa10, fitness="amsi", fitness_kwargs=CM, seed=0, initial_q=q0)
    genes = ga.parametrization.genes_of(q0)[None]
    cold_q, cold_ok, _, _ = ga.evaluate(genes, target, np.full((1, pa10.n), np.nan))
    assert not (cold_ok[0] and np.allclose(cold_q[0], q0, atol=1e-6))
    first = ga.step(target)
    assert first.population_fitness[0] == pytest.approx(
        float(indices.amsi(pa10, q0, **CM)), rel=1e-9
    )
    assert first.fitness >= first.population_fitness[0]


def test_local_search_polishes_a_grid_cell(planar4, grid_optimum):
    par = Parametrization(planar4)

    def fitness(q):
        return indices.amsi(planar4, q, **CM)

    _, value, q = local_search(par, fitness, np.deg2rad([41.0, 105.0]), TARGET)
    assert value == pytest.approx(grid_optimum, rel=1e-6)
    np.testing.assert_allclose(planar4.task_position(q), TARGET, atol=1e-9)


# ---------------------------------------------------------------------- validation
def test_bad_inputs_give_clear_errors(planar4, pa10):
    with pytest.raises(ValueError, match="population must be an integer >= 2"):
        OneStepGA(planar4, population=0)
    with pytest.raises(ValueError, match="population must be an integer >= 2"):
        OneStepGA(planar4, population=1)
    with pytest.raises(ValueError, match="elite must be smaller than the population"):
        OneStepGA(planar4, population=4, elite=4)
    with pytest.raises(ValueError, match="exceed the population"):
        OneStepGA(planar4, population=4, elite=2, immigrants=3)
    with pytest.raises(ValueError, match="unknown fitness 'amsy'"):
        OneStepGA(planar4, fitness="amsy")
    with pytest.raises(ValueError, match="needs a scene"):
        OneStepGA(planar4, fitness="amsip")
    with pytest.raises(ValueError, match="probability"):
        OneStepGA(planar4, mutation_rate=1.5)
    with pytest.raises(ValueError, match="crossover must be one of"):
        OneStepGA(planar4, crossover="two-point")
    with pytest.raises(ValueError, match="seed must be a non-negative integer or None"):
        OneStepGA(planar4, seed=1.5)
    with pytest.raises(ValueError, match="seed must be a non-negative integer"):
        OneStepGA(planar4, seed=-1)
    with pytest.raises(ResourceLimitError, match="population = 100000000 is beyond the bound"):
        OneStepGA(planar4, population=100_000_000)
    with pytest.raises(TypeError):
        OneStepGA(planar4, fitness="amsi", fitness_kwargs={"length_units": 0.01})
    with pytest.raises(ValueError, match="another robot"):
        OneStepGA(planar4, parametrization=Parametrization(pa10))
    ga = OneStepGA(planar4, fitness="amsi", fitness_kwargs=CM)
    with pytest.raises(ValueError, match=r"target must have shape \(2,\)"):
        ga.step([1.0, 1.0, 0.0])
    with pytest.raises(ValueError, match="target must be finite"):
        ga.step([np.nan, 1.0])
    with pytest.raises(ValueError, match=r"targets must have shape \(p, 2\)"):
        ga.step_many([1.0, 1.0])
    bad = OneStepGA(planar4, fitness=lambda q: np.zeros(3))
    with pytest.raises(ValueError, match="one value per configuration"):
        bad.step(TARGET)


def test_repr(planar4):
    text = repr(OneStepGA(planar4, fitness="amsi", fitness_kwargs=CM, seed=5))
    assert "fitness='amsi'" in text and "seed=5" in text and "population=32" in text
