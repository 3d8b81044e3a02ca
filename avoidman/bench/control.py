"""Closed loop: multiple-preview control periods inside running simulations, whole experiments.

A control period is timed inside ``simulate`` as the camera window's construction (what the
camera sees of the world), ``controller.command(t, q, window)`` (three GA generations, one per
future time, and the preview law) plus the tracking law's integration
over the period (``avoidman.sim.loop._integrate``: two midpoint steps, each J_n⁺ and L_n at two
points, saturation). The simulator's own per-period bookkeeping (the logged indices, the
collision check) is not part of the period; it is in the whole-experiment time.
"""

from __future__ import annotations

import time
from contextlib import contextmanager

import numpy as np

from ..cli.simulate import controller_hints, make_controller
from ..control import Controller, MultiplePreview, controller_class, controller_names
from ..engine import use_engine
from ..scenario import load_scenario
from ..sim import loop as sim_loop
from ..sim.loop import simulate
from ..sim.window import PreviewWindow
from .baselines import LoopGA
from .core import NUMPY_ENGINE, Record, Settings, Timing, compiled_engine

SCENARIOS = {"planar": "planar_steps", "PA10": "pa10_corner"}
MOVING = "planar_moving"
BUDGETS = {"planar": 1.0e-3, "PA10": 2.5e-3}
#: The preview QP's period budgets (≤ 2 ms planar, ≤ 5 ms PA10).
PREVIEW_QP_BUDGETS = {"planar": 2.0e-3, "PA10": 5.0e-3}
#: Simulated seconds of each registered controller's timed run (at most the experiment's).
REGISTERED_SPAN_S = 10.0


class TimedController(Controller):
    """Wraps a controller and records the wall time of each ``command``."""

    def __init__(self, inner: Controller) -> None:
        self.inner = inner
        self.name = inner.name
        self.horizon = inner.horizon
        self.offline = getattr(inner, "offline", False)
        self.times: list[float] = []

    def reset(self, context) -> None:
        super().reset(context)
        self.inner.reset(context)

    def command(self, t, q, window, state=None):
        start = time.perf_counter()
        command = self.inner.command(t, q, window, state)
        self.times.append(time.perf_counter() - start)
        return command


class LoopGAMultiplePreview(MultiplePreview):
    """Multiple preview whose GA decodes and scores one individual at a time (the baseline)."""

    name = "multiple (loop GA)"

    def reset(self, context) -> None:
        super().reset(context)
        self.ga = LoopGA(
            context.robot,
            scene=context.scene,
            fitness_kwargs=context.index_kwargs,
            population=self.population,
            elite=self.elite,
            seed=context.seed,
            initial_q=None if context.q0 is None else context.q0[None],
        )


@contextmanager
def _timed_integration(times: list[float]):
    """Record the time of every tracking-law integration of ``simulate`` (one per period)."""
    original = getattr(sim_loop, "_integrate", None)
    if original is None:  # pragma: no cover - the loop was restructured; time commands only
        yield False
        return

    def timed(*args, **kwargs):
        start = time.perf_counter()
        result = original(*args, **kwargs)
        times.append(time.perf_counter() - start)
        return result

    sim_loop._integrate = timed
    try:
        yield True
    finally:
        sim_loop._integrate = original


def timed_run(scenario, controller: Controller, duration: float, q0=None):
    """One ``simulate`` run, with the scenario's camera (``scenario.fov``).

    Returns:
        ``(log, wall, periods, parts)``: the log, the run's wall seconds, seconds per period
        (camera window + command + law) and a dict of the parts per period (``"window"``: the
        camera's view of the world, ``"command"``, and ``"law"`` when the loop's integration
        could be timed).
    """
    timed = TimedController(controller)
    law: list[float] = []
    windows: list[float] = []

    def window(*args, **kwargs):
        start = time.perf_counter()
        made = PreviewWindow(*args, **kwargs)
        windows.append(time.perf_counter() - start)
        return made

    with _timed_integration(law) as with_law:
        start = time.perf_counter()
        log = simulate(
            scenario.robot,
            scenario.path,
            timed,
            scene=scenario.scene,
            duration=duration,
            index_kwargs=scenario.index_kwargs,
            q0=q0,
            progress=False,
            scenario_name=scenario.name,
            window_factory=window,
            fov=getattr(scenario, "fov", None),
        )
        wall = time.perf_counter() - start
    steps = len(timed.times)
    parts = {"window": np.asarray(windows[-steps:]), "command": np.asarray(timed.times)}
    if with_law:
        parts["law"] = np.asarray(law[:steps])
    return log, wall, sum(parts.values()), parts


