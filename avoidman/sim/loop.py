"""The fixed-step control loop: controller, limits, integration, collision checks, the log."""

from __future__ import annotations

import time
import warnings

import numpy as np
from tqdm.auto import tqdm

from .. import engine
from .._validation import check_positive
from ..control.base import Command, ControlContext, Controller, LoopState
from ..control.law import resolve_task
from ..control.limits import (
    BOUND_SLACK,
    LimitedRate,
    joint_rate_bounds,
    limited_tracking_law,
)
from ..errors import InputError, UnreachableError
from ..indices import avoidance_singular_values, measures_from_singular_values
from ..optimize.ga import OneStepGA
from .checks import check_run
from .log import ARRAYS, CollisionEvent, SimulationLog, info_arrays
from .memory import SceneMemory
from .window import PreviewWindow

#: The video rate the method was designed for.
DEFAULT_RATE_HZ = 30.0


def initial_configuration(
    robot, target, scene=None, index_kwargs=None, seed: int = 0, generations: int = 300
) -> np.ndarray:
    """The best shape for the EE at ``target``: the 1-step GA run for many generations.

    Args:
        robot: the arm. target: (m,) EE position. scene: working scene (AMSIP) or ``None``
        (AMSI). index_kwargs: the index's keyword arguments. seed: GA seed.
        generations: generations at the fixed target.

    Raises:
        UnreachableError: no reachable shape was found (the target is out of reach).
    """
    ga = OneStepGA(
        robot,
        fitness="amsip" if scene is not None else "amsi",
        scene=scene,
        population=64,
        seed=seed,
        fitness_kwargs=index_kwargs or {},
    )
    best = None
    for _ in range(generations):
        best = ga.step(target)
    if best is None or not best.ok:
        raise UnreachableError(
            f"no configuration puts the end-effector on {np.round(target, 4).tolist()}"
        )
    return best.q


