"""All-link avoidance analysis (¹M_i, ranks, singular values, axes, V_i) against the loops."""

from __future__ import annotations

import warnings

import numpy as np

from ..analysis import SingularityWarning, analyze
from ..engine import use_engine
from ..kinematics import load_robot
from .baselines import BaselineUnavailable, PinocchioLoop, RTBLoop
from .core import (
    NUMPY_ENGINE,
    Record,
    Settings,
    Timing,
    compiled_engine,
    elapsed,
    interleaved,
    numba_threads,
    on_engine,
)

ROBOTS = ("pa10", "planar7", "panda")

RTB_DH = RTBLoop.NAMES["dh"]
PINOCCHIO = "Pinocchio loop"  # the plain loop of the 10× target: one svd call per link

#: Largest difference of singular values allowed between implementations.
AGREEMENT = 1e-9


def _baselines(robot, log) -> tuple[list, list[str]]:
    """The loops that can run here, and the reasons for those that cannot."""
    loops, skipped = [PinocchioLoop(robot), PinocchioLoop(robot, stacked=True)], []
    for engine in ("dh", "ets"):
        try:
            loops.append(RTBLoop(robot, engine))
        except BaselineUnavailable as error:
            skipped.append(f"Robotics Toolbox baselines skipped: {error}")
            log(f"  {robot.name}: {skipped[-1]}")
            break
    return loops, skipped


def check_agreement(robot, configurations: np.ndarray, loops) -> float:
    """Largest singular-value difference between avoidman and every loop (asserted ≤ 1e-9).

    Ranks and V_i are compared too: ranks exactly, V_i to 1e-9 relative.

    Raises:
        AssertionError: an implementation disagrees.
    """
    ours = analyze(robot, configurations)
    single = analyze(robot, configurations[0])
    worst = float(np.max(np.abs(single.singular_values - ours.singular_values[0])))
    for loop in loops:
        results = loop.run(loop.prepare(configurations))
        sigma = np.array([r.singular_values for r in results])
        rank = np.array([r.rank for r in results])
        volume = np.array([r.volume for r in results])
        difference = float(np.max(np.abs(sigma - ours.singular_values)))
        if difference > AGREEMENT:
            raise AssertionError(
                f"{robot.name}: {loop.name} singular values differ from avoidman's by "
                f"{difference:.3g} (> {AGREEMENT:g})"
            )
        if not np.array_equal(rank, ours.rank):
            raise AssertionError(f"{robot.name}: {loop.name} ranks differ from avoidman's")
        np.testing.assert_allclose(volume, ours.volume, rtol=1e-9, atol=1e-12)
        worst = max(worst, difference)
    return worst


def run(settings: Settings, log=print, robots=ROBOTS) -> list[Record]:
    """The single-configuration and batched analysis workloads of each robot."""
    records = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SingularityWarning)
        for name in robots:
            records.extend(_robot(load_robot(name, load_geometry=False), settings, log))
    return records


def _robot(robot, settings: Settings, log) -> list[Record]:
    batch = robot.random_configurations(settings.batch, seed=0)
    loops, skipped = _baselines(robot, log)
    worst = check_agreement(robot, batch[: settings.agreement_sample], loops)
    names = ", ".join(["avoidman", *(loop.name for loop in loops)])
    agreement = (
        f"singular values of {names} agree to 1e-9 (max |Δσ| = {worst:.1e} over "
        f"{settings.agreement_sample} configurations; ranks equal, V_i to 1e-9)"
    )
    log(f"  {robot.name}: {agreement}")
    single = _single(robot, batch, loops, settings)
    batched = _batched(robot, batch, loops, settings)
    for record in batched:
        record.notes.extend([agreement, *skipped])
    return [single, *batched]


def _loop_sample(loop, settings: Settings, batch: np.ndarray) -> int:
    if isinstance(loop, PinocchioLoop):
        return len(batch) if settings.loop_sample is None else min(settings.loop_sample, len(batch))
    return min(settings.rtb_sample, len(batch))


