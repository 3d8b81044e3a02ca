"""The dynamic study family: draws, aim, presence, skips and the camera (avoidman.studies.dynamic)."""

import math

import numpy as np
import pytest
from planar_reference import planar_tips
from shapely.geometry import LineString, Point
from shapely.geometry import Polygon as ShapelyPolygon
from test_sim import Probe, brute_visible

from avoidman.studies import dynamic, make_family, recess

SEED = 0
FIRST = range(10)


@pytest.fixture(scope="module")
def family():
    return make_family("dynamic")


@pytest.fixture(scope="module")
def drawn(family):
    """Instances 0..9 of seed 0, built (the cheap geometric rules decided, not the checks)."""
    return {i: family.instance(SEED, i) for i in FIRST}


def kept(drawn):
    return [x for x in drawn.values() if x.problem is None]


def test_instances_are_deterministic_and_do_not_depend_on_n(family, drawn):
    for i in (3, 7):
        again = family.instance(SEED, i)  # drawn alone, after the others: the same world
        first = drawn[i]
        assert again.params.keys() == first.params.keys()
        assert all(
            (math.isnan(v) and math.isnan(again.params[k])) or v == again.params[k]
            for k, v in first.params.items()
        )
        if first.problem is None:
            for a, b in zip(first.obstacles, again.obstacles, strict=True):
                for t in (0.0, a.meet_s, 30.0):
                    np.testing.assert_array_equal(a.polygon(t).vertices, b.polygon(t).vertices)
                assert (a.t_on, a.t_off) == (b.t_on, b.t_off)
    assert family.parameters(np.random.default_rng([SEED + 1, 3])) != family.parameters(
        np.random.default_rng([SEED, 3])
    )
    # the recess geometry is that of the static family's instance i of the same seed
    static = make_family("recess")
    for i in FIRST:
        params = static.instance(SEED, i).params
        assert {k: drawn[i].params[k] for k in params} == params


def test_every_parameter_is_within_its_stated_range(family):
    draws = [family.parameters(np.random.default_rng([SEED, i])) for i in range(40)]
    for p in draws:
        assert p["obstacles"] in (1.0, 2.0)
        for j in (1, 2):
            assert p[f"o{j}_disc"] in (0.0, 1.0) and p[f"o{j}_link"] in (2.0, 3.0, 4.0)
            for key, (low, high) in dynamic.OBSTACLE_RANGES.items():
                assert low <= p[f"o{j}_{key}"] <= high
    assert {int(p["obstacles"]) for p in draws} == {1, 2}
    assert all(0.0 <= p[f"o{j}_shape"] < 1.0 for p in draws for j in (1, 2))


def test_aimed_at_any_shape_the_world_is_the_same_but_the_aim(drawn):
    """``aim_any_shape = 1``: the same draws, each thrust aimed at a drawn shape of S > 0 with
    the EE on r_d(t_m) (the independent planar kinematics) that is, for most, not the static
    optimum; the meeting point on its link."""
    family = make_family("dynamic", aim_any_shape=1)
    moved = 0
    for i in FIRST:
        x, default = family.instance(SEED, i), drawn[i]
        draws = family.parameters(np.random.default_rng([SEED, i]))
        assert all(x.params[key] == default.params[key] == value for key, value in draws.items())
        for obstacle in x.obstacles:
            q, t = obstacle.reference_q, obstacle.meet_s
            tips = planar_tips(np.array(recess.LINKS_CM), q)
            np.testing.assert_allclose(tips[-1], x.path.position(t) / dynamic.UNIT, atol=1e-6)
            k = obstacle.link
            link = LineString([tips[k - 1], tips[k]])
            assert link.distance(Point(obstacle.meet_point_cm)) < 1e-6
            clear = x.static_scene.link_distances(x.robot.tip_positions(q)).distance
            assert clear.min() > 0.0  # S > 0: no link in the object
            optimum = dynamic.static_optimum(x.robot, x.static_scene, x.path.position(t))
            moved += not np.allclose(q, optimum)
    assert moved >= 5


def test_the_blocks_fill_the_recess_object_exactly(drawn):
    for x in drawn.values():
        _, vertices = recess.geometry(x.params)
        whole = ShapelyPolygon(vertices)
        parts = [ShapelyPolygon(b) for b in dynamic.blocks(x.params)]
        assert sum(p.area for p in parts) == pytest.approx(whole.area, rel=1e-12)
        union = parts[0]
        for p in parts[1:]:
            assert union.intersection(p).area == pytest.approx(0.0, abs=1e-9)
            union = union.union(p)
        assert union.symmetric_difference(whole).area == pytest.approx(0.0, abs=1e-6)


def _mover(instance, obstacle, t):
    """The obstacle's polygon in the instance's true world at t (cm, shapely)."""
    world = {o.name: o for o in instance.scene.at(t).objects}
    return ShapelyPolygon(np.asarray(world[obstacle.name].vertices) / dynamic.UNIT)


def test_each_obstacle_meets_the_static_optimum_link_at_its_stated_time(drawn):
    instances = kept(drawn)
    assert len(instances) >= 6
    for x in instances:
        for obstacle in x.obstacles:
            t = obstacle.meet_s
            q = obstacle.reference_q
            tips = planar_tips(np.array(recess.LINKS_CM), q)  # independent kinematics, cm
            np.testing.assert_allclose(tips[-1], x.path.position(t) / dynamic.UNIT, atol=1e-6)
            k = obstacle.link
            link = LineString([tips[k - 1], tips[k]])
            body = _mover(x, obstacle, t)
            assert body.intersects(link), (x.name, obstacle.name)
            assert body.centroid.distance(Point(obstacle.meet_point_cm)) < 1e-6
            assert link.distance(Point(obstacle.meet_point_cm)) < 1e-6
            # a thrust: 1 s before and after t_m the centre is v d behind m (the stated speed
            # and direction of approach)
            j = obstacle.name[-1]
            angle = math.radians(x.params[f"o{j}_direction"])
            behind = x.params[f"o{j}_speed"] * np.array([math.cos(angle), math.sin(angle)])
            for dt in (-1.0, 1.0):
                if obstacle.present(t + dt):
                    centre = _mover(x, obstacle, t + dt).centroid.coords[0]
                    np.testing.assert_allclose(centre, obstacle.meet_point_cm - behind, atol=1e-9)


