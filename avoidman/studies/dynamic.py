r"""The dynamic study family: recess worlds with movers and popping blocks (docs/theory.md §9).

Instance i of seed s is a world of the static recess family (:mod:`avoidman.studies.recess`:
the same planar 4-link arm, path A..F, speed, rate, shells and controller settings) that a
camera at the EE sees only in part, and that moves. Every random choice comes from one
generator, ``numpy.random.default_rng([s, i])``: first the six recess parameters (so the
geometry is exactly that of static instance i of seed s), then the number of moving obstacles
and the parameters of two obstacles (both are always drawn, so that instance i does not depend
on how many obstacles it uses, nor on N).

**Popping blocks.** The recess object is built from five separate static blocks that fill its
polygon exactly (as the bundled ``planar_popup``): cut at x_A − 20 cm, at the lips B′ and E′
and at x_F + 15 cm. The true world is the static one; each block is seen only while it is in
the camera's field of view.

**The camera.** Every point within 40 cm of the next 15 s of path (``PathFieldOfView(0.4,
15)``; the family's options ``fov_radius_cm`` and ``fov_horizon_s``): the camera of the bundled
moving worlds, a wrist depth camera with a 58° field whose half-width is 40 cm about 73 cm ahead
(reasons in ``planar_moving.toml``). Each obstacle's first sighting (every 0.1 s) and its
warning (t_m minus that time, when it is seen before t_m) are recorded in the parameters.

**Moving obstacles** (1 or 2, each with probability 1/2), drawn uniformly:

    shape      a square (side s) or a disc (diameter s, a regular 16-gon), 1/2 each
    size s     15 .. 25 cm                    speed v    3.75 .. 15 cm/s (0.5 .. 2x the EE's)
    direction  0 .. 360 deg (of approach)     turn       0 .. 90 deg (the polygon's orientation)
    meeting    t_m = 8 s + u (T - 11 s), u in [0, 1), T the path's duration
    link       2, 3 or 4                      fraction   0.25 .. 0.75 along that link
    travel D   40 .. 100 cm

Each obstacle is a *thrust* aimed at the arm: its centre reaches, at t_m, the point m at that
fraction of that link of the *static optimum* at t_m, the shape of largest S (the
distribution map, 4° grid, both elbow branches, on the static world) with the EE on
r_d(t_m). With the option ``aim_any_shape = 1`` the aimed shape is instead any shape the arm
could take there: a cell drawn uniformly (by ``o{j}_shape``, u in [0, 1), drawn after all
the others so that the rest of an instance is the same) among the cells of that map with
S > 0, so that a thrust favours no controller's shapes (the static optimum is the shape an
S-seeking controller holds). It comes in a straight line along the drawn direction d from D before m, at
constant speed v, without turning, and goes back the same way: c(t) = m − v |t_m − t| d for
|t − t_m| ≤ D / v. A thrust, not a crossing: an obstacle that crossed the arm's workspace would
cross the chain of links from the base to the EE unless it passed round one of its ends, so
most crossings could not be avoided by any shape; a thrust can be, by folding a link away. It
appears when its thrust begins (present from the start when that is before t = 0) or later,
when it comes out of the fixture, and vanishes when its thrust ends or it goes back into the
fixture (sampled every 0.05 s): the obstacles move in the free space under and beside the
object. Two obstacles may pass through each other.

**Skips** (counted with their reasons; instances that no controller could pass, or that the
family cannot pose): an obstacle that overlaps the fixture at t_m; that appears inside or
next to the arm (within 10 cm, the shells' reach, of the static optimum at that time); that
covers the base or the
point r_d(t) of the path while the EE must be there (sampled every 0.05 s); and the static
family's rules on the true world: the path leaves the arm's reach, the start shape (the 1-step
GA for 300 generations at r_d(0) on what the camera sees at t = 0, as ``simulate`` chooses it)
collides with the true world or has S ≤ 0 there, or at some time (every second) the S map of
the true world at that time has no shape with S > 0.

A run (:func:`avoidman.studies.run`) *succeeds* when no link enters any object of the true
world and the EE stays within 1 mm of the path (the static family's criterion). It ends at its
first collision (``Instance.stop_on_collision``): its outcome is decided there, and collided
runs are most of a study's cost; the clearance and S of a collided run are those of its steps
up to that one. Runs are seeded as in the static family.

The geometric skip rules are decided by :meth:`Dynamic.build` (cheap: two S maps per
obstacle) and reported by :meth:`Dynamic.check` with the others.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .._validation import check_count
from ..errors import InputError
from ..scene import DynamicScene, MovingObject, Polygon, Scene, Waypoints
from ..sim.fov import PathFieldOfView
from . import recess, register_family
from .base import Family, Instance

UNIT = recess.UNIT
MAX_OBSTACLES = 2
#: Uniform ranges of each obstacle's parameters (cm, cm/s, degrees, s; ``meet`` is u).
OBSTACLE_RANGES = {
    "size": (15.0, 25.0),
    "speed": (3.75, 15.0),
    "direction": (0.0, 360.0),
    "turn": (0.0, 90.0),
    "meet": (0.0, 1.0),
    "fraction": (0.25, 0.75),
    "travel": (40.0, 100.0),
}
LINKS = (2, 3, 4)
MEET_START_S = 8.0
MEET_END_MARGIN_S = 3.0
DISC_SIDES = 16
BLOCK_NAMES = ("left", "lip_b", "recess_top", "lip_e", "right")
#: Sampling step (s) of the obstacles' motion for the fixture, base and path checks.
STEP_S = 0.05
#: An obstacle must appear farther than this from the static optimum (cm): the shells' reach.
APPEAR_CLEARANCE_CM = recess.SHELL_CM
#: Sampling step (s) of the camera's view of each obstacle (the recorded first sighting).
SIGHT_STEP_S = 0.1


@dataclass(frozen=True)
class Obstacle:
    r"""One moving obstacle of an instance, a thrust to the arm and back (cm, s).

    .. math::

        c(t) = m - v\,|t_m - t|\,d,\qquad |t - t_m| \le D / v

    Attributes:
        name: its object name (``mover1``, ``mover2``).
        outline_cm: (k, 2) its polygon about its centre.
        meet_point_cm: m, the point of the static optimum's link its centre reaches at t_m.
        direction: d, the unit direction of its approach. speed_cm_s: v. travel_cm: D.
        meet_s: t_m. link: the link aimed at (1-based). reference_q: the static optimum at t_m.
        t_on, t_off: its presence (``None``: from the start / to the end).
    """

    name: str
    outline_cm: np.ndarray
    meet_point_cm: np.ndarray
    direction: np.ndarray
    speed_cm_s: float
    travel_cm: float
    meet_s: float
    link: int
    reference_q: np.ndarray
    t_on: float | None
    t_off: float | None

    def centre(self, t) -> np.ndarray:
        """c(t) (cm), held at its start outside the thrust; ``t`` a number or an array."""
        back = np.minimum(self.speed_cm_s * np.abs(self.meet_s - np.asarray(t)), self.travel_cm)
        return self.meet_point_cm - back[..., None] * self.direction

    def polygon(self, t: float) -> Polygon:
        """The obstacle at time t (SI units), whether or not it is present then."""
        return Polygon((self.outline_cm + self.centre(float(t))) * UNIT, name=self.name)

    def moving_object(self) -> MovingObject:
        """The thrust as a :class:`~avoidman.scene.MovingObject` (waypoints, SI units)."""
        rise = self.travel_cm / self.speed_cm_s
        times = [self.meet_s - rise, self.meet_s, self.meet_s + rise]
        start = self.polygon(times[0])
        shift = (self.centre(self.meet_s) - self.centre(times[0])) * UNIT
        motion = Waypoints(times, [[0.0, 0.0], shift, [0.0, 0.0]])
        return MovingObject(start, motion, self.t_on, self.t_off)

    def present(self, t: float) -> bool:
        """Whether it exists at t (``t_on <= t < t_off``)."""
        return (self.t_on is None or self.t_on <= t) and (self.t_off is None or t < self.t_off)


@dataclass(frozen=True, eq=False)
class DynamicInstance(Instance):
    """An :class:`~avoidman.studies.base.Instance` of the dynamic family, with its parts.

    Attributes:
        obstacles: the moving obstacles (1 or 2), as aimed. blocks_cm: the five blocks' (4, 2)
            rectangles. static_scene: the recess object alone (the static world).
        problem: the geometric skip rule the draw breaks (``None``: none), reported by
            :meth:`Dynamic.check`.
    """

    obstacles: tuple = ()
    blocks_cm: tuple = ()
    static_scene: Scene | None = None
    problem: str | None = None

    def __repr__(self) -> str:
        movers = ", ".join(f"{o.name} at link {o.link} at {o.meet_s:.1f} s" for o in self.obstacles)
        return f"DynamicInstance({self.name}: {movers}, duration={self.duration:.1f} s)"


def blocks(params: dict) -> tuple[np.ndarray, ...]:
    """The five static blocks (cm) that fill the recess object's polygon exactly.

    Cut at x_A − 20, at the lips B′ and E′, and at x_F + 15 (module docstring).
    """
    points, vertices = recess.geometry(params)
    left, floor = vertices[0]
    lip_b, top = vertices[1][0], vertices[2][1]
    lip_e = vertices[3][0]
    right, roof = vertices[6]
    cuts = (left, points[0][0] - 20.0, lip_b, lip_e, points[5][0] + 15.0, right)
    bottoms = (floor, floor, top, floor, floor)
    return tuple(
        np.array([[x0, y], [x1, y], [x1, roof], [x0, roof]])
        for x0, x1, y in zip(cuts[:-1], cuts[1:], bottoms, strict=True)
    )


def obstacle_outline(params: dict, j: int) -> np.ndarray:
    """Obstacle j's polygon (cm) about the origin: a square of side s or a 16-gon of diameter s,
    turned by its ``turn`` angle."""
    size = params[f"o{j}_size"]
    turn = math.radians(params[f"o{j}_turn"])
    if params[f"o{j}_disc"]:
        angles = turn + 2.0 * math.pi * np.arange(DISC_SIDES) / DISC_SIDES
        radius = size / 2.0
    else:
        angles = turn + math.pi / 4.0 + 0.5 * math.pi * np.arange(4)
        radius = size / math.sqrt(2.0)
    return radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)


def s_map(robot, scene: Scene, target):
    """The S map with the EE on ``target`` (m): 4° grid, both elbow branches, on ``scene``."""
    from ..optimize.maps import distribution_map

    return distribution_map(
        robot,
        target,
        index="amsip",
        scene=scene,
        step_deg=4.0,
        branch="best",
        length_unit=UNIT,
        progress=False,
    )


def static_optimum(robot, scene: Scene, target) -> np.ndarray:
    """The shape of largest S with the EE on ``target`` (m): the best cell of :func:`s_map`."""
    return s_map(robot, scene, target).peaks(1)[0].q


def _overlaps(static_scene: Scene, obstacle: Obstacle, times) -> np.ndarray:
    """Whether the obstacle meets the fixture at each time (one of its edges within or crossing
    it; a convex obstacle inside the fixture has its edges inside)."""
    start = obstacle.outline_cm[None] + obstacle.centre(times)[:, None, :]
    end = np.roll(start, -1, axis=1)
    distance = static_scene.segment_distance(start * UNIT, end * UNIT).distance
    return distance.min(axis=1) <= 0.0


def _presence(static_scene: Scene, obstacle: Obstacle, duration: float):
    """(t_on, t_off): the thrust, cut where the obstacle is in the fixture (it comes out of it
    and goes back into it), or None when it overlaps the fixture at t_m."""
    meet = obstacle.meet_s
    if _overlaps(static_scene, obstacle, np.array([meet]))[0]:
        return None
    rise = obstacle.travel_cm / obstacle.speed_cm_s
    back = meet - np.arange(0.0, rise + 1e-9, STEP_S)
    hit = np.flatnonzero(_overlaps(static_scene, obstacle, back))
    t_on = float(back[hit[0] - 1] if hit.size else meet - rise)
    ahead = meet + np.arange(0.0, rise + 1e-9, STEP_S)
    hit = np.flatnonzero(_overlaps(static_scene, obstacle, ahead))
    t_off = float(ahead[hit[0]] if hit.size else meet + rise)
    return (None if t_on <= 0.0 else t_on), (None if t_off >= duration else t_off)


def any_shape(robot, scene: Scene, target, u: float) -> np.ndarray:
    """A shape with the EE on ``target`` (m) drawn by u in [0, 1): the cell number ⌊u K⌋, in
    row-major order, of the K cells of S > 0 of :func:`s_map` (the
    static optimum where no cell has S > 0: the family's skip rules then drop the instance)."""
    dmap = s_map(robot, scene, target)
    cells = np.argwhere(dmap.reachable & (dmap.values > 0.0))
    if not len(cells):
        return dmap.peaks(1)[0].q
    i, k = cells[min(int(u * len(cells)), len(cells) - 1)]
    return dmap.configuration(int(i), int(k))


def aim(
    params: dict, j: int, robot, static_scene: Scene, path, any_shape_aim: bool = False
) -> tuple[Obstacle | None, str | None]:
    """Obstacle j aimed at the static optimum, or with ``any_shape_aim`` at any shape (module
    docstring): ``(obstacle, None)``, or ``(None, reason)`` when it breaks a geometric skip
    rule."""
    duration = float(path.duration)
    meet = MEET_START_S + params[f"o{j}_meet"] * (duration - MEET_START_S - MEET_END_MARGIN_S)
    link = int(params[f"o{j}_link"])
    if any_shape_aim:
        q_ref = any_shape(robot, static_scene, path.position(meet), params[f"o{j}_shape"])
    else:
        q_ref = static_optimum(robot, static_scene, path.position(meet))
    tips = robot.tip_positions(q_ref)[:, :2] / UNIT
    s = params[f"o{j}_fraction"]
    point = tips[link - 1] + s * (tips[link] - tips[link - 1])
    angle = math.radians(params[f"o{j}_direction"])
    name = obstacle_name(j)
    obstacle = Obstacle(
        name,
        obstacle_outline(params, j),
        point,
        np.array([math.cos(angle), math.sin(angle)]),
        params[f"o{j}_speed"],
        params[f"o{j}_travel"],
        meet,
        link,
        q_ref,
        None,
        None,
    )
    presence = _presence(static_scene, obstacle, duration)
    if presence is None:
        return (
            None,
            f"{name} overlaps the fixture where it meets the arm (link {link} at {meet:.1f} s)",
        )
    obstacle = dataclasses.replace(obstacle, t_on=presence[0], t_off=presence[1])
    t_on = presence[0]
    if t_on is not None:
        q_on = static_optimum(robot, static_scene, path.position(t_on))
        clear = Scene([obstacle.polygon(t_on)]).link_distances(robot.tip_positions(q_on))
        if clear.distance.min() <= APPEAR_CLEARANCE_CM * UNIT:
            return None, (
                f"{name} appears within {APPEAR_CLEARANCE_CM:g} cm of the arm (the static "
                f"optimum) at {t_on:.2f} s"
            )
    end = duration if obstacle.t_off is None else obstacle.t_off
    times = np.arange(0.0 if t_on is None else t_on, end, STEP_S)
    base = robot.tip_positions(np.zeros(robot.n))[0, :2] / UNIT
    shape = Polygon(obstacle.outline_cm * UNIT, name=name)
    for label, where in (
        ("the base", np.broadcast_to(base, (times.size, 2))),
        ("the path point r_d(t)", path.position(times) / UNIT),
    ):
        inside = shape.signed_distance((where - obstacle.centre(times)) * UNIT) <= 0.0
        if inside.any():
            return None, f"{name} covers {label} at t = {times[np.argmax(inside)]:.2f} s"
    return obstacle, None


def first_sighting(instance: DynamicInstance, obstacle: Obstacle) -> float | None:
    """The first time (every :data:`SIGHT_STEP_S`) the camera sees the obstacle, or None."""
    start = 0.0 if obstacle.t_on is None else obstacle.t_on
    end = instance.duration if obstacle.t_off is None else min(obstacle.t_off, instance.duration)
    for t in np.arange(start, end, SIGHT_STEP_S):
        world = instance.scene.at(float(t))
        seen = instance.fov.visible(world, instance.path, float(t), instance.fov.horizon)
        if any(s and o.name == obstacle.name for o, s in zip(world.objects, seen, strict=True)):
            return float(t)
    return None


def count_skips(reasons) -> dict[str, int]:
    """How many skips of each kind: the reasons without the obstacle's name, times and links."""
    counts: dict[str, int] = {}
    for reason in reasons:
        kind = re.sub(r"^mover\d+ ", "", reason)
        kind = re.sub(r" (\(.*\)|at t = .*|at [\d.]+ s)$", "", kind)
        kind = re.sub(r" \(the static optimum\)", "", kind).split(":")[0]
        counts[kind] = counts.get(kind, 0) + 1
    return counts


def warned(params: dict) -> bool:
    """Whether the camera saw every obstacle of an instance before it met its link."""
    return all(
        not math.isnan(params[f"o{j}_warning_s"]) for j in range(1, int(params["obstacles"]) + 1)
    )


def obstacle_name(j: int) -> str:
    """The name of an instance's obstacle j (1-based), as collisions report it."""
    return f"mover{j}"


def seen_before(params: dict, name: str, t: float) -> bool:
    """Whether the camera had seen obstacle ``name`` (``"mover1"``, ``"mover2"``) by time t (its
    first sighting, ``o<j>_seen_s``, at or before t; an obstacle never seen: False).

    Raises:
        InputError: ``name`` is not one of the instance's obstacles.
    """
    names = [obstacle_name(j) for j in range(1, int(params["obstacles"]) + 1)]
    if name not in names:
        raise InputError(f"must be one of {names}, got {name!r}", name="name")
    seen = params[f"o{names.index(name) + 1}_seen_s"]
    return not math.isnan(seen) and seen <= t


@register_family
class Dynamic(Family):
    """Recess worlds with moving obstacles and popping blocks under a camera (module docstring).

    Options: ``fov_radius_cm`` and ``fov_horizon_s``, the camera (default 40 cm, 15 s),
    ``fov_memory`` (1: the camera keeps the standing objects it has seen,
    :class:`~avoidman.sim.memory.SceneMemory`; default 0), ``aim_any_shape`` (1: each thrust
    aimed at a shape drawn among those of S > 0 rather than at the static optimum; default 0),
    and the
    recess family's ``start_generations`` and ``map_step_deg`` (the skip rules' resolution).
    """

    name = "dynamic"
    OPTIONS: ClassVar[dict[str, float]] = {
        "fov_radius_cm": 40.0,
        "fov_horizon_s": 15.0,
        "fov_memory": 0.0,
        "aim_any_shape": 0.0,
        **recess.Recess.OPTIONS,
    }

    def parameters(self, rng: np.random.Generator) -> dict[str, float]:
        params = recess.Recess().parameters(rng)  # first: the static instance's geometry
        params["obstacles"] = float(rng.integers(1, MAX_OBSTACLES + 1))
        for j in range(1, MAX_OBSTACLES + 1):  # both always drawn: the stream does not depend
            params[f"o{j}_disc"] = float(rng.integers(2))  # on how many are used
            params[f"o{j}_link"] = float(LINKS[int(rng.integers(len(LINKS)))])
            for key, (low, high) in OBSTACLE_RANGES.items():
                params[f"o{j}_{key}"] = float(rng.uniform(low, high))
        for j in range(1, MAX_OBSTACLES + 1):  # last: the draws above are as they were
            params[f"o{j}_shape"] = float(rng.uniform())
        return params

    def build(self, seed: int, index: int, params: dict[str, float]) -> DynamicInstance:
        """The instance; the derived timings join ``params`` (``o{j}_meet_s``, ``o{j}_t_on_s``
        (0: from the start), ``o{j}_t_off_s`` (inf: never), ``o{j}_seen_s`` (the camera's first
        sighting, NaN: never) and ``o{j}_warning_s`` (t_m minus it, NaN: not seen before t_m))."""
        static = recess.Recess().build(seed, index, params)
        params = dict(static.params)
        robot, path, static_scene = static.robot, static.path, static.scene
        obstacles, problem = [], None
        for j in range(1, int(params["obstacles"]) + 1):
            obstacle, problem = aim(
                params, j, robot, static_scene, path, bool(self.options["aim_any_shape"])
            )
            if problem is not None:
                break
            obstacles.append(obstacle)
            params[f"o{j}_meet_s"] = obstacle.meet_s
            params[f"o{j}_t_on_s"] = 0.0 if obstacle.t_on is None else obstacle.t_on
            params[f"o{j}_t_off_s"] = math.inf if obstacle.t_off is None else obstacle.t_off
        cells = blocks(params)
        objects = [Polygon(b * UNIT, name=n) for b, n in zip(cells, BLOCK_NAMES, strict=True)]
        objects += [o.moving_object() for o in obstacles]
        fov = PathFieldOfView(
            self.options["fov_radius_cm"] * UNIT,
            self.options["fov_horizon_s"],
            memory=bool(self.options["fov_memory"]),
        )
        instance = DynamicInstance(
            family=self.name,
            seed=seed,
            index=index,
            params=params,
            robot=robot,
            path=path,
            scene=DynamicScene(objects, static_scene.shells, static_scene.points_per_link),
            duration=static.duration,
            rate=static.rate,
            run_seed=static.run_seed,
            index_kwargs=dict(static.index_kwargs),
            hints=dict(static.hints),
            fov=fov,
            options=dict(self.options),
            stop_on_collision=True,
            obstacles=tuple(obstacles),
            blocks_cm=cells,
            static_scene=static_scene,
            problem=problem,
        )
        for j, obstacle in enumerate(obstacles, start=1):
            seen = first_sighting(instance, obstacle)
            params[f"o{j}_seen_s"] = math.nan if seen is None else seen
            early = seen is not None and seen <= obstacle.meet_s
            params[f"o{j}_warning_s"] = obstacle.meet_s - seen if early else math.nan
        return instance

    def check(self, instance: DynamicInstance) -> tuple[np.ndarray | None, str]:
        """The geometric rules, then the static family's on the true world (module docstring)."""
        from ..sim.loop import initial_configuration
        from ..sim.paths import path_reach_violation
        from ..sim.window import PreviewWindow

        if instance.problem is not None:
            return None, instance.problem
        robot, scene, path = instance.robot, instance.scene, instance.path
        violation = path_reach_violation(robot, path, instance.duration)
        if violation is not None:
            return None, f"out of reach: {violation.describe(UNIT, 'cm')}"
        seen = PreviewWindow(path, 0.0, 0.0, scene, fov=instance.fov).scene
        generations = check_count(self.options["start_generations"], "start_generations", minimum=1)
        try:
            q0 = initial_configuration(
                robot,
                path.position(0.0),
                seen,
                instance.index_kwargs,
                instance.run_seed,
                generations,
            )
        except ValueError as error:
            return None, f"no start shape: {error}"
        problem = recess.start_problem(instance, q0, scene.at(0.0))
        problem = problem or recess.unsafe_time(instance, scene.at, self.options["map_step_deg"])
        return (None, problem) if problem else (q0, "ok")
