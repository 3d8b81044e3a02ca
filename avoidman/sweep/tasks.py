"""The tasks of a sweep and what a worker does with one: draw an instance, or run a controller.

A spec expands into *draw* tasks, one per (family options, seed, index), and *run* tasks, one
per kept instance and (controller, parameters) setting. A task is a small dict of JSON values
with a stable identity, the SHA-1 of its canonical JSON: the same spec gives the same task ids
on every machine, which is how a resumed sweep knows what is already in its table. A worker
rebuilds the instance from the family (:mod:`avoidman.studies.base`), so no robot model is ever
sent over the network; a run that raises returns its error as a row instead of raising.
"""

from __future__ import annotations

import hashlib
import json
import socket
import time
import traceback

from .spec import SweepSpec


def task_id(task: dict) -> str:
    """The task's identity: SHA-1 (20 hex digits) of its canonical JSON."""
    text = json.dumps(task, sort_keys=True, separators=(",", ":"))
    return hashlib.sha1(text.encode()).hexdigest()[:20]


def draw_tasks(spec: SweepSpec) -> list[dict]:
    """Every instance of the spec, in the spec's order (family options, seed, index)."""
    return [
        {"family": spec.family, "options": dict(options), "seed": seed, "index": index}
        for options in spec.family_settings
        for seed in spec.seeds
        for index in spec.indices
    ]


def run_tasks(spec: SweepSpec, draw: dict, q0) -> list[dict]:
    """The runs of one kept instance (its draw task and start shape), in the spec's order."""
    return [
        {
            **draw,
            "q0": q0,
            "controller": setting.name,
            "params": dict(setting.params),
            "duration": spec.duration,
        }
        for setting in spec.settings
    ]


def _draw_of(task: dict) -> dict:
    """The draw task of a run task (or the draw task itself)."""
    return {k: task[k] for k in ("family", "options", "seed", "index")}


def _identity(task: dict) -> dict:
    """What identifies a run (its start shape follows from its instance)."""
    return {k: v for k, v in task.items() if k != "q0"}


_limited = False


def _once_per_process() -> None:
    global _limited
    if not _limited:
        from .threads import limit_threads

        limit_threads()
        _limited = True


def _error(exc: BaseException) -> str:
    last = traceback.extract_tb(exc.__traceback__)[-1:] if exc.__traceback__ else []
    where = f" (at {last[0].filename}:{last[0].lineno})" if last else ""
    return f"{type(exc).__name__}: {exc}{where}"


def draw(task: dict) -> dict:
    """Worker side of a draw task: the instance's row (kept with its start shape, or the skip
    reason; ``error`` when the draw raised)."""
    from ..studies import Instance, make_family

    _once_per_process()
    started = time.perf_counter()
    row = {"draw_id": task_id(task), **_flat(task), "params": None, "q0": None}
    try:
        drawn = make_family(task["family"], **task["options"]).draw(task["seed"], task["index"])
    except Exception as exc:  # recorded, the sweep goes on
        row.update(kept=False, reason=None, error=_error(exc))
    else:
        kept = isinstance(drawn, Instance)
        row.update(
            kept=kept,
            reason=None if kept else drawn.reason,
            error=None,
            params=json.dumps(drawn.params),
            q0=json.dumps(drawn.q0.tolist()) if kept else None,
        )
    row["wall_s"] = time.perf_counter() - started
    return row


def run(task: dict) -> dict:
    """Worker side of a run task: one row of the table (the run's summary, or its error)."""
    import dataclasses

    from .. import __version__
    from ..studies import make_family
    from ..studies import run as run_instance

    _once_per_process()
    started = time.perf_counter()
    row = {
        "task_id": task_id(_identity(task)),
        **_flat(task),
        "controller": task["controller"],
        "params": json.dumps(task["params"], sort_keys=True),
        **{f"param.{k}": _scalar(v) for k, v in task["params"].items()},
        "avoidman_version": __version__,
        "host": socket.gethostname(),
    }
    try:
        family = make_family(task["family"], **task["options"])
        instance = family.instance(task["seed"], task["index"]).with_start(task["q0"])
        if task["duration"] is not None:
            instance = dataclasses.replace(
                instance, duration=min(instance.duration, task["duration"])
            )
        row["run_seed"] = instance.run_seed
        row.update(run_instance(instance, task["controller"], task["params"]))
        row["error"] = None
    except Exception as exc:  # recorded, the sweep goes on
        row["error"] = _error(exc)
    row["wall_s"] = time.perf_counter() - started
    return row


def _flat(task: dict) -> dict:
    """The instance's identity as columns: family, options (JSON and one column each)."""
    return {
        "family": task["family"],
        "options": json.dumps(task["options"], sort_keys=True),
        **{f"option.{k}": v for k, v in task["options"].items()},
        "seed": task["seed"],
        "index": task["index"],
    }


def _scalar(value):
    """A parameter as a table cell: numbers and strings as they are, lists as JSON."""
    return json.dumps(value) if isinstance(value, (list, tuple, dict)) else value
