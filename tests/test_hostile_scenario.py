"""Bad scenario files: a ScenarioError naming the file and the key at fault, or acceptance.

Each case mutates a small valid scenario (a planar arm or the PA10) and states the key the error
must name (``ScenarioError.key``), ``None`` for a file-level problem, or ACCEPT.
"""

from __future__ import annotations

import copy
import json
import math
import re

import pytest
from hostile import assert_cli_refuses

from avoidman.errors import ScenarioError
from avoidman.scenario import load_scenario

ACCEPT = "accept"
DELETE = object()


class Raw(str):
    """TOML text written as it is (e.g. an array nested too deeply)."""


PLANAR = {
    "scenario": {"name": "hostile", "duration": 4.0, "length_unit": "cm"},
    "robot": {"name": "planar", "lengths": [100, 100, 100, 100]},
    "objects": [
        {
            "type": "polygon",
            "name": "block",
            "vertices": [[110, 20], [150, 20], [150, 90], [110, 90]],
        }
    ],
    "shells": {"thickness": 5},
    "path": {"type": "polyline", "points": [[100, 100], [160, 100]], "speed": 10},
    "controller": {"rate": 30},
}

PA10 = {
    "scenario": {"name": "hostile_pa10", "duration": 2.0},
    "robot": {"name": "pa10"},
    "objects": [{"type": "box", "name": "crate", "center": [0, 0.8, 0.3], "size": [0.2, 0.2, 0.2]}],
    "path": {"type": "polyline", "points": [[-0.8, -0.5, 0.6], [-0.8, -0.35, 0.6]], "speed": 0.05},
}

