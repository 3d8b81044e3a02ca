"""Run a sweep on Dask distributed into one resumable table (``DIR/runs.parquet``).

Every draw and every run is one Dask task (:mod:`avoidman.sweep.tasks`), on a
``LocalCluster`` of this machine by default (one worker process per core, one thread each,
BLAS / OpenMP / numba limited to one thread, bound to 127.0.0.1, no dashboard) or on the
scheduler at ``scheduler`` (``tcp://HOST:PORT``) with whatever workers it has. The client
submits the draws, and each kept instance's runs as soon as its draw arrives, with priority
to runs and to earlier instances, so the table fills instance by instance; rows are written as
they come (:class:`~avoidman.sweep.store.Store`), so an interrupted sweep keeps what it
finished, and the same spec into the same DIR runs only what is missing.

Exactly once: a task's id is the hash of what it computes; a row whose id is in the table is
never submitted again nor written twice. A run that raises comes back as a row with its error
(the sweep goes on). A worker that dies mid-task has its task rescheduled by Dask on another
worker (``distributed.scheduler.allowed-failures`` times, default 3); a task that kills every
worker it reaches is recorded with the error ``KilledWorker``. The table is written sorted in
the spec's task order, so the same spec and seeds give the same table (apart from the measured
times and host names) whatever the number of workers or machines.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import logging
import os
import re
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError
from . import require_sweep_packages, tasks
from .spec import SweepSpec
from .store import Store, read_rows

#: Seconds to wait for a scheduler given by address before giving up.
CONNECT_TIMEOUT_S = 10.0
#: Columns that hold measured times or places, which differ from one sweep to the next.
MEASURED = ("wall_s", "run_wall_s", "wall_time_s", "mean_period_s", "host")


@dataclass
class SweepResult:
    """What a sweep left in DIR: the instances' rows, the runs' rows (spec order), the files."""

    spec: SweepSpec
    out: Path
    instances: list[dict]
    runs: list[dict]
    submitted: int
    wall_s: float


@contextlib.contextmanager
def connect(
    scheduler: str | None = None, workers: int | None = None, timeout: float = CONNECT_TIMEOUT_S
) -> Iterator[object]:
    """A Dask client: of the scheduler at ``scheduler``, or of a new single-threaded
    ``LocalCluster`` with ``workers`` processes (default: one per core).

    Raises:
        InputError: a malformed address, a scheduler that does not answer within ``timeout``
            seconds, or a worker count below 1.
    """
    from distributed import Client, LocalCluster

    from .threads import single_threaded_children

    if scheduler is not None:
        if not re.fullmatch(r"(tcp|tls|ucx|ws|wss)://[^\s:/]+:\d+/?", scheduler):
            raise InputError(
                f"must be an address like tcp://HOST:PORT, got {scheduler!r}", name="--scheduler"
            )
        try:
            client = Client(scheduler, timeout=f"{timeout}s")
        except (OSError, TimeoutError) as error:
            raise InputError(
                f"no Dask scheduler answers at {scheduler} within {timeout:g} s ({error})",
                name="--scheduler",
            ) from None
        try:
            yield client
        finally:
            client.close()
        return
    count = (os.cpu_count() or 1) if workers is None else workers
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise InputError(f"must be an integer >= 1, got {workers!r}", name="--workers")
    with single_threaded_children():
        cluster = LocalCluster(
            n_workers=count,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            # the scheduler's HTTP routes (health, metrics) on a free loopback port, not 8787
            scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
            silence_logs=logging.CRITICAL,
            memory_limit=0,
        )
    try:
        with Client(cluster) as client:
            yield client
    finally:
        cluster.close()


def prepare_dir(out: str | os.PathLike, spec: SweepSpec, create: bool = True) -> Path:
    """DIR for ``spec``: created with ``sweep.json`` (the spec's digest), or one of its earlier
    sweeps.

    Raises:
        InputError: DIR holds the table of another spec, or a table without ``sweep.json``, or
            (``create`` false) no sweep at all.
    """
    from .. import __version__

    out = Path(out)
    meta = out / "sweep.json"
    if meta.is_file():
        known = json.loads(meta.read_text())
        if known.get("digest") != spec.digest:
            raise InputError(
                f"{out} holds the table of another spec ({known.get('name')!r} from "
                f"{known.get('source')}); give another --out or remove that directory",
                name="--out",
            )
        return out
    if (out / "runs.parquet").exists() or (out / "runs").is_dir():
        raise InputError(f"{out} holds a table but no sweep.json; give another --out", name="--out")
    if not create:
        raise InputError(f"{out} holds no sweep (no sweep.json)", name="--out")
    out.mkdir(parents=True, exist_ok=True)
    meta.write_text(
        json.dumps(
            {
                "name": spec.name,
                "source": spec.source,
                "digest": spec.digest,
                "avoidman_version": __version__,
                "spec": spec.normalized(),
            },
            indent=1,
        )
        + "\n"
    )
    return out


def _failed(kind: str, task: dict, identity: str, exc: BaseException) -> dict:
    """The row of a task whose future raised (its worker died too often, ...)."""
    row = {"draw_id" if kind == "draw" else "task_id": identity, **tasks._flat(task)}
    if kind == "draw":
        row["kept"] = False
    else:
        row.update(controller=task["controller"], params=json.dumps(task["params"], sort_keys=True))
    return {**row, "error": f"{type(exc).__name__}: {exc}"}


def run_sweep(
    spec: SweepSpec,
    out: str | os.PathLike,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = True,
    client=None,
) -> SweepResult:
    """Run every task of ``spec`` not yet in DIR's table (module docstring).

    Args:
        spec: the parsed spec. out: DIR. scheduler, workers: see :func:`connect`.
        progress: tqdm bars of the instances and the runs. client: an existing Dask client
            (then ``scheduler`` and ``workers`` are ignored).

    Raises:
        InputError: see :func:`prepare_dir` and :func:`connect`.
        MissingDependencyError: the ``sweep`` extra (Dask, pyarrow) is not installed.
    """
    require_sweep_packages()
    from distributed import as_completed
    from tqdm.auto import tqdm

    started = time.perf_counter()
    out = prepare_dir(out, spec)
    draws = Store(out, "instances", "draw_id")
    runs = Store(out, "runs", "task_id")
    draw_list = tasks.draw_tasks(spec)
    per_instance = len(spec.settings)
    position = {}  # task id -> its place in the spec's order
    by_draw = {}
    for number, task in enumerate(draw_list):
        by_draw[tasks.task_id(task)] = (number, task)
    known = {row["draw_id"]: row for row in draws.rows}

    def pending_runs(draw_id: str, q0) -> list[dict]:
        number, task = by_draw[draw_id]
        todo = []
        for offset, run in enumerate(tasks.run_tasks(spec, task, q0)):
            identity = tasks.task_id(tasks._identity(run))
            position[identity] = number * per_instance + offset
            if identity not in runs:
                todo.append(run)
        return todo

    # what is missing: draws not in the table, runs of kept instances not in the table
    plan = []
    for draw_id, (_, task) in by_draw.items():
        row = known.get(draw_id)
        if row is None:
            plan.append(("draw", task, draw_id))
        elif row["kept"]:
            for run in pending_runs(draw_id, json.loads(row["q0"])):
                plan.append(("run", run, tasks.task_id(tasks._identity(run))))

    def execute(client) -> int:
        """Submit the plan, then each kept instance's runs as its draw arrives; write rows."""
        meta = {}
        queue = as_completed()

        def submit(kind: str, task: dict, identity: str) -> None:
            # runs before draws, earlier instances first: the table fills instance by instance
            number = by_draw[tasks.task_id(tasks._draw_of(task))][0]
            priority = (len(by_draw) if kind == "run" else 0) + len(by_draw) - number
            function = tasks.draw if kind == "draw" else tasks.run
            future = client.submit(
                function, task, key=f"{kind}-{identity}", pure=False, priority=priority
            )
            meta[future.key] = (kind, task, identity)
            queue.add(future)

        for kind, task, identity in plan:
            submit(kind, task, identity)
        expected = sum(per_instance if kind == "draw" else 1 for kind, _, _ in plan)
        missing_draws = sum(kind == "draw" for kind, _, _ in plan)
        bars = (
            tqdm(total=missing_draws, desc="instances", disable=not progress or not missing_draws),
            tqdm(total=expected, desc="runs", unit="run", disable=not progress),
        )
        count = len(plan)
        try:
            for future in queue:
                kind, task, identity = meta.pop(future.key)
                try:
                    row = future.result()
                except Exception as exc:  # KilledWorker, a lost scheduler, ...
                    row = _failed(kind, task, identity, exc)
                future.release()
                if kind == "draw":
                    draws.add(row)
                    bars[0].update()
                    todo = []
                    if row["kept"] and not row.get("error"):
                        todo = pending_runs(identity, json.loads(row["q0"]))
                        for run in todo:
                            submit("run", run, tasks.task_id(tasks._identity(run)))
                    count += len(todo)
                    bars[1].total -= per_instance - len(todo)
                    bars[1].refresh()
                else:
                    row["task"] = position[identity]
                    runs.add(row)
                    bars[1].update()
        finally:
            for bar in bars:
                bar.close()
            draws.flush()
            runs.flush()
        return count

    submitted = 0
    if plan:
        context = (
            contextlib.nullcontext(client) if client is not None else connect(scheduler, workers)
        )
        with context as active:
            submitted = execute(active)
    order = {tasks.task_id(t): n for n, t in enumerate(draw_list)}
    draws.compact(lambda r: order.get(r["draw_id"], len(order)))
    runs.compact(lambda r: r.get("task", 0))
    return dataclasses.replace(
        collect(spec, out), submitted=submitted, wall_s=time.perf_counter() - started
    )


def collect(spec: SweepSpec, out: str | os.PathLike) -> SweepResult:
    """What DIR holds of ``spec`` now (computing nothing): its instances' rows and its runs'
    rows in the spec's order, every column of the table in each (also while a sweep runs).

    Raises:
        InputError: see :func:`prepare_dir`.
        MissingDependencyError: pyarrow (the ``sweep`` extra) is not installed.
    """
    require_sweep_packages("reading a sweep's table")
    out = prepare_dir(out, spec, create=False)
    draw_list = tasks.draw_tasks(spec)
    order = {tasks.task_id(t): n for n, t in enumerate(draw_list)}
    instance_rows = sorted(
        (r for r in read_rows(out, "instances", "draw_id") if r["draw_id"] in order),
        key=lambda r: order[r["draw_id"]],
    )
    position = {}
    for row in instance_rows:
        if row["kept"] and not row.get("error"):
            number = order[row["draw_id"]]
            for offset, run in enumerate(
                tasks.run_tasks(spec, draw_list[number], json.loads(row["q0"]))
            ):
                position[tasks.task_id(tasks._identity(run))] = number * len(spec.settings) + offset
    run_rows = sorted(
        (r for r in read_rows(out, "runs", "task_id") if r["task_id"] in position),
        key=lambda r: position[r["task_id"]],
    )
    return SweepResult(spec, out, instance_rows, run_rows, 0, 0.0)