def simulate(
    robot,
    path,
    controller: Controller,
    *,
    scene=None,
    duration: float | None = None,
    dt: float = 1.0 / DEFAULT_RATE_HZ,
    q0=None,
    kp: float = 10.0,
    index_kwargs: dict | None = None,
    seed: int = 0,
    stop_on_collision: bool = False,
    substeps: int = 2,
    viewer=None,
    progress: bool = True,
    scenario_name: str = "custom",
    window_factory=PreviewWindow,
    fov=None,
    stop=None,
) -> SimulationLog:
    """Run a controller along an EE path at a fixed control period (docs/theory.md §6).

    Every period: compute the forward pass once (tips, J_1..J_n: the controller's
    :class:`~avoidman.control.LoopState`), ask the controller for its command through its camera
    window (one GA generation per period for the preview controllers), and integrate

    .. math::

        \\dot q = J_n^+ (\\dot r_d + K_p (r_d - r)) + L_n v

    over the period in ``substeps`` midpoint-rule steps, re-evaluating J_n at each (v is held).
    A controller may instead return its own joint velocity q̇_c (held over the period), which is
    then the whole q̇, or is added to the tracking law J_n⁺(ṙ_d + K_p(r_d − r)) unprojected
    (:class:`~avoidman.control.Command`); such a q̇ is clipped into the step's bounds below. The
    URDF's joint position and velocity limits bound q̇ over each step; a joint that would cross
    its bound is held there and the EE task is re-solved with the others (saturation in the
    null space, :func:`~avoidman.control.limits.limited_tracking_law`); only when no joint can
    be spared does the shape motion shrink, and then the EE task. Such steps are logged as
    saturated. Collisions are checked every period on whole link segments (exact distance,
    docs/theory.md §10) and logged with time, link and the link's deepest point; the log's
    clearance is the smallest link distance; the run goes on unless ``stop_on_collision``.

    The world may move (docs/theory.md §9): collisions, U and S are measured every period
    against the true world ``scene.at(t)``. An on-line controller sees it only through its
    camera window (the objects in the field of view ``fov`` at t, and its prediction of them);
    its :class:`~avoidman.control.ControlContext` holds what the camera sees at t = 0. An
    off-line controller is given the world as known at t = 0, ``scene.at(0)``; a controller
    whose class sets ``oracle = True`` is given the true time-varying scene. The default start
    shape is the best one for what the camera sees at t = 0, so it knows nothing unseen either.

    Args:
        robot: the arm. path: the desired EE path (``position``, ``velocity``, ``duration``).
        controller: a :class:`~avoidman.control.Controller`.
        scene: the world: a :class:`~avoidman.scene.Scene`, a
            :class:`~avoidman.scene.DynamicScene`, or ``None``.
        duration: seconds to simulate (default: the path's duration).
        dt: control period (default 1/30 s).
        q0: initial configuration (default: :func:`initial_configuration` at r_d(0)).
        kp: K_p of the tracking law (1/s): a number >= 0 or one per task row.
        index_kwargs: keyword arguments of the indices (``length_unit``, ``ke``, ``ku``).
        seed: seed of every random choice (GA, initial shape).
        stop_on_collision: end the run at the first collision.
        substeps: integration steps per period.
        viewer: an object with ``display(q, ...)`` (e.g. the meshcat viewer), or ``None``.
        progress: show a progress bar.
        window_factory: builds the camera window (tests swap in a stricter one).
        fov: the camera's field of view (:mod:`avoidman.sim.fov`); ``None`` sees everything.
        stop: an object with ``is_set()`` (a ``threading.Event``, set on Ctrl-C by the
            command line): once set, the run ends after the current period, logged so far.

    Returns:
        The :class:`~avoidman.sim.log.SimulationLog`.

    Raises:
        InputError: the initial configuration does not put the EE on r_d(0), a bad period,
            duration, gain, seed or path, a non-redundant arm, a path faster than the arm can
            follow (:mod:`avoidman.sim.checks`).
        ResourceLimitError: more control periods than :data:`~avoidman.sim.checks.MAX_STEPS`.
        UnreachableError: no initial configuration puts the EE on r_d(0).
    """
    dt = check_positive(dt, "dt", "seconds")
    duration, steps, kp, seed, substeps = check_run(
        robot, path, duration=duration, dt=dt, kp=kp, seed=seed, substeps=substeps
    )
    index_kwargs = dict(index_kwargs or {})
    rows = robot.task_rows
    camera = {"fov": fov}
    if getattr(fov, "memory", False):  # one memory for the run's windows
        camera["memory"] = SceneMemory()
    first_window = window_factory(path, 0.0, controller.horizon, scene, **camera)
    if q0 is None:
        q0 = initial_configuration(
            robot, path.position(0.0), first_window.scene, index_kwargs, seed
        )
    q = robot.check_q(q0, "q0").astype(float).copy()
    start_error = np.linalg.norm(robot.ee_position(q)[rows] - path.position(0.0))
    if start_error > 1e-3:
        raise InputError(
            f"q0 puts the end-effector {start_error:.4g} m away from the path start "
            f"{np.round(path.position(0.0), 4).tolist()}"
        )
    offline_path = path if getattr(controller, "offline", False) else None
    known = _known_world(controller, scene, first_window)
    controller.reset(
        ControlContext(robot, known, index_kwargs, dt, seed, q.copy(), offline_path, kp)
    )
    length_unit = index_kwargs.get("length_unit", 1.0)
    ke, ku = index_kwargs.get("ke", 1.0), index_kwargs.get("ku", 1.0)
    record = {name: [] for name in ARRAYS}
    no_scene = np.full(robot.n, np.inf)
    collisions: list[CollisionEvent] = []
    future: list[list[np.ndarray]] = []
    infos: list[dict] = []
    started = time.perf_counter()
    bar = tqdm(range(steps), desc=controller.name, unit="step", disable=not progress, leave=False)
    for k in bar:
        t = k * dt
        tips, jacobians = engine.kinematics(robot, q)
        window = (
            first_window if k == 0 else window_factory(path, t, controller.horizon, scene, **camera)
        )
        world = scene.at(t) if scene is not None else None  # the truth, whatever the camera saw
        target = path.position(t)
        # one decomposition serves the log's σ and ¹E = Σ_{i<n} V_i (unit weights)
        sigma, rank = avoidance_singular_values(jacobians)
        energy = float(measures_from_singular_values(sigma[:-1], rank[:-1], length_unit).sum())
        potential = float(engine.potential(world, tips)) if world is not None else 0.0
        # exact distance of every link segment (docs/theory.md §10); a collision is D_i <= 0
        clearance = world.link_distances(tips).distance if world is not None else no_scene
        hits = world.collisions(tips) if clearance.min() <= 0.0 else []
        not_ee = np.linalg.norm(tips[1:] - tips[-1], axis=1) > 1e-9  # links not ending at the EE
        for hit in hits:
            collisions.append(
                CollisionEvent(t, hit.link, hit.fraction, hit.position, hit.object_name, hit.depth)
            )
        state = LoopState.from_kinematics(robot, q, tips, jacobians, target, path.velocity(t), kp)
        command = controller.command(t, q, window, state)
        future.append(command.future_shapes)
        infos.append(dict(command.info))
        q_next, qdot, leak, saturated = _integrate(robot, q, path, t, dt, command, kp, substeps)
        for name, value in (
            ("t", t),
            ("q", q.copy()),
            ("qdot", qdot),
            ("tips", tips),
            ("target", target),
            ("E", energy),
            ("U", potential),
            ("S", ke * energy + ku * potential),
            ("sv", sigma),
            ("tracking_error", float(np.linalg.norm(tips[-1, rows] - target))),
            ("saturated", saturated),
            ("collided", bool(hits)),
            ("clearance", float(clearance.min())),
            ("clearance_non_ee", float(clearance[not_ee].min(initial=np.inf))),
            ("link_clearance", clearance),
            ("null_leak", leak),
            ("visible_objects", 0 if window.scene is None else len(window.scene.objects)),
        ):
            record[name].append(value)
        if viewer is not None:
            _show(viewer, q, t, command, window, scene)
        q = q_next
        if (hits and stop_on_collision) or (stop is not None and stop.is_set()):
            break
    bar.close()
    arrays = {name: np.asarray(values) for name, values in record.items()}
    arrays.update(info_arrays(infos))
    return SimulationLog(
        arrays,
        collisions,
        controller.name,
        scenario_name,
        dt,
        time.perf_counter() - started,
        future,
        infos,
    )


