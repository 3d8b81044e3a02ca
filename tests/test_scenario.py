"""Tests of avoidman.scenario: bundled scenario files and the errors of malformed ones."""

import math
import re
from importlib import resources

import numpy as np
import pytest

from avoidman.optimize.planar_ik import planar_ik
from avoidman.scenario import ScenarioError, available_scenarios, load_scenario
from avoidman.scene import Box, Polygon
from avoidman.sim import PA10Path, Polyline

BUNDLED = (
    "pa10_corner",
    "pa10_elbow",
    "pa10_moving",
    "planar_moving",
    "planar_popup",
    "planar_steps",
)
CORNERS_CM = [[10, 140], [85, 140], [85, 215], [160, 215], [160, 140], [235, 140]]


# ----------------------------------------------------------------------------- bundled files


def test_every_bundled_scenario_is_listed_and_loads():
    assert sorted(available_scenarios()) == sorted(BUNDLED)
    for name in BUNDLED:
        scenario = load_scenario(name)
        assert scenario.name == name
        assert scenario.duration > 0
        assert scenario.description
        assert scenario.source.endswith(f"{name}.toml")
        assert name in repr(scenario)


def test_scenario_files_ship_inside_the_package():
    folder = resources.files("avoidman") / "scenarios"
    names = {entry.name for entry in folder.iterdir()}
    assert {f"{name}.toml" for name in BUNDLED} <= names
    for name in BUNDLED:
        text = (folder / f"{name}.toml").read_text(encoding="utf-8")
        assert text.startswith(f"# {name}:")  # every file documents itself at the top
        assert "Schema" in text


def test_loading_by_path_equals_loading_by_name(planar_steps):
    again = load_scenario(planar_steps.source)
    np.testing.assert_array_equal(again.path.points, planar_steps.path.points)
    assert again.name == planar_steps.name


def test_planar_steps_is_the_4_link_arm_with_100_cm_links(planar_steps):
    assert (
        planar_steps.robot.n == 4 and planar_steps.robot.m == 2 and planar_steps.robot.task == "xy"
    )
    np.testing.assert_array_equal(planar_steps.robot.planar_lengths, [1.0, 1.0, 1.0, 1.0])
    assert planar_steps.length_unit == 0.01 and planar_steps.unit_name == "cm"
    assert planar_steps.index_kwargs == {"length_unit": 0.01}


def test_planar_steps_path_is_five_75_cm_segments_from_a_to_f_in_50_s(planar_steps):
    path = planar_steps.path
    assert isinstance(path, Polyline)
    np.testing.assert_allclose(planar_steps.to_file_units(path.points), CORNERS_CM, atol=1e-12)
    np.testing.assert_allclose(planar_steps.to_file_units(path.segment_lengths), 75.0, atol=1e-12)
    np.testing.assert_allclose(planar_steps.to_file_units(path.start), [10, 140], atol=1e-12)
    np.testing.assert_allclose(planar_steps.to_file_units(path.end), [235, 140], atol=1e-12)
    assert planar_steps.to_file_units(path.speed) == pytest.approx(7.5)
    assert path.duration == pytest.approx(50.0) and planar_steps.duration == 50.0
    np.testing.assert_allclose(path.corner_times, [0, 10, 20, 30, 40, 50], atol=1e-9)


def test_planar_steps_object_is_a_simple_polygon_with_right_angle_corners(planar_steps):
    (obj,) = planar_steps.scene.objects
    assert isinstance(obj, Polygon)
    v = obj.vertices
    edges = np.roll(v, -1, axis=0) - v
    cosines = np.einsum("ij,ij->i", edges, np.roll(edges, -1, axis=0))
    np.testing.assert_allclose(cosines, 0.0, atol=1e-12)  # every corner is a sharp 90 degrees


