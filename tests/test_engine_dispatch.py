"""The public API on both engines: same ranks, singular values, indices, maps and GA steps.

Singular values agree to 1e-9 σ_max(J_n) wherever σ_min/σ_max(J_n) ≥ 1e-7 (the engines differ
in their SVD paths: LAPACK or closed forms in numpy, one-sided Jacobi on J_i N in the kernel);
below that the null-space projector amplifies rounding by σ_max/σ_min, as for any
double-precision method, and the tests check that bound instead.
"""

import warnings

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import avoidman as am
from avoidman import engine, indices
from avoidman import nullspace as ns
from avoidman.errors import InputError
from avoidman.scene import Box, Polygon, PotentialShells, Scene, Sphere

pytestmark = pytest.mark.skipif(not engine.numba_available(), reason="numba is not installed")

EPS = np.finfo(float).eps

#: A chain of revolute and prismatic joints on unaligned axes with rotated joint frames.
MIXED_URDF = """<?xml version="1.0"?>
<robot name="mixed">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="l4"/>
  <link name="l5"/><link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0.1 0 0.2" rpy="0 0 0.3"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="prismatic"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.3 0 0.1" rpy="0.2 -0.4 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0 0.4 0" rpy="0 0.5 0"/><axis xyz="0.6 0.8 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j4" type="prismatic"><parent link="l3"/><child link="l4"/>
    <origin xyz="0.2 0.1 0.3" rpy="0.1 0.2 0.3"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-0.4" upper="0.4" effort="1" velocity="1"/></joint>
  <joint name="j5" type="revolute"><parent link="l4"/><child link="l5"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="l5"/><child link="tool"/>
    <origin xyz="0.25 0.05 0"/></joint>
</robot>
"""

#: Ratios σ_min/σ_max(J_n) of the near-singular families.
RATIOS = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12)


@pytest.fixture(scope="module")
def mixed(tmp_path_factory):
    path = tmp_path_factory.mktemp("urdf") / "mixed.urdf"
    path.write_text(MIXED_URDF)
    return am.load_robot(path, ee_frame="tool", load_geometry=False)


_ROBOTS = {}


def robot(name: str, task: str | None = None):
    if (name, task) not in _ROBOTS:
        _ROBOTS[name, task] = am.load_robot(name, task=task, load_geometry=False)
    return _ROBOTS[name, task]


