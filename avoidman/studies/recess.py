"""The static recess family of the randomized study: random paths into a recess under an overhang.

Every instance is "of the same kind" as the bundled ``planar_steps`` scenario: the same planar
4-link arm (links of 100 cm, base at the origin), the same speed (7.5 cm/s), the same control
rate (30 Hz), shells, potential values and controller hints (single preview t̃ = 10 s, multiple
preview t̃ = 5 s with weights 0.3/0.65/0.05, default gains), and a path of five straight segments
A-B-C-D-E-F that climbs into, crosses and leaves a rectangular recess in the lower edge of an
overhanging object, 5 cm below its surface (see ``avoidman/scenarios/planar_steps.toml`` for why
the object is on the upper side). Drawn per instance from ``default_rng([seed, index])``
(uniformly, centimetres, in this order):

    y0 (height of A-B and E-F)  125 .. 155      x_a (A's abscissa)   -5 .. 30
    ab = |AB|                    55 .. 95       depth = |BC| = |DE|  55 .. 95
    width = |CD|                 60 .. 95       ef = |EF|            55 .. 95

(the bundled scenario is y0 = 140, x_a = 10 and 75 cm everywhere).

An instance is *skipped* when its path is not trackable from a collision-free start: the path
leaves the arm's reach, or the start shape (the 1-step GA run for 300 generations at A, as
``simulate`` chooses it, seeded ``seed * 100000 + index``) collides or has S <= 0, or at some
time (sampled every second) the S map (4-degree grid, both elbow branches) has no shape with
S > 0 (options ``start_generations`` = 300 and ``map_step_deg`` = 4 set that resolution,
for quick tests). Runs are seeded ``seed * 100000 + index`` too (docs/theory.md §6 for the controllers).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from .._validation import check_count
from . import register_family
from .base import Family, Instance

UNIT = 0.01  # metres per centimetre: every length below is in cm, the library works in metres
LINKS_CM = (100.0, 100.0, 100.0, 100.0)
SPEED_CM_S = 7.5
CLEARANCE_CM = 5.0
SHELL_CM = 10.0
RANGES_CM = {
    "y0": (125.0, 155.0),
    "x_a": (-5.0, 30.0),
    "ab": (55.0, 95.0),
    "depth": (55.0, 95.0),
    "width": (60.0, 95.0),
    "ef": (55.0, 95.0),
}
#: The bundled scenario's controller table (published preview settings).
HINTS = {
    "rate": 30.0,
    "single_horizon": 10.0,
    "multiple_horizon": 5.0,
    "weights": (0.3, 0.65, 0.05),
    "window": 15.0,
}
#: Seeds of an instance's start-shape GA and of its runs: ``seed * SEED_STRIDE + index``.
SEED_STRIDE = 100_000


def geometry(params: dict) -> tuple[np.ndarray, np.ndarray]:
    """Path corners A..F, (6, 2), and the object's polygon, (8, 2), in cm.

    The object's lower edge and recess are the path offset by the clearance towards the object
    (as in ``planar_steps``): lips B' = B + (-c, c) and E' = E + (c, c), inner corners C + (-c, c)
    and D + (c, c); the ends and the top lie beyond anything the arm can touch while on the path.
    """
    c = CLEARANCE_CM
    y0, x_a = params["y0"], params["x_a"]
    a = (x_a, y0)
    b = (x_a + params["ab"], y0)
    top = y0 + params["depth"]
    cc = (b[0], top)
    d = (b[0] + params["width"], top)
    e = (d[0], y0)
    f = (e[0] + params["ef"], y0)
    points = np.array([a, b, cc, d, e, f])
    right = max(320.0, f[0] + 85.0)
    roof = top + c + 40.0
    vertices = np.array(
        [
            (-100.0, y0 + c),
            (b[0] - c, y0 + c),
            (b[0] - c, top + c),
            (d[0] + c, top + c),
            (d[0] + c, y0 + c),
            (right, y0 + c),
            (right, roof),
            (-100.0, roof),
        ]
    )
    return points, vertices


_ROBOT = None


def planar_robot():
    """The family's arm (loaded once per process)."""
    global _ROBOT
    if _ROBOT is None:
        from ..kinematics import load_robot

        _ROBOT = load_robot("planar", lengths=[x * UNIT for x in LINKS_CM], load_geometry=False)
    return _ROBOT