def test_planar_steps_ee_runs_in_the_first_shell_never_inside(planar_steps):
    t = np.linspace(0.0, 50.0, 5001)
    distance = planar_steps.scene.signed_distance(planar_steps.path.position(t))
    assert distance.min() == pytest.approx(0.05)
    assert distance.max() == pytest.approx(0.05 * math.sqrt(2.0))
    assert np.all(planar_steps.scene.shells.layer(distance) == 1)
    np.testing.assert_array_equal(planar_steps.scene.shells.values, [-40000, -3000, -25, -5])
    assert planar_steps.scene.shells.thickness == pytest.approx(0.10)


def test_planar_steps_has_collision_free_shapes_at_the_corners(planar_steps):
    angles = np.deg2rad(np.arange(0.0, 360.0, 4.0))
    free = np.stack(np.meshgrid(angles, angles, indexing="ij"), axis=-1).reshape(-1, 2)
    for label, t in zip("ACDF", [0.0, 20.0, 30.0, 50.0], strict=True):
        count = 0
        for branch in (1, -1):
            q, ok = planar_ik(
                planar_steps.robot.planar_lengths, free, planar_steps.path.position(t), branch
            )
            tips = planar_steps.robot.tip_positions(np.where(ok[:, None], q, 0.0))
            count += int(np.sum(ok & ~planar_steps.scene.in_collision(tips)))
        assert count > 50, f"only {count} collision-free shapes at {label}"


def test_planar_steps_controller_hints_are_the_published_preview_settings(planar_steps):
    hints = planar_steps.controller
    assert hints["single_horizon"] == 10.0
    assert hints["multiple_horizon"] == 5.0
    assert hints["weights"] == (0.3, 0.65, 0.05)
    assert hints["rate"] == 30.0


def test_pa10_corner_uses_the_published_path(pa10_corner):
    assert pa10_corner.robot.name == "pa10" and pa10_corner.robot.m == 3
    assert isinstance(pa10_corner.path, PA10Path)
    assert pa10_corner.duration == 36.0 and pa10_corner.length_unit == 1.0
    np.testing.assert_allclose(pa10_corner.path.start, [-0.8, -0.5, 0.6])
    np.testing.assert_allclose(pa10_corner.path.position(20.0), [-0.8, 0.5, 0.6])
    np.testing.assert_allclose(pa10_corner.path.end, [0.0, 0.5, 0.6])
    assert pa10_corner.index_kwargs == {"length_unit": 0.01}


def test_pa10_corner_wall_has_its_corner_at_the_path_corner(pa10_corner):
    (wall,) = pa10_corner.scene.objects
    assert isinstance(wall, Box)
    hi = wall.bounds[1]
    np.testing.assert_allclose(
        [hi[0], hi[1]], [-0.875, 0.575]
    )  # the vertical edge at the pa10_corner
    first_leg = pa10_corner.path.position(np.linspace(0.0, 20.0, 201))
    np.testing.assert_allclose(wall.signed_distance(first_leg), 0.075)  # along the face x = -0.875
    corner_point = pa10_corner.path.position(20.0)
    edge = np.array([hi[0], hi[1], corner_point[2]])
    assert np.linalg.norm(edge - corner_point) == pytest.approx(0.075 * math.sqrt(2))
    second_leg = pa10_corner.path.position(np.linspace(20.0, 36.0, 161))
    assert np.all(np.diff(wall.signed_distance(second_leg)) > 0)  # moving away from the wall
    layers = pa10_corner.scene.shells.layer(
        wall.signed_distance(pa10_corner.path.position([0, 20, 21, 22]))
    )
    np.testing.assert_array_equal(layers, [2, 2, 3, 4])  # u_2 along the wall, free 2 s later
    base = pa10_corner.robot.tip_positions(np.zeros(7))[0]
    assert wall.signed_distance(base) > 0.5
    assert pa10_corner.scene.shells.thickness == 0.05


# ----------------------------------------------------------------------------- names


def test_an_unknown_name_lists_the_bundled_scenarios():
    with pytest.raises(
        ScenarioError, match=r"unknown scenario 'planar_step'.*did you mean 'planar_steps'"
    ):
        load_scenario("planar_step")
    with pytest.raises(ScenarioError, match="pa10_corner, pa10_elbow, pa10_moving, planar_moving"):
        load_scenario("nothing_like_it")