def _single(robot, batch, loops, settings: Settings) -> Record:
    """One configuration per call: ``analyze(robot, q)`` against one loop iteration."""
    count = min(settings.single_calls, len(batch))
    configurations = batch[:count]
    analyze(robot, configurations[0])  # warm caches and lazy imports
    engines = {"avoidman": lambda q: analyze(robot, q)}
    if compiled_engine():

        def numpy_analyze(q):
            with use_engine("numpy"):
                return analyze(robot, q)

        engines[NUMPY_ENGINE] = numpy_analyze
        numpy_analyze(configurations[0])
    samples = {name: [] for name in engines}
    prepared = {}
    for loop in loops:
        samples[loop.name] = []
        prepared[loop.name] = loop.prepare(configurations)
        loop.run(prepared[loop.name][:1])
    rtb_count = min(settings.rtb_sample, count)
    # alternate implementations call by call, so that load changes hit all alike
    for k in range(count):
        for name, function in engines.items():
            samples[name].append(elapsed(function, configurations[k]))
        for loop in loops:
            if isinstance(loop, PinocchioLoop) or k < rtb_count:
                samples[loop.name].append(elapsed(loop.run, prepared[loop.name][k : k + 1]))
    record = Record(
        f"analysis {robot.name}, one configuration (per configuration)",
        Timing(np.asarray(samples.pop("avoidman"))),
        {name: Timing(np.asarray(values)) for name, values in samples.items()},
    )
    record.notes.append(
        f"{count} calls of analyze(robot, q), each on its own configuration; RTB loops on the "
        f"first {rtb_count}"
    )
    record.budget_target(15e-6, f"one {robot.name} configuration")
    record.ratio_target(PINOCCHIO, 5.0, f"one {robot.name} configuration vs Pinocchio loop")
    return record


def _batched(robot, batch, loops, settings: Settings) -> list[Record]:
    """``analyze(robot, Q)`` with Q of ``settings.batch`` rows against the loops.

    On the compiled engine, once on one numba thread (the targets) and once on two, beside the
    numpy engine; the loops are timed once and shown in both records.
    """
    threads = (1, 2) if compiled_engine() else (None,)
    functions = {}
    for count in threads:

        def ours(count=count):
            with numba_threads(count or 1):
                return analyze(robot, batch)

        ours()  # warm-up (and the threaded driver's compilation)
        functions[count] = (ours, settings.batch_repeats, len(batch))
    notes = [f"avoidman: {settings.batch_repeats} calls of analyze(robot, Q), Q of {len(batch)}"]
    if compiled_engine():
        numpy_engine = on_engine("numpy", lambda: analyze(robot, batch))
        numpy_engine()
        functions[NUMPY_ENGINE] = (numpy_engine, settings.batch_repeats, len(batch))
    for loop in loops:
        count = _loop_sample(loop, settings, batch)
        prepared = loop.prepare(batch[:count])
        functions[loop.name] = (
            lambda loop=loop, prepared=prepared: loop.run(prepared),
            settings.loop_repeats,
            count,
        )
        notes.append(
            f"{loop.name}: {settings.loop_repeats} runs over {count} of the configurations"
        )
    samples = interleaved(functions)
    baselines = {name: Timing(values) for name, values in samples.items() if name not in threads}
    records = []
    for count in threads:
        suffix = "" if count is None else f", {count} thread{'s' if count > 1 else ''}"
        record = Record(
            f"analysis {robot.name}, batch of {len(batch)}{suffix} (per configuration)",
            Timing(samples[count]),
            dict(baselines),
            notes=["; ".join(notes)],
        )
        if count in (None, 1):
            record.ratio_target(PINOCCHIO, 25.0, f"batched {robot.name} vs Pinocchio loop")
            record.ratio_target(RTB_DH, 300.0, f"batched {robot.name} vs RTB loop")
        records.append(record)
    return records
