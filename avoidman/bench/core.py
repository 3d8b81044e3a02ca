"""The benchmark framework: settings, timing with medians and spreads, records and the table."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError


@dataclass(frozen=True)
class Settings:
    """Sizes and repeat counts of one benchmark run.

    Attributes:
        name: ``"full"``, ``"quick"`` or ``"tiny"`` (a smoke test: timings meaningless).
        batch: configurations of the batched analysis workloads (the issue's 10 000).
        batch_repeats: timed repeats of each batched avoidman call.
        single_calls: timed single-configuration calls (each on its own configuration).
        loop_sample: configurations of the batch that the Pinocchio loop times per repeat
            (``None``: the whole batch).
        rtb_sample: configurations that the Robotics Toolbox loops time per repeat.
        loop_repeats: timed repeats of each loop baseline.
        agreement_sample: configurations on which every implementation's singular values are
            compared (plus the single configuration).
        map_repeats: timed repeats of the 360 × 360 map (and of its batched numpy baseline).
        map_step_deg: grid step of the map (1° gives 360 × 360).
        map_loop_sample: reachable cells the per-cell loop times (extrapolated to the map).
        ga_warmup: GA generations at the target before timing (steady-state population).
        ga_generations: timed batched generations.
        ga_loop_generations: timed individual-by-individual generations.
        experiment_duration: simulated seconds of each whole experiment per scenario name
            (``None``: the scenario's full duration).
        experiment_repeats: whole-experiment runs per scenario.
        baseline_period_duration: simulated seconds of the run whose controller evaluates the
            GA individual by individual (the control-period baseline).
    """

    name: str = "full"
    batch: int = 10_000
    batch_repeats: int = 7
    single_calls: int = 300
    loop_sample: int | None = None
    rtb_sample: int = 2000
    loop_repeats: int = 3
    agreement_sample: int = 200
    map_repeats: int = 7
    map_step_deg: float = 1.0
    map_loop_sample: int = 1500
    ga_warmup: int = 30
    ga_generations: int = 500
    ga_loop_generations: int = 30
    experiment_duration: dict = field(default_factory=lambda: {})
    experiment_repeats: int = 3
    baseline_period_duration: float = 3.0

    @classmethod
    def full(cls) -> Settings:
        return cls()

    @classmethod
    def quick(cls) -> Settings:
        return cls(
            name="quick",
            batch_repeats=5,
            single_calls=100,
            loop_sample=2000,
            rtb_sample=200,
            loop_repeats=2,
            agreement_sample=50,
            map_repeats=5,
            map_loop_sample=300,
            ga_generations=150,
            ga_loop_generations=8,
            experiment_duration={"planar_steps": 10.0, "pa10_corner": 5.0},
            experiment_repeats=1,
            baseline_period_duration=1.0,
        )

    @classmethod
    def tiny(cls) -> Settings:
        """Tiny inputs, one repeat: exercises every code path in seconds (tests)."""
        return cls(
            name="tiny",
            batch=300,
            batch_repeats=1,
            single_calls=3,
            loop_sample=20,
            rtb_sample=3,
            loop_repeats=1,
            agreement_sample=5,
            map_repeats=1,
            map_step_deg=10.0,
            map_loop_sample=10,
            ga_warmup=2,
            ga_generations=3,
            ga_loop_generations=1,
            experiment_duration={"planar_steps": 0.2, "pa10_corner": 0.1, "planar_moving": 0.2},
            experiment_repeats=1,
            baseline_period_duration=0.1,
        )

    @classmethod
    def named(cls, name: str) -> Settings:
        factories = {"full": cls.full, "quick": cls.quick, "tiny": cls.tiny}
        if name not in factories:
            raise InputError(
                f"unknown settings {name!r}; choose one of {sorted(factories)}", name="settings"
            )
        return factories[name]()


@dataclass(frozen=True)
class Timing:
    """Samples of one measured quantity, in seconds per unit of work (configuration, period, …)."""

    samples: np.ndarray
    note: str = ""

    @property
    def median(self) -> float:
        return float(np.median(self.samples))

    @property
    def spread(self) -> tuple[float, float]:
        """(25th, 75th) percentiles of the samples."""
        low, high = np.percentile(self.samples, [25, 75])
        return float(low), float(high)

    def __repr__(self) -> str:
        return f"Timing(median={format_seconds(self.median)}, n={self.samples.size})"


@dataclass
class Target:
    """A speed target of the issue: the avoidman median within a budget, or a ratio reached."""

    text: str
    passed: bool | None  # None: not measured (a baseline could not run)
    value: str

    def to_dict(self) -> dict:
        return {"target": self.text, "passed": self.passed, "value": self.value}


@dataclass
class Record:
    """One row of the table: a workload, avoidman's timing and the baselines' timings.

    All times are seconds per unit of the workload (its name says which: per configuration, per
    map, per generation, per period or per run).
    """

    workload: str
    avoidman: Timing
    baselines: dict[str, Timing] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    targets: list[Target] = field(default_factory=list)

    @property
    def ratios(self) -> dict[str, float]:
        """baseline median / avoidman median, per baseline (above 1: avoidman is faster)."""
        return {name: t.median / self.avoidman.median for name, t in self.baselines.items()}

    def to_json(self) -> dict:
        low, high = self.avoidman.spread
        return {
            "workload": self.workload,
            "avoidman_s": self.avoidman.median,
            "baselines": {name: t.median for name, t in self.baselines.items()},
            "ratios": self.ratios,
            "avoidman_spread_s": [low, high],
            "samples": int(self.avoidman.samples.size),
            "targets": [t.to_dict() for t in self.targets],
            "notes": list(self.notes),
        }

    def ratio_target(self, baseline: str, minimum: float, what: str) -> None:
        """Add the target ``baseline / avoidman ≥ minimum`` (if that baseline ran)."""
        text = f"{what} ≥ {minimum:g}×"
        if baseline in self.baselines:
            ratio = self.ratios[baseline]
            self.targets.append(Target(text, ratio >= minimum, f"{ratio:.1f}×"))
        else:
            self.targets.append(Target(text, None, f"not measured ({baseline} did not run)"))

    def budget_target(self, budget_s: float, what: str) -> None:
        """Add the target ``avoidman median ≤ budget_s``."""
        median = self.avoidman.median
        self.targets.append(
            Target(
                f"{what} ≤ {format_seconds(budget_s)}", median <= budget_s, format_seconds(median)
            )
        )


# ------------------------------------------------------------------------------------ timing


def time_calls(function: Callable[[], object], repeats: int, per: int = 1) -> np.ndarray:
    """Wall-clock seconds of ``repeats`` calls of ``function``, each divided by ``per``."""
    out = np.empty(repeats)
    for k in range(repeats):
        start = time.perf_counter()
        function()
        out[k] = (time.perf_counter() - start) / per
    return out


def interleaved(
    functions: dict[str, tuple[Callable[[], object], int, int]],
) -> dict[str, np.ndarray]:
    """Time several implementations of one workload in alternation.

    Repeat r runs every function once (in the given order) before repeat r + 1 starts, so a
    change in the machine's load during the run affects all of them alike.

    Args:
        functions: name → (function, repeats, per): each call's time is divided by ``per``.

    Returns:
        name → seconds per unit, one sample per repeat.
    """
    samples: dict[str, list[float]] = {name: [] for name in functions}
    rounds = max(repeats for _, repeats, _ in functions.values())
    for r in range(rounds):
        for name, (function, repeats, per) in functions.items():
            if r < repeats:
                samples[name].extend(time_calls(function, 1, per))
    return {name: np.asarray(values) for name, values in samples.items()}


#: Name of the numpy-engine entry next to each compiled-engine timing.
NUMPY_ENGINE = "avoidman, numpy engine"


def compiled_engine() -> bool:
    """Whether the compiled engine is in force (then the numpy engine is timed beside it)."""
    from ..engine import compiled

    return compiled()


def on_engine(name: str, function: Callable[[], object]) -> Callable[[], object]:
    """``function`` run with the engine ``name`` (``"numba"`` or ``"numpy"``)."""
    from ..engine import use_engine

    def run():
        with use_engine(name):
            return function()

    return run


@contextmanager
def numba_threads(count: int):
    """Run a block with ``count`` numba threads (no-op on the numpy engine)."""
    if not compiled_engine():
        yield
        return
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(min(count, numba.config.NUMBA_NUM_THREADS))
    try:
        yield
    finally:
        numba.set_num_threads(before)


def elapsed(function: Callable[..., object], *args) -> float:
    """Wall-clock seconds of one call ``function(*args)``."""
    start = time.perf_counter()
    function(*args)
    return time.perf_counter() - start


# ------------------------------------------------------------------------------------ table


def format_seconds(seconds: float) -> str:
    """A time with a unit chosen for 3–4 significant digits (ns, µs, ms or s)."""
    if not np.isfinite(seconds):
        return str(seconds)
    magnitude = abs(seconds)
    for scale, unit in ((1.0, "s"), (1e-3, "ms"), (1e-6, "µs"), (1e-9, "ns")):
        if magnitude >= scale or unit == "ns":
            value = seconds / scale
            digits = 0 if abs(value) >= 100 else 1 if abs(value) >= 10 else 2
            return f"{value:.{digits}f} {unit}"
    raise AssertionError("unreachable")  # pragma: no cover


def format_ratio(ratio: float) -> str:
    return f"{ratio:.0f}×" if ratio >= 100 else f"{ratio:.1f}×" if ratio >= 1 else f"{ratio:.2f}×"


def format_table(records: Sequence[Record]) -> str:
    """The records as a Markdown table: workload, avoidman median and spread, baselines."""
    header = [
        "workload",
        "avoidman median",
        "spread (p25–p75)",
        "baselines: median (ratio = baseline / avoidman)",
    ]
    rows = []
    for record in records:
        low, high = record.avoidman.spread
        baselines = "; ".join(
            f"{name} {format_seconds(t.median)} ({format_ratio(record.ratios[name])})"
            for name, t in record.baselines.items()
        )
        rows.append(
            [
                record.workload,
                format_seconds(record.avoidman.median),
                f"{format_seconds(low)} – {format_seconds(high)}",
                baselines or "—",
            ]
        )
    widths = [max(len(row[k]) for row in [header, *rows]) for k in range(len(header))]

    def line(cells):
        return "| " + " | ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True)) + " |"

    separator = "|" + "|".join("-" * (w + 2) for w in widths) + "|"
    return "\n".join([line(header), separator, *(line(row) for row in rows)])


def format_targets(records: Sequence[Record]) -> str:
    lines = []
    for record in records:
        for target in record.targets:
            verdict = {True: "PASS", False: "MISS", None: "SKIP"}[target.passed]
            lines.append(f"{verdict}  {target.text}: {target.value}  [{record.workload}]")
    return "\n".join(lines)


def format_notes(records: Sequence[Record]) -> str:
    lines = []
    for record in records:
        for note in record.notes:
            lines.append(f"- {record.workload}: {note}")
    return "\n".join(lines)