def test_obstacles_stay_out_of_the_fixture_and_off_the_path_while_present(drawn):
    for x in kept(drawn):
        _, vertices = recess.geometry(x.params)
        fixture = ShapelyPolygon(vertices)
        for obstacle in x.obstacles:
            start = 0.0 if obstacle.t_on is None else obstacle.t_on
            end = x.duration if obstacle.t_off is None else min(obstacle.t_off, x.duration)
            slack = obstacle.speed_cm_s * dynamic.STEP_S
            travel = 0.0
            for t in np.linspace(start, end - 1e-6, 40):
                body = _mover(x, obstacle, float(t))
                travel = max(travel, body.centroid.distance(Point(obstacle.meet_point_cm)))
                assert body.intersection(fixture).area < slack * 30.0  # grazes between samples
                assert not body.contains(Point(x.path.position(float(t)) / dynamic.UNIT))
                assert not body.contains(Point(0.0, 0.0))
            assert (
                obstacle.name not in {o.name for o in x.scene.at(max(start - 0.1, 0.0)).objects}
                or obstacle.t_on is None
            )


def test_skips_are_counted_with_their_reasons(family, drawn):
    skips = [x for x in drawn.values() if x.problem is not None]
    assert skips, "the first instances of seed 0 include skipped ones"
    for skip in skips:
        assert family.check(skip) == (None, skip.problem)  # reported before any costly check
    counts = dynamic.count_skips([s.problem for s in skips] + ["the start shape collides"])
    assert sum(counts.values()) == len(skips) + 1
    assert set(counts) <= {
        "overlaps the fixture where it meets the arm",
        "appears within 10 cm of the arm",
        "covers the base",
        "covers the path point r_d(t)",
        "the start shape collides",
    }, counts


def test_the_camera_shows_a_controller_only_what_it_sees(drawn):
    instance = next(x for x in kept(drawn) if len(x.obstacles) == 2)
    robot, path = instance.robot, instance.path
    q0 = dynamic.static_optimum(robot, instance.static_scene, path.position(0.0))
    probe = Probe()
    probe.horizon = instance.fov.horizon
    from avoidman.sim.loop import simulate

    simulate(
        robot,
        path,
        probe,
        scene=instance.scene,
        fov=instance.fov,
        q0=q0,
        duration=1.0,
        progress=False,
    )
    radius = instance.fov.radius
    names = set()
    for t, reached in probe.log:
        world = {o.name: o for o in instance.scene.at(t).objects}
        for shape in reached:
            assert brute_visible(world[shape.name], path, t, probe.horizon, radius), shape.name
            names.add(shape.name)
    assert names < {o.name for o in instance.scene.objects}  # something stays hidden


def test_a_run_ends_at_its_first_collision_and_names_the_object(drawn):
    import dataclasses

    from avoidman.scene import DynamicScene, MovingObject, Polygon
    from avoidman.studies import run

    instance = kept(drawn)[0]
    q0 = dynamic.static_optimum(instance.robot, instance.static_scene, instance.path.position(0))
    joint = instance.robot.tip_positions(q0)[2, :2]
    ram = Polygon(joint + 0.05 * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]), name="ram")
    world = DynamicScene([*instance.scene.objects, MovingObject(ram, t_on=0.5)])
    short = dataclasses.replace(instance, scene=world, duration=2.0, q0=q0)
    summary = run(short, "none")
    assert summary["collided"] and not summary["success"]
    assert summary["first_collision_object"] == "ram"
    assert summary["first_collision_time_s"] == pytest.approx(0.5, abs=1.0 / instance.rate)
    assert summary["steps"] == round(0.5 * instance.rate) + 1  # stopped there


def test_a_kept_instance_starts_collision_free_on_the_true_world(drawn):
    coarse = make_family("dynamic", start_generations=60, map_step_deg=12.0)  # same worlds
    instance = kept(drawn)[0]
    q0, reason = coarse.check(instance)
    assert reason == "ok" or q0 is None
    if q0 is not None:
        tips = instance.robot.tip_positions(q0)
        np.testing.assert_allclose(tips[-1, :2], instance.path.position(0.0), atol=1e-6)
        assert instance.scene.at(0.0).link_distances(tips).distance.min() > 0.0


def test_seen_before_follows_the_cameras_first_sighting(drawn):
    checked = 0
    for instance in drawn.values():
        for j, obstacle in enumerate(instance.obstacles, start=1):
            name, seen = obstacle.name, instance.params[f"o{j}_seen_s"]
            assert name == f"mover{j}"
            if math.isnan(seen):
                assert not dynamic.seen_before(instance.params, name, instance.duration)
                continue
            radius, horizon = instance.fov.radius, instance.fov.horizon
            world = {o.name: o for o in instance.scene.at(seen).objects}
            assert brute_visible(world[name], instance.path, seen, horizon, radius)
            assert dynamic.seen_before(instance.params, name, seen)
            assert not dynamic.seen_before(instance.params, name, seen - 1e-6)
            checked += 1
    assert checked >= 3
    with pytest.raises(ValueError, match="mover"):
        dynamic.seen_before(drawn[0].params, "lip_b", 1.0)