def test_a_missing_file_is_a_scenario_error_naming_it(tmp_path):
    with pytest.raises(ScenarioError, match=r"no_such\.toml: no such file"):
        load_scenario(tmp_path / "no_such.toml")


# ----------------------------------------------------------------------------- malformed files

VALID = """\
[scenario]
name = "test"
description = "a small valid scenario"
duration = 10.0
length_unit = "cm"

[robot]
name = "planar"
lengths = [100, 100, 100, 100]

[[objects]]
type = "polygon"
name = "block"
vertices = [[100, 0], [200, 0], [200, 100], [100, 100]]

[shells]
thickness = 10
values = [-40000, -3000, -25, -5]

[path]
type = "polyline"
points = [[50, 150], [150, 150]]
speed = 10

[controller]
single_horizon = 10.0
"""

PA10 = """\
[scenario]
name = "test3d"
length_unit = "m"

[robot]
name = "pa10"

[[objects]]
type = "box"
center = [-1.0, 0.0, 0.5]
size = [0.2, 0.2, 0.2]

[path]
type = "pa10"
"""


def edit(text, old, new):
    assert old in text, old
    return text.replace(old, new, 1)


# (test id, file text, key named in the message, problem named in the message)
MALFORMED = [
    (
        "unknown top-level table",
        VALID.replace("[shells]", "[shell]"),
        "shell",
        r"unknown key 'shell' in the top level \(did you mean 'shells'\?\)",
    ),
    (
        "unknown key in a table",
        edit(VALID, "lengths =", "lenghts ="),
        "robot.lenghts",
        r"unknown key 'lenghts' in \[robot\] \(did you mean 'lengths'\?\)",
    ),
    (
        "unknown key in an object",
        edit(VALID, "vertices =", "vertice ="),
        "objects[0].vertice",
        r"did you mean 'vertices'\?",
    ),
    (
        "unknown controller hint",
        edit(VALID, "single_horizon =", "single_horizn ="),
        "controller.single_horizn",
        r"did you mean 'single_horizon'\?",
    ),
    (
        "missing required key",
        edit(VALID, 'name = "planar"\n', ""),
        "robot.name",
        r"missing required key 'name' in \[robot\]",
    ),
    (
        "missing polyline points",
        edit(VALID, "points = [[50, 150], [150, 150]]\n", ""),
        "path.points",
        r"missing required key 'points'",
    ),
    (
        "missing table",
        edit(
            VALID, '[path]\ntype = "polyline"\npoints = [[50, 150], [150, 150]]\nspeed = 10\n', ""
        ),
        "path",
        r"missing required key 'path' in the top level",
    ),
    (
        "wrong type of a number",
        edit(VALID, "speed = 10", 'speed = "fast"'),
        "path.speed",
        r"must be a number, got a string: 'fast'",
    ),
    (
        "wrong type of an array",
        edit(
            VALID, "vertices = [[100, 0], [200, 0], [200, 100], [100, 100]]", 'vertices = "square"'
        ),
        "objects[0].vertices",
        r"must be an array of arrays of numbers, got a string",
    ),
    (
        "wrong type of an entry",
        edit(VALID, "[200, 0], [200, 100]", "[200, 0], [200, true]"),
        "objects[0].vertices[2][1]",
        r"must be a number, got a boolean",
    ),
    (
        "objects as a table",
        edit(VALID, "[[objects]]", "[objects]"),
        "objects",
        r"must be an array of tables: write \[\[objects\]\]",
    ),
    (
        "non-simple polygon",
        edit(
            VALID,
            "[[100, 0], [200, 0], [200, 100], [100, 100]]",
            "[[100, 0], [200, 100], [200, 0], [100, 100]]",
        ),
        "objects[0].vertices",
        r"polygon 'block' is self-intersecting.*must be simple",
    ),
    (
        "shell values not increasing",
        edit(VALID, "values = [-40000, -3000, -25, -5]", "values = [-40000, -25, -3000, -5]"),
        "shells.values",
        r"strictly increasing .*v_1 = .*-25\.0.* >= v_2 = .*-3000\.0",
    ),
    (
        "shell values not negative",
        edit(VALID, "values = [-40000, -3000, -25, -5]", "values = [-40000, -3000, -25, 5]"),
        "shells.values",
        r"must all be negative",
    ),
    (
        "non-positive shell thickness",
        edit(VALID, "thickness = 10", "thickness = 0"),
        "shells.thickness",
        r"must be > 0, got 0",
    ),
    (
        "unknown robot",
        edit(VALID, 'name = "planar"\nlengths = [100, 100, 100, 100]', 'name = "pa11"'),
        "robot.name",
        r"unknown robot 'pa11'.*\(did you mean 'pa10'\?\)",
    ),
    (
        "planar robot without lengths",
        edit(VALID, "lengths = [100, 100, 100, 100]\n", ""),
        "robot.lengths",
        r"missing required key 'lengths'",
    ),
    (
        "non-redundant robot",
        edit(VALID, "lengths = [100, 100, 100, 100]", "lengths = [100, 100]"),
        "robot.name",
        r"redundant arm",
    ),
    (
        "orientation task",
        edit(
            VALID,
            "lengths = [100, 100, 100, 100]",
            'lengths = [100, 100, 100, 100]\ntask = "xy+rz"',
        ),
        "robot.task",
        r"orientation rows",
    ),
    (
        "unknown object type",
        edit(VALID, 'type = "polygon"', 'type = "polygone"'),
        "objects[0].type",
        r"unknown object type 'polygone' \(did you mean 'polygon'\?\)",
    ),
    (
        "path dimension mismatch",
        edit(VALID, "points = [[50, 150], [150, 150]]", "points = [[50, 150, 0], [150, 150, 0]]"),
        "path.points",
        r"points have 3 coordinates but robot 'planar4' has task 'xy' with m = 2",
    ),
    (
        "pa10 path for a planar arm",
        edit(
            VALID,
            'type = "polyline"\npoints = [[50, 150], [150, 150]]\nspeed = 10',
            'type = "pa10"',
        ),
        "path.type",
        r"'pa10' path has 3 coordinates",
    ),
    (
        "negative duration",
        edit(VALID, "duration = 10.0", "duration = -5.0"),
        "scenario.duration",
        r"must be > 0, got -5.0",
    ),
    (
        "bad speed",
        edit(VALID, "speed = 10", "speed = 0"),
        "path.speed",
        r"must be > 0, got 0",
    ),
    (
        "speed and duration both given",
        edit(VALID, "speed = 10", "speed = 10\nduration = 10"),
        "path.speed",
        r"exactly one of 'speed'.*got both",
    ),
    (
        "repeated path point",
        edit(VALID, "[[50, 150], [150, 150]]", "[[50, 150], [50, 150], [150, 150]]"),
        "path.points[1]",
        r"no zero-length segment",
    ),
    (
        "path out of reach",
        edit(
            VALID,
            "points = [[50, 150], [150, 150]]\nspeed = 10",
            "points = [[100, 100], [500, 100]]\nspeed = 100",
        ),
        "path",
        r"leaves the workspace at t = 2\.87298 s: the point \(387\.298, 100\) cm is 400 cm from "
        r"the arm's fixed point \(0, 0, 0\) cm, beyond the reach 400 cm",
    ),
    (
        "path through the object",
        edit(VALID, "points = [[50, 150], [150, 150]]", "points = [[50, 150], [150, 50]]"),
        "path",
        r"the path enters object 'block' at t = 7\.07107 s, point \(100, 100\) cm",
    ),
    (
        "object over the base",
        edit(
            VALID,
            "[[100, 0], [200, 0], [200, 100], [100, 100]]",
            "[[-10, -10], [10, -10], [10, 10], [-10, 10]]",
        ),
        "objects",
        r"object 'block' contains the arm's base point \(0, 0, 0\) cm: every shape would collide",
    ),
    (
        "unknown length unit",
        edit(VALID, 'length_unit = "cm"', 'length_unit = "cms"'),
        "scenario.length_unit",
        r"unknown unit 'cms' \(did you mean 'cm'\?\)",
    ),
    (
        "controller weights not summing to one",
        edit(VALID, "single_horizon = 10.0", "weights = [0.3, 0.6, 0.05]"),
        "controller.weights",
        r"must sum to 1",
    ),
    (
        "preview beyond the camera window",
        edit(VALID, "single_horizon = 10.0", "single_horizon = 10.0\nwindow = 5.0"),
        "controller.single_horizon",
        r"beyond the camera window of 5 s",
    ),
    (
        "polygon for a spatial arm",
        edit(
            PA10,
            'type = "box"\ncenter = [-1.0, 0.0, 0.5]\nsize = [0.2, 0.2, 0.2]',
            'type = "polygon"\nvertices = [[1, 1], [2, 1], [2, 2]]',
        ),
        "objects[0].type",
        r"a polygon is a planar object",
    ),
    (
        "box of the wrong size",
        edit(PA10, "size = [0.2, 0.2, 0.2]", "size = [0.2, 0.2]"),
        "objects[0].size",
        r"must have 3 numbers, got 2",
    ),
    (
        "waypoint times that do not increase",
        edit(
            VALID,
            "vertices = [[100, 0], [200, 0], [200, 100], [100, 100]]",
            "vertices = [[100, 0], [200, 0], [200, 100], [100, 100]]\n"
            '[objects.motion]\ntype = "waypoints"\ntimes = [0, 5, 5]\n'
            "translations = [[0, 0], [1, 0], [2, 0]]",
        ),
        "objects[0].motion.times",
        r"strictly increasing, got times\[1\] = 5 s and times\[2\] = 5 s",
    ),
    (
        "an object that vanishes before it appears",
        edit(VALID, 'name = "block"', 'name = "block"\nt_on = 8.0\nt_off = 3.0'),
        "objects[0].t_on",
        r"must appear before it vanishes, got t_on = 8 s >= t_off = 3 s",
    ),
    (
        "an unknown motion type",
        edit(VALID, 'name = "block"', 'name = "block"\nmotion = { type = "spiral" }'),
        "objects[0].motion.type",
        r"unknown motion type 'spiral'; choose one of constant, waypoints",
    ),
    (
        "a planar velocity with three numbers",
        edit(
            VALID,
            'name = "block"',
            'name = "block"\nmotion = { type = "constant", velocity = [1, 0, 0] }',
        ),
        "objects[0].motion.velocity",
        r"must have 2 numbers, got 3",
    ),
    (
        "translations that do not match the times",
        edit(
            VALID,
            'name = "block"',
            'name = "block"\nmotion = { type = "waypoints", times = [0, 1], '
            "translations = [[0, 0]] }",
        ),
        "objects[0].motion.translations",
        r"one displacement per time \(2\), got 1",
    ),
    (
        "a negative field-of-view radius",
        VALID + "\n[camera]\nfov_radius = -5\n",
        "camera.fov_radius",
        r"must be >= 0, got -5",
    ),
    (
        "a field of view that is neither a radius nor all",
        VALID + '\n[camera]\nfov = "some"\n',
        "camera.fov",
        r'must be "all"',
    ),
    (
        "a camera with a radius and fov = all",
        VALID + '\n[camera]\nfov = "all"\nfov_radius = 5\n',
        "camera.fov_radius",
        r"exactly one of 'fov_radius'",
    ),
    (
        "a moving object that runs into the path",
        edit(
            VALID,
            'name = "block"',
            'name = "block"\nmotion = { type = "constant", velocity = [0, 10] }',
        ),
        "path",
        r"the path enters object 'block' at t = 5\d* s",
    ),
    (
        "lengths for a robot that has its own",
        edit(PA10, 'name = "pa10"', 'name = "pa10"\nlengths = [1, 1]'),
        "robot.lengths",
        r'lengths are only for name = "planar"',
    ),
]