def moving_world_record(settings: Settings, log=print) -> Record:
    """The multiple-preview period on ``planar_moving`` (a box that moves, a 40 cm camera)
    beside the same period on ``planar_steps``, the runs alternating (static, moving, static,
    ...) so that the machine's load weighs on both alike. The whole 50 s run in every setting but
    ``tiny``: the box exists from 32 s on."""
    moving, static = load_scenario(MOVING), load_scenario(SCENARIOS["planar"])
    duration = settings.experiment_duration.get(MOVING, moving.duration)
    periods: dict[str, list[np.ndarray]] = {MOVING: [], static.name: []}
    for _ in range(settings.experiment_repeats):
        for scenario in (static, moving):
            controller = make_controller("multiple", controller_hints(scenario))
            run_log, _, period, _ = timed_run(scenario, controller, duration)
            periods[scenario.name].append(period)
    log(
        f"  experiment {MOVING}: {run_log.steps} periods, up to "
        f"{int(run_log.visible_objects.max())} objects seen"
    )
    baseline = f"the same on {static.name} (static, seen whole), runs alternating"
    record = Record(
        f"moving-world multiple-preview period {MOVING} (per period)",
        Timing(np.concatenate(periods[MOVING])),
        {baseline: Timing(np.concatenate(periods[static.name]))},
        notes=[
            "camera window (its field of view: which objects it sees, their velocities) + "
            "command (three GA generations, each scored on the camera's prediction of the world "
            f"at its future time) + tracking law, over {duration:g} s of {MOVING} "
            f"({run_log.steps} periods × {settings.experiment_repeats} runs), each run "
            f"alternating with one on {static.name}"
        ],
    )
    record.ratio_target(
        baseline, 1.0 / 1.3, f"{static.name} period / {MOVING} period (moving ≤ 1.3× static)"
    )
    return record


def _baseline_controller(controller: MultiplePreview) -> LoopGAMultiplePreview:
    return LoopGAMultiplePreview(
        horizon=controller.step_ahead,
        weights=controller.weights,
        kv=controller.kv,
        population=controller.population,
        elite=controller.elite,
    )


def registered_periods_record(label: str, scenario, duration: float, q0) -> Record:
    """The preview QP's period beside every other registered on-line controller's: each runs
    ``duration`` s of the scenario from the same start shape (the off-line planners, which plan
    in ``reset``, are left out)."""
    hints = controller_hints(scenario)
    timings = {}
    for name in controller_names():
        if not controller_class(name).offline:
            _, _, periods, _ = timed_run(scenario, make_controller(name, hints), duration, q0=q0)
            timings[name] = Timing(periods)
    record = Record(
        f"control period of each registered controller {label} (per period, preview_qp)",
        timings.pop("preview_qp"),
        timings,
        notes=[
            f"camera window + command + tracking law, timed inside simulate on {scenario.name}, "
            f"{duration:g} s from the same q0, every on-line controller of the registry"
        ],
    )
    record.budget_target(PREVIEW_QP_BUDGETS[label], f"preview_qp period {label}")
    return record


def run(settings: Settings, log=print) -> list[Record]:
    periods_records, experiment_records = [], []
    for label, name in SCENARIOS.items():
        scenario = load_scenario(name)
        hints = controller_hints(scenario)
        duration = settings.experiment_duration.get(name, scenario.duration)
        walls, periods, commands, laws = [], [], [], []
        for _ in range(settings.experiment_repeats):
            controller = make_controller("multiple", hints)
            run_log, wall, period, parts = timed_run(scenario, controller, duration)
            walls.append(wall)
            periods.append(period)
            commands.append(parts["command"])
            laws.append(parts.get("law", np.zeros(0)))
        q0, steps = run_log.q[0], run_log.steps
        collisions = len(run_log.collisions)
        log(f"  experiment {name}: {steps} periods, {collisions} collision events")
        base_duration = min(settings.baseline_period_duration, duration)
        _, _, base_periods, _ = timed_run(
            scenario, _baseline_controller(controller), base_duration, q0=q0
        )
        baselines = {"same controller, GA one individual at a time": Timing(base_periods)}
        if compiled_engine():
            with use_engine("numpy"):
                numpy_controller = make_controller("multiple", hints)
                _, _, numpy_periods, _ = timed_run(scenario, numpy_controller, duration)
            baselines = {NUMPY_ENGINE: Timing(numpy_periods), **baselines}
        law = np.concatenate(laws)
        what = (
            f"command (median {np.median(np.concatenate(commands)) * 1e3:.2f} ms) + tracking "
            f"law (median {np.median(law) * 1e3:.2f} ms)"
            if law.size
            else "command only (the loop's integration could not be timed)"
        )
        record = Record(
            f"multiple-preview control period {label} (per period)",
            Timing(np.concatenate(periods)),
            baselines,
            notes=[
                f"{what}, timed inside simulate on {name} ({steps} periods × "
                f"{settings.experiment_repeats} runs); baseline over the first "
                f"{base_duration:g} s ({base_periods.size} periods) from the same q0; the "
                "numpy engine over the same run once"
            ],
        )
        record.budget_target(BUDGETS[label], f"multiple-preview period {label}")
        periods_records.append(record)
        span = min(REGISTERED_SPAN_S, duration)
        periods_records.append(registered_periods_record(label, scenario, span, q0))
        if name == "planar_steps":
            periods_records.append(moving_world_record(settings, log))
        full = duration >= scenario.duration
        span = (
            f"{scenario.duration:g} s"
            if full
            else f"first {duration:g} s of {scenario.duration:g} s"
        )
        experiment_records.append(
            Record(
                f"experiment {name}, multiple preview, {span} simulated (per run)",
                Timing(np.asarray(walls)),
                notes=[
                    f"simulate(..., MultiplePreview) as `avoidman simulate {name} --controller "
                    "multiple` runs it, including the initial shape search (300 GA "
                    f"generations); {settings.experiment_repeats} run(s)"
                    + ("" if full else "; shortened (--quick)")
                ],
            )
        )
    return periods_records + experiment_records