def both(function, *args, **kwargs):
    """``function`` on the numpy engine, then on the compiled one."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", am.SingularityWarning)
        with engine.use_engine("numpy"):
            reference = function(*args, **kwargs)
        with engine.use_engine("numba"):
            compiled = function(*args, **kwargs)
    return reference, compiled


def ee_scale(analysis) -> np.ndarray:
    sigma = np.linalg.svd(analysis.jacobians[..., -1, :, :], compute_uv=False)
    return sigma[..., 0], sigma[..., -1] / sigma[..., 0]


def assert_same_axes(reference, compiled, same=None, gap=1e-6):
    """Axes of well-separated semi-axes agree up to sign: |u_j · u'_j| = 1 (on the links
    whose ranks agree, ``same``)."""
    sigma = reference.singular_values
    for index in np.ndindex(sigma.shape[:-1]):
        if same is not None and not same[index]:
            continue
        s = sigma[index]
        for j in range(s.size):
            others = np.delete(s, j)
            if s[j] == 0 or np.min(np.abs(others - s[j])) <= gap * s[0]:
                continue
            dot = reference.axes[index][:, j] @ compiled.axes[index][:, j]
            assert abs(abs(dot) - 1.0) < 1e-6, (index, j, dot)


def assert_ranks_agree(reference, compiled, allowed):
    """Identical ranks, but where a semi-axis lies within ``allowed`` (per configuration) of
    the rank tolerance: singular values that agree to δ can fall on either side of it there,
    which no agreement bound rules out. Returns where the ranks agree."""
    same = compiled.rank == reference.rank
    for index in zip(*np.nonzero(~same), strict=True):
        low, high = sorted((int(reference.rank[index]), int(compiled.rank[index])))
        kept = np.maximum(reference.singular_values[index], compiled.singular_values[index])
        batch = index[:-1]
        gap = np.abs(kept[low:high] - reference.tolerance[batch])
        assert np.all(gap <= allowed[batch]), (index, kept[low:high], reference.tolerance[batch])
    return same


def assert_same_analysis(reference, compiled, tolerance=1e-9):
    scale, _ = ee_scale(reference)
    same = assert_ranks_agree(reference, compiled, tolerance * scale)
    difference = np.abs(compiled.singular_values - reference.singular_values)
    assert np.all(difference <= tolerance * scale[..., None, None])
    np.testing.assert_array_equal(compiled.kind[same], reference.kind[same])
    np.testing.assert_allclose(compiled.tips, reference.tips, atol=1e-12)
    np.testing.assert_allclose(compiled.jacobians, reference.jacobians, atol=1e-12)
    # V_i = c_r σ_1 ⋯ σ_r: each engine's V_i is its own product, and the two differ at most by
    # what the semi-axes' differences δ allow, r c_r (σ_1 + δ)^(r−1) δ
    rank, sigma = compiled.rank, compiled.singular_values
    np.testing.assert_allclose(compiled.volume, ns.ellipsoid_measure(sigma, rank), rtol=1e-12)
    delta = difference.max(axis=-1)
    c = np.array([ns.unit_ball_volume(r) for r in range(sigma.shape[-1] + 1)])[rank]
    bound = rank * c * (sigma[..., 0] + delta) ** np.maximum(rank - 1, 0) * delta
    rounding = 16 * EPS * np.abs(reference.volume)
    assert np.all(np.abs(compiled.volume - reference.volume) <= 1.01 * bound + rounding)
    np.testing.assert_allclose(compiled.M, reference.M, atol=tolerance * scale.max())
    np.testing.assert_allclose(compiled.projector, reference.projector, atol=1e-9)
    np.testing.assert_allclose(
        compiled.ee_singular_values, reference.ee_singular_values, atol=1e-12
    )
    np.testing.assert_allclose(compiled.tolerance, reference.tolerance, rtol=1e-12)
    assert_same_axes(reference, compiled, same)


@pytest.mark.parametrize(
    ("name", "task"),
    [
        ("pa10", None),
        ("pa10", "full"),
        ("planar4", None),
        ("planar7", "xy+rz"),
        ("panda", None),
        ("panda", "full"),
    ],
)
def test_engines_agree_on_random_batches_and_single_configurations(name, task):
    arm = robot(name, task)
    q = arm.random_configurations(300, seed=11)
    assert_same_analysis(*both(am.analyze, arm, q))
    for k in range(3):
        assert_same_analysis(*both(am.analyze, arm, q[k]))


def test_engines_agree_on_a_chain_of_prismatic_and_unaligned_joints(mixed):
    q = mixed.random_configurations(300, seed=2)
    reference, compiled = both(am.analyze, mixed, q)
    assert_same_analysis(reference, compiled)
    assert np.any(reference.rank[:, 1:-1] > 0)
    assert_same_analysis(*both(am.analyze, mixed, q[0]))


@pytest.mark.parametrize("name", ["pa10", "planar4"])
def test_the_control_laws_ee_kinematics_agree_on_both_engines(name, mixed):
    for arm in (robot(name), mixed):
        for q in arm.random_configurations(20, seed=5):
            (position, jacobian), (position_c, jacobian_c) = both(engine.ee_kinematics, arm, q)
            expected = arm.ee_kinematics(q)
            np.testing.assert_array_equal(position, expected[0])  # numpy: Pinocchio itself
            np.testing.assert_array_equal(jacobian, expected[1])
            np.testing.assert_allclose(position_c, expected[0], rtol=0, atol=1e-12)
            np.testing.assert_allclose(jacobian_c, expected[1], rtol=0, atol=1e-12)
            assert jacobian_c.shape == (arm.m, arm.n)


def assert_within_the_projector_noise(reference, compiled, label=""):
    """Batches below σ_min/σ_max(J_n) = 1e-7: both engines are exact to eps · σ_max/σ_min
    (the projector's condition), and a rank differs only where a semi-axis lies within that
    noise of the tolerance."""
    scale, achieved = ee_scale(reference)
    noise = 1e3 * EPS * scale / np.maximum(achieved * scale, reference.tolerance)
    difference = np.abs(compiled.singular_values - reference.singular_values)
    assert np.all(difference <= noise[:, None, None] * scale[:, None, None])
    differs = np.any(compiled.rank != reference.rank, axis=-1)
    for b in np.flatnonzero(differs):
        near = np.abs(reference.singular_values[b] - reference.tolerance[b])
        assert np.any(near <= noise[b] * scale[b]), (label, b)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(-np.pi, np.pi), min_size=7, max_size=7))
@example([0.0] * 7)  # upright and stretched: J_n loses rank
@example([0.3, 1e-9, -0.2, 1e-9, 0.4, 1e-9, 0.1])  # upright to 1e-9 rad: ratio 1.1e-10
@example([0.3, 1e-5, -0.2, 1e-5, 0.4, 1e-5, 0.1])  # ratio 1.1e-6: the 1e-9 rule holds
def test_engines_agree_on_any_pa10_configuration(values):
    """The agreement rule: 1e-9 σ_max(J_n) wherever σ_min/σ_max(J_n) ≥ 1e-7 (random draws
    include stretched elbows and aligned wrists, q_4 = 0 or q_6 = 0); below, the noise bound."""
    q = np.array(values)
    reference, compiled = both(am.analyze, robot("pa10"), q)
    if ee_scale(reference)[1] >= 1e-7:
        assert_same_analysis(reference, compiled)
    else:
        assert_within_the_projector_noise(*both(am.analyze, robot("pa10"), q[None]), str(values))


def _near_singular(arm, family, q0, ratio):
    """q(δ) of ``family`` whose EE Jacobian has σ_min/σ_max = ratio (bisection in log δ)."""
    low, high = -16.0, 0.0
    for _ in range(60):
        middle = 0.5 * (low + high)
        sigma = np.linalg.svd(arm.jacobians(family(q0, 10.0**middle))[-1], compute_uv=False)
        low, high = (middle, high) if sigma[-1] / sigma[0] < ratio else (low, middle)
    return family(q0, 10.0**high)


FAMILIES = {
    "planar4 stretched": ("planar4", None, lambda q, d: np.r_[q[0], d, d, d]),
    "pa10 elbow stretched, full task": ("pa10", "full", lambda q, d: np.r_[q[:3], d, q[4:]]),
    "pa10 upright, wrist aligned": (
        "pa10",
        None,
        lambda q, d: np.r_[q[0], d, q[2], d, q[4], d, q[6]],
    ),
}


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_engines_agree_near_singularities_down_to_one_in_a_trillion(family):
    name, task, shape = FAMILIES[family]
    arm = robot(name, task)
    starts = arm.random_configurations(12, seed=5)
    for ratio in RATIOS:
        q = np.array([_near_singular(arm, shape, q0, ratio) for q0 in starts])
        reference, compiled = both(am.analyze, arm, q)
        _, achieved = ee_scale(reference)
        np.testing.assert_allclose(achieved, ratio, rtol=1e-3)
        if ratio >= 1e-7:
            assert_same_analysis(reference, compiled)
            continue
        assert_within_the_projector_noise(reference, compiled, f"{family} at {ratio:g}")


def test_out_reuses_the_arrays_and_matches_a_fresh_call():
    arm = robot("pa10")
    q = arm.random_configurations(2, seed=4)
    for name in ("numba", "numpy"):
        with engine.use_engine(name):
            first = am.analyze(arm, q[0])
            sigma = first.singular_values
            again = am.analyze(arm, q[1], out=first)
            assert again is first
            fresh = am.analyze(arm, q[1])
            np.testing.assert_array_equal(again.singular_values, fresh.singular_values)
            np.testing.assert_array_equal(again.q, q[1])
            np.testing.assert_array_equal(again.kind, fresh.kind)
            if name == "numba":
                assert again.singular_values is sigma  # the same array, refilled
            batch = am.analyze(arm, q)
            assert am.analyze(arm, q[::-1], out=batch) is batch
            np.testing.assert_array_equal(batch.rank, am.analyze(arm, q[::-1]).rank)


def test_out_of_another_shape_or_robot_is_refused():
    arm = robot("pa10")
    result = am.analyze(arm, arm.random_configurations(3, seed=1))
    with pytest.raises(InputError, match="q of shape"):
        am.analyze(arm, np.full(7, 0.3), out=result)
    with pytest.raises(InputError, match="out must be an AvoidanceAnalysis"):
        am.analyze(arm, np.full(7, 0.3), out=np.zeros(7))
    with pytest.raises(InputError, match="planar4"):
        am.analyze(robot("planar4"), np.full(4, 0.3), out=am.analyze(arm, np.full(7, 0.3)))


def test_a_strided_or_read_only_configuration_gives_the_same_analysis():
    """One configuration that is not an aligned, writeable, contiguous array goes through
    numba's dispatch instead of the kernel's compiled entry: the same numbers."""
    arm = robot("panda")
    plain = arm.random_configurations(1, seed=11)[0]
    interleaved = np.zeros(2 * arm.n)
    interleaved[::2] = plain
    strided = interleaved[::2]
    read_only = plain.copy()
    read_only.flags.writeable = False
    assert not strided.flags.c_contiguous
    with engine.use_engine("numba"):
        expected = am.analyze(arm, plain)
        for q in (strided, read_only):
            result = am.analyze(arm, q)
            for name in ("singular_values", "rank", "volume", "M", "axes", "tips"):
                np.testing.assert_array_equal(getattr(result, name), getattr(expected, name))
            np.testing.assert_array_equal(result.q, plain)


def test_kind_strings_are_built_only_when_read():
    arm = robot("pa10")
    result = am.analyze(arm, arm.random_configurations(5, seed=3))
    assert "kind" not in result.__dict__
    assert result.kind.shape == (5, 7)
    assert "kind" in result.__dict__


def test_singularity_warning_is_the_same_on_both_engines():
    """The same message, and it names the line that called ``analyze`` (this file), for one
    configuration (a new robot's first call, which makes its compiled call, and the next
    ones), for a batch and for ``out=``."""
    arm = am.load_robot("planar4", load_geometry=False)
    straight = np.zeros(4)
    for name in ("numpy", "numba"):
        with engine.use_engine(name):
            for q in (straight, straight, np.stack([straight, straight + 0.3])):
                with pytest.warns(am.SingularityWarning, match="singular in 1") as caught:
                    am.analyze(arm, q)
                assert caught[0].filename == __file__
            previous = am.analyze(arm, straight + 0.3)
            with pytest.warns(am.SingularityWarning) as caught:
                am.analyze(arm, straight, out=previous)
            assert caught[0].filename == __file__
        with engine.use_engine(name), pytest.raises(ValueError, match="rtol"):
            am.analyze(arm, np.zeros(4), rtol=-1.0)


@pytest.mark.parametrize(("name", "task"), [("pa10", None), ("planar4", None), ("panda", "full")])
def test_amsi_agrees_on_both_engines(name, task):
    arm = robot(name, task)
    q = arm.random_configurations(400, seed=9)
    weights = np.linspace(0.5, 1.5, arm.n - 1)
    for kwargs in ({}, {"weights": weights}, {"strict": True}):
        reference, compiled = both(indices.amsi, arm, q, **kwargs)
        np.testing.assert_allclose(compiled, reference, rtol=1e-8, atol=1e-14)
        single = both(indices.amsi, arm, q[0], **kwargs)
        np.testing.assert_allclose(single[1], single[0], rtol=1e-8, atol=1e-14)
    if arm.task == "xy":
        reference, compiled = both(indices.amsi, arm, q, length_unit=0.01)
        np.testing.assert_allclose(compiled, reference, rtol=1e-8)


def _pa10_scene():
    shells = PotentialShells(0.05)
    rotation = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    rotation = rotation @ np.array(
        [[1.0, 0.0, 0.0], [0.0, np.cos(0.4), -np.sin(0.4)], [0.0, np.sin(0.4), np.cos(0.4)]]
    )
    objects = [
        Box([0.5, 0.1, 0.5], [0.2, 0.6, 0.5], rotation=rotation),
        Sphere([0.0, 0.45, 0.7], 0.2),
        Polygon([[-0.6, -0.6], [-0.2, -0.6], [-0.2, -0.1], [-0.4, -0.3], [-0.6, -0.1]]),
    ]
    return Scene(objects, shells, points_per_link=7)


def test_potential_and_amsip_agree_for_polygons_boxes_and_spheres():
    arm = robot("pa10")
    scene = _pa10_scene()
    q = arm.random_configurations(2000, seed=6)
    reference, compiled = both(indices.potential, arm, q, scene)
    np.testing.assert_array_equal(compiled, reference)
    assert np.unique(reference).size > 5  # shapes in several layers, collisions among them
    assert np.any(reference <= scene.shells.collision_value)
    reference, compiled = both(indices.amsip, arm, q, scene, ke=2.0, ku=0.5)
    np.testing.assert_allclose(compiled, reference, rtol=1e-8)
    planar = am.load_scenario("planar_steps")
    q = planar.robot.random_configurations(2000, seed=1)
    reference, compiled = both(indices.potential, planar.robot, q, planar.scene)
    np.testing.assert_array_equal(compiled, reference)
    assert np.any(reference < 0)


def test_links_that_cross_thin_objects_between_their_sample_points_count_on_both_engines():
    """Objects thinner than the sample spacing: links that cross them with every sample point
    outside get the collision term v_0 from the kernel as from the numpy reference."""
    tilted = np.array([[1.0, 0.0, 0.0], [0.0, np.cos(0.7), -np.sin(0.7)], [0.0, np.sin(0.7), 0.0]])
    tilted[2, 2] = np.cos(0.7)
    objects = [
        Box([0.3, 0.0, 0.3], [0.01, 0.8, 0.8], rotation=tilted),  # a tilted wall, 1 cm thick
        Sphere([-0.3, 0.2, 0.4], 0.02),
        Polygon([[-0.5, -0.5], [-0.1, -0.5], [-0.1, -0.49], [-0.5, -0.49]]),  # a 1 cm slab
    ]
    scene = Scene(objects, PotentialShells(0.005), points_per_link=4)
    rng = np.random.default_rng(12)
    starts = rng.uniform([-0.7, -0.7, 0.0], [0.7, 0.7, 0.8], size=(4000, 1, 3))
    steps = rng.normal(scale=0.25, size=(4000, 3, 3))
    tips = np.concatenate([starts, starts + np.cumsum(steps, axis=1)], axis=1)
    reference = scene.potential(tips)
    with engine.use_engine("numba"):
        compiled = engine.potential(scene, tips)
    np.testing.assert_array_equal(compiled, reference)
    term = scene.link_collision_term(tips)
    assert np.count_nonzero(term) > 50 and np.any(term <= 2 * scene.shells.collision_value)
    flat = tips.copy()  # planar shapes for the slab: z = 0
    flat[..., 2] = 0.0
    planar = Scene(objects[2:], PotentialShells(0.005), points_per_link=4)
    reference = planar.potential(flat)
    with engine.use_engine("numba"):
        np.testing.assert_array_equal(engine.potential(planar, flat), reference)
    assert np.count_nonzero(planar.link_collision_term(flat)) > 20


def test_a_scene_with_a_mesh_falls_back_to_numpy():
    from avoidman.engine.pack import packed_scene
    from avoidman.scene import Mesh

    vertices = np.array([[0.3, 0.0, 0.3], [0.6, 0.0, 0.3], [0.3, 0.3, 0.3], [0.3, 0.0, 0.6]])
    mesh = Mesh(vertices, [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    scene = Scene([mesh, Sphere([0.0, 0.45, 0.7], 0.2)], PotentialShells(0.05))
    assert packed_scene(scene) is None
    arm = robot("pa10")
    q = arm.random_configurations(50, seed=2)
    reference, compiled = both(indices.potential, arm, q, scene)
    np.testing.assert_array_equal(compiled, reference)


def test_distribution_map_agrees_on_both_engines():
    scenario = am.load_scenario("planar_steps")
    target = scenario.path.position(20.0)
    for index in ("amsi", "amsip"):
        reference, compiled = both(
            am.distribution_map,
            scenario.robot,
            target,
            index=index,
            scene=scenario.scene,
            step_deg=6.0,
            progress=False,
        )
        np.testing.assert_array_equal(compiled.reachable, reference.reachable)
        np.testing.assert_allclose(compiled.values, reference.values, rtol=1e-8, atol=1e-9)


@pytest.mark.parametrize("scenario_name", ["planar_steps", "pa10_corner"])
def test_ga_generations_agree_on_both_engines(scenario_name):
    scenario = am.load_scenario(scenario_name)
    target = scenario.path.position(5.0)

    def run():
        ga = am.OneStepGA(scenario.robot, "amsip", scene=scenario.scene, population=16, seed=3)
        results = [ga.step(target) for _ in range(4)]
        return [r.population_fitness for r in results], results[-1].q

    (fit_ref, q_ref), (fit_new, q_new) = both(run)
    for a, b in zip(fit_ref, fit_new, strict=True):
        np.testing.assert_allclose(b, a, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(q_new, q_ref, atol=1e-9)


@pytest.mark.parametrize("scenario_name", ["planar_steps", "pa10_corner"])
@pytest.mark.parametrize(
    "options",
    [
        {},
        {"crossover": "uniform"},
        {"crossover": "none"},
        {"immigrants": 0, "elite": 1, "tournament": 2},
    ],
)
def test_compiled_breeding_is_the_numpy_breeding_bit_for_bit(scenario_name, options, monkeypatch):
    # the same random draws in the same order and the same arithmetic: identical populations
    scenario = am.load_scenario(scenario_name)
    target = scenario.path.position(5.0)

    def populations():
        with engine.use_engine("numba"):
            ga = am.OneStepGA(scenario.robot, "amsi", population=16, seed=3, **options)
            for _ in range(5):
                ga.step(target)
            return ga._slots[0].genes.copy(), ga._slots[0].warm.copy()

    compiled = populations()
    monkeypatch.setattr(am.OneStepGA, "_compiled_breeding", lambda self, *args: None)
    reference = populations()
    for new, old in zip(compiled, reference, strict=True):
        np.testing.assert_array_equal(new, old)


def test_newton_ik_converges_to_the_same_joints_on_both_engines():
    arm = robot("pa10")
    par = am.Parametrization(arm)
    rng = np.random.default_rng(8)
    genes = par.random_genes(64, rng)
    reachable = arm.task_position(arm.random_configurations(64, seed=8))
    warm = arm.random_configurations(64, seed=9)
    warm[::2] = np.nan  # half the rows start cold (ranked seeded starts)
    (q_ref, ok_ref), (q_new, ok_new) = both(par.decode, genes, reachable, warm_start=warm)
    np.testing.assert_array_equal(ok_new, ok_ref)
    assert ok_ref.sum() > 32
    np.testing.assert_allclose(q_new[ok_ref], q_ref[ok_ref], atol=1e-8)
    np.testing.assert_allclose(arm.task_position(q_new[ok_new]), reachable[ok_new], atol=1e-9)


@pytest.mark.parametrize("branch", [1, -1])
def test_planar_closed_form_decoding_agrees_on_both_engines(branch):
    arm = am.load_robot("planar", lengths=[0.9, 1.1, 0.7, 1.3, 0.8], load_geometry=False)
    par = am.Parametrization(arm, branch=branch)
    genes = par.random_genes(500, np.random.default_rng(3))
    targets = np.random.default_rng(4).uniform(-3.0, 3.0, size=(500, 2))
    (q0, ok0, tips0, j0), (q1, ok1, tips1, j1) = both(
        par.decode_kinematics, genes, targets, None, branch
    )
    np.testing.assert_array_equal(ok1, ok0)
    assert 0 < ok0.sum() < 500  # reachable and unreachable targets
    np.testing.assert_allclose(q1[ok0], q0[ok0], atol=1e-12)
    assert np.all(np.isnan(q1[~ok0, -2:]))
    np.testing.assert_allclose(tips1, tips0, atol=1e-12)
    np.testing.assert_allclose(j1, j0, atol=1e-12)


def test_widened_shells_agree_on_both_engines():
    arm = robot("pa10")
    scene = _pa10_scene()
    wide = scene.with_shells(scene.shells.widened(0.07))
    q = arm.random_configurations(2000, seed=8)
    reference, compiled = both(indices.potential, arm, q, wide)
    np.testing.assert_array_equal(compiled, reference)
    assert np.count_nonzero(reference < indices.potential(arm, q, scene)) > 50