@pytest.mark.parametrize(
    ("text", "key", "problem"), [m[1:] for m in MALFORMED], ids=[m[0] for m in MALFORMED]
)
def test_a_malformed_file_names_the_file_the_key_and_the_problem(tmp_path, text, key, problem):
    file = tmp_path / "bad.toml"
    file.write_text(text, encoding="utf-8")
    with pytest.raises(ScenarioError) as caught:
        load_scenario(file)
    message = str(caught.value)
    assert str(file) in message
    assert f"key {key!r}" in message
    assert re.search(problem, message), message
    assert caught.value.key == key
    assert caught.value.file == str(file)
    assert isinstance(caught.value, ValueError)


def test_a_toml_syntax_error_names_the_file_and_the_line(tmp_path):
    file = tmp_path / "broken.toml"
    file.write_text(edit(VALID, "speed = 10", "speed = = 10"), encoding="utf-8")
    with pytest.raises(ScenarioError) as caught:
        load_scenario(file)
    message = str(caught.value)
    line = VALID.splitlines().index("speed = 10") + 1
    assert str(file) in message
    assert f"line {line}" in message and caught.value.line == line
    assert "invalid TOML syntax" in message


def test_the_valid_test_files_load(tmp_path):
    for name, text in (("planar.toml", VALID), ("pa10.toml", PA10)):
        file = tmp_path / name
        file.write_text(text, encoding="utf-8")
        scenario = load_scenario(file)
        assert scenario.duration > 0
    assert load_scenario(tmp_path / "pa10.toml").duration == 36.0  # the path's, by default


