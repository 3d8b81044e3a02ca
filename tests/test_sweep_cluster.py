"""The README's cluster recipe on 127.0.0.1: ``dask scheduler`` and two ``dask worker``
processes from the command line, ``avoidman sweep --scheduler``; one worker is killed while it
runs a task and the sweep's client is killed part way; the resumed table is complete, with each
run exactly once."""

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

import avoidman
from avoidman.sweep.spec import load_spec
from avoidman.sweep.store import read_rows

SPEC = """
[sweep]
name = "cluster"
[instances]
family = "recess"
seeds = [0]
n = 2
options = { start_generations = 20, map_step_deg = 30.0 }
[runs]
# long enough that the sweep is still running when the client is killed: on a fast machine
# 6 s runs (0.15 s of work each) let the whole sweep end, and its parts be compacted, between
# two polls for the first part on disk
duration = 40.0
[[controllers]]
name = "none"
[[controllers]]
name = "multiple"
grid = { kv = [0.3, 0.5, 0.7] }
"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start(args, log: Path) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(Path(avoidman.__file__).resolve().parents[1]))
    return subprocess.Popen(
        [sys.executable, "-m", *args],
        stdout=log.open("w"),
        stderr=subprocess.STDOUT,
        env=env,
        start_new_session=True,
    )


def wait_for(condition, what: str, limit: float = 300.0):
    """Poll ``condition`` until it returns something true (a guard, not a timed assertion)."""
    deadline = time.monotonic() + limit
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.1)
    pytest.fail(f"gave up waiting for {what}")


@pytest.fixture
def cluster(tmp_path):
    from distributed import Client

    address = f"tcp://127.0.0.1:{free_port()}"
    port = address.rsplit(":", 1)[1]
    procs = {
        "scheduler": start(
            [
                "dask",
                "scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                port,
                "--no-dashboard",
                "--dashboard-address",
                "127.0.0.1:0",
            ],
            tmp_path / "scheduler.log",
        )
    }
    client = None
    try:
        client = wait_for(lambda: _client(Client, address), "the scheduler", 120)
        for name in ("w1", "w2"):
            procs[name] = start(
                [
                    "dask",
                    "worker",
                    address,
                    "--name",
                    name,
                    "--nthreads",
                    "1",
                    "--no-nanny",
                    "--host",
                    "127.0.0.1",
                    "--no-dashboard",
                ],
                tmp_path / f"{name}.log",
            )
        client.wait_for_workers(2, timeout=120)
        yield address, client, procs
    finally:
        if client is not None:
            client.close()
        for proc in procs.values():
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGTERM)
        for proc in procs.values():
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)


def _client(Client, address):
    try:
        return Client(address, timeout="2s")
    except OSError:
        return None


def _worker_running_a_run(client, name):
    for worker, keys in client.processing().items():
        info = client.scheduler_info()["workers"].get(worker, {})
        if info.get("name") == name and any(str(k).startswith("run-") for k in keys):
            return worker
    return None


def test_a_killed_worker_and_a_killed_client_leave_a_complete_table(cluster, tmp_path):
    address, client, procs = cluster
    spec_file = tmp_path / "cluster.toml"
    spec_file.write_text(SPEC)
    out = tmp_path / "out"
    sweep = ["avoidman", "sweep", str(spec_file), "--scheduler", address, "--out", str(out)]
    first = start([*sweep, "--quiet"], tmp_path / "sweep1.log")
    try:
        wait_for(lambda: _worker_running_a_run(client, "w1"), "a run on worker w1")
        os.killpg(procs["w1"].pid, signal.SIGKILL)  # the worker dies mid-run
        procs["w1"].wait(timeout=30)
        # the client dies once some rows are on disk
        wait_for(lambda: list(out.glob("runs/part-*.parquet")), "the first rows on disk")
        os.killpg(first.pid, signal.SIGKILL)
        first.wait(timeout=30)
    finally:
        if first.poll() is None:
            os.killpg(first.pid, signal.SIGKILL)
    partial = read_rows(out, "runs", "task_id")
    assert 0 < len(partial) < 8
    resumed = subprocess.run(
        [sys.executable, "-m", *sweep, "--quiet", "--no-figures"],
        capture_output=True,
        text=True,
        timeout=600,
        env=dict(os.environ, PYTHONPATH=str(Path(avoidman.__file__).resolve().parents[1])),
    )
    assert resumed.returncode == 0, resumed.stderr
    rows = read_rows(out, "runs", "task_id")
    spec = load_spec(spec_file)
    assert len(rows) == 2 * len(spec.settings) == 8
    assert len({r["task_id"] for r in rows}) == 8  # each run exactly once
    assert sorted((r["index"], r["controller"], r["params"]) for r in rows) == sorted(
        (i, s.name, json.dumps(s.params, sort_keys=True)) for i in (0, 1) for s in spec.settings
    )
    assert all(r["error"] is None for r in rows), [r["error"] for r in rows]
    assert {r["task_id"] for r in partial} <= {r["task_id"] for r in rows}
    assert f"{len(rows)} runs" in resumed.stdout