SQUARE_MESH = {
    "vertices": [[0, 0.8, 0.2], [0.1, 0.8, 0.2], [0, 0.9, 0.2], [0, 0.8, 0.3]],
    "triangles": [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
}


def toml_value(value) -> str:
    if isinstance(value, Raw):
        return str(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and math.isnan(value):
        return "nan"
    if isinstance(value, float) and math.isinf(value):
        return "inf" if value > 0 else "-inf"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(value)


def _is_table(value) -> bool:
    """A table or an array of tables (written under headers, after the top-level keys)."""
    return isinstance(value, dict) or (
        isinstance(value, list) and bool(value) and all(isinstance(v, dict) for v in value)
    )


def to_toml(data: dict) -> str:
    """The scenario as TOML: tables, the [[objects]] array of tables and their motion."""
    lines = [f"{k} = {toml_value(v)}" for k, v in data.items() if not _is_table(v)]
    for section, body in data.items():
        if not _is_table(body):
            continue
        if isinstance(body, list) and body and all(isinstance(b, dict) for b in body):
            for entry in body:
                lines.append(f"[[{section}]]")
                nested = {}
                for key, value in entry.items():
                    if isinstance(value, dict):
                        nested[key] = value
                    else:
                        lines.append(f"{key} = {toml_value(value)}")
                for key, value in nested.items():
                    lines.append(f"[{section}.{key}]")
                    lines.extend(f"{k} = {toml_value(v)}" for k, v in value.items())
        else:
            lines.append(f"[{section}]")
            lines.extend(f"{k} = {toml_value(v)}" for k, v in body.items())
    return "\n".join(lines) + "\n"


def mutate(base: dict, changes: dict) -> dict:
    """A copy of ``base`` with ``changes`` applied: dotted keys with [i] indices → value."""
    data = copy.deepcopy(base)
    for key, value in changes.items():
        parts = [int(p) if p.isdigit() else p for p in re.findall(r"[^.\[\]]+", key)]
        holder = data
        for part in parts[:-1]:
            if isinstance(holder, dict) and part not in holder:
                holder[part] = {}
            holder = holder[part]
        if value is DELETE:
            del holder[parts[-1]]
        else:
            holder[parts[-1]] = value
    return data


DEEP = Raw("[" * 5000 + "]" * 5000)
MOVING = {"type": "constant", "velocity": [0, 1]}
WAYPOINTS = {"type": "waypoints", "times": [0, 1], "translations": [[0, 0], [0, 5]]}

CASES = [
    # ------------------------------------------------------------------ the top level
    ("planar", {}, ACCEPT),
    ("pa10", {}, ACCEPT),
    ("planar", {"extra": {"a": 1}}, "extra"),
    ("planar", {"scenario": DELETE}, "scenario"),
    ("planar", {"robot": DELETE}, "robot"),
    ("planar", {"objects": DELETE}, "objects"),
    ("planar", {"path": DELETE}, "path"),
    ("planar", {"scenario": 5}, "scenario"),
    # -------------------------------------------------------------------- [scenario]
    ("planar", {"scenario.name": 5}, "scenario.name"),
    ("planar", {"scenario.name": DELETE}, "scenario.name"),
    ("planar", {"scenario.description": ["a"]}, "scenario.description"),
    ("planar", {"scenario.nme": "x"}, "scenario.nme"),
    ("planar", {"scenario.duration": "x"}, "scenario.duration"),
    ("planar", {"scenario.duration": -1.0}, "scenario.duration"),
    ("planar", {"scenario.duration": 0.0}, "scenario.duration"),
    ("planar", {"scenario.duration": math.inf}, "scenario.duration"),
    ("planar", {"scenario.duration": math.nan}, "scenario.duration"),
    ("planar", {"scenario.duration": True}, "scenario.duration"),
    ("planar", {"scenario.duration": 1e9, "controller": DELETE}, "scenario.duration"),
    ("planar", {"scenario.duration": 100.0}, ACCEPT),  # beyond the path: it holds its end
    ("planar", {"scenario.length_unit": "km"}, "scenario.length_unit"),
    ("planar", {"scenario.length_unit": "CM"}, "scenario.length_unit"),
    ("planar", {"scenario.length_unit": -0.01}, "scenario.length_unit"),
    ("planar", {"scenario.length_unit": 0}, "scenario.length_unit"),
    ("planar", {"scenario.length_unit": 0.01}, ACCEPT),
    ("planar", {"scenario.index_unit": "inch"}, "scenario.index_unit"),
    ("planar", {"scenario.index_unit": "m"}, ACCEPT),
    # ----------------------------------------------------------------------- [robot]
    ("planar", {"robot.name": 5}, "robot.name"),
    ("planar", {"robot.name": "nothing", "robot.lengths": DELETE}, "robot.name"),
    ("planar", {"robot.name": "nothing"}, "robot.lengths"),
    ("planar", {"robot.name": "missing.urdf", "robot.lengths": DELETE}, "robot.name"),
    ("planar", {"robot.lengths": DELETE}, "robot.lengths"),
    ("planar", {"robot.lengths": [1e300, 100, 100, 100]}, "robot.lengths"),
    ("planar", {"robot.lengths": [0, 100, 100, 100]}, "robot.lengths"),
    ("planar", {"robot.lengths": [-100, 100, 100, 100]}, "robot.lengths"),
    ("planar", {"robot.lengths": ["a", 100, 100, 100]}, "robot.lengths[0]"),
    ("planar", {"robot.lengths": [math.nan, 100, 100, 100]}, "robot.lengths[0]"),
    ("planar", {"robot.lengths": [math.inf, 100, 100, 100]}, "robot.lengths[0]"),
    ("planar", {"robot.lengths": [100]}, "robot.lengths"),
    ("planar", {"robot.lengths": 100}, "robot.lengths"),
    ("planar", {"robot.lengths": [100] * 5000}, "robot.lengths"),
    ("planar", {"robot.lengths": [[100, 100], [100, 100]]}, "robot.lengths[0]"),
    ("planar", {"robot.lengths": [100, 100]}, "robot.name"),  # not redundant for "xy"
    ("planar", {"robot.lengths": [100, 100, 100, 100, 100]}, ACCEPT),
    ("planar", {"robot.task": "abc"}, "robot.task"),
    ("planar", {"robot.task": "full"}, "robot.task"),
    ("planar", {"robot.task": "xy+rz"}, "robot.task"),
    ("planar", {"robot.task": 3}, "robot.task"),
    ("planar", {"robot.ee_frame": "nope"}, "robot.ee_frame"),
    ("planar", {"robot.ee_frame": 7}, "robot.ee_frame"),
    ("planar", {"robot.tip_frames": "link_1"}, "robot.tip_frames"),
    ("planar", {"robot.tip_frames": [1, 2, 3, 4]}, "robot.tip_frames[0]"),
    ("planar", {"robot.tip_frames": ["nope"] * 4}, "robot.tip_frames"),
    ("planar", {"robot.base_yaw_deg": "x"}, "robot.base_yaw_deg"),
    ("planar", {"robot.base_yaw_deg": math.nan}, "robot.base_yaw_deg"),
    ("planar", {"robot.base_position": [0, 0]}, "robot.base_position"),
    ("planar", {"robot.base_position": [0, 0, "z"]}, "robot.base_position[2]"),
    ("planar", {"robot.base_position": [0, 0, math.inf]}, "robot.base_position[2]"),
    ("planar", {"robot.base_position": [0, 0, 0, 0]}, "robot.base_position"),
    ("planar", {"robot.colour": "red"}, "robot.colour"),
    ("pa10", {"robot.lengths": [1, 1]}, "robot.lengths"),
    ("pa10", {"robot.task": "xy", "path.points": [[-0.8, -0.5], [-0.8, -0.35]]}, ACCEPT),
    ("pa10", {"robot.ee_frame": "link_W1"}, "path"),  # the shorter arm does not reach it
    ("pa10", {"robot.ee_frame": "tool99"}, "robot.ee_frame"),
    ("pa10", {"robot.base_yaw_deg": 1e300}, ACCEPT),
    # --------------------------------------------------------------------- [[objects]]
    ("planar", {"objects": {"type": "polygon"}}, "objects"),
    ("planar", {"objects": []}, "objects"),
    ("planar", {"objects": [5]}, "objects[0]"),
    ("planar", {"objects[0].type": DELETE}, "objects[0].type"),
    ("planar", {"objects[0].type": "cube"}, "objects[0].type"),
    ("planar", {"objects[0].type": 1}, "objects[0].type"),
    ("planar", {"objects[0].name": 5}, "objects[0].name"),
    ("planar", {"objects[0].shape": "x"}, "objects[0].shape"),
    ("planar", {"objects[0].vertices": DELETE}, "objects[0].vertices"),
    ("planar", {"objects[0].vertices": [[0, 0], [1, 1]]}, "objects[0].vertices"),
    ("planar", {"objects[0].vertices": [[0, 0], [1, 1], [2, 2]]}, "objects[0].vertices"),
    (
        "planar",
        {"objects[0].vertices": [[110, 20], [150, 90], [150, 20], [110, 90]]},
        "objects[0].vertices",
    ),
    (
        "planar",
        {"objects[0].vertices": [[110, 20, 0], [150, 20, 0], [150, 90, 0]]},
        "objects[0].vertices[0]",
    ),
    ("planar", {"objects[0].vertices": [[110, 20], [150, 20], [150]]}, "objects[0].vertices[2]"),
    (
        "planar",
        {"objects[0].vertices": [[110, 20], [150, "a"], [150, 90]]},
        "objects[0].vertices[1][1]",
    ),
    ("planar", {"objects[0].vertices": [[1e300, 20], [150, 20], [150, 90]]}, "objects[0].vertices"),
    ("planar", {"objects[0].vertices": DEEP}, None),  # the TOML reader gives up: no key
    ("planar", {"objects[0].vertices": [[-10, -10], [10, -10], [10, 10], [-10, 10]]}, "objects"),
    ("planar", {"objects[0].vertices": [[90, 90], [170, 90], [170, 110], [90, 110]]}, "path"),
    ("planar", {"objects[0].t_on": "x"}, "objects[0].t_on"),
    ("planar", {"objects[0].t_on": math.nan}, "objects[0].t_on"),
    ("planar", {"objects[0].t_on": 3.0, "objects[0].t_off": 1.0}, "objects[0].t_on"),
    ("planar", {"objects[0].t_on": 1.0, "objects[0].t_off": 3.0}, ACCEPT),
    ("planar", {"objects[0].motion": 5}, "objects[0].motion"),
    ("planar", {"objects[0].motion": {"velocity": [0, 1]}}, "objects[0].motion.type"),
    ("planar", {"objects[0].motion": {"type": "spin"}}, "objects[0].motion.type"),
    ("planar", {"objects[0].motion": {"type": "constant"}}, "objects[0].motion.velocity"),
    (
        "planar",
        {"objects[0].motion": {"type": "constant", "velocity": [1]}},
        "objects[0].motion.velocity",
    ),
    (
        "planar",
        {"objects[0].motion": {"type": "constant", "velocity": [0, math.nan]}},
        "objects[0].motion.velocity[1]",
    ),
    (
        "planar",
        {"objects[0].motion": {**MOVING, "angular_velocity_deg": [0, 0, 1]}},
        "objects[0].motion.angular_velocity_deg",
    ),
    ("planar", {"objects[0].motion": {**MOVING, "colour": 1}}, "objects[0].motion.colour"),
    ("planar", {"objects[0].motion": MOVING}, ACCEPT),
    (
        "planar",
        {"objects[0].motion": {**MOVING, "velocity": [0, 1e300]}},
        "objects[0].motion.velocity",
    ),
    ("planar", {"objects[0].motion": {**WAYPOINTS, "times": [0]}}, "objects[0].motion.times"),
    ("planar", {"objects[0].motion": {**WAYPOINTS, "times": [1, 0]}}, "objects[0].motion.times"),
    ("planar", {"objects[0].motion": {**WAYPOINTS, "times": [0, 0]}}, "objects[0].motion.times"),
    (
        "planar",
        {"objects[0].motion": {**WAYPOINTS, "translations": [[0, 0]]}},
        "objects[0].motion.translations",
    ),
    (
        "planar",
        {"objects[0].motion": {**WAYPOINTS, "translations": [[0, 0, 0], [0, 0, 1]]}},
        "objects[0].motion.translations[0]",
    ),
    (
        "planar",
        {"objects[0].motion": {**WAYPOINTS, "angles_deg": [0]}},
        "objects[0].motion.angles_deg",
    ),
    (
        "planar",
        {"objects[0].motion": {**WAYPOINTS, "rotations_deg": [[0, 0, 1], [0, 0, 2]]}},
        "objects[0].motion.rotations_deg",
    ),
    (
        "planar",
        {
            "objects[0].motion": {
                **WAYPOINTS,
                "angles_deg": [0, 1],
                "rotations_deg": [[0, 0, 1], [0, 0, 2]],
            }
        },
        "objects[0].motion.rotations_deg",
    ),
    ("planar", {"objects[0].motion": WAYPOINTS}, ACCEPT),
    (
        "planar",
        {"objects[0].motion": {**WAYPOINTS, "translations": [[0, 0], [1e300, 0]]}},
        "objects[0].motion.translations",
    ),
    (
        "planar",
        {"objects[0]": {"type": "box", "center": [130, 50, 0], "size": [40, 70, 10]}},
        ACCEPT,
    ),
    (
        "pa10",
        {"objects[0]": {"type": "polygon", "vertices": [[1, 0], [2, 0], [2, 1]]}},
        "objects[0].type",
    ),
    ("pa10", {"objects[0].center": [0, 1e300, 0]}, "objects[0].center"),
    ("pa10", {"objects[0].size": [1e300, 1, 1]}, "objects[0].size"),
    (
        "pa10",
        {"objects[0]": {"type": "sphere", "center": [0, 0.8, 0.3], "radius": 1e300}},
        "objects[0].radius",
    ),
    ("pa10", {"objects[0].size": [0, 0.2, 0.2]}, "objects[0].size"),
    ("pa10", {"objects[0].size": [0.2, 0.2]}, "objects[0].size"),
    ("pa10", {"objects[0].center": [0, 0.8]}, "objects[0].center"),
    ("pa10", {"objects[0].center": DELETE}, "objects[0].center"),
    ("pa10", {"objects[0].rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 2]]}, "objects[0].rotation"),
    ("pa10", {"objects[0].rotation": [[1, 0], [0, 1]]}, "objects[0].rotation"),
    ("pa10", {"objects[0].rotation": [[0, -1, 0], [1, 0, 0], [0, 0, 1]]}, ACCEPT),
    ("pa10", {"objects[0].center": [0, 0, 0]}, "objects"),  # it holds the base
    ("pa10", {"objects[0].center": [-0.8, -0.4, 0.6]}, "path"),
    (
        "pa10",
        {"objects[0]": {"type": "sphere", "center": [0, 0.8, 0.3], "radius": -1}},
        "objects[0].radius",
    ),
    ("pa10", {"objects[0]": {"type": "sphere", "center": [0, 0.8, 0.3], "radius": 0.1}}, ACCEPT),
    ("pa10", {"objects[0]": {"type": "sphere", "center": [0, 0.8, 0.3]}}, "objects[0].radius"),
    ("pa10", {"objects[0]": {"type": "mesh", **SQUARE_MESH}}, ACCEPT),
    (
        "pa10",
        {"objects[0]": {"type": "mesh", **SQUARE_MESH, "triangles": [[0, 1, 2]] * 4}},
        "objects[0].triangles",
    ),
    (
        "pa10",
        {
            "objects[0]": {
                "type": "mesh",
                **SQUARE_MESH,
                "triangles": [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 9]],
            }
        },
        "objects[0].triangles",
    ),
    (
        "pa10",
        {
            "objects[0]": {
                "type": "mesh",
                **SQUARE_MESH,
                "triangles": [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, -3]],
            }
        },
        "objects[0].triangles[3][2]",
    ),
    # ---------------------------------------------------------------------- [shells]
    ("planar", {"shells.thickness": 0}, "shells.thickness"),
    ("planar", {"shells.thickness": -1}, "shells.thickness"),
    ("planar", {"shells.thickness": "x"}, "shells.thickness"),
    ("planar", {"shells.thickness": DELETE}, "shells.thickness"),
    ("planar", {"shells.values": [1, 2]}, "shells.values"),
    ("planar", {"shells.values": [-1, -2]}, "shells.values"),
    ("planar", {"shells.values": []}, "shells.values"),
    ("planar", {"shells.values": [-3000, -25, -5]}, ACCEPT),
    ("planar", {"shells.points_per_link": 1}, "shells.points_per_link"),
    ("planar", {"shells.points_per_link": 2.5}, "shells.points_per_link"),
    ("planar", {"shells.points_per_link": 10_000_000}, "shells.points_per_link"),
    ("planar", {"shells.points_per_link": 1000}, ACCEPT),
    ("planar", {"shells.depth": 1}, "shells.depth"),
    # ------------------------------------------------------------------------ [path]
    ("planar", {"path.type": DELETE}, "path.type"),
    ("planar", {"path.type": "spline"}, "path.type"),
    ("planar", {"path": {"type": "pa10"}}, "path.type"),
    ("planar", {"path.type": "pa10"}, "path.points"),  # a pa10 path takes no points
    ("planar", {"path.points": DELETE}, "path.points"),
    ("planar", {"path.points": [[100, 100]]}, "path.points"),
    ("planar", {"path.points": [[100, 100, 0], [160, 100, 0]]}, "path.points"),
    ("planar", {"path.points": [[100, 100], [100, 100]]}, "path.points[1]"),
    ("planar", {"path.points": [[100, 100], ["a", 100]]}, "path.points[1][0]"),
    (
        "planar",
        {"path.points": [[100, 100], [500, 100]], "scenario.duration": DELETE},
        "path",
    ),  # beyond the reach
    ("planar", {"path.points": DEEP}, None),
    ("planar", {"path.points": [[100, 100], [160, 100]] * 50_001}, "path.points"),
    ("planar", {"path.speed": 0}, "path.speed"),
    ("planar", {"path.speed": -1}, "path.speed"),
    ("planar", {"path.speed": 1e300}, "path.speed"),
    ("planar", {"path.speed": 1e6}, "path.speed"),  # 10 km/s: beyond the joint rate limits
    ("planar", {"path.speed": math.inf}, "path.speed"),
    ("planar", {"path.speed": DELETE}, "path.speed"),
    ("planar", {"path.duration": 6.0}, "path.speed"),  # both
    ("planar", {"path.speed": DELETE, "path.duration": 0}, "path.duration"),
    ("planar", {"path.speed": DELETE, "path.duration": 6.0}, ACCEPT),
    ("planar", {"path.speed": DELETE, "path.duration": 1e-300}, "path.speed"),
    ("planar", {"path.colour": 1}, "path.colour"),
    ("pa10", {"path": {"type": "pa10"}, "scenario.duration": 1.0}, ACCEPT),
    ("pa10", {"path.points": [[-0.8, -0.5], [-0.8, -0.35]]}, "path.points"),
    # ------------------------------------------------------------------ [controller]
    ("planar", {"controller.rate": 0}, "controller.rate"),
    ("planar", {"controller.rate": -30}, "controller.rate"),
    ("planar", {"controller.rate": 1e9, "scenario.duration": 1e9}, "controller.rate"),
    ("planar", {"controller.rate": 1e300}, "controller.rate"),
    ("planar", {"controller.rate": "fast"}, "controller.rate"),
    ("planar", {"controller.single_horizon": 0}, "controller.single_horizon"),
    ("planar", {"controller.multiple_horizon": math.nan}, "controller.multiple_horizon"),
    ("planar", {"controller.weights": [0.5, 0.6]}, "controller.weights"),
    ("planar", {"controller.weights": [0, 1]}, "controller.weights"),
    ("planar", {"controller.weights": []}, "controller.weights"),
    ("planar", {"controller.weights": [0.25, 0.75]}, ACCEPT),
    ("planar", {"controller.kv": [1, 2]}, "controller.kv"),
    ("planar", {"controller.kv": -1}, "controller.kv"),
    ("planar", {"controller.kv": [1, 1, 1, 1]}, ACCEPT),
    ("planar", {"controller.kp": [-1, 0]}, "controller.kp"),
    ("planar", {"controller.kp": [1, 1, 1]}, "controller.kp"),
    ("planar", {"controller.kp": [5, 10]}, ACCEPT),
    ("planar", {"controller.population": 1}, "controller.population"),
    ("planar", {"controller.population": 100_000_000}, "controller.population"),
    ("planar", {"controller.population": 2.5}, "controller.population"),
    ("planar", {"controller.population": 64}, ACCEPT),
    ("planar", {"controller.seed": -1}, "controller.seed"),
    ("planar", {"controller.seed": "x"}, "controller.seed"),
    ("planar", {"controller.seed": 1.5}, "controller.seed"),
    ("planar", {"controller.seed": 7}, ACCEPT),
    (
        "planar",
        {"controller.window": 1.0, "controller.single_horizon": 5.0},
        "controller.single_horizon",
    ),
    (
        "planar",
        {"controller.window": 4.0, "controller.multiple_horizon": 2.0},
        "controller.multiple_horizon",
    ),
    ("planar", {"controller.gain": 1}, "controller.gain"),
    ("planar", {"controller": 5}, "controller"),
    # ---------------------------------------------------------------------- [camera]
    ("planar", {"camera": {}}, "camera.fov_radius"),
    ("planar", {"camera": {"fov": "all", "fov_radius": 5}}, "camera.fov_radius"),
    ("planar", {"camera": {"fov": "some"}}, "camera.fov"),
    ("planar", {"camera": {"fov_radius": -1}}, "camera.fov_radius"),
    ("planar", {"camera": {"fov_radius": 20, "horizon": 0}}, "camera.horizon"),
    ("planar", {"camera": {"fov": "all", "horizon": 5}}, "camera.horizon"),
    ("planar", {"camera": {"fov_radius": 20, "lens": 1}}, "camera.lens"),
    ("planar", {"camera": {"fov_radius": 20, "memory": "yes"}}, "camera.memory"),
    ("planar", {"camera": {"fov": "all", "memory": True}}, "camera.memory"),
    ("planar", {"camera": {"fov_radius": 20}}, ACCEPT),
    ("planar", {"camera": {"fov": "all"}}, ACCEPT),
]

BASES = {"planar": PLANAR, "pa10": PA10}


def _id(case) -> str:
    base, changes, expected = case
    shown = ", ".join(f"{k}={'DELETE' if v is DELETE else str(v)[:20]}" for k, v in changes.items())
    return f"{base}: {shown or 'as is'} -> {expected}"


@pytest.mark.parametrize(("base", "changes", "expected"), CASES, ids=[_id(c) for c in CASES])
def test_a_scenario_file_is_refused_naming_its_key_or_accepted(tmp_path, base, changes, expected):
    file = tmp_path / "case.toml"
    file.write_text(to_toml(mutate(BASES[base], changes)))
    if expected == ACCEPT:
        scenario = load_scenario(file)
        assert scenario.source == str(file)
        if "controller.seed" in changes:
            assert scenario.controller["seed"] == changes["controller.seed"]
        return
    with pytest.raises(ScenarioError) as caught:
        load_scenario(file)
    error = caught.value
    assert error.file == str(file)
    assert error.key == expected, str(error)
    assert str(file) in str(error) and "\n" not in str(error)


RAW_FILES = [
    ("not toml at all [", "invalid TOML", 1),
    ("[scenario]\nname = \n", "invalid TOML", 2),
    ("", "missing required key", None),
    ("a = " + "[" * 5000 + "]" * 5000 + "\n", "nested too deeply", None),
    ("[scenario]\nname = 'x'\n[scenario]\nname = 'y'\n", "invalid TOML", None),
]


@pytest.mark.parametrize(("text", "words", "line"), RAW_FILES, ids=[r[1] for r in RAW_FILES])
def test_a_file_that_is_not_a_scenario_is_refused_naming_the_file(tmp_path, text, words, line):
    file = tmp_path / "raw.toml"
    file.write_text(text)
    with pytest.raises(ScenarioError, match=words) as caught:
        load_scenario(file)
    assert caught.value.file == str(file)
    if line is not None:
        assert caught.value.line == line


def test_bytes_that_are_not_utf8_and_files_that_are_missing_or_directories(tmp_path):
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"\xff\xfe[scenario]\n")
    for path, words in [
        (binary, "not UTF-8"),
        (tmp_path / "missing.toml", "no such file"),
        (tmp_path, "directory"),
    ]:
        with pytest.raises(ScenarioError, match=words) as caught:
            load_scenario(path)
        assert caught.value.file == str(path)


def test_a_huge_file_is_refused_before_it_is_parsed(tmp_path):
    file = tmp_path / "huge.toml"
    file.write_text("# " + "x" * 10_000_001 + "\n")
    with pytest.raises(ScenarioError, match="beyond the bound"):
        load_scenario(file)


@pytest.mark.parametrize(
    ("changes", "words"),
    [
        ({"path.speed": 1e300}, ["path.speed", "cannot follow"]),
        ({"controller.rate": 1e9, "scenario.duration": 1e9}, ["controller.rate", "bound"]),
        ({"robot.lengths": [1e300, 100, 100, 100]}, ["robot.lengths"]),
        ({"controller.population": 100_000_000}, ["controller.population", "bound"]),
    ],
)
def test_the_command_line_refuses_the_same_files_in_one_line(tmp_path, capsys, changes, words):
    file = tmp_path / "case.toml"
    file.write_text(to_toml(mutate(PLANAR, changes)))
    out = tmp_path / "out"
    assert_cli_refuses(["simulate", file, "--out", out, "--quiet"], [str(file), *words], capsys)


def test_the_scenario_seed_is_used_unless_the_command_line_gives_one(tmp_path):
    from argparse import Namespace

    from avoidman.cli.simulate import run_options

    file = tmp_path / "seeded.toml"
    file.write_text(to_toml(mutate(PLANAR, {"controller.seed": 7})))
    scenario = load_scenario(file)
    assert run_options(scenario, Namespace(duration=None, seed=None))["seed"] == 7
    assert run_options(scenario, Namespace(duration=None, seed=3))["seed"] == 3
    assert (
        run_options(load_scenario("planar_steps"), Namespace(duration=None, seed=None))["seed"] == 0
    )
