"""Scenario files: a robot, its working objects, potential shells and EE path, read from TOML.

A scenario is a TOML file. Bundled ones live in ``avoidman/scenarios/<name>.toml`` and load by
name (``load_scenario("planar_steps")``); any other file loads by its path. Every length in a
file is in the file's ``length_unit``; the loaded :class:`Scenario` is in SI units (metres,
seconds, radians). Schema (``*`` = required; every table rejects keys it does not list)::

    [scenario]                      *
    name = "planar_steps"           *  a label (bundled files: the file's stem)
    description = "..."                one paragraph
    duration = 50.0                    simulated time in s, > 0 (default: the path's duration)
    length_unit = "cm"                 "m" (default), "cm", "mm", or metres per unit (0.01)
    index_unit = "cm"                  the length unit the indices report in (E, E', S), same
                                       choices; default: length_unit

    [robot]                         *
    name = "planar"                 *  "planar" (with lengths), a bundled robot ("pa10",
                                       "planar4", "planar7"), an example-robot-data name, or a
                                       path to a URDF file (relative to the scenario file)
    lengths = [100, 100, 100, 100]     planar only: link lengths in length_unit
    task = "xy"                        a position task: "xy" or "xyz" (default: the robot's)
    ee_frame = "tool0"                 end-effector frame (URDF robots)
    tip_frames = ["...", ...]          frames of the link tips (see load_robot)
    base_yaw_deg = 180                 the base turned about the world z axis (degrees)
    base_position = [0, 0, 0]          the base's position in the world, in length_unit

    [[objects]]                     *  one table per working object, at least one
    type = "polygon"                *  "polygon" | "box" | "sphere" | "mesh"
    name = "block"                     used in collision reports (default "<type>_<index>")
    vertices = [[x, y], ...]           polygon *: a simple polygon (planar "xy" robots only)
    center = [x, y, z]                 box *, sphere *
    size = [sx, sy, sz]                box *: full edge lengths
    rotation = [[...], [...], [...]]   box: rotation matrix (columns = box axes; default I)
    radius = 0.1                       sphere *
    vertices = [[x, y, z], ...]        mesh *
    triangles = [[i, j, k], ...]       mesh *: closed, consistently oriented
    t_on = 5.0                         s: the object appears then (default: there from the start)
    t_off = 30.0                       s: it vanishes then (default: never); t_on < t_off

    [objects.motion]                   a rigid motion of that object (default: it stands still),
                                       about its reference point, the centre of its bounding box
                                       as given (docs/theory.md §9)
    type = "constant"               *  "constant" | "waypoints"
    velocity = [vx, vy]                constant *: length_unit per second (3-D: [vx, vy, vz])
    angular_velocity_deg = 10.0        constant: deg/s about z (3-D: [wx, wy, wz]), default 0
    times = [0.0, 10.0, 20.0]          waypoints *: seconds, strictly increasing (>= 2)
    translations = [[dx, dy], ...]     waypoints *: displacement from where [[objects]] puts it,
                                       one per time, in length_unit (3-D: [dx, dy, dz])
    angles_deg = [0, 30, 90]           waypoints: turn about z at each time (default 0)
    rotations_deg = [[rx, ry, rz], ...]  waypoints, 3-D objects: rotation vectors (axis times
                                       angle in degrees), instead of angles_deg

    [shells]                           potential shells (default: DEFAULT_THICKNESS = 0.1 m,
                                       the published values, 10 points per link)
    thickness = 10                  *  shell thickness Δh in length_unit, > 0
    values = [-40000, -3000, -25, -5]  v_0 (inside) < v_1 < ... < v_K < 0 (default: published)
    points_per_link = 10               sample points per link, joints included, >= 2

    [path]                          *  the desired EE path r_d(t)
    type = "polyline"               *  "polyline" | "pa10"
    points = [[x, y], ...]             polyline *: corners in length_unit, m coordinates each
    speed = 7.5                        polyline: length_unit per second, > 0 (or duration)
    duration = 50.0                    polyline: seconds for the whole path (instead of speed)
                                       "pa10": the published formula, always in metres, 36 s

    [controller]                       optional hints for controllers, all validated
    rate = 30                          control periods per second, > 0
    single_horizon = 10.0              single preview t̃ in s, > 0
    multiple_horizon = 5.0             multiple preview t̃ in s, > 0
    weights = [0.3, 0.65, 0.05]        multiple preview k_1..k_p, > 0, summing to 1
    window = 15.0                      camera window in s; must cover both horizons
    kv = 1.0                           null-space gain K_v: >= 0, a number or n numbers
    kp = 0.0                           EE feedback gain K_p: >= 0, a number or m numbers
    population = 32                    GA population, integer >= 2
    seed = 0                           integer >= 0

    [camera]                           what the controllers see of the objects (default: all)
    fov_radius = 25                    every object within this distance (length_unit, >= 0) of
                                       the visible path r_d([t, t + horizon])
    fov = "all"                        instead of fov_radius: every object (the published setting)
    horizon = 15.0                     s of path the field of view covers, > 0 (default:
                                       [controller] window when given, else each controller's own
                                       preview horizon)
    memory = false                     keep the standing objects once seen (with fov_radius;
                                       docs/theory.md §9)

Consistency checks after the structure: the robot must exist and be redundant for a position
task; the path must have m coordinates; every sampled path point must lie within the arm's
reach (:func:`avoidman.sim.paths.reach_bounds`) and outside every object present at its time;
the arm's fixed base must lie outside every object at every sampled time.

A scenario whose objects all stand still and are always present has a static
:class:`~avoidman.scene.Scene`; otherwise its scene is a :class:`~avoidman.scene.DynamicScene`
(``scene.at(t)`` is the world at t).

Every problem raises :class:`ScenarioError` naming the file, the key and the problem.
"""

