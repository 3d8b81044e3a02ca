"""Seconds from ``avoidman demo`` (live view) to its URL and to the arm's first move.

    python scripts/bench_demo_start.py [--cold] [--duration 20]

Starts ``python -m avoidman demo --duration D`` (the ``avoidman`` command) as a user would and timestamps its output: the line with
the meshcat URL, and the first update of the run's progress bar (the simulation has started, the
view shows the arm moving). ``--cold`` first deletes the numba cache files of the installed
package (a fresh machine's first run). The engine is whatever ``AVOIDMAN_ENGINE`` says.
"""

from __future__ import annotations

import argparse
import os
import selectors
import subprocess
import sys
import time
from pathlib import Path


def clear_cache() -> int:
    import avoidman

    removed = 0
    for path in Path(avoidman.__file__).parent.rglob("*.nb[ic]"):
        path.unlink()
        removed += 1
    return removed


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cold", action="store_true")
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--out", default="avoidman-out-start")
    args = parser.parse_args()
    if args.cold:
        print(f"removed {clear_cache()} numba cache files")
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    start = time.perf_counter()
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "avoidman",
            "demo",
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
    )
    selector = selectors.DefaultSelector()
    selector.register(process.stdout, selectors.EVENT_READ, "out")
    selector.register(process.stderr, selectors.EVENT_READ, "err")
    url = moving = None
    errors = ""
    while selector.get_map():
        for key, _ in selector.select(timeout=1.0):
            data = key.fileobj.read(1) if key.data == "err" else key.fileobj.readline()
            if not data:
                selector.unregister(key.fileobj)
                continue
            now = time.perf_counter() - start
            if key.data == "out" and url is None and "http://127.0.0.1" in data:
                url = now
            if key.data == "err":
                errors += data
                if moving is None and "%|" in errors:
                    moving = now
    code = process.wait()
    total = time.perf_counter() - start
    print(f"load average at the start {load}; exit {code}; total {total:.1f} s")
    print(f"URL printed at {url:.1f} s" if url is not None else "no URL printed", file=sys.stdout)
    print(f"arm moving at {moving:.1f} s" if moving is not None else "no progress bar seen")
    return code


if __name__ == "__main__":
    raise SystemExit(main())
