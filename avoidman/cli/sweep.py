"""``avoidman sweep``: run a spec's (instance, controller, parameters, seed) tasks on Dask."""

from __future__ import annotations


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "sweep", help="run a sweep spec on Dask (local cluster or a scheduler) into one table"
    )
    parser.add_argument("spec", help="bundled spec name (e.g. static_study) or a .toml file")
    parser.add_argument("--out", required=True, help="output directory (resumed if it exists)")
    parser.add_argument(
        "--scheduler", metavar="ADDRESS", default=None, help="tcp://HOST:PORT of a Dask scheduler"
    )
    parser.add_argument(
        "--workers", type=int, default=None, help="local worker processes (default: one per core)"
    )
    parser.add_argument("--no-figures", action="store_true", help="write no figures")
    parser.add_argument(
        "--status",
        action="store_true",
        help="only report what DIR holds now (also while a sweep runs); compute nothing",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(handler=run)


def run(args) -> int:
    from .._validation import check_count
    from ..sweep import require_sweep_packages
    from ..sweep.report import report
    from ..sweep.runner import collect, run_sweep
    from ..sweep.spec import load_spec
    from .output import check_output_dir

    if args.workers is not None:
        check_count(args.workers, "--workers", minimum=1)
    require_sweep_packages()
    check_output_dir(args.out, "--out")
    spec = load_spec(args.spec)
    if args.status:
        result = collect(spec, args.out)
    else:
        result = run_sweep(
            spec, args.out, scheduler=args.scheduler, workers=args.workers, progress=not args.quiet
        )
    report(result, figures=not args.no_figures)
    return 0