from __future__ import annotations

import difflib
import math
import numbers
import os
import re
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from ._validation import check_extent
from .control.registry import controller_parameters
from .errors import FrameNotFound, InputError, ResourceLimitError, RobotLoadError, ScenarioError
from .kinematics import Robot, load_robot
from .kinematics.tasks import TASK_ROWS
from .optimize.ga import MAX_POPULATION
from .scene import (
    Box,
    ConstantVelocity,
    DynamicScene,
    Mesh,
    MovingObject,
    Polygon,
    PotentialShells,
    Scene,
    Sphere,
    Waypoints,
)
from .scene.link_points import MAX_POINTS_PER_LINK
from .scene.scene import DEFAULT_THICKNESS
from .scene.shells import PUBLISHED_VALUES
from .sim.checks import check_path_speed, simulation_steps
from .sim.fov import PathFieldOfView
from .sim.loop import DEFAULT_RATE_HZ
from .sim.paths import PA10Path, Polyline, first_time, path_reach_violation, path_times
from .sim.paths import Path as EEPath

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

#: The largest scenario file read (bytes).
MAX_SCENARIO_BYTES = 10_000_000

UNITS = {"m": 1.0, "cm": 100.0, "mm": 1000.0}
"""Named length units, as units per metre."""

_TOP = ("scenario", "robot", "objects", "shells", "path", "controller", "camera")
_SCENARIO = ("name", "description", "duration", "length_unit", "index_unit")
_ROBOT = ("name", "lengths", "task", "ee_frame", "tip_frames", "base_yaw_deg", "base_position")
_OBJECT_KEYS = {
    "polygon": ("type", "name", "vertices"),
    "box": ("type", "name", "center", "size", "rotation"),
    "sphere": ("type", "name", "center", "radius"),
    "mesh": ("type", "name", "vertices", "triangles"),
}
_OBJECT_COMMON = ("t_on", "t_off", "motion")
_MOTION_KEYS = {
    "constant": ("type", "velocity", "angular_velocity_deg"),
    "waypoints": ("type", "times", "translations", "angles_deg", "rotations_deg"),
}
_MOTION_REQUIRED = {"constant": ("velocity",), "waypoints": ("times", "translations")}
_CAMERA = ("fov_radius", "fov", "horizon", "memory")
_OBJECT_REQUIRED = {
    "polygon": ("vertices",),
    "box": ("center", "size"),
    "sphere": ("center", "radius"),
    "mesh": ("vertices", "triangles"),
}
_SHELLS = ("thickness", "values", "points_per_link")
_PATH_KEYS = {"polyline": ("type", "points", "speed", "duration"), "pa10": ("type",)}
_CONTROLLER = (
    "rate",
    "single_horizon",
    "multiple_horizon",
    "weights",
    "window",
    "kv",
    "kp",
    "population",
    "seed",
)


@dataclass(frozen=True, eq=False)
class Scenario:
    """A loaded scenario, in SI units.

    Attributes:
        name: The scenario's name.
        description: Its description.
        robot: The loaded robot.
        scene: The working objects and potential shells: a :class:`~avoidman.scene.Scene`, or
            a :class:`~avoidman.scene.DynamicScene` when some object moves, appears or vanishes.
        path: The desired EE path (positions in metres).
        duration: Simulated time in seconds.
        length_unit: Metres per length unit of the file (0.01 for "cm").
        unit_name: The file's unit, ``"m"``, ``"cm"``, ``"mm"`` or ``"<x> m"``.
        index_unit: Metres per length unit of the indices (``index_kwargs``); by default
            ``length_unit``.
        source: The file it was read from.
        controller: The validated ``[controller]`` hints (only the keys the file gives).
        fov: The camera's field of view from ``[camera]`` (``None``: it sees everything).
    """

    name: str
    description: str
    robot: Robot
    scene: Scene | DynamicScene
    path: EEPath
    duration: float
    length_unit: float
    unit_name: str
    source: str
    index_unit: float
    controller: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    fov: PathFieldOfView | None = None

    @property
    def index_kwargs(self) -> dict[str, float]:
        """Keyword arguments for the indices (``amsi``, ``amsip``, maps): the index unit."""
        return {"length_unit": self.index_unit}

    def to_file_units(self, metres: object) -> np.ndarray:
        """Lengths in metres converted to the file's unit."""
        return np.asarray(metres, dtype=float) / self.length_unit

    def __repr__(self) -> str:
        return (
            f"Scenario(name={self.name!r}, robot={self.robot.name!r}, "
            f"objects={[o.name for o in self.scene.objects]}, path={type(self.path).__name__}, "
            f"duration={self.duration:.6g}, unit={self.unit_name!r})"
        )