def test_a_polyline_may_give_its_duration_instead_of_its_speed(tmp_path):
    file = tmp_path / "timed.toml"
    file.write_text(edit(VALID, "speed = 10", "duration = 4"), encoding="utf-8")
    scenario = load_scenario(file)
    assert scenario.path.speed == pytest.approx(0.25)  # 100 cm in 4 s
    assert scenario.duration == 10.0  # [scenario].duration: the EE rests at the end after 4 s


def test_robot_base_pose_keys_move_the_robot(tmp_path):
    import avoidman as am

    text = open(am.load_scenario("planar_steps").source).read()
    text = text.replace(
        "lengths = [100, 100, 100, 100]",
        "lengths = [100, 100, 100, 100]\nbase_position = [1, 2, 0]",
    )
    path = tmp_path / "moved.toml"
    path.write_text(text)
    scenario = am.load_scenario(path)
    np.testing.assert_allclose(scenario.robot.tip_positions(np.zeros(4))[0], [0.01, 0.02, 0.0])
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("base_position = [1, 2, 0]", "base_position = [1, 2]"))
    with pytest.raises(ValueError, match="base_position"):
        am.load_scenario(bad)


def test_base_yaw_turns_tips_and_jacobians():
    import avoidman as am

    robot = am.load_robot("pa10", load_geometry=False)
    turned = am.load_robot("pa10", base_yaw_deg=180, load_geometry=False)
    flip = np.diag([-1.0, -1.0, 1.0])
    q = robot.random_configurations(4, seed=3)
    np.testing.assert_allclose(turned.tip_positions(q), robot.tip_positions(q) @ flip, atol=1e-12)
    np.testing.assert_allclose(turned.jacobians(q[0]), flip @ robot.jacobians(q[0]), atol=1e-12)
    with pytest.raises(ValueError, match="base pose"):
        am.load_robot("pa10", base_yaw_deg=float("nan"))


