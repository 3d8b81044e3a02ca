"""``python -m avoidman.bench [--quick] [--json FILE]``: every workload, one table, one machine.

Workloads (times per configuration, map, generation, period or run, as each name says):
all-link avoidance analysis of pa10, planar7 and panda for one configuration and a batch of
10 000 against a plain Pinocchio + numpy loop and Robotics Toolbox for Python; the 360 × 360
AMSIP map against numpy and a per-cell loop; one GA generation and one multiple-preview control
period, planar and PA10, against the same with the GA evaluated one individual at a time; the
planar and PA10 experiments. Robotics Toolbox comes with ``pip install 'avoidman[bench]'``;
without it, its baselines are skipped with the reason.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from .core import Settings, format_notes, format_table, format_targets
from .machine import format_machine, machine_info
from .runner import FAMILIES, run_all


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m avoidman.bench", description=__doc__.splitlines()[0]
    )
    size = parser.add_mutually_exclusive_group()
    size.add_argument(
        "--quick",
        action="store_true",
        help="fewer repeats and samples, short experiments (< 2 min)",
    )
    size.add_argument(
        "--tiny",
        action="store_true",
        help="smoke test: tiny inputs, one repeat (timings meaningless; for tests)",
    )
    parser.add_argument("--json", metavar="FILE", help="write the records as a JSON list")
    parser.add_argument(
        "--only",
        nargs="+",
        choices=FAMILIES,
        default=list(FAMILIES),
        help="run only these workload families",
    )
    args = parser.parse_args(argv)
    settings = Settings.named("quick" if args.quick else "tiny" if args.tiny else "full")

    def log(line: str) -> None:
        print(line, file=sys.stderr, flush=True)

    info = machine_info()
    start = time.perf_counter()
    records = run_all(settings, args.only, log=log)
    elapsed = time.perf_counter() - start

    print(f"avoidman benchmarks ({settings.name} run, {elapsed:.0f} s)\n")
    print(format_machine(info))
    print()
    print(format_table(records))
    targets = format_targets(records)
    if targets:
        print("\nTargets (medians):")
        print(targets)
    print("\nNotes:")
    print(format_notes(records))
    if args.json:
        path = Path(args.json)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps([r.to_json() for r in records], indent=2) + "\n")
        print(f"\nwrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