def _bundled_dir():
    return resources.files("avoidman") / "scenarios"


def available_scenarios() -> dict[str, str]:
    """Bundled scenarios, name → the first sentence of their description."""
    out = {}
    for entry in sorted(_bundled_dir().iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml"):
            data = tomllib.loads(entry.read_text(encoding="utf-8"))
            text = str(data.get("scenario", {}).get("description", "")).strip()
            out[entry.name[: -len(".toml")]] = text.split(". ")[0].rstrip(".")
    return out


def scenario_file(name_or_path: str | os.PathLike) -> str:
    """The file a name or path refers to (bundled names → ``avoidman/scenarios/<name>.toml``).

    Raises:
        ScenarioError: An unknown bundled name (the message lists the bundled scenarios), or a
            path that does not name a file.
    """
    key = os.fspath(name_or_path)
    looks_like_path = (
        isinstance(name_or_path, os.PathLike)
        or key.lower().endswith(".toml")
        or os.sep in key
        or "/" in key
    )
    if looks_like_path:
        path = Path(key).expanduser()
        if not path.is_file():
            problem = "is a directory, not a file" if path.is_dir() else "no such file"
            raise ScenarioError(problem, file=os.fspath(path))
        return os.fspath(path)
    entry = _bundled_dir() / f"{key}.toml"
    if not entry.is_file():
        choices = sorted(available_scenarios())
        hint = _suggest(key, choices)
        raise ScenarioError(
            f"unknown scenario {key!r}{hint}; the bundled scenarios are {', '.join(choices)}, "
            "or give a path to a .toml file"
        )
    return os.fspath(entry)


def load_scenario(name_or_path: str | os.PathLike) -> Scenario:
    """Load a bundled scenario by name, or any scenario file by path (schema: module docstring).

    Args:
        name_or_path: A bundled name (see :func:`available_scenarios`) or a ``.toml`` path.

    Returns:
        The :class:`Scenario`, in SI units.

    Raises:
        ScenarioError: The file is not valid TOML, is malformed (unknown or missing keys, wrong
            types or values) or inconsistent (unknown robot, a path of the wrong dimension or out
            of reach, ...), or cannot be read; the message names the file, the key and the
            problem.
    """
    file = scenario_file(name_or_path)
    try:
        if os.path.getsize(file) > MAX_SCENARIO_BYTES:
            raise ResourceLimitError(
                "scenario file size", os.path.getsize(file), MAX_SCENARIO_BYTES, "bytes"
            )
        text = Path(file).read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"not UTF-8 text ({exc.reason})", file=file) from exc
    except ResourceLimitError as exc:
        raise ScenarioError(str(exc), file=file) from None
    except OSError as exc:
        raise ScenarioError(f"cannot be read ({exc.strerror})", file=file) from None
    try:
        data = tomllib.loads(text)
    except RecursionError:
        raise ScenarioError(
            "invalid TOML: arrays or tables nested too deeply to read", file=file
        ) from None
    except tomllib.TOMLDecodeError as exc:
        match = re.search(r"\(at line (\d+), column (\d+)\)", str(exc))
        line = int(match.group(1)) if match else None
        raise ScenarioError(f"invalid TOML syntax: {exc}", file=file, line=line) from exc
    return _Reader(file).scenario(data)


# ----------------------------------------------------------------------------- reading