# ----------------------------------------------------------------------------- moving worlds


def test_a_file_with_moving_objects_and_a_camera_loads_in_si_units(tmp_path):
    text = edit(
        VALID,
        'name = "block"',
        'name = "block"\nt_on = 1.0\nt_off = 9.0\n'
        'motion = { type = "constant", velocity = [2, -1], angular_velocity_deg = 10 }',
    )
    file = tmp_path / "moving.toml"
    file.write_text(text + "\n[camera]\nfov_radius = 30\nhorizon = 5\n", encoding="utf-8")
    scenario = load_scenario(file)
    assert scenario.scene.moving
    assert scenario.fov.radius == pytest.approx(0.3) and scenario.fov.horizon == 5.0
    assert scenario.scene.at(0.5).objects == ()
    (twist,) = scenario.scene.velocity_at(2.0)
    np.testing.assert_allclose(twist.linear, [0.02, -0.01, 0.0])
    np.testing.assert_allclose(twist.angular, [0.0, 0.0, math.radians(10)])
    block = scenario.scene.at(4.0).objects[0]
    assert block.area == pytest.approx(1.0)  # 100 cm x 100 cm, turned and carried
    np.testing.assert_allclose(block.vertices.mean(axis=0), [1.58, 0.46])
    all_seen = tmp_path / "all.toml"
    all_seen.write_text(VALID + '\n[camera]\nfov = "all"\n', encoding="utf-8")
    assert load_scenario(all_seen).fov is None
    assert load_scenario(tmp_path / "moving.toml").scene.objects[0].t_off == 9.0
    assert not scenario.fov.memory
    remembering = tmp_path / "memory.toml"
    remembering.write_text(text + "\n[camera]\nfov_radius = 30\nmemory = true\n", encoding="utf-8")
    assert load_scenario(remembering).fov.memory