def _known_world(controller: Controller, scene, first_window):
    """What a controller is set up with (docs/theory.md §9): the true scene for an oracle, the
    world at t = 0 for an off-line controller, what the camera sees at t = 0 for the others."""
    if scene is None:
        return None
    if getattr(controller, "oracle", False):
        return scene
    if controller.offline:
        return scene.at(0.0)
    return first_window.scene


def _integrate(robot, q, path, t, dt, command, kp, substeps):
    """Advance q over one period [t, t + dt]; returns (q, mean q̇, max null leak, saturated).

    The tracking part reads the desired path only inside the present period.
    """
    h = dt / substeps
    saturated = False
    leak = 0.0
    mean_qdot = np.zeros_like(q)
    for j in range(substeps):
        now = t + j * h
        # q̇ bounds of this step from its start: the whole step stays within the limits
        bounds = joint_rate_bounds(q, robot.lower, robot.upper, robot.velocity_limit, h)
        # midpoint rule (second order): the law at q, then at q + h/2 q̇, the second one used
        rate, _ = _law(robot, q, path, now, command, kp, bounds)
        q_half = np.clip(q + 0.5 * h * rate.qdot, robot.lower, robot.upper)
        rate, step_leak = _law(robot, q_half, path, now + 0.5 * h, command, kp, bounds)
        leak = max(leak, step_leak)
        saturated |= rate.limited
        q = np.clip(q + rate.qdot * h, robot.lower, robot.upper)  # rounding only
        mean_qdot += rate.qdot / substeps
    return q, mean_qdot, leak, saturated


def _law(robot, q, path, now, command: Command, kp, bounds):
    """The limited tracking law at (q, now) and the EE velocity ‖J_n q̇_null‖ its shape part
    adds (zero up to rounding; 0 for a controller's own joint velocity, which has no such part).
    """
    ee_position, ee_jacobian = engine.ee_kinematics(robot, q)
    error = path.position(now) - ee_position[robot.task_rows]
    task_velocity = path.velocity(now) + kp * error
    if command.joint_velocity is None:
        rate = limited_tracking_law(ee_jacobian, task_velocity, command.null_velocity, *bounds)
        return rate, float(np.linalg.norm(ee_jacobian @ rate.null_part))
    qdot = np.asarray(command.joint_velocity, dtype=float)
    if command.add_task_law:
        qdot = resolve_task(ee_jacobian, task_velocity, np.zeros(robot.n))[0] + qdot
    return _bounded(qdot, *bounds), 0.0


def _bounded(qdot: np.ndarray, low: np.ndarray, high: np.ndarray) -> LimitedRate:
    """A controller's own q̇ clipped into the step's bounds; clipped joints count as clamped."""
    clipped = np.clip(qdot, low, high)
    clamped = np.abs(clipped - qdot) > BOUND_SLACK
    return LimitedRate(clipped, np.zeros_like(clipped), clamped)


def _show(viewer, q, t, command, window, scene=None) -> None:
    """One frame for the viewer (rate-limited on its side; a viewer never stops a run): the
    world at its true time-t poses with what the camera sees, when the viewer draws worlds."""
    points = None
    if window.horizon > 0:
        points = window.visible_path()
        if points.shape[-1] == 2:
            points = np.column_stack([points, np.zeros(len(points))])
    try:
        if scene is not None and hasattr(viewer, "show_world"):
            viewer.show_world(scene, t, window)
        viewer.display(q, t=t, ghosts=command.future_shapes, window=points)
    except Exception as error:  # the viewer warns and goes headless by itself; belt and braces
        warnings.warn(f"viewer failed ({error}); going on without it", stacklevel=3)