def _suggest(word: str, choices) -> str:
    close = difflib.get_close_matches(str(word), list(choices), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _type_name(value: object) -> str:
    names = {bool: "a boolean", int: "an integer", float: "a number", str: "a string"}
    names |= {list: "an array", dict: "a table"}
    return names.get(type(value), type(value).__name__)


class _Reader:
    """Reads one parsed file into a Scenario, raising ScenarioError with file and key."""

    def __init__(self, file: str) -> None:
        self.file = file
        self.unit = 1.0
        self.per_metre: float | None = 1.0
        self.unit_name = "m"

    def error(self, key: str | None, problem: str) -> ScenarioError:
        return ScenarioError(problem, file=self.file, key=key)

    # -- primitives -------------------------------------------------------------------------

    def table(self, value, key: str, allowed, required=()) -> dict:
        if not isinstance(value, dict):
            raise self.error(key, f"must be a table, got {_type_name(value)}: {value!r}")
        prefix = f"{key}." if key else ""
        where = f"[{key}]" if key else "the top level"
        for name in value:
            if name not in allowed:
                raise self.error(
                    prefix + name,
                    f"unknown key {name!r} in {where}{_suggest(name, allowed)}; allowed keys: "
                    f"{', '.join(allowed)}",
                )
        for name in required:
            if name not in value:
                raise self.error(prefix + name, f"missing required key {name!r} in {where}")
        return value

    def string(self, value, key: str) -> str:
        if not isinstance(value, str):
            raise self.error(key, f"must be a string, got {_type_name(value)}: {value!r}")
        return value

    def number(self, value, key: str, *, positive=False, nonnegative=False) -> float:
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise self.error(key, f"must be a number, got {_type_name(value)}: {value!r}")
        number = float(value)
        if not math.isfinite(number):
            raise self.error(key, f"must be finite, got {value!r}")
        if positive and number <= 0.0:
            raise self.error(key, f"must be > 0, got {value!r}")
        if nonnegative and number < 0.0:
            raise self.error(key, f"must be >= 0, got {value!r}")
        return number

    def integer(self, value, key: str, minimum: int, limit: int | None = None) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(key, f"must be an integer, got {_type_name(value)}: {value!r}")
        if value < minimum:
            raise self.error(key, f"must be >= {minimum}, got {value!r}")
        if limit is not None and value > limit:
            raise self.error(key, f"{value!r} is beyond the bound of {limit}")
        return int(value)

    def numbers(self, value, key: str, *, size=None, min_size=1) -> np.ndarray:
        if not isinstance(value, list):
            raise self.error(
                key, f"must be an array of numbers, got {_type_name(value)}: {value!r}"
            )
        out = [self.number(v, f"{key}[{i}]") for i, v in enumerate(value)]
        if size is not None and len(out) != size:
            raise self.error(key, f"must have {size} numbers, got {len(out)}: {value!r}")
        if len(out) < min_size:
            raise self.error(key, f"must have at least {min_size} numbers, got {len(out)}")
        return np.array(out, dtype=float)

    def rows(self, value, key: str, *, width=None, min_rows=1, integer=False) -> np.ndarray:
        """An array of equal-length arrays of numbers (points, triangles, a matrix)."""
        what = "integers" if integer else "numbers"
        if not isinstance(value, list):
            raise self.error(
                key, f"must be an array of arrays of {what}, got {_type_name(value)}: {value!r}"
            )
        if len(value) < min_rows:
            raise self.error(key, f"must have at least {min_rows} entries, got {len(value)}")
        out = []
        for i, row in enumerate(value):
            k = f"{key}[{i}]"
            if not isinstance(row, list):
                raise self.error(k, f"must be an array of {what}, got {_type_name(row)}: {row!r}")
            if integer:
                out.append([self.integer(v, f"{k}[{j}]", 0) for j, v in enumerate(row)])
            else:
                out.append([self.number(v, f"{k}[{j}]") for j, v in enumerate(row)])
            expected = width if width is not None else len(out[0])
            if len(row) != expected:
                raise self.error(
                    k, f"must have {expected} coordinates like the others, got {len(row)}: {row!r}"
                )
        return np.array(out, dtype=np.int64 if integer else float)

    def length(self, value) -> np.ndarray | float:
        """File units to metres (divide by units per metre for named units: exact rounding)."""
        if self.per_metre is not None:
            return value / self.per_metre
        return value * self.unit

    # -- sections ---------------------------------------------------------------------------

    def scenario(self, data: dict) -> Scenario:
        self.table(data, "", _TOP, required=("scenario", "robot", "objects", "path"))
        head = self.table(data["scenario"], "scenario", _SCENARIO, required=("name",))
        name = self.string(head["name"], "scenario.name")
        description = " ".join(
            self.string(head.get("description", ""), "scenario.description").split()
        )
        self.unit, self.per_metre, self.unit_name = self.units(
            head.get("length_unit", "m"), "scenario.length_unit"
        )
        index_unit = self.unit
        if "index_unit" in head:
            index_unit = self.units(head["index_unit"], "scenario.index_unit")[0]
        robot = self.robot(data["robot"])
        shells, per_link = self.shells(data.get("shells"))
        objects = self.objects(data["objects"], robot)
        try:
            if any(o.moving for o in objects):
                scene = DynamicScene(objects, shells, per_link)
            else:
                scene = Scene([o.shape for o in objects], shells, per_link)
        except (TypeError, ValueError) as exc:
            raise self.error("objects", str(exc)) from exc
        path = self.path(data["path"], robot)
        if "duration" in head:
            duration = self.number(head["duration"], "scenario.duration", positive=True)
        else:
            duration = path.duration
        controller = self.controller(data.get("controller", {}), robot)
        try:
            simulation_steps(duration, 1.0 / controller.get("rate", DEFAULT_RATE_HZ))
        except ResourceLimitError as exc:
            key = "controller.rate" if "rate" in controller else "scenario.duration"
            raise self.error(key, exc.problem) from None
        fov = self.camera(data.get("camera"), controller)
        self.consistency(robot, objects, path, duration)
        return Scenario(
            name=name,
            description=description,
            robot=robot,
            scene=scene,
            path=path,
            duration=duration,
            length_unit=self.unit,
            unit_name=self.unit_name,
            source=self.file,
            index_unit=index_unit,
            controller=MappingProxyType(controller),
            fov=fov,
        )

    def units(self, value, key: str) -> tuple[float, float | None, str]:
        """(metres per unit, units per metre for a named unit or None, the unit's name)."""
        if isinstance(value, str):
            if value not in UNITS:
                raise self.error(
                    key,
                    f"unknown unit {value!r}{_suggest(value, UNITS)}; use "
                    f"{', '.join(map(repr, UNITS))} or a number of metres per unit",
                )
            return 1.0 / UNITS[value], UNITS[value], value
        unit = self.number(value, key, positive=True)
        return unit, None, f"{unit:g} m"

    def robot(self, value) -> Robot:
        section = self.table(value, "robot", _ROBOT, required=("name",))
        name = self.string(section["name"], "robot.name")
        kwargs: dict[str, Any] = {}
        if "lengths" in section:
            if name != "planar":
                raise self.error(
                    "robot.lengths", f'lengths are only for name = "planar", not for {name!r}'
                )
            lengths = self.numbers(section["lengths"], "robot.lengths", min_size=2)
            if np.any(lengths <= 0.0):
                raise self.error("robot.lengths", f"must all be > 0, got {section['lengths']!r}")
            kwargs["lengths"] = [float(x) for x in self.length(lengths)]
        elif name == "planar":
            raise self.error(
                "robot.lengths", "missing required key 'lengths' in [robot] for name = \"planar\""
            )
        if "task" in section:
            task = self.string(section["task"], "robot.task")
            positions = [t for t, rows in TASK_ROWS.items() if max(rows) <= 2]
            if task not in TASK_ROWS:
                raise self.error(
                    "robot.task",
                    f"unknown task {task!r}{_suggest(task, TASK_ROWS)}; choose "
                    f"{' or '.join(positions)}",
                )
            if task not in positions:
                raise self.error(
                    "robot.task",
                    f"task {task!r} has orientation rows, but a scenario path gives positions "
                    f"only; choose {' or '.join(positions)}",
                )
            kwargs["task"] = task
        if "ee_frame" in section:
            kwargs["ee_frame"] = self.string(section["ee_frame"], "robot.ee_frame")
        if "tip_frames" in section:
            frames = section["tip_frames"]
            if not isinstance(frames, list):
                raise self.error("robot.tip_frames", f"must be an array of strings, got {frames!r}")
            kwargs["tip_frames"] = [
                self.string(f, f"robot.tip_frames[{i}]") for i, f in enumerate(frames)
            ]
        if "base_yaw_deg" in section:
            kwargs["base_yaw_deg"] = self.number(section["base_yaw_deg"], "robot.base_yaw_deg")
        if "base_position" in section:
            point = self.numbers(section["base_position"], "robot.base_position", min_size=3)
            if point.size != 3:
                raise self.error(
                    "robot.base_position", f"must be 3 numbers (x, y, z), got {point.tolist()}"
                )
            kwargs["base_position"] = [float(x) for x in self.length(point)]
        target: str = name
        if name.lower().endswith(".urdf"):
            target = os.fspath((Path(self.file).parent / Path(name).expanduser()).resolve())
        try:
            robot = load_robot(target, **kwargs)
        except FrameNotFound as exc:
            key = "robot.ee_frame" if exc.name == kwargs.get("ee_frame") else "robot.tip_frames"
            raise self.error(key, str(exc)) from exc
        except InputError as exc:
            field = (exc.name or "").split(" ")[0]  # "lengths (joint count)" is about lengths
            key = f"robot.{field}" if field in ("task", "lengths", "tip_frames") else None
            raise self.error(key or "robot.name", str(exc)) from exc
        except RobotLoadError as exc:
            raise self.error("robot.name", str(exc)) from exc
        if any(r > 2 for r in robot.task_rows):
            raise self.error(
                "robot.task",
                f"robot {name!r} has task {robot.task!r} with orientation rows; a scenario path "
                'gives positions only: set task = "xy" or "xyz"',
            )
        try:
            robot.require_redundant()
        except InputError as exc:
            raise self.error("robot.name", str(exc)) from exc
        return robot

    def shells(self, value) -> tuple[PotentialShells, int]:
        if value is None:
            return PotentialShells(DEFAULT_THICKNESS), 10
        section = self.table(value, "shells", _SHELLS, required=("thickness",))
        thickness = self.number(section["thickness"], "shells.thickness", positive=True)
        values = PUBLISHED_VALUES
        if "values" in section:
            values = tuple(self.numbers(section["values"], "shells.values").tolist())
        per_link = 10
        if "points_per_link" in section:
            per_link = self.integer(
                section["points_per_link"], "shells.points_per_link", 2, MAX_POINTS_PER_LINK
            )
        try:
            shells = PotentialShells(float(self.length(thickness)), values)
        except ValueError as exc:
            raise self.error(
                "shells.values", f"{exc} (v_0 is the layer inside the object)"
            ) from exc
        return shells, per_link

    def objects(self, value, robot: Robot) -> list:
        if isinstance(value, dict):
            raise self.error(
                "objects", "must be an array of tables: write [[objects]], not [objects]"
            )
        if not isinstance(value, list) or not value:
            raise self.error(
                "objects", f"must be one or more [[objects]] tables, got {_type_name(value)}"
            )
        return [self.object(entry, f"objects[{i}]", i, robot) for i, entry in enumerate(value)]

    def object(self, value, key: str, index: int, robot: Robot) -> MovingObject:
        shape = self.shape(value, key, index, robot)
        t_on = t_off = None
        if "t_on" in value:
            t_on = self.number(value["t_on"], f"{key}.t_on")
        if "t_off" in value:
            t_off = self.number(value["t_off"], f"{key}.t_off")
        if t_on is not None and t_off is not None and t_on >= t_off:
            raise self.error(
                f"{key}.t_on",
                f"object {shape.name!r} must appear before it vanishes, got t_on = {t_on:g} s >= "
                f"t_off = {t_off:g} s",
            )
        motion = None
        if "motion" in value:
            motion = self.motion(value["motion"], f"{key}.motion", shape)
        try:
            return MovingObject(shape, motion, t_on, t_off)
        except InputError as exc:
            raise self.error(f"{key}.motion", exc.problem) from exc

    def motion(self, value, key: str, shape):
        if not isinstance(value, dict):
            raise self.error(key, f"must be a table [{key}], got {_type_name(value)}: {value!r}")
        if "type" not in value:
            raise self.error(f"{key}.type", f"missing required key 'type' in [{key}]")
        kind = self.string(value["type"], f"{key}.type")
        if kind not in _MOTION_KEYS:
            raise self.error(
                f"{key}.type",
                f"unknown motion type {kind!r}{_suggest(kind, _MOTION_KEYS)}; choose one of "
                f"{', '.join(_MOTION_KEYS)}",
            )
        self.table(value, key, _MOTION_KEYS[kind], _MOTION_REQUIRED[kind])
        planar = isinstance(shape, Polygon)
        dims = 2 if planar else 3
        if kind == "constant":
            velocity = self.numbers(value["velocity"], f"{key}.velocity", size=dims)
            spin = value.get("angular_velocity_deg", 0.0)
            if planar or not isinstance(spin, list):
                if isinstance(spin, list):
                    raise self.error(
                        f"{key}.angular_velocity_deg",
                        f"a planar object turns about z: give one number (deg/s), got {spin!r}",
                    )
                w = self.number(spin, f"{key}.angular_velocity_deg")
                angular = np.array([0.0, 0.0, math.radians(w)])
            else:
                angular = np.radians(self.numbers(spin, f"{key}.angular_velocity_deg", size=3))
            speed = self.length(velocity)
            try:
                check_extent(speed, "velocity")  # beyond it, positions overflow within seconds
            except InputError as exc:
                raise self.error(f"{key}.velocity", f"{exc.problem} per second") from None
            return ConstantVelocity(speed, angular)
        times = self.numbers(value["times"], f"{key}.times", min_size=2)
        steps = np.diff(times)
        if np.any(steps <= 0.0):
            j = int(np.flatnonzero(steps <= 0.0)[0])
            raise self.error(
                f"{key}.times",
                f"must be strictly increasing, got times[{j}] = {times[j]:g} s and "
                f"times[{j + 1}] = {times[j + 1]:g} s",
            )
        translations = self.rows(
            value["translations"], f"{key}.translations", width=dims, min_rows=1
        )
        if len(translations) != len(times):
            raise self.error(
                f"{key}.translations",
                f"must have one displacement per time ({len(times)}), got {len(translations)}",
            )
        rotations = None
        if "angles_deg" in value and "rotations_deg" in value:
            raise self.error(f"{key}.rotations_deg", "give angles_deg or rotations_deg, not both")
        if "angles_deg" in value:
            angles = self.numbers(value["angles_deg"], f"{key}.angles_deg", size=len(times))
            rotations = np.radians(angles)
        elif "rotations_deg" in value:
            if planar:
                raise self.error(
                    f"{key}.rotations_deg",
                    "a planar object turns about z only: use angles_deg",
                )
            vectors = self.rows(value["rotations_deg"], f"{key}.rotations_deg", width=3)
            if len(vectors) != len(times):
                raise self.error(
                    f"{key}.rotations_deg",
                    f"must have one rotation per time ({len(times)}), got {len(vectors)}",
                )
            rotations = np.radians(vectors)
        try:
            check_extent(self.length(translations), "translations")
        except InputError as exc:
            raise self.error(f"{key}.translations", exc.problem) from None
        try:
            return Waypoints(times, self.length(translations), rotations)
        except InputError as exc:  # pragma: no cover - the parts are validated above
            raise self.error(f"{key}.{exc.name}", exc.problem) from exc

    def camera(self, value, controller: dict) -> PathFieldOfView | None:
        if value is None:
            return None
        section = self.table(value, "camera", _CAMERA)
        if ("fov_radius" in section) == ("fov" in section):
            raise self.error(
                "camera.fov_radius",
                "[camera] needs exactly one of 'fov_radius' (length_unit) and fov = \"all\", got "
                + ("both" if "fov_radius" in section else "neither"),
            )
        if "fov" in section:
            fov = self.string(section["fov"], "camera.fov")
            if fov != "all":
                raise self.error(
                    "camera.fov",
                    f'must be "all" (the camera sees every object), got {fov!r}; for a '
                    "restricted view set fov_radius instead",
                )
            for key in ("horizon", "memory"):
                if key in section:
                    raise self.error(f"camera.{key}", f'a {key} needs fov_radius, not fov = "all"')
            return None
        radius = self.number(section["fov_radius"], "camera.fov_radius", nonnegative=True)
        horizon = controller.get("window")
        if "horizon" in section:
            horizon = self.number(section["horizon"], "camera.horizon", positive=True)
        memory = section.get("memory", False)
        if not isinstance(memory, bool):
            raise self.error(
                "camera.memory", f"must be true or false, got {_type_name(memory)}: {memory!r}"
            )
        return PathFieldOfView(float(self.length(radius)), horizon, memory=memory)

    def shape(self, value, key: str, index: int, robot: Robot):
        if not isinstance(value, dict):
            raise self.error(key, f"must be a table, got {_type_name(value)}: {value!r}")
        if "type" not in value:
            raise self.error(f"{key}.type", f"missing required key 'type' in [{key}]")
        kind = self.string(value["type"], f"{key}.type")
        if kind not in _OBJECT_KEYS:
            raise self.error(
                f"{key}.type",
                f"unknown object type {kind!r}{_suggest(kind, _OBJECT_KEYS)}; choose one of "
                f"{', '.join(_OBJECT_KEYS)}",
            )
        self.table(value, key, _OBJECT_KEYS[kind] + _OBJECT_COMMON, _OBJECT_REQUIRED[kind])
        name = self.string(value.get("name", f"{kind}_{index}"), f"{key}.name")
        if kind == "polygon":
            if robot.task != "xy":
                raise self.error(
                    f"{key}.type",
                    f"a polygon is a planar object for a planar 'xy' robot; robot "
                    f"{robot.name!r} has task {robot.task!r}: use a box, sphere or mesh",
                )
            vertices = self.rows(value["vertices"], f"{key}.vertices", width=2, min_rows=3)
            try:
                return Polygon(self.length(vertices), name=name)
            except ValueError as exc:
                raise self.error(f"{key}.vertices", f"{exc} (coordinates in metres)") from exc
        if kind == "box":
            center = self.length(self.numbers(value["center"], f"{key}.center", size=3))
            size = self.numbers(value["size"], f"{key}.size", size=3)
            if np.any(size <= 0.0):
                raise self.error(f"{key}.size", f"must all be > 0, got {value['size']!r}")
            rotation = None
            if "rotation" in value:
                rotation = self.rows(value["rotation"], f"{key}.rotation", width=3, min_rows=3)
                if rotation.shape != (3, 3):
                    raise self.error(f"{key}.rotation", f"must be 3 x 3, got {rotation.shape}")
            try:
                return Box(center, self.length(size), rotation, name=name)
            except InputError as exc:
                field = exc.name if exc.name in ("center", "size") else "rotation"
                raise self.error(f"{key}.{field}", str(exc)) from exc
        if kind == "sphere":
            center = self.length(self.numbers(value["center"], f"{key}.center", size=3))
            radius = self.number(value["radius"], f"{key}.radius", positive=True)
            try:
                return Sphere(center, float(self.length(radius)), name=name)
            except InputError as exc:
                field = exc.name if exc.name in ("center", "radius") else "radius"
                raise self.error(f"{key}.{field}", str(exc)) from exc
        vertices = self.rows(value["vertices"], f"{key}.vertices", width=3, min_rows=4)
        triangles = self.rows(
            value["triangles"], f"{key}.triangles", width=3, min_rows=4, integer=True
        )
        try:
            return Mesh(self.length(vertices), triangles, name=name)
        except ValueError as exc:
            which = "vertices" if getattr(exc, "name", None) == "vertices" else "triangles"
            raise self.error(f"{key}.{which}", str(exc)) from exc

    def path(self, value, robot: Robot) -> EEPath:
        if not isinstance(value, dict):
            raise self.error("path", f"must be a table, got {_type_name(value)}: {value!r}")
        if "type" not in value:
            raise self.error("path.type", "missing required key 'type' in [path]")
        kind = self.string(value["type"], "path.type")
        if kind not in _PATH_KEYS:
            raise self.error(
                "path.type",
                f"unknown path type {kind!r}{_suggest(kind, _PATH_KEYS)}; choose one of "
                f"{', '.join(_PATH_KEYS)}",
            )
        self.table(value, "path", _PATH_KEYS[kind])
        if kind == "pa10":
            if robot.m != 3:
                raise self.error(
                    "path.type",
                    f"the 'pa10' path has 3 coordinates (x, y, z) but robot {robot.name!r} has "
                    f"task {robot.task!r} with m = {robot.m}",
                )
            return PA10Path()
        if "points" not in value:
            raise self.error("path.points", "missing required key 'points' in [path]")
        points = self.rows(value["points"], "path.points", min_rows=2)
        if points.shape[1] != robot.m:
            raise self.error(
                "path.points",
                f"points have {points.shape[1]} coordinates but robot {robot.name!r} has task "
                f"{robot.task!r} with m = {robot.m}: give {robot.m} coordinates per point",
            )
        if ("speed" in value) == ("duration" in value):
            raise self.error(
                "path.speed",
                "a polyline needs exactly one of 'speed' (length_unit per second) and "
                f"'duration' (seconds), got {'both' if 'speed' in value else 'neither'}",
            )
        points = self.length(points)
        steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
        if np.any(steps == 0.0):
            j = int(np.flatnonzero(steps == 0.0)[0])
            raise self.error(
                f"path.points[{j + 1}]",
                f"repeats point {j} {value['points'][j]!r}: a polyline has no zero-length segment",
            )
        if "speed" in value:
            speed = float(self.length(self.number(value["speed"], "path.speed", positive=True)))
        else:
            duration = self.number(value["duration"], "path.duration", positive=True)
            speed = float(np.sum(steps)) / duration
        try:
            return Polyline(points, speed)
        except InputError as exc:
            key = "path.points" if exc.name in ("points", "path points") else "path.speed"
            raise self.error(key, exc.problem) from None

    def controller(self, value, robot: Robot) -> dict[str, Any]:
        section = self.table(value, "controller", _CONTROLLER)
        out: dict[str, Any] = {}
        for name in ("rate", "single_horizon", "multiple_horizon", "window"):
            if name in section:
                out[name] = self.number(section[name], f"controller.{name}", positive=True)
        if "weights" in section:
            weights = self.numbers(section["weights"], "controller.weights")
            if np.any(weights <= 0.0):
                raise self.error(
                    "controller.weights", f"must all be > 0, got {section['weights']!r}"
                )
            if abs(float(np.sum(weights)) - 1.0) > 1e-9:
                raise self.error(
                    "controller.weights",
                    f"must sum to 1, got {section['weights']!r} (sum {float(np.sum(weights)):.6g})",
                )
            out["weights"] = tuple(weights.tolist())
        for name, size in (("kv", robot.n), ("kp", robot.m)):
            if name in section:
                raw = section[name]
                key = f"controller.{name}"
                if isinstance(raw, list):
                    gains = self.numbers(raw, key, size=size)
                    if np.any(gains < 0.0):
                        raise self.error(key, f"must all be >= 0, got {raw!r}")
                    out[name] = tuple(gains.tolist())
                else:
                    out[name] = self.number(raw, key, nonnegative=True)
        if "population" in section:
            out["population"] = self.integer(
                section["population"], "controller.population", 2, MAX_POPULATION
            )
        if "seed" in section:
            out["seed"] = self.integer(section["seed"], "controller.seed", 0)
        if "window" in out:
            window = out["window"]
            if out.get("single_horizon", 0.0) > window:
                raise self.error(
                    "controller.single_horizon",
                    f"the preview t* = t + {out['single_horizon']:g} s lies beyond the camera "
                    f"window of {window:g} s",
                )
            weights = out.get("weights", controller_parameters("multiple")["weights"])
            reach = out.get("multiple_horizon", 0.0) * len(weights)
            if reach > window:
                raise self.error(
                    "controller.multiple_horizon",
                    f"the furthest preview t + p t̃ = t + {reach:g} s lies beyond the camera "
                    f"window of {window:g} s",
                )
        return out

    # -- cross checks -----------------------------------------------------------------------

    def fmt(self, metres: np.ndarray) -> str:
        scaled = np.asarray(metres) / self.unit
        return "(" + ", ".join(f"{x:.6g}" for x in scaled) + f") {self.unit_name}"

    def consistency(self, robot: Robot, objects, path: EEPath, duration: float) -> None:
        violation = path_reach_violation(robot, path, duration)
        if violation is not None:
            raise self.error("path", violation.describe(self.unit, self.unit_name))
        try:
            check_path_speed(robot, path, duration)
        except InputError as exc:
            key = "path.type" if isinstance(path, PA10Path) else "path.speed"
            raise self.error(key, exc.problem) from None
        times = path_times(path, duration)
        # The points of the arm that no joint moves (the base) must be outside every object.
        q = np.vstack([np.zeros(robot.n), robot.random_configurations(8, 0)])
        tips = robot.tip_positions(q)
        fixed = np.all(np.ptp(tips, axis=0) <= 1e-9, axis=-1)
        still = tips[0, : int(np.argmin(fixed)) if not np.all(fixed) else len(fixed)]
        for entry in objects:
            # The EE itself must stay outside every object (in a shell at worst).
            def inside(t: np.ndarray, entry=entry) -> np.ndarray:
                points = self.embed(robot, path.position(t))
                if not entry.moving:
                    return entry.shape.signed_distance(points) <= 0.0
                return np.array(
                    [self.contains(entry, tk, p[None])[0] for tk, p in zip(t, points, strict=True)]
                )

            t = first_time(inside, times)
            if t is not None:
                raise self.error(
                    "path",
                    f"the path enters object {entry.name!r} at t = {t:.6g} s, point "
                    f"{self.fmt(path.position(t))}: the EE itself would collide",
                )
            for tk in times if entry.moving else times[:1]:
                hit = self.contains(entry, float(tk), still)
                if np.any(hit):
                    i = int(np.flatnonzero(hit)[0])
                    what = "base point" if i == 0 else f"tip of link {i} (fixed)"
                    when = f" at t = {tk:.6g} s" if entry.moving else ""
                    raise self.error(
                        "objects",
                        f"object {entry.name!r} contains the arm's {what} {self.fmt(still[i])}"
                        f"{when}: every shape would collide",
                    )

    def contains(self, entry: MovingObject, t: float, points: np.ndarray) -> np.ndarray:
        """Whether the object, as it is at time t, holds the points (none when it is absent)."""
        try:
            shape = entry.shape_at(t)
        except InputError as exc:  # pragma: no cover - file motions are validated
            raise self.error("objects", exc.problem) from exc
        if shape is None:
            return np.zeros(len(points), dtype=bool)
        return shape.signed_distance(points) <= 0.0

    @staticmethod
    def embed(robot: Robot, points: np.ndarray) -> np.ndarray:
        """Task-space path points as 3-D points (a planar task gets the arm plane's height)."""
        out = np.tile(robot.ee_position(np.zeros(robot.n)), (len(points), 1))
        out[:, list(robot.task_rows)] = points
        return out