def test_waypoint_motions_of_3d_objects_read_rotation_vectors_in_degrees(tmp_path):
    text = edit(
        PA10,
        "size = [0.2, 0.2, 0.2]",
        'size = [0.2, 0.2, 0.2]\n[objects.motion]\ntype = "waypoints"\ntimes = [0, 10]\n'
        "translations = [[0, 0, 0], [0, 0, -0.2]]\nrotations_deg = [[0, 0, 0], [0, 0, 90]]",
    )
    file = tmp_path / "box.toml"
    file.write_text(text, encoding="utf-8")
    box = load_scenario(file).scene.at(5.0).objects[0]
    np.testing.assert_allclose(box.center[2], 0.4)
    np.testing.assert_allclose(
        box.rotation[:2, :2], [[0.7071068, -0.7071068], [0.7071068, 0.7071068]], atol=1e-7
    )


def test_planar_popup_is_the_world_of_planar_steps_in_five_blocks(planar_steps):
    popup = load_scenario("planar_popup")
    assert not popup.scene.moving and popup.fov.radius == pytest.approx(0.4)
    assert [o.name for o in popup.scene.objects] == [
        "left",
        "lip_b",
        "recess_top",
        "lip_e",
        "right",
    ]
    rng = np.random.default_rng(0)
    points = rng.uniform([-1.2, 1.0], [3.3, 2.8], (20000, 2))
    mine, theirs = popup.scene.signed_distance(points), planar_steps.scene.signed_distance(points)
    np.testing.assert_array_equal(mine <= 0, theirs <= 0)
    outside = theirs > 0
    np.testing.assert_allclose(mine[outside], theirs[outside], atol=1e-12)


def test_planar_moving_aims_its_box_at_the_static_optimum_link_4_at_42_s(planar_steps):
    moving = load_scenario("planar_moving")
    assert moving.scene.moving and [o.name for o in moving.scene.at(10.0).objects] == ["overhang"]
    box = moving.scene.at(42.0).objects[1]
    assert box.area == pytest.approx(0.04)  # 20 cm square
    np.testing.assert_allclose(box.vertices.mean(axis=0), [1.472, 0.985], atol=1e-5)
    (_, twist) = moving.scene.velocity_at(40.0)
    assert np.linalg.norm(twist.linear) == pytest.approx(0.075, rel=1e-5)  # file rounding
    np.testing.assert_array_equal(moving.path.points, planar_steps.path.points)


def test_pa10_moving_passes_its_ball_through_the_static_optimum_elbow_at_30_s(pa10_corner):
    moving = load_scenario("pa10_moving")
    ball = moving.scene.at(30.0).objects[1]
    np.testing.assert_allclose(ball.center, [-0.425, 0.058, 0.451], atol=2e-4)
    (_, twist) = moving.scene.velocity_at(0.0)
    assert np.linalg.norm(twist.linear) == pytest.approx(0.05, rel=1e-4)
    assert moving.fov.radius == pytest.approx(0.3) and moving.fov.horizon == 15.0