@register_family
class Recess(Family):
    """Random recess objects and paths of the ``planar_steps`` kind (module docstring)."""

    name = "recess"
    #: the skip rules' resolution: GA generations of the start shape, grid step of the S maps
    OPTIONS: ClassVar[dict[str, float]] = {"start_generations": 300, "map_step_deg": 4.0}

    def parameters(self, rng: np.random.Generator) -> dict[str, float]:
        return {key: float(rng.uniform(low, high)) for key, (low, high) in RANGES_CM.items()}

    def build(self, seed: int, index: int, params: dict[str, float]) -> Instance:
        from ..scene import Polygon, PotentialShells, Scene
        from ..sim.paths import Polyline

        points, vertices = geometry(params)
        scene = Scene(
            [Polygon(vertices * UNIT, name="overhang")],
            shells=PotentialShells(SHELL_CM * UNIT),
            points_per_link=10,
        )
        path = Polyline(points * UNIT, SPEED_CM_S * UNIT)
        return Instance(
            family=self.name,
            seed=seed,
            index=index,
            params=dict(params),
            robot=planar_robot(),
            path=path,
            scene=scene,
            duration=float(path.duration),
            rate=HINTS["rate"],
            run_seed=seed * SEED_STRIDE + index,
            index_kwargs={"length_unit": UNIT},
            hints=dict(HINTS),
            options=dict(self.options),
        )

    def check(self, instance: Instance) -> tuple[np.ndarray | None, str]:
        from ..sim.loop import initial_configuration
        from ..sim.paths import path_reach_violation

        robot, scene, path = instance.robot, instance.scene, instance.path
        violation = path_reach_violation(robot, path, instance.duration)
        if violation is not None:
            return None, f"out of reach: {violation.describe(UNIT, 'cm')}"
        try:
            q0 = initial_configuration(
                robot,
                path.position(0.0),
                scene,
                instance.index_kwargs,
                instance.run_seed,
                generations=check_count(
                    self.options["start_generations"], "start_generations", minimum=1
                ),
            )
        except ValueError as error:
            return None, f"no start shape: {error}"
        problem = start_problem(instance, q0, scene)
        problem = problem or unsafe_time(instance, lambda t: scene, self.options["map_step_deg"])
        return (None, problem) if problem else (q0, "ok")


def start_problem(instance: Instance, q0: np.ndarray, world) -> str | None:
    """Why the start shape q0 is refused on the world at t = 0 (it collides, or S <= 0)."""
    from ..indices import amsip

    if world.in_collision(instance.robot.tip_positions(q0)).any():
        return "the start shape collides"
    if float(amsip(instance.robot, q0[None], world, **instance.index_kwargs)[0]) <= 0.0:
        return "the start shape has S <= 0"
    return None


def unsafe_time(instance: Instance, world_at, step_deg: float) -> str | None:
    """The first time (every second) at which the S map (grid step ``step_deg``, both elbow
    branches) of the world ``world_at(t)`` has no shape with S > 0 with the EE on the path, as
    a reason; ``None`` when there is none."""
    from ..optimize.maps import distribution_map

    for t in np.arange(0.0, instance.duration + 1e-9, 1.0):
        dmap = distribution_map(
            instance.robot,
            instance.path.position(t),
            index="amsip",
            scene=world_at(float(t)),
            step_deg=step_deg,
            branch="best",
            length_unit=UNIT,
            progress=False,
        )
        if not np.any(dmap.reachable & (dmap.values > 0.0)):
            return f"no shape with S > 0 at t = {t:.0f} s"
    return None
