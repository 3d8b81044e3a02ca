"""Seconds from ``avoidman demo`` (live view) to its URL and to the arm's first move.

    python scripts/bench_demo_start.py [--cold] [--duration 20] [--which planar|pa10]

Starts ``python -m avoidman demo --duration D`` (the ``avoidman`` command) as a user would and
timestamps its output: the line with the meshcat URL, and the first update of the run's
progress bar (the simulation has started, the view shows the arm moving), with the demo's own
CPU seconds until each (what an idle machine would take in wall time). It prints the demo's
line on its engine (numpy until the compiled kernels were ready, and when) and the CPU seconds
of the demo and its children. ``--cold`` gives the demo an empty numba cache (a fresh
``NUMBA_CACHE_DIR``: a fresh machine's first run). The engine is whatever ``AVOIDMAN_ENGINE``
says.
"""

from __future__ import annotations

import argparse
import os
import resource
import selectors
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def cpu_seconds(pid: int) -> float:
    """CPU seconds (user + system) a running process has used so far, from /proc (NaN
    elsewhere): on a loaded machine, what an idle one would take in wall time, this process's
    part (its server and compiling child run beside it)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return float("nan")
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cold", action="store_true")
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--which", default="planar", choices=("planar", "pa10"))
    parser.add_argument("--out", default="avoidman-out-start")
    args = parser.parse_args()
    env = dict(os.environ)
    cache = None
    if args.cold:
        cache = tempfile.TemporaryDirectory(prefix="numba-cache-")
        env["NUMBA_CACHE_DIR"] = cache.name
        print(f"empty numba cache {cache.name}")
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    start = time.perf_counter()
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "avoidman",
            "demo",
            args.which,
            "--out",
            args.out,
            "--duration",
            str(args.duration),
            "--no-hold",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        bufsize=1,
        env=env,
    )
    selector = selectors.DefaultSelector()
    selector.register(process.stdout, selectors.EVENT_READ, "out")
    selector.register(process.stderr, selectors.EVENT_READ, "err")
    url = moving = None
    engine = "no engine line"
    errors = ""
    while selector.get_map():
        for key, _ in selector.select(timeout=1.0):
            data = key.fileobj.read(1) if key.data == "err" else key.fileobj.readline()
            if not data:
                selector.unregister(key.fileobj)
                continue
            now = time.perf_counter() - start
            if key.data == "out" and url is None and "http://127.0.0.1" in data:
                url, url_cpu = now, cpu_seconds(process.pid)
            if key.data == "out" and data.startswith("engine:"):
                engine = data.strip()
            if key.data == "err":
                errors += data
                if moving is None and "%|" in errors:
                    moving, moving_cpu = now, cpu_seconds(process.pid)
    code = process.wait()
    total = time.perf_counter() - start
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    if cache is not None:
        cache.cleanup()
    print(f"load average at the start {load}; exit {code}; total {total:.1f} s")
    print(f"CPU of the demo and its children {usage.ru_utime + usage.ru_stime:.1f} s; {engine}")
    if url is None:
        print("no URL printed")
    else:
        print(f"URL printed at {url:.1f} s (the demo's own CPU until then: {url_cpu:.2f} s)")
    if moving is None:
        print("no progress bar seen")
    else:
        print(f"arm moving at {moving:.1f} s (the demo's own CPU until then: {moving_cpu:.2f} s)")
    return code


if __name__ == "__main__":
    raise SystemExit(main())
