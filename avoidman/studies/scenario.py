"""A scenario as a family: a bundled scenario or a scenario file in a sweep, beside the drawn ones.

Option ``scenario`` names it (a bundled name such as ``planar_steps``, or a ``.toml`` path,
which every worker must see at the same path). Nothing is drawn: instance ``index`` of seed
``seed`` is the scenario itself, run with the seed ``seed * 100000 + index``, so the indices
of one seed are replicates of the controllers' random choices (GA) and seed 0, index 0 is
``avoidman simulate SCENARIO --seed 0``. The run uses the scenario's ``[controller]`` hints
(rate, K_p, horizons, ...), its camera and duration. The start shape is the one ``simulate``
chooses (the 1-step GA, 300 generations at the path's start, seeded like the run) on the world
at t = 0, the same for every controller; an instance is skipped when no shape reaches the
path's start. A scenario seen through a field of view gets its start shape from the whole world
here, where ``simulate`` would use what the camera sees (docs/theory.md §6).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from ..errors import InputError, ScenarioError
from . import register_family
from .base import Family, Instance
from .recess import SEED_STRIDE

_LOADED: dict[str, object] = {}


def _scenario(name: str):
    """The loaded scenario (once per process)."""
    if name not in _LOADED:
        from ..scenario import load_scenario

        _LOADED[name] = load_scenario(name)
    return _LOADED[name]


@register_family
class ScenarioFamily(Family):
    """A bundled scenario or a scenario file (module docstring)."""

    name = "scenario"
    OPTIONS: ClassVar[dict[str, float | str]] = {"scenario": "planar_steps"}

    def __init__(self, **options) -> None:
        from ..scenario import scenario_file

        super().__init__(**options)
        try:
            scenario_file(self.options["scenario"])
        except ScenarioError as error:  # an unknown bundled name, a missing file
            raise InputError(str(error), name="scenario") from None

    def parameters(self, rng: np.random.Generator) -> dict[str, float]:
        return {}

    def build(self, seed: int, index: int, params: dict[str, float]) -> Instance:
        from ..sim.loop import DEFAULT_RATE_HZ

        scenario = _scenario(self.options["scenario"])
        hints = dict(scenario.controller)
        return Instance(
            family=self.name,
            seed=seed,
            index=index,
            params={},
            robot=scenario.robot,
            path=scenario.path,
            scene=scenario.scene,
            duration=float(scenario.duration),
            rate=float(hints.get("rate", DEFAULT_RATE_HZ)),
            run_seed=seed * SEED_STRIDE + index,
            index_kwargs=dict(scenario.index_kwargs),
            hints=hints,
            fov=scenario.fov,
            kp=hints.get("kp", 10.0),
            options=dict(self.options),
        )

    def check(self, instance: Instance) -> tuple[np.ndarray | None, str]:
        from ..sim.loop import initial_configuration

        try:
            q0 = initial_configuration(
                instance.robot,
                instance.path.position(0.0),
                instance.scene.at(0.0),
                instance.index_kwargs,
                instance.run_seed,
            )
        except ValueError as error:
            return None, f"no start shape: {error}"
        return q0, "ok"
