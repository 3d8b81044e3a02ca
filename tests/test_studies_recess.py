"""The static recess family: deterministic draws, geometry, skip rules, transport, one run."""

import pickle

import numpy as np
import pytest

from avoidman.control import make_controller
from avoidman.errors import InputError
from avoidman.scene import Polygon
from avoidman.sim.loop import simulate
from avoidman.studies import Instance, Skip, family_names, make_family, recess, run


@pytest.fixture(scope="module")
def family():
    return make_family("recess")


def test_instances_are_reproducible_for_a_seed_and_drawn_from_default_rng(family):
    for index in range(5):
        a, b = family.instance(3, index), family.instance(3, index)
        assert a.params == b.params
        rng = np.random.default_rng([3, index])
        assert list(a.params.values()) == [
            rng.uniform(lo, hi) for lo, hi in recess.RANGES_CM.values()
        ]
        t = np.linspace(0, a.duration, 50)
        np.testing.assert_array_equal(a.path.position(t), b.path.position(t))
        assert a.run_seed == 3 * recess.SEED_STRIDE + index
    assert family.instance(3, 0).params != family.instance(4, 0).params
    assert family.instance(3, 0).params != family.instance(3, 1).params


def test_instances_are_simple_polygons_with_the_path_at_the_clearance(family):
    for index in range(30):
        instance = family.instance(0, index)
        points, vertices = recess.geometry(instance.params)
        Polygon(vertices)  # raises on a self-intersecting polygon
        for key, (low, high) in recess.RANGES_CM.items():
            assert low <= instance.params[key] <= high
        t = np.linspace(0.0, instance.duration, 400)
        distance = instance.scene.signed_distance(instance.path.position(t)) / recess.UNIT
        assert np.all(distance >= recess.CLEARANCE_CM - 1e-9)
        assert np.min(distance) == pytest.approx(recess.CLEARANCE_CM, abs=1e-6)
        assert instance.duration * recess.SPEED_CM_S == pytest.approx(
            sum(instance.params[k] for k in ("ab", "depth", "width", "ef"))
            + instance.params["depth"]
        )
        np.testing.assert_allclose(instance.path.position(0.0), points[0] * recess.UNIT)


def test_a_path_out_of_reach_is_skipped_with_its_reason(family):
    params = {**family.instance(0, 0).params, "y0": 400.0}
    q0, reason = family.check(family.build(0, 0, params))
    assert q0 is None
    assert reason.startswith("out of reach")


def test_the_registry_knows_the_family_and_refuses_bad_names_and_options():
    assert "recess" in family_names()
    with pytest.raises(InputError, match="family"):
        make_family("recesss")
    with pytest.raises(InputError, match="no option 'speed'"):
        make_family("recess", speed=1.0)


def test_an_instance_travels_as_its_seeds_and_start_shape(family):
    instance = family.instance(0, 2).with_start(np.array([0.1, 0.2, 0.3, 0.4]))
    data = pickle.dumps(instance)
    assert len(data) < 1000  # no robot model or scene inside
    back = pickle.loads(data)
    assert back.params == instance.params and back.name == "recess_0_2"
    np.testing.assert_array_equal(back.q0, instance.q0)
    t = np.linspace(0, instance.duration, 20)
    np.testing.assert_array_equal(back.path.position(t), instance.path.position(t))


def test_draw_keeps_an_instance_with_a_collision_free_start_or_skips_it(family):
    drawn = family.draw(0, 0)
    assert isinstance(drawn, (Instance, Skip))
    if isinstance(drawn, Instance):
        assert drawn.q0 is not None
        tips = drawn.robot.tip_positions(drawn.q0)
        assert not drawn.scene.in_collision(tips).any()
        np.testing.assert_allclose(tips[-1, :2], drawn.path.position(0.0), atol=1e-6)


def test_run_is_the_loop_summary_of_the_same_run_plus_its_success(family):
    instance = family.instance(0, 0)
    summary = run(instance, "none", {"gradient_gain": 0.0})
    log = simulate(
        instance.robot,
        instance.path,
        make_controller("none", instance.hints),
        scene=instance.scene,
        duration=instance.duration,
        dt=1.0 / instance.rate,
        index_kwargs=instance.index_kwargs,
        seed=instance.run_seed,
        progress=False,
    )
    expected = log.summary()
    for key in ("collided", "first_collision_time_s", "mean_S", "min_non_ee_clearance_m"):
        assert summary[key] == expected[key], key
    assert summary["median_non_ee_clearance_m"] == pytest.approx(
        float(np.median(log.clearance_non_ee))
    )
    assert summary["success"] == (
        not expected["collided"] and expected["max_tracking_error_m"] <= 1e-3
    )
    assert summary["mean_period_s"] > 0.0


def test_run_refuses_an_unknown_controller_parameter_before_running(family):
    with pytest.raises(InputError, match="takes no parameter 'gain'"):
        run(family.instance(0, 0), "multiple", {"gain": 1.0})
