"""Sweep specs: which instances, which controllers with which parameters, read from TOML.

A spec is a TOML file (bundled ones in ``avoidman/studies/specs/<name>.toml`` load by name).
Every table rejects keys it does not list (``*`` = required)::

    [sweep]
    name = "static_study"              a label (default: the file's stem)
    description = "..."

    [instances]                     *  the instances: a registered study family
    family = "recess"               *  avoidman.studies.family_names(); "scenario" runs
                                       bundled scenarios or files (option scenario = "NAME")
    seeds = [0]                     *  instance seeds s (non-negative integers)
    n = 100                            instances i = 0 .. n-1 of every seed, or
    indices = [0, 3, 7]                an explicit list (one of n / indices)
    options = { fov_radius = 0.3 }     the family's options (its OPTIONS), fixed
    grid = { fov_radius = [0.2, 0.4] } family options swept (every combination)

    [runs]
    duration = 10.0                    cap every run at this many seconds (default: whole path)

    [[controllers]]                 *  one table per controller setting, at least one
    name = "multiple"               *  a registered controller (avoidman.control)
    params = { horizon = 5.0 }         fixed constructor parameters
    grid = { kv = [0.3, 0.5, 0.7] }    swept parameters: every combination of the lists
    draws = { n = 8, seed = 1, ranges = { kv = [0.2, 0.8] } }
                                       random settings: n uniform draws in the ranges from
                                       default_rng(seed) (beside the grid's combinations)

The tasks are every (family options, seed, index) instance, drawn once, times every
(controller, parameters) setting (:mod:`avoidman.sweep.tasks`). Parameter names are checked
against the controller's constructors and option names against the family, and lists must not
be empty: a bad spec raises :class:`~avoidman.errors.ScenarioError` naming the file and key.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import AvoidmanError, ScenarioError

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

#: The most tasks (draws and runs) a spec may expand into.
MAX_TASKS = 1_000_000
#: The most settings one grid or one list of draws may give (each is checked on reading).
MAX_SETTINGS = 10_000
#: Where the bundled specs live.
SPECS_DIR = Path(__file__).resolve().parents[1] / "studies" / "specs"


@dataclass(frozen=True)
class ControllerSetting:
    """One controller with one set of constructor parameters (JSON-able values)."""

    name: str
    params: dict = field(default_factory=dict)


@dataclass(frozen=True)
class SweepSpec:
    """A parsed spec (module docstring).

    Attributes:
        name, description, source: label, text and the file read.
        family: the study family's name. seeds, indices: the instances of every seed.
        family_settings: every combination of the family's options (fixed and swept).
        settings: every (controller, parameters) setting, in the file's order.
        swept: the swept names, ``"option.<name>"`` (family) and ``"param.<name>"`` (controller).
        duration: the runs' duration cap (s) or ``None``.
    """

    name: str
    description: str
    source: str
    family: str
    seeds: tuple[int, ...]
    indices: tuple[int, ...]
    family_settings: tuple[dict, ...]
    settings: tuple[ControllerSetting, ...]
    swept: tuple[str, ...] = ()
    duration: float | None = None

    def normalized(self) -> dict:
        """What defines the spec's table (every field but the label, text and file)."""
        return {
            "family": self.family,
            "seeds": list(self.seeds),
            "indices": list(self.indices),
            "family_settings": [dict(s) for s in self.family_settings],
            "settings": [{"name": s.name, "params": dict(s.params)} for s in self.settings],
            "duration": self.duration,
        }

    @property
    def digest(self) -> str:
        """SHA-256 of :meth:`normalized` (canonical JSON): two specs with the same digest make
        the same table."""
        text = json.dumps(self.normalized(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()


def available_specs() -> list[str]:
    """The bundled spec names."""
    return sorted(p.stem for p in SPECS_DIR.glob("*.toml"))


def spec_file(name_or_path: str | os.PathLike) -> Path:
    """The file of a bundled spec name or of a path.

    Raises:
        ScenarioError: neither a bundled name nor an existing file.
    """
    path = Path(name_or_path)
    if path.suffix != ".toml" and (SPECS_DIR / f"{path}.toml").is_file():
        return SPECS_DIR / f"{path}.toml"
    if path.is_file():
        return path
    raise ScenarioError(
        f"no such spec file or bundled spec; bundled: {', '.join(available_specs())}",
        file=str(name_or_path),
    )


def load_spec(name_or_path: str | os.PathLike) -> SweepSpec:
    """Read and check a spec (schema: module docstring).

    Raises:
        ScenarioError: unreadable, invalid TOML, unknown or missing keys, empty lists, unknown
            family, controller, option or parameter (file and key in the message).
    """
    file = spec_file(name_or_path)
    try:
        data = tomllib.loads(file.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as error:
        raise ScenarioError(f"cannot read the spec: {error}", file=str(file)) from error
    return _Reader(str(file)).spec(data, file.stem)


class _Reader:
    def __init__(self, file: str) -> None:
        self.file = file

    def error(self, key: str | None, problem: str) -> ScenarioError:
        return ScenarioError(problem, file=self.file, key=key)

    def table(self, value, key: str, allowed, required=()) -> dict:
        if not isinstance(value, dict):
            raise self.error(key, f"must be a table, got {value!r}")
        for name in value:
            if name not in allowed:
                raise self.error(
                    f"{key}.{name}" if key else name,
                    f"unknown key; {key or 'the top level'} takes {', '.join(allowed)}",
                )
        for name in required:
            if name not in value:
                raise self.error(f"{key}.{name}" if key else name, "missing")
        return value

    def integers(self, value, key: str) -> tuple[int, ...]:
        if not isinstance(value, list) or not value:
            raise self.error(key, f"must be a non-empty array of integers, got {value!r}")
        for item in value:
            if isinstance(item, bool) or not isinstance(item, int) or item < 0:
                raise self.error(key, f"must hold integers >= 0, got {item!r}")
        if len(set(value)) != len(value):
            raise self.error(key, f"holds a value twice: {value!r}")
        return tuple(value)

    def grid(self, value, key: str) -> list[dict]:
        """Every combination of a table of non-empty lists (``[{}]`` for an empty table)."""
        value = self.table(value, key, list(value) if isinstance(value, dict) else ())
        names = list(value)
        for name in names:
            if not isinstance(value[name], list) or not value[name]:
                raise self.error(f"{key}.{name}", f"must be a non-empty array, got {value[name]!r}")
        if math.prod(len(v) for v in value.values()) > MAX_SETTINGS:
            raise self.error(key, f"has more than {MAX_SETTINGS} combinations")
        return [
            dict(zip(names, combo, strict=True)) for combo in itertools.product(*value.values())
        ]

    def draws(self, value, key: str) -> list[dict]:
        value = self.table(value, key, ("n", "seed", "ranges"), ("n", "seed", "ranges"))
        n, seed = value["n"], value["seed"]
        for name, number in (("n", n), ("seed", seed)):
            if isinstance(number, bool) or not isinstance(number, int) or number < (name == "n"):
                raise self.error(f"{key}.{name}", f"must be an integer >= {int(name == 'n')}")
        if n > MAX_SETTINGS:
            raise self.error(f"{key}.n", f"must be at most {MAX_SETTINGS}")
        ranges = self.table(value["ranges"], f"{key}.ranges", list(value["ranges"]))
        if not ranges:
            raise self.error(f"{key}.ranges", "must name at least one parameter")
        for name, bounds in ranges.items():
            ok = isinstance(bounds, list) and len(bounds) == 2
            ok = ok and all(isinstance(b, (int, float)) and not isinstance(b, bool) for b in bounds)
            if not ok or not bounds[0] <= bounds[1]:
                raise self.error(f"{key}.ranges.{name}", f"must be [low, high], got {bounds!r}")
        rng = np.random.default_rng(seed)
        return [
            {name: float(rng.uniform(low, high)) for name, (low, high) in ranges.items()}
            for _ in range(n)
        ]

    def instances(self, value) -> tuple:
        from ..studies import family_class, make_family

        key = "instances"
        allowed = ("family", "seeds", "n", "indices", "options", "grid")
        value = self.table(value, key, allowed, ("family", "seeds"))
        try:
            family = family_class(value["family"]).name
        except AvoidmanError as error:
            raise self.error(f"{key}.family", str(error)) from None
        seeds = self.integers(value["seeds"], f"{key}.seeds")
        if ("n" in value) == ("indices" in value):
            raise self.error(key, "give one of n (instances 0 .. n-1) and indices")
        if "n" in value:
            n = value["n"]
            if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_TASKS:
                raise self.error(f"{key}.n", f"must be an integer in 1..{MAX_TASKS}, got {n!r}")
            indices = tuple(range(n))
        else:
            indices = self.integers(value["indices"], f"{key}.indices")
        options = self.table(
            value.get("options", {}), f"{key}.options", family_class(family).OPTIONS
        )
        grid = self.grid(value.get("grid", {}), f"{key}.grid")
        settings = []
        for combo in grid:
            for name in combo:
                if name in options:
                    raise self.error(f"{key}.grid.{name}", "is also a fixed option")
            merged = {**options, **combo}
            try:
                make_family(family, **merged)
            except AvoidmanError as error:
                where = getattr(error, "name", None)
                raise self.error(
                    f"{key}.{'grid' if where in combo else 'options'}.{where}", str(error)
                ) from None
            settings.append(merged)
        swept = [f"option.{name}" for name in (value.get("grid") or {})]
        return family, seeds, indices, tuple(settings), swept

    def controllers(self, value) -> tuple[list[ControllerSetting], list[str]]:
        from ..studies.base import make_controller

        if not isinstance(value, list) or not value:
            raise self.error("controllers", "give at least one [[controllers]] table")
        settings, swept = [], []
        for number, entry in enumerate(value):
            key = f"controllers[{number}]"
            entry = self.table(entry, key, ("name", "params", "grid", "draws"), ("name",))
            name = entry["name"]
            params = self.table(
                entry.get("params", {}), f"{key}.params", list(entry.get("params", {}))
            )
            combos = self.grid(entry["grid"], f"{key}.grid") if "grid" in entry else []
            if "draws" in entry:
                combos += self.draws(entry["draws"], f"{key}.draws")
            for combo in combos or [{}]:
                for param in combo:
                    if param in params:
                        raise self.error(f"{key}.grid.{param}", "is also a fixed parameter")
                merged = {**params, **combo}
                try:
                    make_controller(name, None, merged)
                except AvoidmanError as error:
                    where = getattr(error, "name", None)
                    part = "name"
                    if where in merged:
                        part = f"{'params' if where in params else 'grid'}.{where}"
                    raise self.error(f"{key}.{part}", str(error)) from None
                settings.append(ControllerSetting(name, merged))
            for param in list(entry.get("grid", {})) + list(
                entry.get("draws", {}).get("ranges", {})
            ):
                if f"param.{param}" not in swept:
                    swept.append(f"param.{param}")
        return settings, swept

    def spec(self, data: dict, stem: str) -> SweepSpec:
        self.table(
            data, "", ("sweep", "instances", "runs", "controllers"), ("instances", "controllers")
        )
        head = self.table(data.get("sweep", {}), "sweep", ("name", "description"))
        runs = self.table(data.get("runs", {}), "runs", ("duration",))
        duration = runs.get("duration")
        if duration is not None and (
            isinstance(duration, bool) or not isinstance(duration, (int, float)) or not duration > 0
        ):
            raise self.error("runs.duration", f"must be a number of seconds > 0, got {duration!r}")
        family, seeds, indices, family_settings, swept = self.instances(data["instances"])
        settings, params_swept = self.controllers(data["controllers"])
        count = len(family_settings) * len(seeds) * len(indices) * (1 + len(settings))
        if count > MAX_TASKS:
            raise self.error(None, f"{count} tasks, more than the bound of {MAX_TASKS}")
        keys = [json.dumps([s.name, s.params], sort_keys=True) for s in settings]
        if len(set(keys)) != len(keys):
            twice = next(k for k in keys if keys.count(k) > 1)
            raise self.error("controllers", f"the same setting twice: {twice}")
        return SweepSpec(
            name=str(head.get("name", stem)),
            description=str(head.get("description", "")),
            source=self.file,
            family=family,
            seeds=seeds,
            indices=indices,
            family_settings=family_settings,
            settings=tuple(settings),
            swept=tuple(swept + params_swept),
            duration=None if duration is None else float(duration),
        )
